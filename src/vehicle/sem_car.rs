//! The reference Shell Eco-marathon car assembled from its components: body, DC motors,
//! gear pairs, freewheels, PWM controller and battery.
//!
//! With the freewheel **engaged** the motor speed is tied to the wheel, ω = G·v/r, and the
//! electrical loop is solved in closed form (docs/model.md §8):
//!
//! ```text
//! electrical model:  I_m = (d·E − k·ω) / (R + n·d²·r_b/η)     (E, r_b: pack Thevenin source)
//!                    I_b = n·d·I_m/η,   V_b = E − r_b·I_b
//! datasheet curve:   T = h·T_s·(1 − ω/n_0),  I_m = T/k + I_0,  P_b = n·V_m·I_m/η,
//!                    I_b from (E − r_b·I_b)·I_b = P_b
//! ```
//!
//! with η = η(I_m, h) from the controller map (fixed-point iterations). The drive force is
//! F = n·T·G·η_g/r. While the freewheel **overruns**, the rotor follows
//! J·dω/dt = T(ω) in closed form (exponential while driven, linear friction spin-down while
//! the chopper passes no current), see [`SemCar::free_rotor`].

use serde::{Deserialize, Serialize};

use crate::effects::{Adjust, Interval, ModelKind, Nominal};
use crate::error::Result;
use crate::vehicle::battery::{Battery, BatteryParams};
use crate::vehicle::body::{Body, RoadLoad, GRAVITY_MPS2};
use crate::vehicle::controller::{Controller, ControllerParams};
use crate::vehicle::freewheel::Freewheel;
use crate::vehicle::motor::{DcMotor, DrivenLine, MotorModel};
use crate::vehicle::transmission::Transmission;

/// Parameters of the SEM car as stored in a vehicle file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SemCarParams {
    /// Vehicle name.
    pub name: String,
    /// File kind tag, `"sem_car"` (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// One-line description.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    pub body: Body,
    pub motor: DcMotor,
    pub transmission: Transmission,
    #[serde(default)]
    pub freewheel: Freewheel,
    pub controller: ControllerParams,
    pub battery: BatteryParams,
    /// Effects the measurement code applies on top of the car (docs/measurement.md), e.g. an
    /// idle draw fitted by `ecotwin calibrate`; the forward simulation does not model them.
    #[serde(default, skip_serializing_if = "Vec::is_empty", rename = "effect")]
    pub effects: Vec<crate::effects::EffectSpec>,
}

/// Validated SEM car.
#[derive(Debug, Clone)]
pub struct SemCar {
    pub params: SemCarParams,
    pub body: Body,
    pub motor: DcMotor,
    pub transmission: Transmission,
    pub freewheel: Freewheel,
    pub controller: Controller,
    pub battery: Battery,
    /// G / r [rad/m]: motor speed per unit of vehicle speed.
    pub motor_rad_per_m: f64,
    /// Standby current I_s drawn beside the motors whenever the car is on [A]
    /// (`controller.standby_current_a`).
    pub standby_current_a: f64,
    /// Controller efficiency at the motor's no-load current, by throttle (the map's column
    /// used by [`SemCar::driven_line`], tabulated once).
    idle_efficiency: crate::table::Table1,
}

/// Every powertrain signal at one instant (per motor where marked).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriveState {
    pub throttle: f64,
    pub duty: f64,
    /// Motor speed [rad/s].
    pub motor_speed_rad_s: f64,
    /// Armature current of one motor [A].
    pub motor_current_a: f64,
    /// Shaft torque of one motor [N·m] (may be ≤ 0: then the freewheel overruns).
    pub motor_torque_nm: f64,
    /// Tractive force at the wheels [N].
    pub drive_force_n: f64,
    pub controller_efficiency: f64,
    /// Pack current [A]: the controller's draw plus the standby current I_s.
    pub battery_current_a: f64,
    pub battery_voltage_v: f64,
    /// Battery terminal power [W] (the standby draw's share included).
    pub battery_power_w: f64,
    /// Standby draw V_b·I_s [W] (booked as `aux`).
    pub standby_w: f64,
    /// Pack chemical power OCV·I [W].
    pub chemical_power_w: f64,
    /// Copper loss of all motors [W].
    pub copper_w: f64,
    /// No-load (friction) loss of all motors [W].
    pub no_load_w: f64,
    /// Gear loss [W].
    pub gear_w: f64,
    /// Controller loss [W].
    pub controller_w: f64,
    /// Battery internal loss (ohmic + RC) [W].
    pub battery_internal_w: f64,
    /// The datasheet curve asked for more voltage or power than the pack can give (the
    /// duty is capped at 1): a limit of that model, reported as a violation.
    pub voltage_limited: bool,
    /// The controller's current limit holds the armature current at I_lim.
    pub current_limited: bool,
}

/// The pack while only the standby current flows, from [`SemCar::standby`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Standby {
    /// Pack current I_s [A], terminal voltage [V], terminal power V_b·I_s [W] and chemical
    /// power OCV·I_s [W].
    pub current_a: f64,
    pub voltage_v: f64,
    pub power_w: f64,
    pub chemical_w: f64,
}

/// A stop on the standby draw, from [`SemCar::stand`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Standing {
    /// Terminal (booked as `aux`) and chemical energy of the wait [J].
    pub terminal_j: f64,
    pub chemical_j: f64,
    /// State of charge and RC voltage of one cell [V] at its end.
    pub soc: f64,
    pub v_rc: f64,
}

/// Result of integrating one free (overrunning) rotor over an interval.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FreeRotor {
    /// Duration actually integrated [s] (shorter than asked when the rotor catches the wheel).
    pub duration_s: f64,
    /// Rotor speed at the end [rad/s].
    pub omega_end_rad_s: f64,
    /// The rotor caught up with the wheel at the end of the interval.
    pub engaged: bool,
    /// ∫I dt [A·s], ∫I² dt [A²·s], ∫ω dt [rad], ∫ω·I dt [A·rad] of one motor.
    pub int_current: f64,
    pub int_current_sq: f64,
    pub int_omega: f64,
    pub int_omega_current: f64,
}

/// The pack's state at the start of an interval: SoC, the RC voltage of a cell [V] and the
/// previous interval's pack current [A] (the first guess of the voltage).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PackPoint {
    pub soc: f64,
    pub v_rc_v: f64,
    pub previous_current_a: f64,
}

/// Every power of one interval of a speed trace [W] (forces [N]), from
/// [`SemCar::interval_power`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SemIntervalPower {
    /// Road load at the interval's mean speed (grade as climb power instead).
    pub road: RoadLoad,
    /// Hill-climb power m·g·Δh/Δt [W].
    pub climb_w: f64,
    /// Wheel force F_wheel [N].
    pub wheel_force_n: f64,
    /// Throttle h and duty, motor speed [rad/s], armature current [A] and torque [N·m] of
    /// one motor, controller efficiency (1 when freewheeling).
    pub throttle: f64,
    pub duty: f64,
    pub motor_speed_rad_s: f64,
    pub motor_current_a: f64,
    pub motor_torque_nm: f64,
    pub controller_efficiency: f64,
    /// Losses of all motors, the gears and the controller, and the brake [W].
    pub copper_w: f64,
    pub no_load_w: f64,
    pub gear_w: f64,
    pub controller_w: f64,
    pub brake_w: f64,
    /// Auxiliary power drawn from the pack [W]: logged and effect loads, and the standby
    /// draw V_b·I_s.
    pub aux_w: f64,
    /// Battery terminal power, current and voltage (the pack's: standby included).
    pub battery_w: f64,
    pub battery_current_a: f64,
    pub battery_voltage_v: f64,
    /// The motors need more than full duty (the trace cannot be driven here).
    pub over_throttle: bool,
    /// The pack cannot deliver the power (the current falls back to P/V).
    pub undeliverable: bool,
}

impl SemCar {
    /// The one power function of an interval of a speed trace (backward mode, docs/model.md
    /// §11), with the changes `adj` of effects and the pack at `pack`:
    ///
    /// ```text
    /// F = F_roll + F_aero + F_corner (at mass m + Δm) + (m_eff + Δm)·a + ΔF + (m + Δm)·g·Δh/Δs
    /// F > 0, v̄ > 0:  T = F·r/(n·G·η_g),  ω = G·v̄/r,  I_m = T/k + I_0,  V_m = R·I_m + k·ω,
    ///                P_m = n·V_m·I_m;  3×: h = min(1, V_m/(V_b·d_max)), η = η(I_m, h),
    ///                P_b = P_m/η, I_b from (E − r_b·I_b)·I_b = P_b
    /// else:          freewheeling, −F·Δs to the brake
    /// P_load = P_b + P_known + ΔP_aux,  I_load from (E − r_b·(I_load + I_s))·I_load = P_load
    /// I_batt = I_load + I_s,  P_batt = P_load + V_b·I_s       (I_s: standby current)
    /// ```
    pub fn interval_power(
        &self,
        iv: &Interval,
        adj: &Adjust,
        pack: &PackPoint,
    ) -> SemIntervalPower {
        let v = iv.speed_mps;
        let m0 = self.body.mass_kg();
        let mass_ratio = (iv.mass_kg + adj.mass_kg) / m0;
        let nominal = self
            .body
            .road_load(v, 0.0, iv.cos_grade(), iv.curvature_1pm);
        let road = RoadLoad {
            rolling_n: nominal.rolling_n * mass_ratio,
            aero_n: nominal.aero_n,
            grade_n: 0.0,
            cornering_n: nominal.cornering_n * mass_ratio * mass_ratio,
        };
        let climb_w = (iv.mass_kg + adj.mass_kg) * GRAVITY_MPS2 * iv.dh_m / iv.dt_s;
        let inertia_n = (self.engaged_mass_kg() + iv.mass_kg - m0 + adj.mass_kg) * iv.accel_mps2;
        let climb_n = if iv.ds_m > 0.0 {
            climb_w * iv.dt_s / iv.ds_m
        } else {
            0.0
        };
        let f_wheel =
            road.rolling_n + road.aero_n + road.cornering_n + inertia_n + adj.force_n + climb_n;
        let aux_w = iv.known_aux_w + adj.aux_w;
        let b = &self.battery;
        let i_s = self.standby_current_a;
        let (soc, v_rc) = (pack.soc, pack.v_rc_v);
        let mut out = SemIntervalPower {
            road,
            climb_w,
            wheel_force_n: f_wheel,
            controller_efficiency: 1.0,
            aux_w,
            ..SemIntervalPower::default()
        };
        let p_drive = if f_wheel > 0.0 && v > 0.0 {
            let (n, g, r) = (
                self.motor_count(),
                self.transmission.ratio(),
                self.body.wheel_radius_m,
            );
            let eta_g = self.transmission.efficiency;
            let mo = &self.motor;
            let torque = f_wheel * r / (n * g * eta_g);
            let omega = g * v / r;
            let i = mo.current_from_torque_a(torque);
            let vm = mo.terminal_voltage_v(i, omega);
            let p_m = n * vm * i;
            let mut vb = b.terminal_voltage_v(soc, v_rc, pack.previous_current_a);
            let (mut p_b, mut h) = (p_m, 0.0);
            for _ in 0..3 {
                h = (vm / vb / self.controller.duty_max).min(1.0);
                p_b = p_m / self.controller.efficiency(i, h);
                let ib = match b.load_current_for_power_a(soc, v_rc, p_b + aux_w, i_s) {
                    Some(ib) => ib,
                    None => {
                        out.undeliverable = true;
                        (p_b + aux_w) / vb
                    }
                };
                vb = b.terminal_voltage_v(soc, v_rc, ib + i_s);
            }
            out.over_throttle = vm > vb * self.controller.duty_max * (1.0 + 1e-9);
            out.throttle = h;
            out.duty = h * self.controller.duty_max;
            out.motor_speed_rad_s = omega;
            out.motor_current_a = i;
            out.motor_torque_nm = torque;
            out.controller_efficiency = p_m / p_b;
            out.copper_w = n * mo.resistance_ohm * i * i;
            out.no_load_w = n * mo.friction_torque_nm() * omega;
            out.gear_w = n * torque * omega * (1.0 - eta_g);
            out.controller_w = p_b - p_m;
            p_b
        } else {
            // freewheeling; any force deficit is braking
            out.brake_w = (-f_wheel * v).max(0.0);
            0.0
        };
        out.battery_w = p_drive + aux_w;
        let ib = if out.battery_w == 0.0 {
            0.0
        } else {
            match b.load_current_for_power_a(soc, v_rc, out.battery_w, i_s) {
                Some(ib) => ib,
                None => {
                    out.undeliverable = true;
                    out.battery_w / b.thevenin_beside(soc, v_rc, 0.0, i_s).source_v
                }
            }
        };
        out.battery_current_a = ib + i_s;
        out.battery_voltage_v = b.terminal_voltage_v(soc, v_rc, ib + i_s);
        let standby_w = out.battery_voltage_v * i_s;
        out.aux_w += standby_w;
        out.battery_w += standby_w;
        out
    }

    /// What effects are told about the car (its drive efficiency is the gear's; it has no
    /// regeneration and no auxiliary load of its own).
    pub fn nominal(&self) -> Nominal {
        let b = &self.battery;
        Nominal {
            kind: ModelKind::SemCar,
            mass_kg: self.body.mass_kg(),
            cda_m2: self.body.cda_m2,
            crr: self.body.crr,
            air_density_kg_m3: self.body.air_density_kg_m3,
            aux_power_w: 0.0,
            drive_efficiency: self.transmission.efficiency,
            regen_efficiency: 0.0,
            battery_resistance_ohm: b.thevenin(b.initial_soc, 0.0, 0.0).resistance_ohm,
        }
    }

    /// Validates every component and assembles the car.
    pub fn new(params: SemCarParams, context: &str) -> Result<Self> {
        params.body.validate(context)?;
        params.motor.validate(context)?;
        params.transmission.validate(context)?;
        params.freewheel.validate(context)?;
        let controller = Controller::new(&params.controller, context)?;
        if controller.max_current_a <= params.motor.no_load_current_a {
            return Err(crate::error::Error::param(
                format!("{context} [controller]"),
                "max_current_a",
                controller.max_current_a,
                format!(
                    "expected more than the motor's no-load current ({} A), or the motor could not turn",
                    params.motor.no_load_current_a
                ),
            ));
        }
        let battery = Battery::new(&params.battery, context)?;
        for e in &params.effects {
            e.resolve(context)?;
        }
        if let Some(k) = &params.kind {
            if k != "sem_car" {
                return Err(crate::error::Error::Parse {
                    path: context.into(),
                    message: format!("key `kind` = \"{k}\": expected \"sem_car\" for this file"),
                });
            }
        }
        let motor_rad_per_m = params.transmission.ratio() / params.body.wheel_radius_m;
        let throttle_axis = params.controller.map.throttle.clone();
        let idle: Vec<f64> = throttle_axis
            .iter()
            .map(|&h| controller.efficiency(params.motor.no_load_current_a, h))
            .collect();
        let idle_efficiency = crate::table::Table1::new(
            context,
            "controller.map.throttle",
            throttle_axis,
            "idle efficiency",
            idle,
        )?;
        Ok(SemCar {
            body: params.body.clone(),
            motor: params.motor.clone(),
            transmission: params.transmission.clone(),
            freewheel: params.freewheel.clone(),
            controller,
            battery,
            motor_rad_per_m,
            standby_current_a: params.controller.standby_current_a,
            idle_efficiency,
            params,
        })
    }

    /// Number of motors as a float.
    #[inline]
    pub fn motor_count(&self) -> f64 {
        self.motor.count as f64
    }

    /// Inertial mass with the freewheel engaged: m + n_w·J_w/r² + n·J_m·G²/r² [kg].
    #[inline]
    pub fn engaged_mass_kg(&self) -> f64 {
        self.body.inertial_mass_kg()
            + self.motor_count()
                * self.motor.rotor_inertia_kg_m2
                * self.motor_rad_per_m
                * self.motor_rad_per_m
    }

    /// Kinetic energy of the car, wheels and rotors [J].
    #[inline]
    pub fn kinetic_energy_j(&self, speed_mps: f64, rotor_speed_rad_s: f64) -> f64 {
        0.5 * self.body.inertial_mass_kg() * speed_mps * speed_mps
            + 0.5
                * self.motor_count()
                * self.motor.rotor_inertia_kg_m2
                * rotor_speed_rad_s
                * rotor_speed_rad_s
    }

    /// Powertrain state with the freewheel engaged at vehicle speed `speed_mps`.
    pub fn engaged(&self, throttle: f64, speed_mps: f64, soc: f64, v_rc: f64) -> DriveState {
        let throttle = throttle.clamp(0.0, 1.0);
        let n = self.motor_count();
        let m = &self.motor;
        let omega = self.motor_rad_per_m * speed_mps.max(0.0);
        let duty = self.controller.duty(throttle);
        let mut st = DriveState {
            throttle,
            duty,
            motor_speed_rad_s: omega,
            controller_efficiency: 1.0,
            ..Default::default()
        };
        let (current, ib, vb, eta, th) = match m.model {
            MotorModel::Electrical => {
                if duty <= 0.0 {
                    (
                        0.0,
                        0.0,
                        self.battery.terminal_voltage_v(soc, v_rc, 0.0),
                        1.0,
                        self.drive_pack(soc, v_rc, 0.0),
                    )
                } else {
                    // fixed point on η(I); the voltage map's chord resistance also depends on I
                    let k = m.torque_constant_nm_per_a;
                    let mut th = self.drive_pack(soc, v_rc, 0.0);
                    let solve = |th: &crate::vehicle::battery::PackThevenin, eta: f64| {
                        ((duty * th.source_v - k * omega)
                            / (m.resistance_ohm + n * duty * duty * th.resistance_ohm / eta))
                            .max(0.0)
                    };
                    // one fixed-point refinement of η(I): η varies slowly with I, and a
                    // second refinement changes the reference lap energy by 1.5e-5
                    let i0 = solve(&th, 0.97);
                    let eta = self.controller.efficiency(i0, throttle);
                    if self.battery.has_voltage_map() {
                        th = self.drive_pack(soc, v_rc, n * duty * i0 / eta);
                    }
                    let i = solve(&th, eta);
                    if i > self.controller.max_current_a {
                        // the chopper holds I = I_lim by lowering the duty
                        let (d_lim, eta) = self.limited_duty(omega, &th, throttle);
                        let i = self.controller.max_current_a;
                        st.duty = d_lim;
                        st.current_limited = true;
                        let ib = n * d_lim * i / eta;
                        let vb = th.source_v - th.resistance_ohm * ib;
                        (i, ib, vb, eta, th)
                    } else {
                        let ib = n * duty * i / eta;
                        let vb = th.source_v - th.resistance_ohm * ib;
                        (i, ib, vb, eta, th)
                    }
                }
            }
            MotorModel::DatasheetCurve => {
                let t = m.curve_torque_nm(throttle, omega);
                if throttle <= 0.0 || t <= 0.0 {
                    st.motor_torque_nm = if throttle <= 0.0 {
                        -m.friction_torque_nm()
                    } else {
                        t
                    };
                    st.battery_voltage_v = self.battery.terminal_voltage_v(soc, v_rc, 0.0);
                    return self.with_standby(st, soc, v_rc);
                }
                let mut i = m.current_from_torque_a(t);
                if i > self.controller.max_current_a {
                    i = self.controller.max_current_a;
                    st.current_limited = true;
                }
                let p_motor = n * m.terminal_voltage_v(i, omega) * i;
                let eta = self.controller.efficiency(i, throttle);
                let p_batt = p_motor / eta;
                let i_s = self.standby_current_a;
                let ib = match self
                    .battery
                    .load_current_for_power_a(soc, v_rc, p_batt, i_s)
                {
                    Some(ib) => ib,
                    None => {
                        st.voltage_limited = true;
                        p_batt / self.drive_pack(soc, v_rc, 0.0).source_v
                    }
                };
                let th = self.drive_pack(soc, v_rc, ib);
                let vb = if ib > 0.0 { p_batt / ib } else { th.source_v };
                let duty = m.terminal_voltage_v(i, omega) / vb;
                st.voltage_limited |= duty > 1.0;
                st.duty = duty.min(1.0);
                (i, ib, vb, eta, th)
            }
        };
        let torque = m.torque_from_current_nm(current);
        st.motor_current_a = current;
        st.motor_torque_nm = if current > 0.0 {
            torque
        } else {
            -m.friction_torque_nm()
        };
        st.battery_voltage_v = vb;
        if current <= 0.0 || torque <= 0.0 {
            // the freewheel will overrun; the caller switches mode
            return self.with_standby(st, soc, v_rc);
        }
        let g = self.transmission.ratio();
        let eta_g = self.transmission.efficiency;
        st.drive_force_n = n * torque * g * eta_g / self.body.wheel_radius_m;
        st.controller_efficiency = eta;
        let i_pack = ib + self.standby_current_a;
        st.battery_current_a = i_pack;
        let p_motor = n * m.terminal_voltage_v(current, omega) * current;
        let p_drive = p_motor / eta;
        st.standby_w = vb * self.standby_current_a;
        st.battery_power_w = p_drive + st.standby_w;
        st.chemical_power_w = th.ocv_v * i_pack;
        st.copper_w = n * m.resistance_ohm * current * current;
        st.no_load_w = n * m.friction_torque_nm() * omega;
        st.gear_w = n * torque * omega * (1.0 - eta_g);
        st.controller_w = p_drive - p_motor;
        st.battery_internal_w = st.chemical_power_w - st.battery_power_w;
        st
    }

    /// The pack as the controller sees it beside the standby current I_s
    /// ([`Battery::thevenin_beside`]); `drive_guess_a` is the controller's draw.
    #[inline]
    pub fn drive_pack(
        &self,
        soc: f64,
        v_rc: f64,
        drive_guess_a: f64,
    ) -> crate::vehicle::battery::PackThevenin {
        self.battery
            .thevenin_beside(soc, v_rc, drive_guess_a, self.standby_current_a)
    }

    /// The pack when the controller draws nothing and only the standby current I_s flows:
    /// I_b = I_s, V_b = E − r_b·I_s, P_b = V_b·I_s (booked as `aux`), P_chem = OCV·I_s
    /// [W]. All zero, the voltage included, when I_s = 0: nothing flows, and the pack is not
    /// evaluated (the forward run's free steps and the DP's coast points call this).
    #[inline]
    pub fn standby(&self, soc: f64, v_rc: f64) -> Standby {
        let i_s = self.standby_current_a;
        if i_s == 0.0 {
            return Standby::default();
        }
        let ocv_v = self.battery.thevenin(soc, v_rc, i_s).ocv_v;
        let voltage_v = self.battery.terminal_voltage_v(soc, v_rc, i_s);
        Standby {
            current_a: i_s,
            voltage_v,
            power_w: voltage_v * i_s,
            chemical_w: ocv_v * i_s,
        }
    }

    /// The car standing for `wait_s` on the standby draw alone (a stop): the terminal and
    /// chemical energy E = V_b·I_s·t and OCV·I_s·t [J] at the stop's start, the SoC less
    /// I_s·t/(3600·N_p·Q), and the RC voltage relaxed exactly towards R_1·I_s/N_p. The
    /// forward simulation and the DP both stand on it.
    pub fn stand(&self, soc: f64, v_rc: f64, wait_s: f64) -> Standing {
        let sb = self.standby(soc, v_rc);
        Standing {
            terminal_j: sb.power_w * wait_s,
            chemical_j: sb.chemical_w * wait_s,
            soc: soc + self.battery.soc_rate_per_s(sb.current_a) * wait_s,
            v_rc: self.battery.v_rc_after(v_rc, sb.current_a, wait_s),
        }
    }

    /// `st` (no current through the controller) with the standby draw's pack current,
    /// voltage and powers; `st` as it is when I_s = 0 (nothing flows: no pack to evaluate).
    #[inline]
    fn with_standby(&self, mut st: DriveState, soc: f64, v_rc: f64) -> DriveState {
        if self.standby_current_a == 0.0 {
            return st;
        }
        let sb = self.standby(soc, v_rc);
        st.battery_current_a = sb.current_a;
        st.battery_voltage_v = sb.voltage_v;
        st.standby_w = sb.power_w;
        st.battery_power_w = sb.power_w;
        st.chemical_power_w = sb.chemical_w;
        st.battery_internal_w = sb.chemical_w - sb.power_w;
        st
    }

    /// Duty d_lim and controller efficiency at which the armature current equals the
    /// controller's limit I_lim at motor speed `omega`: the smaller root of
    /// a·d² − E·d + c = 0 with a = n·I_lim·r_b/η and c = k·ω + R·I_lim (the loop of
    /// [`SemCar::engaged`] solved for the duty), η refined once at (I_lim, d/d_max).
    fn limited_duty(
        &self,
        omega: f64,
        th: &crate::vehicle::battery::PackThevenin,
        throttle: f64,
    ) -> (f64, f64) {
        let m = &self.motor;
        let lim = self.controller.max_current_a;
        let c = m.torque_constant_nm_per_a * omega + m.resistance_ohm * lim;
        let root = |eta: f64| {
            let a = self.motor_count() * lim * th.resistance_ohm / eta;
            let e = th.source_v;
            if a < 1e-12 {
                return c / e;
            }
            let disc = (e * e - 4.0 * a * c).max(0.0);
            // (E − √disc)/(2a) written without cancellation
            2.0 * c / (e + disc.sqrt())
        };
        let mut eta = self.controller.efficiency(lim, throttle);
        let mut d = root(eta);
        eta = self
            .controller
            .efficiency(lim, d / self.controller.duty_max);
        d = root(eta).min(self.controller.duty(throttle));
        (d, eta)
    }

    /// The driven current/torque line of one motor at `throttle`, fed by the pack at `soc`,
    /// `v_rc` with all `n` motors drawing alike: the armature sees d·E behind
    /// R + n·d²·r_b/η (the same loop [`SemCar::engaged`] solves), with η taken at the no-load
    /// current so that both agree where the torque crosses zero.
    #[inline]
    pub fn driven_line(&self, throttle: f64, soc: f64, v_rc: f64) -> Option<DrivenLine> {
        let t = throttle.clamp(0.0, 1.0);
        if t <= 0.0 {
            return None;
        }
        let d = self.controller.duty(t);
        let th = self.drive_pack(soc, v_rc, 0.0);
        let eta = self.idle_efficiency.eval(t);
        let series = self.motor_count() * d * d * th.resistance_ohm / eta;
        let m = &self.motor;
        m.driven_line(t, d, th.source_v, series).map(|l| {
            l.with_current_limit(
                self.controller.max_current_a,
                m.torque_constant_nm_per_a,
                m.no_load_current_a,
            )
        })
    }

    /// Integrates one overrunning rotor from `omega0` for up to `dt_s`, in closed form, and
    /// stops early when it catches the wheel-side speed `w0 + w_rate·t`.
    ///
    /// While the chopper passes current (I = c0 − c1·ω > 0): J·ω' = t0 − t1·ω, so
    /// ω(t) = ω_ss + (ω0 − ω_ss)·e^(−t1·t/J) with ω_ss = t0/t1. Below the controller's limit
    /// speed the current is held at I_lim and the torque at T_lim = k·(I_lim − I_0):
    /// ω(t) = ω0 + T_lim·t/J. Otherwise only friction acts: ω(t) = max(0, ω0 − k·I_0·t/J).
    pub fn free_rotor(
        &self,
        line: Option<DrivenLine>,
        omega0: f64,
        dt_s: f64,
        w0: f64,
        w_rate: f64,
    ) -> FreeRotor {
        let caught = |om: f64, t: f64| self.freewheel.caught_up(om, w0 + w_rate * t);
        let full = self.rotor_integrals(line, omega0, dt_s);
        if !caught(full.omega_end_rad_s, dt_s) {
            return full;
        }
        // caught at the very end (a step already shortened to this event): no search
        let near = dt_s * (1.0 - 1e-6);
        if !caught(
            self.rotor_integrals(line, omega0, near).omega_end_rad_s,
            near,
        ) {
            return FreeRotor {
                engaged: true,
                ..full
            };
        }
        // bisection on the first time the rotor reaches the wheel side
        let (mut lo, mut hi) = (0.0, dt_s);
        // until the rotor is within 1e-6 (relative) of the wheel speed at the catch time
        let mut r = self.rotor_integrals(line, omega0, hi);
        for _ in 0..60 {
            let w_hi = w0 + w_rate * hi;
            if r.omega_end_rad_s - w_hi <= 1e-6 * w_hi.abs().max(1.0) || hi - lo < 1e-12 {
                break;
            }
            let mid = 0.5 * (lo + hi);
            let m = self.rotor_integrals(line, omega0, mid);
            if caught(m.omega_end_rad_s, mid) {
                hi = mid;
                r = m;
            } else {
                lo = mid;
            }
        }
        r.duration_s = hi;
        r.engaged = true;
        r
    }

    fn rotor_integrals(&self, line: Option<DrivenLine>, omega0: f64, tau: f64) -> FreeRotor {
        let j = self.motor.rotor_inertia_kg_m2;
        let alpha = self.motor.friction_torque_nm() / j; // friction deceleration [rad/s²]
        let mut out = FreeRotor {
            duration_s: tau,
            ..Default::default()
        };
        // friction-only phase
        // a line whose torque cannot beat friction even at rest leaves the rotor to friction
        let (omega_cut, driven) = match line {
            Some(l) if l.c1_a_s_per_rad > 0.0 && l.t0_nm > 0.0 => {
                (l.c0_a / l.c1_a_s_per_rad, Some(l))
            }
            _ => (0.0, None),
        };
        let mut omega = omega0.max(0.0);
        let mut t_left = tau;
        if omega > omega_cut || driven.is_none() {
            let target = if driven.is_some() { omega_cut } else { 0.0 };
            let t_to = if alpha > 0.0 {
                (omega - target) / alpha
            } else {
                f64::INFINITY
            };
            let t_f = t_to.min(t_left);
            out.int_omega += omega * t_f - 0.5 * alpha * t_f * t_f;
            omega = if t_to <= t_left {
                target
            } else {
                omega - alpha * t_f
            };
            t_left -= t_f;
        }
        if let (Some(l), true) = (driven, t_left > 0.0) {
            // below the limit speed the chopper holds I = I_lim: constant torque, linear
            // spin-up ω(t) = ω0 + (T_lim/J)·t
            let w_lim = l.limit_speed_rad_s();
            if omega < w_lim && l.max_torque_nm > 0.0 {
                let acc = l.max_torque_nm / j;
                let t_to = (w_lim - omega) / acc;
                let t_l = t_to.min(t_left);
                let int_w = omega * t_l + 0.5 * acc * t_l * t_l;
                let i = l.max_current_a;
                out.int_omega += int_w;
                out.int_current += i * t_l;
                out.int_current_sq += i * i * t_l;
                out.int_omega_current += i * int_w;
                omega = if t_to <= t_left {
                    w_lim
                } else {
                    omega + acc * t_l
                };
                t_left -= t_l;
            }
        }
        if let (Some(l), true) = (driven, t_left > 0.0) {
            let b = l.t1_nm_s_per_rad / j;
            let w_ss = l.t0_nm / l.t1_nm_s_per_rad;
            let d0 = omega - w_ss;
            let one_minus_e = -(-b * t_left).exp_m1(); // 1 − e^{−bT}
            let one_minus_e2 = one_minus_e * (2.0 - one_minus_e); // 1 − e^{−2bT}
            let int_w = w_ss * t_left + d0 * one_minus_e / b;
            let int_w2 = w_ss * w_ss * t_left
                + 2.0 * w_ss * d0 * one_minus_e / b
                + d0 * d0 * one_minus_e2 / (2.0 * b);
            let (c0, c1) = (l.c0_a, l.c1_a_s_per_rad);
            out.int_omega += int_w;
            out.int_current += c0 * t_left - c1 * int_w;
            out.int_current_sq += c0 * c0 * t_left - 2.0 * c0 * c1 * int_w + c1 * c1 * int_w2;
            out.int_omega_current += c0 * int_w - c1 * int_w2;
            omega = w_ss + d0 * (1.0 - one_minus_e);
        }
        out.omega_end_rad_s = omega.max(0.0);
        out
    }
}

#[cfg(test)]
mod tests {
    use crate::vehicle::presets;

    /// The overrunning rotor's electrical input equals copper + friction + ΔKE exactly.
    #[test]
    fn free_rotor_energy_closes() {
        let car = presets::sem_car();
        let j = car.motor.rotor_inertia_kg_m2;
        for (throttle, omega0) in [
            (0.5, 0.0),
            (0.5, 300.0),
            (0.0, 300.0),
            (0.2, 400.0),
            (1.0, 0.0),
            (0.9, 100.0),
        ] {
            let line = car.driven_line(throttle, 0.9, 0.0);
            let r = car.free_rotor(line, omega0, 0.3, 1e9, 0.0);
            let m = &car.motor;
            let e_in = m.resistance_ohm * r.int_current_sq
                + m.torque_constant_nm_per_a * r.int_omega_current;
            let rhs = m.resistance_ohm * r.int_current_sq
                + m.friction_torque_nm() * r.int_omega
                + 0.5 * j * (r.omega_end_rad_s.powi(2) - omega0 * omega0);
            assert!(
                (e_in - rhs).abs() < 1e-9 * e_in.abs().max(1.0),
                "h={throttle}: {e_in} vs {rhs}"
            );
        }
    }

    /// At a standing start with full throttle the chopper holds the armature current at its
    /// limit (25 A per channel on the reference car) by lowering the duty, and the power
    /// chain still closes: P_batt = n·V_m·I/η and V_m = d·V_b.
    #[test]
    fn standing_start_is_held_at_the_controller_limit() {
        let car = presets::sem_car();
        let st = car.engaged(1.0, 0.0, 0.9, 0.0);
        assert!(st.current_limited);
        assert!(
            (st.motor_current_a - 25.0).abs() < 1e-12,
            "{}",
            st.motor_current_a
        );
        assert!(st.duty < car.controller.duty(1.0), "{}", st.duty);
        let m = &car.motor;
        let v_m = m.terminal_voltage_v(st.motor_current_a, 0.0);
        assert!(
            (st.duty * st.battery_voltage_v - v_m).abs() < 1e-3 * v_m,
            "{} vs {v_m}",
            st.duty * st.battery_voltage_v
        );
        let p_m = car.motor_count() * v_m * st.motor_current_a;
        assert!((st.battery_power_w * st.controller_efficiency - p_m).abs() < 1e-9 * p_m);
        // a gentle throttle stays below the limit and is not touched
        let st = car.engaged(0.3, 0.0, 0.9, 0.0);
        assert!(!st.current_limited && st.motor_current_a < 25.0);
    }

    /// A rotor spun up from rest at full throttle draws exactly I_lim until it reaches the
    /// limit speed, then follows the line.
    #[test]
    fn free_rotor_spin_up_is_current_limited() {
        let car = presets::sem_car();
        let line = car.driven_line(1.0, 0.9, 0.0).unwrap();
        let w_lim = line.limit_speed_rad_s();
        assert!(w_lim > 0.0);
        let acc = line.max_torque_nm / car.motor.rotor_inertia_kg_m2;
        let t_l = w_lim / acc;
        let r = car.free_rotor(Some(line), 0.0, 0.5 * t_l, 1e9, 0.0);
        assert!((r.int_current - 25.0 * 0.5 * t_l).abs() < 1e-12);
        assert!((r.omega_end_rad_s - 0.5 * w_lim).abs() < 1e-9 * w_lim);
        assert_eq!(line.current_a(0.0), 25.0);
    }

    /// With no throttle the rotor spins down linearly at k·I0/J and draws no current.
    #[test]
    fn free_rotor_spins_down_on_friction() {
        let car = presets::sem_car();
        let alpha = car.motor.friction_torque_nm() / car.motor.rotor_inertia_kg_m2;
        let r = car.free_rotor(None, 300.0, 0.5, 1e9, 0.0);
        assert!((r.omega_end_rad_s - (300.0 - alpha * 0.5)).abs() < 1e-9);
        assert_eq!(r.int_current, 0.0);
    }

    /// A driven rotor catches a slower wheel within a few time constants.
    #[test]
    fn free_rotor_catches_the_wheel() {
        let car = presets::sem_car();
        let line = car.driven_line(0.9, 0.9, 0.0);
        let r = car.free_rotor(line, 0.0, 0.5, 200.0, 0.0);
        assert!(r.engaged);
        assert!(
            (r.omega_end_rad_s - 200.0).abs() < 1e-3,
            "{}",
            r.omega_end_rad_s
        );
        assert!(r.duration_s < 0.05, "{}", r.duration_s);
    }
}
