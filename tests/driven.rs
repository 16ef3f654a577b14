//! Driven (forward) mode: a driver follows a cycle or a route under a policy. Physics checks
//! (the ledger, step size, an analytic cruise, agreement with backward mode), the policy's
//! limits along the trip, honest lateness, and the battery-ageing comparison of policies.

use std::path::Path;

use ecotwin::driver::reference::builtin_cycle;
use ecotwin::driver::{Policy, Reference, Route};
use ecotwin::sim::driven::{run_driven, DrivenOptions, DrivenRun};
use ecotwin::sim::{simulate_backward, simulate_driven, SimOptions};
use ecotwin::vehicle::{presets, PmsmEv, SimpleEv, Vehicle};

fn wltc_low() -> Reference {
    Reference::from_cycle(&builtin_cycle("wltc3-low").unwrap()).unwrap()
}

fn bus() -> PmsmEv {
    match presets::vehicle("ebus-12m").unwrap() {
        Vehicle::PmsmEv(b) => *b,
        _ => unreachable!(),
    }
}

fn minibus() -> SimpleEv {
    match presets::vehicle("minibus-ev").unwrap() {
        Vehicle::SimpleEv(e) => e,
        _ => unreachable!(),
    }
}

fn drive(vehicle: &str, policy: &str, step_s: f64, trace: bool) -> DrivenRun {
    let opts = DrivenOptions {
        step_s,
        record_trace: trace,
        ..DrivenOptions::default()
    };
    simulate_driven(
        &presets::vehicle(vehicle).unwrap(),
        &wltc_low(),
        &Policy::builtin(policy).unwrap(),
        None,
        &opts,
    )
    .unwrap()
}

fn route(legs: &[(f64, f64, bool, f64)]) -> Reference {
    let text = legs
        .iter()
        .map(|(l, v, stop, dwell)| {
            format!(
                "[[leg]]\nlength_m = {l}\nspeed_limit_kmh = {v}\nstop = {stop}\ndwell_s = {dwell}\n"
            )
        })
        .collect::<String>();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("route.toml");
    std::fs::write(
        &path,
        format!(
            "kind = \"route\"\nname = \"test\"\nnominal_accel_mps2 = 0.8\nnominal_decel_mps2 = 0.8\n{text}"
        ),
    )
    .unwrap();
    Reference::from_route(&Route::from_file(&path).unwrap()).unwrap()
}

/// Every joule booked once: E_chemical = ΔE_kinetic + ΔE_potential + Σ losses, to rounding,
/// for both EV kinds and every built-in policy.
#[test]
fn ledger_closes_for_every_policy_and_vehicle() {
    for vehicle in ["ebus-12m", "minibus-ev"] {
        for policy in ["nominal", "gentle", "aggressive"] {
            let r = drive(vehicle, policy, 0.25, false);
            let s = &r.summary;
            assert!(
                s.balance_error_rel() < 1e-9,
                "{vehicle}/{policy}: {} J of {} J",
                s.balance_error_j,
                s.battery_chemical_energy_j
            );
            assert!(s.feasible, "{vehicle}/{policy}: {:?}", s.violations);
            let terminal = s.battery_chemical_energy_j - s.losses_j["battery_internal"];
            assert!((terminal - s.energy_j).abs() < 1e-6 * s.energy_j);
        }
    }
}

/// Halving the step changes the trip energy by less than 0.1 % and the capacity loss by less
/// than 0.2 %.
#[test]
fn halving_the_step_changes_the_trip_by_less_than_a_tenth_of_a_percent() {
    for policy in ["nominal", "gentle"] {
        let a = drive("ebus-12m", policy, 0.25, false);
        let b = drive("ebus-12m", policy, 0.125, false);
        let de = (a.summary.energy_j - b.summary.energy_j) / b.summary.energy_j;
        eprintln!(
            "{policy}: 0.25 s {:.0} J, 0.125 s {:.0} J",
            a.summary.energy_j, b.summary.energy_j
        );
        assert!(
            de.abs() < 1e-3,
            "{policy}: energy changes {:.4} %",
            100.0 * de
        );
        let (qa, qb) = (a.ageing.models[0].q_loss_pct, b.ageing.models[0].q_loss_pct);
        assert!(
            ((qa - qb) / qb).abs() < 2e-3,
            "{policy}: q_loss {qa} vs {qb}"
        );
        assert!((a.tracking.lateness_max_s - b.tracking.lateness_max_s).abs() < 1.0);
    }
}

/// Energy and distance by which a 3 km route at 36 km/h exceeds a 1 km one (the same start and
/// stop, 2 km more cruise).
fn cruise_difference<D: ecotwin::vehicle::Drivetrain>(d: &D) -> (f64, f64) {
    let policy = Policy::builtin("nominal").unwrap();
    let opts = DrivenOptions::default();
    let run =
        |l: f64| run_driven(d, &route(&[(l, 36.0, true, 0.0)]), &policy, None, &opts).unwrap();
    let (short, long) = (run(1000.0), run(3000.0));
    (
        long.summary.distance_m - short.summary.distance_m,
        long.summary.energy_j - short.summary.energy_j,
    )
}

/// Constant-speed cruise: a longer cruise of ΔL at speed v costs ΔE = (F_road(v)·ΔL)/η_drive
/// + P_aux·ΔL/v for the simple EV, with F_road = m·g·C_rr + ½·ρ·C_dA·v².
#[test]
fn constant_speed_cruise_costs_road_load_over_efficiency() {
    let ev = minibus();
    let v = 36.0 / 3.6;
    let (d_l, got) = cruise_difference(&ev);
    assert!((d_l - 2000.0).abs() < 0.5, "{d_l}");
    let f_road = ev.mass_kg * 9.81 * ev.crr + 0.5 * ev.air_density_kg_m3 * ev.cda_m2 * v * v;
    let expect = f_road * d_l / ev.drive_efficiency + ev.aux_power_w * d_l / v;
    eprintln!("simple EV cruise: {got:.1} J vs {expect:.1} J analytic");
    assert!(
        ((got - expect) / expect).abs() < 1e-6,
        "{got} J vs {expect} J"
    );
}

/// The same for the bus, with the DC power of the PMSM loss model evaluated by hand from the
/// preset's coefficients: P = aux + T·ω + (k_cu + k_con)·T² + k_sw·T + no-load(ω).
#[test]
fn bus_cruise_matches_the_hand_evaluated_loss_model() {
    let b = bus();
    let p = &b.params;
    let m = &p.motor;
    let v = 36.0 / 3.6;
    let (d_l, got) = cruise_difference(&b);
    let mass = p.body.curb_mass_kg + p.body.payload_kg;
    let f_road = mass * 9.81 * p.body.crr
        + 0.5 * p.body.air_density_kg_m3 * p.body.drag_coefficient * p.body.frontal_area_m2 * v * v;
    let g = p.driveline.gear_ratio;
    let r = p.body.wheel_radius_m;
    let w = g * v / r;
    let t = f_road * r / (g * p.driveline.gear_efficiency);
    let x = w * 30.0 / std::f64::consts::PI / 1000.0;
    let no_load = m.iron_loss_w_at_1000rpm * x.powf(m.iron_loss_speed_exponent)
        + m.friction_loss_w_at_1000rpm * x
        + m.windage_loss_w_at_1000rpm * x.powi(3);
    let p_dc = t * w
        + (m.copper_loss_w_per_nm2 + m.inverter_conduction_w_per_nm2) * t * t
        + m.inverter_switching_w_per_nm * t
        + no_load;
    let expect = (p_dc + p.aux_power_w) * d_l / v;
    eprintln!("bus cruise: {got:.1} J vs {expect:.1} J hand-evaluated");
    assert!(
        ((got - expect) / expect).abs() < 1e-6,
        "{got} J vs {expect} J"
    );
}

/// With limits that never bind, the driver follows the cycle and the energy is that of
/// backward mode on the same cycle (an independent integration of the same model).
#[test]
fn forward_with_a_wide_policy_matches_backward_mode() {
    let cycle = builtin_cycle("wltc3-low").unwrap();
    for vehicle in ["ebus-12m", "minibus-ev"] {
        let fwd = drive(vehicle, "nominal", 0.25, false);
        assert!(
            fwd.tracking.speed_rms_error_mps < 0.05,
            "{:?}",
            fwd.tracking
        );
        let (back, _) = simulate_backward(
            &presets::vehicle(vehicle).unwrap(),
            &cycle,
            None,
            &SimOptions::default(),
        )
        .unwrap();
        // like with like: the forward run ends on arrival (567 s), the cycle at 589 s, so
        // compare the energy without the auxiliary load, which runs on with time
        let e_fwd = fwd.summary.energy_j - fwd.summary.losses_j["aux"];
        let e_back = back.energy_j - back.losses_j["aux"];
        let de = (e_fwd - e_back) / e_back;
        eprintln!(
            "{vehicle}: forward {e_fwd:.0} J, backward {e_back:.0} J without aux ({:+.3} %)",
            100.0 * de
        );
        assert!(
            de.abs() < 2e-3,
            "{vehicle}: forward vs backward {:.3} %",
            100.0 * de
        );
    }
}

/// Along the gentle trip the policy's limits hold at every step: acceleration, deceleration,
/// the current limit, the ramp of the drawn current, and no traction while coasting.
#[test]
fn policy_limits_hold_along_the_trip() {
    let policy = Policy::builtin("gentle").unwrap();
    let r = drive("ebus-12m", "gentle", 0.25, true);
    let limit = policy.battery_current_limit_a.unwrap();
    let slew = policy.current_slew_a_per_s.unwrap();
    let mut prev_i = 0.0f64;
    let mut prev_t = 0.0;
    let stops: Vec<f64> = wltc_low().stops.iter().map(|s| s.position_m).collect();
    let mut coast_over_at = f64::NAN; // the stop whose coasting has ended
    for row in &r.trace.rows {
        assert!(row.accel_mps2 <= policy.max_accel_mps2 + 1e-9, "{row:?}");
        assert!(row.accel_mps2 >= -policy.max_decel_mps2 - 1e-9, "{row:?}");
        assert!(row.battery_current_a <= limit * (1.0 + 1e-6), "{row:?}");
        let dt = row.time_s - prev_t;
        let rise = row.battery_current_a - prev_i.max(0.0);
        if row.motor_torque_nm > 0.0 {
            assert!(
                rise <= slew * dt * (1.0 + 1e-6) + 1e-6,
                "ramp {rise} A in {dt} s: {row:?}"
            );
        }
        // coasting: from entering the zone until the speed first falls below the minimum
        let start = row.distance_m - row.speed_mps * dt;
        let next = stops.iter().copied().find(|s| *s > start + 0.5);
        if let Some(stop) = next {
            let in_zone = stop - start <= policy.coast_distance_m;
            let v_start = row.speed_mps - row.accel_mps2 * dt;
            if in_zone && v_start < policy.driver.coast_min_speed_mps {
                coast_over_at = stop;
            }
            if in_zone && coast_over_at != stop && row.motor_torque_nm > 0.0 {
                panic!("traction while coasting: {row:?}");
            }
        }
        prev_i = row.battery_current_a;
        prev_t = row.time_s;
    }
    assert!((r.tracking.max_decel_mps2 - policy.max_decel_mps2).abs() < 1e-9);
}

/// A slow policy falls behind; the lateness is measured from the motion and is the same as
/// reading it off the trace; the bus still makes every stop and the whole distance.
#[test]
fn a_slow_policy_is_late_and_says_so() {
    let slow = Policy {
        name: "slow".into(),
        battery_current_limit_a: Some(120.0),
        max_accel_mps2: 0.4,
        max_decel_mps2: 0.5,
        ..Policy::default()
    };
    let reference = wltc_low();
    let opts = DrivenOptions {
        record_trace: true,
        ..DrivenOptions::default()
    };
    let r = run_driven(&bus(), &reference, &slow, None, &opts).unwrap();
    let t = &r.tracking;
    assert!(t.finished && t.missed_stops == 0, "{t:?}");
    assert_eq!(t.stops.len(), reference.stops.len());
    assert!(t.lateness_max_s > 5.0 && t.lateness_end_s > 0.0, "{t:?}");
    assert!(t.distance_deficit_max_m > 20.0, "{t:?}");
    let end = reference.stops.last().unwrap();
    let arrival = r.trace.rows.last().unwrap().time_s;
    assert!((t.lateness_end_s - (arrival - end.arrive_s)).abs() < 1e-9);
    assert!((r.summary.distance_m - reference.total_distance_m()).abs() < 0.5);
    assert!(t.speed_rms_error_mps > 1.0);
}

/// Catching up: a bus that arrives late at a stop leaves on time whenever the scheduled dwell
/// is longer than its lateness (it leaves as soon as it may), and drives to the stretch's top
/// speed when behind.
#[test]
fn a_late_bus_catches_up_within_the_limits() {
    let r = drive("ebus-12m", "gentle", 0.25, false);
    let t = &r.tracking;
    assert!(t.distance_deficit_max_m > 5.0, "{t:?}");
    let mut absorbed = 0;
    for s in &t.stops[1..t.stops.len() - 1] {
        let dwell = s.scheduled_depart_s - s.scheduled_arrive_s;
        if s.arrival_late_s < dwell {
            assert!(s.departure_late_s.abs() < 1e-6, "{s:?}");
            absorbed += usize::from(s.arrival_late_s > 1.0);
        } else {
            // too late for the dwell: it leaves at once
            assert!((s.depart_s - s.arrive_s).abs() < 1e-6, "{s:?}");
        }
    }
    assert!(absorbed >= 1, "{t:?}");
}

/// The study's claim, in this model: gentle driving ages the battery less over the same
/// distance (both cycle models), and buys service life.
#[test]
fn gentle_policy_ages_the_battery_less_than_aggressive() {
    let gentle = drive("ebus-12m", "gentle", 0.25, false);
    let aggressive = drive("ebus-12m", "aggressive", 0.25, false);
    assert!((gentle.summary.distance_m - aggressive.summary.distance_m).abs() < 1.0);
    for (g, a) in gentle.ageing.models.iter().zip(&aggressive.ageing.models) {
        assert!(
            g.q_loss_pct < 0.98 * a.q_loss_pct,
            "{}: gentle {} % vs aggressive {} %",
            g.model,
            g.q_loss_pct,
            a.q_loss_pct
        );
    }
    assert!(gentle.ageing.peak_c_rate < aggressive.ageing.peak_c_rate);
    let duty = ecotwin::degradation::DailyDuty::default();
    let lg = gentle.service_life(&duty).unwrap();
    let la = aggressive.service_life(&duty).unwrap();
    for (g, a) in lg.iter().zip(&la) {
        assert!(
            g.years > a.years,
            "{}: {} vs {} years",
            g.cycle_model,
            g.years,
            a.years
        );
    }
}

/// The bus on WLTC class 3 low uses a plausible energy: published 12 m e-buses use about
/// 0.8–1.8 kWh/km (docs/validation.md §8); the study measured 1.34 kWh/km on this cycle and
/// modelled 1.69 kWh/km with the same fitted C_d and f.
#[test]
fn bus_energy_on_wltc_low_is_plausible() {
    let r = drive("ebus-12m", "nominal", 0.25, false);
    assert!(
        (1.2..1.7).contains(&r.kwh_per_km),
        "{} kWh/km",
        r.kwh_per_km
    );
    assert!(r.summary.feasible, "{:?}", r.summary.violations);
}

/// A route of speed limits and stops: the bus stops at each stop, keeps the dwells, never
/// exceeds a limit, and a limit change without a stop is taken at speed.
#[test]
fn a_route_of_limits_and_stops_is_followed() {
    let reference = route(&[
        (400.0, 30.0, false, 0.0),
        (800.0, 50.0, true, 20.0),
        (600.0, 40.0, true, 0.0),
    ]);
    let opts = DrivenOptions {
        record_trace: true,
        ..DrivenOptions::default()
    };
    let policy = Policy::builtin("nominal").unwrap();
    let r = run_driven(&bus(), &reference, &policy, None, &opts).unwrap();
    let t = &r.tracking;
    assert!(t.finished && t.stops.len() == 3, "{t:?}");
    assert!(t.lateness_max_s < 2.0, "{t:?}");
    let mid = t.stops[1];
    assert!(mid.depart_s - mid.arrive_s >= 20.0 - 1.0, "{mid:?}");
    for row in &r.trace.rows {
        let cap = reference.cap_mps(row.distance_m - 1.0);
        assert!(row.speed_mps <= cap + 0.05, "{row:?}");
    }
    let at_change = r
        .trace
        .rows
        .iter()
        .find(|row| row.distance_m >= 400.0)
        .unwrap();
    assert!(at_change.speed_mps > 8.0, "{at_change:?}");
    assert!(r.summary.balance_error_rel() < 1e-9);
}

/// The SEM car is driven by a throttle strategy, and says so.
#[test]
fn the_sem_car_is_refused_with_a_reason() {
    let e = simulate_driven(
        &presets::vehicle("sem-uc").unwrap(),
        &wltc_low(),
        &Policy::default(),
        None,
        &DrivenOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("throttle strategy"), "{e}");
}

/// A route file with an error names the file and the key.
#[test]
fn bad_route_file_names_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("r.toml");
    std::fs::write(
        &path,
        "name = \"r\"\nnominal_accel_mps2 = 1.0\nnominal_decel_mps2 = 1.0\n[[leg]]\nlength_m = 100.0\nspeed_limit_kmh = 900.0\n",
    )
    .unwrap();
    let e = Route::from_file(Path::new(&path)).unwrap_err().to_string();
    assert!(
        e.contains("r.toml") && e.contains("speed_limit_kmh") && e.contains("[[leg]] 1"),
        "{e}"
    );
}

/// On a graded road the hill climb is taken from energy (m·g·Δh per step), so the ledger still
/// closes to rounding and the grade work equals the change of potential energy.
#[test]
fn ledger_closes_on_a_graded_road() {
    let road = presets::track("hilly-test").unwrap();
    let r = simulate_driven(
        &presets::vehicle("ebus-12m").unwrap(),
        &wltc_low(),
        &Policy::builtin("nominal").unwrap(),
        Some(&road),
        &DrivenOptions::default(),
    )
    .unwrap();
    let s = &r.summary;
    assert!(s.delta_potential_j.abs() > 1e5, "{}", s.delta_potential_j);
    assert!(s.balance_error_rel() < 1e-9, "{} J", s.balance_error_j);
    assert!(s.feasible, "{:?}", s.violations);
}
