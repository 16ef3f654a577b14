//! A logged trip as the energy model sees it: per-interval kinematics and the measured
//! battery energy, and the simple-EV model of that energy with any set of effects.
//!
//! Interval k runs from sample k to k + 1 (docs/measurement.md):
//! v̄ = (v_k + v_k+1)/2, a = Δv/Δt, Δs = v̄·Δt, Δh from the (corrected) elevation, heading
//! from the positions when logged (immune to heading resets) or the heading channel, and
//! curvature κ = Δψ/Δs smoothed over distance. The measured energy of the interval is the
//! trapezoid of the logged battery power (or V·I).
//!
//! Model (the hidden-effects-dev nominal model, with an effect [`Adjust`]):
//!
//! ```text
//! F = F_roll + F_aero + (m·(1 + f_rot) + Δm)·a + ΔF      (F_roll + F_aero → f0 + f1·v + f2·v² with road_load)
//! P_wheel = F·v̄ + (m + Δm)·g·Δh/Δt
//! P_batt = P_wheel/(η_d·k_d)  (P_wheel > 0),  P_wheel·η_r·k_r  (else)  + P_aux + ΔP_aux
//! V = OCV − (R + ΔR)·I
//! ```

use crate::effects::{Adjust, Effect, Interval, Nominal};
use crate::error::{Error, Result};
use crate::measure::telemetry::Telemetry;
use crate::vehicle::body::GRAVITY_MPS2;
use crate::vehicle::SimpleEv;

/// A trip ready for comparison and diagnosis.
#[derive(Debug, Clone)]
pub struct Trip {
    pub name: String,
    pub intervals: Vec<Interval>,
    /// Start time [s] and distance [m] of each interval.
    pub t_start_s: Vec<f64>,
    pub s_start_m: Vec<f64>,
    /// Measured battery energy of each interval [J] (None when the log has no power).
    pub measured_j: Option<Vec<f64>>,
    /// Mean measured current [A] and voltage [V] of each interval, when logged.
    pub current_a: Option<Vec<f64>>,
    pub voltage_v: Option<Vec<f64>>,
}

/// Effects with their parameter values.
pub type EffectSet<'a> = [(&'a dyn Effect, Vec<f64>)];

/// The nominal values effects are told about.
pub fn nominal(ev: &SimpleEv) -> Nominal {
    Nominal {
        mass_kg: ev.mass_kg,
        cda_m2: ev.cda_m2,
        crr: ev.crr,
        air_density_kg_m3: ev.air_density_kg_m3,
        aux_power_w: ev.aux_power_w,
        drive_efficiency: ev.drive_efficiency,
        regen_efficiency: ev.regen_efficiency,
        battery_resistance_ohm: ev.battery_resistance_ohm,
    }
}

fn wrap_pi(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let x = a.rem_euclid(two_pi);
    if x > std::f64::consts::PI {
        x - two_pi
    } else {
        x
    }
}

impl Trip {
    /// Builds the intervals of a (corrected) log for a vehicle of nominal mass `mass_kg`
    /// (a logged `mass_kg` channel overrides it per sample).
    pub fn from_telemetry(tel: &Telemetry, mass_kg: f64) -> Result<Trip> {
        let n = tel.time_s.len();
        if n < 3 {
            return Err(Error::Simulation(format!(
                "trip `{}` has {n} rows: too short to compare",
                tel.name
            )));
        }
        // heading: from positions when logged (lat/lon are smooth), else the heading channel
        let heading: Vec<f64> = match (&tel.lat_deg, &tel.lon_deg) {
            (Some(lat), Some(lon)) => {
                let lat0 = lat[0].to_radians();
                let mut h = vec![0.0; n];
                let mut last = tel
                    .heading_deg
                    .as_ref()
                    .map_or(0.0, |hd| hd[0].to_radians());
                for k in 0..n - 1 {
                    let dy = (lat[k + 1] - lat[k]).to_radians() * 6_371_000.0;
                    let dx = (lon[k + 1] - lon[k]).to_radians() * 6_371_000.0 * lat0.cos();
                    if dx * dx + dy * dy > 0.25 {
                        last = dx.atan2(dy); // compass: 0 = north, π/2 = east
                    }
                    h[k] = last;
                }
                h[n - 1] = last;
                h
            }
            _ => match &tel.heading_deg {
                Some(hd) => hd.iter().map(|d| d.to_radians()).collect(),
                None => vec![0.0; n],
            },
        };
        let elev = tel.elevation_m.clone().unwrap_or_else(|| vec![0.0; n]);
        let power = tel.terminal_power_w();
        let mut intervals = Vec::with_capacity(n - 1);
        let (mut t_start, mut s_start) = (Vec::with_capacity(n - 1), Vec::with_capacity(n - 1));
        let mut measured = power.as_ref().map(|_| Vec::with_capacity(n - 1));
        let mut s = 0.0;
        for k in 0..n - 1 {
            let dt = tel.time_s[k + 1] - tel.time_s[k];
            let v = 0.5 * (tel.speed_mps[k] + tel.speed_mps[k + 1]);
            let ds = v * dt;
            let dpsi = wrap_pi(heading[k + 1] - heading[k]);
            let psi = heading[k] + 0.5 * dpsi;
            intervals.push(Interval {
                dt_s: dt,
                speed_mps: v,
                accel_mps2: (tel.speed_mps[k + 1] - tel.speed_mps[k]) / dt,
                ds_m: ds,
                dh_m: elev[k + 1] - elev[k],
                heading_rad: psi,
                curvature_1pm: if ds > 0.5 { dpsi / ds } else { 0.0 },
                ambient_c: tel
                    .ambient_temp_c
                    .as_ref()
                    .map_or(20.0, |t| 0.5 * (t[k] + t[k + 1])),
                mass_kg: tel
                    .mass_kg
                    .as_ref()
                    .map_or(mass_kg, |m| 0.5 * (m[k] + m[k + 1])),
            });
            if let (Some(m), Some(p)) = (measured.as_mut(), power.as_ref()) {
                m.push(0.5 * (p[k] + p[k + 1]) * dt);
            }
            t_start.push(tel.time_s[k]);
            s_start.push(s);
            s += ds;
        }
        smooth_curvature(&mut intervals, 10.0);
        let mean_pair = |c: &Option<Vec<f64>>| {
            c.as_ref()
                .map(|v| (0..n - 1).map(|k| 0.5 * (v[k] + v[k + 1])).collect())
        };
        Ok(Trip {
            name: tel.name.clone(),
            intervals,
            t_start_s: t_start,
            s_start_m: s_start,
            measured_j: measured,
            current_a: mean_pair(&tel.battery_current_a),
            voltage_v: mean_pair(&tel.battery_voltage_v),
        })
    }

    /// Duration [s].
    pub fn duration_s(&self) -> f64 {
        self.intervals.iter().map(|i| i.dt_s).sum()
    }

    /// Distance [m].
    pub fn distance_m(&self) -> f64 {
        self.intervals.iter().map(|i| i.ds_m).sum()
    }

    /// Model energy of every interval [J].
    pub fn model_j(&self, ev: &SimpleEv, effects: &EffectSet) -> Vec<f64> {
        let nom = nominal(ev);
        self.intervals
            .iter()
            .map(|iv| interval_energy_j(ev, &nom, effects, iv))
            .collect()
    }

    /// Model terminal voltage of every interval at the measured current [V].
    pub fn model_voltage_v(&self, ev: &SimpleEv, effects: &EffectSet) -> Option<Vec<f64>> {
        let current = self.current_a.as_ref()?;
        let nom = nominal(ev);
        Some(
            self.intervals
                .iter()
                .zip(current)
                .map(|(iv, &i)| {
                    let mut adj = Adjust::default();
                    for (e, p) in effects {
                        e.apply(p, iv, &nom, &mut adj);
                    }
                    ev.battery_ocv_v - (ev.battery_resistance_ohm + adj.battery_resistance_ohm) * i
                })
                .collect(),
        )
    }
}

impl Trip {
    /// First differences of the terminal-voltage residual, (V_meas − V_model)_k+1 − (…)_k.
    /// Differencing removes the slow drift of the open-circuit voltage with SoC (which the
    /// constant-OCV model lacks), leaving −ΔR·ΔI: the resistance shows in how the voltage
    /// follows changes of current.
    pub fn voltage_residual_steps(&self, ev: &SimpleEv, effects: &EffectSet) -> Option<Vec<f64>> {
        let v = self.voltage_v.as_ref()?;
        let m = self.model_voltage_v(ev, effects)?;
        let r: Vec<f64> = v.iter().zip(&m).map(|(a, b)| a - b).collect();
        Some(r.windows(2).map(|w| w[1] - w[0]).collect())
    }
}

/// Gaussian smoothing of the curvature over distance (σ in metres).
fn smooth_curvature(iv: &mut [Interval], sigma_m: f64) {
    let n = iv.len();
    let mut s = Vec::with_capacity(n);
    let mut acc = 0.0;
    for i in iv.iter() {
        s.push(acc + 0.5 * i.ds_m);
        acc += i.ds_m;
    }
    let k: Vec<f64> = iv.iter().map(|i| i.curvature_1pm).collect();
    let w: Vec<f64> = iv.iter().map(|i| i.ds_m).collect();
    let mut lo = 0;
    for j in 0..n {
        while s[j] - s[lo] > 3.0 * sigma_m {
            lo += 1;
        }
        let (mut num, mut den) = (0.0, 0.0);
        let mut m = lo;
        while m < n && s[m] - s[j] <= 3.0 * sigma_m {
            let u = (s[m] - s[j]) / sigma_m;
            let g = (-0.5 * u * u).exp() * w[m];
            num += g * k[m];
            den += g;
            m += 1;
        }
        if den > 0.0 {
            iv[j].curvature_1pm = num / den;
        }
    }
}

/// Battery energy of one interval [J] for the simple EV with effects.
#[inline]
pub fn interval_energy_j(ev: &SimpleEv, nom: &Nominal, effects: &EffectSet, iv: &Interval) -> f64 {
    let mut adj = Adjust::default();
    for (e, p) in effects {
        e.apply(p, iv, nom, &mut adj);
    }
    let v = iv.speed_mps;
    let m = iv.mass_kg + adj.mass_kg;
    let cos = if iv.ds_m > 0.0 {
        (1.0 - (iv.dh_m / iv.ds_m).clamp(-0.5, 0.5).powi(2)).sqrt()
    } else {
        1.0
    };
    let resist = if v > 0.0 {
        match adj.road_load {
            Some([f0, f1, f2]) => f0 + f1 * v + f2 * v * v,
            None => {
                m * GRAVITY_MPS2 * ev.crr * cos + 0.5 * ev.air_density_kg_m3 * ev.cda_m2 * v * v
            }
        }
    } else {
        0.0
    };
    let inertia = (iv.mass_kg * (1.0 + ev.rotating_mass_factor) + adj.mass_kg) * iv.accel_mps2;
    let wheel_w = (resist + inertia + adj.force_n) * v + m * GRAVITY_MPS2 * iv.dh_m / iv.dt_s;
    let dc = if wheel_w > 0.0 {
        wheel_w / (ev.drive_efficiency * adj.drive_efficiency_factor)
    } else {
        wheel_w * ev.regen_efficiency * adj.regen_efficiency_factor
    };
    (dc + ev.aux_power_w + adj.aux_w) * iv.dt_s
}
