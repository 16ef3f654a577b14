//! Physics checks of the digital twin: energy balance, analytic cases, limits, step size.

use std::path::Path;

use ecotwin::sim::{simulate, simulate_backward, SimOptions, SpeedTrace, Summary};
use ecotwin::strategy::Strategy;
use ecotwin::track::{parse_meta, Track};
use ecotwin::vehicle::{presets, Vehicle};

fn car() -> Vehicle {
    presets::vehicle("sem-uc").unwrap()
}

fn run(track: &str, strategy: &str, step_s: f64, record: bool) -> (Summary, ecotwin::sim::Trace) {
    let opts = SimOptions {
        step_s,
        record_trace: record,
        ..SimOptions::default()
    };
    simulate(
        &car(),
        &presets::track(track).unwrap(),
        &presets::strategy(strategy).unwrap(),
        &opts,
    )
    .unwrap()
}

/// Battery energy = ΔKE + ΔPE + Σ losses within 0.1 % on every shipped strategy and track.
/// ΔPE is m·g·Δh from the track profile and ΔKE from the final state, so this checks the
/// integration of every force, not just the bookkeeping.
#[test]
fn energy_balance_closes_on_every_shipped_strategy_and_track() {
    for (track, _, _) in presets::TRACKS {
        for (strategy, _) in presets::STRATEGIES {
            let (s, _) = run(track, strategy, ecotwin::sim::DEFAULT_STEP_S, false);
            let rel = s.balance_error_rel();
            assert!(
                rel < 1e-3,
                "{track}/{strategy}: balance error {:.3} J ({:.4} %)",
                s.balance_error_j,
                100.0 * rel
            );
            // the terminal energy is the chemical energy less the internal loss
            let internal = s.losses_j["battery_internal"];
            assert!(
                (s.battery_chemical_energy_j - internal - s.energy_j).abs() < 1e-6 * s.energy_j
            );
            assert!(s.energy_j > 0.0);
        }
    }
}

/// The grade work integrated along the lap equals m·g·Δh of the smoothed profile.
#[test]
fn grade_work_matches_potential_energy_on_the_hilly_track() {
    let (s, tr) = run(
        "hilly-test",
        "reference",
        ecotwin::sim::DEFAULT_STEP_S,
        true,
    );
    let last = tr.rows.last().unwrap();
    let grade_work = last.energy.get(ecotwin::sim::Flow::GradeWork);
    let scale = 162.0 * 9.81 * 20.0; // m·g·(elevation range)
    assert!(
        (grade_work - s.delta_potential_j).abs() < 1e-3 * scale,
        "{grade_work} vs {}",
        s.delta_potential_j
    );
}

/// Halving the default step changes the lap energy by less than 0.1 %.
#[test]
fn halving_the_step_changes_lap_energy_by_less_than_a_tenth_of_a_percent() {
    for (track, strategy) in [
        ("sem-london-2017", "reference"),
        ("sem-london-2017", "reference-distance"),
        ("brooklands-like", "reference-brooklands"),
        ("hilly-test", "reference"),
    ] {
        let dt = ecotwin::sim::DEFAULT_STEP_S;
        let (a, _) = run(track, strategy, dt, false);
        let (b, _) = run(track, strategy, dt / 2.0, false);
        let rel = (a.energy_j - b.energy_j).abs() / b.energy_j;
        assert!(
            rel < 1e-3,
            "{track}/{strategy}: {} J vs {} J ({:.4} %)",
            a.energy_j,
            b.energy_j,
            100.0 * rel
        );
    }
}

/// The same holds for a GA-optimised plan (steps with zero ramps, merged pulses), whose
/// throttle is far less smooth than the human-like reference.
#[test]
fn halving_the_step_is_also_harmless_on_an_optimised_plan() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ga-best-sem-london-2017.toml");
    let plan = Strategy::from_file(&path).unwrap();
    let track = presets::track("sem-london-2017").unwrap();
    let dt = ecotwin::sim::DEFAULT_STEP_S;
    let at = |step_s: f64| {
        let opts = SimOptions {
            step_s,
            ..SimOptions::default()
        };
        simulate(&car(), &track, &plan, &opts).unwrap().0
    };
    let (a, b) = (at(dt), at(dt / 2.0));
    assert!(a.feasible, "{:?}", a.violations);
    let rel = (a.energy_j - b.energy_j).abs() / b.energy_j;
    assert!(
        rel < 1e-3,
        "{} J vs {} J ({:.4} %)",
        a.energy_j,
        b.energy_j,
        100.0 * rel
    );
    assert!(a.balance_error_rel() < 1e-3);
}

fn straight_flat(length_m: f64) -> Track {
    let meta = parse_meta(
        Path::new("straight.toml"),
        &format!("name='straight'\nprofile_csv='s.csv'\nclosed_loop=false\nlap_length_m={length_m}\nstanding_start=false\nfinal_stop=false\n"),
    )
    .unwrap();
    Track::from_parts(
        meta,
        Path::new("s.csv"),
        &format!("distance_m,elevation_m\n0,0\n{length_m},0\n"),
    )
    .unwrap()
}

/// A coast-down from 30 km/h on flat ground follows the closed form of
/// m_eff·dv/dt = −(A + B·v²), A = m·g·C_rr, B = ½·ρ·C_dA:
/// v(t) = √(A/B)·tan(atan(v0·√(B/A)) − √(A·B)·t/m_eff).
#[test]
fn coast_down_matches_the_closed_form() {
    let vehicle = car();
    let Vehicle::SemCar(c) = &vehicle else {
        unreachable!()
    };
    let track = straight_flat(5000.0);
    let coast = Strategy::from_toml_str(
        Path::new("coast.toml"),
        "name='coast'\nindex='time'\n[table]\ntime_s=[0,1]\nthrottle=[0,0]\n",
    )
    .unwrap();
    let v0 = 30.0 / 3.6;
    let opts = SimOptions {
        record_trace: true,
        initial_speed_mps: v0,
        max_time_s: Some(120.0),
        ..SimOptions::default()
    };
    let (_, tr) = simulate(&vehicle, &track, &coast, &opts).unwrap();
    let m = c.body.inertial_mass_kg();
    let a = c.body.mass_kg() * 9.81 * c.body.crr;
    let b = 0.5 * c.body.air_density_kg_m3 * c.body.cda_m2;
    let closed =
        |t: f64| (a / b).sqrt() * ((v0 * (b / a).sqrt()).atan() - (a * b).sqrt() * t / m).tan();
    let mut checked = 0;
    for r in tr.rows.iter().filter(|r| r.time_s > 0.0) {
        let v = closed(r.time_s);
        assert!(
            (r.speed_mps - v).abs() < 1e-5 * v0,
            "t = {}: {} vs {v}",
            r.time_s,
            r.speed_mps
        );
        assert!(!r.engaged && r.battery_current_a == 0.0 && r.drive_force_n == 0.0);
        checked += 1;
    }
    assert!(
        checked as f64 >= 119.0 / ecotwin::sim::DEFAULT_STEP_S,
        "{checked} rows"
    );
}

/// The freewheel never transmits negative torque, no current flows while the throttle is
/// closed, and the reported peak current bounds every step.
#[test]
fn freewheel_and_current_limits_hold_along_the_lap() {
    for strategy in ["reference", "reference-distance"] {
        let (s, tr) = run(
            "sem-london-2017",
            strategy,
            ecotwin::sim::DEFAULT_STEP_S,
            true,
        );
        let mut coasting = 0;
        for r in &tr.rows {
            assert!(
                r.drive_force_n >= 0.0,
                "negative drive force at t = {}",
                r.time_s
            );
            if !r.engaged {
                assert_eq!(
                    r.drive_force_n, 0.0,
                    "overrunning freewheel transmits force at t = {}",
                    r.time_s
                );
            }
            if r.throttle == 0.0 {
                assert_eq!(
                    r.battery_current_a, 0.0,
                    "current while coasting at t = {}",
                    r.time_s
                );
                assert_eq!(r.motor_current_a, 0.0);
                coasting += 1;
            }
            assert!(r.battery_current_a <= s.peak_battery_current_a + 1e-9);
        }
        // the judged current is a window mean: never above the instantaneous peak
        assert!(s.max_battery_current_a <= s.peak_battery_current_a + 1e-9);
        assert!(coasting > 100, "{strategy}: the reference lap coasts");
        assert!(s.feasible, "{strategy}: {:?}", s.violations);
        assert!(s.max_battery_current_a <= s.current_limit_a);
    }
}

/// The rotor spins down on its own while the car coasts: after a pulse the motor speed
/// falls below the wheel-side speed.
#[test]
fn motor_spins_down_while_the_wheel_coasts() {
    let (_, tr) = run(
        "sem-london-2017",
        "reference",
        ecotwin::sim::DEFAULT_STEP_S,
        true,
    );
    let Vehicle::SemCar(c) = car() else {
        unreachable!()
    };
    let slower = tr
        .rows
        .iter()
        .filter(|r| {
            !r.engaged
                && r.speed_mps > 1.0
                && r.motor_speed_rad_s < 0.5 * c.motor_rad_per_m * r.speed_mps
        })
        .count();
    assert!(slower > 50, "{slower}");
}

/// Same inputs, same result, to the bit.
#[test]
fn simulation_is_deterministic() {
    let (a, _) = run(
        "sem-london-2017",
        "reference",
        ecotwin::sim::DEFAULT_STEP_S,
        false,
    );
    let (b, _) = run(
        "sem-london-2017",
        "reference",
        ecotwin::sim::DEFAULT_STEP_S,
        false,
    );
    assert_eq!(a, b);
}

/// On the published-like lap the reference strategy uses lap energy of the same order as the
/// published race lap (26.6 kJ, 192 km/kWh).
#[test]
fn brooklands_reference_lap_is_of_the_published_order() {
    let (s, _) = run(
        "brooklands-like",
        "reference-brooklands",
        ecotwin::sim::DEFAULT_STEP_S,
        false,
    );
    assert!(s.feasible, "{:?}", s.violations);
    assert!(
        s.energy_j > 0.5 * 26_600.0 && s.energy_j < 2.0 * 26_600.0,
        "{}",
        s.energy_j
    );
}

/// Backward mode reproduces the nominal-model battery energy of the "none" case of the
/// development telemetry within 2 % (speed smoothed with σ = 1 s, elevation over 100 m).
#[test]
fn backward_mode_reproduces_the_dev_data_none_case() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/hidden-effects-dev");
    if !dir.exists() {
        eprintln!(
            "skipped: {} not found (the development data lives outside the repository)",
            dir.display()
        );
        return;
    }
    let vehicle = Vehicle::from_file(&dir.join("case_01/vehicle.json")).unwrap();
    let answers: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("answers/case_01.json")).unwrap())
            .unwrap();
    assert_eq!(answers["effect"], "none");
    for (k, trip) in answers["trips"].as_array().unwrap().iter().enumerate() {
        let trace = SpeedTrace::from_csv(&dir.join(format!("case_01/trip_{:02}.csv", k + 1)))
            .unwrap()
            .smoothed(1.0);
        let road = trace.road(100.0).unwrap();
        let (s, _) =
            simulate_backward(&vehicle, &trace, road.as_ref(), &SimOptions::default()).unwrap();
        let truth = trip["energy_j"].as_f64().unwrap();
        let err = (s.energy_j - truth) / truth;
        assert!(
            err.abs() < 0.02,
            "trip {}: {} J vs {truth} J ({:.2} %)",
            k + 1,
            s.energy_j,
            100.0 * err
        );
        assert!(
            s.balance_error_rel() < 1e-9,
            "backward ledger closes exactly"
        );
    }
}

/// Backward mode on a shipped drive cycle: the simple EV's ledger closes exactly and the
/// SEM car refuses speeds its motors cannot reach.
#[test]
fn backward_mode_on_a_drive_cycle() {
    let csv = "time_s,speed_kmh\n0,0\n10,20\n20,20\n30,0\n";
    let trace = SpeedTrace::from_csv_str(Path::new("c.csv"), csv).unwrap();
    let bev = presets::vehicle("compact-bev").unwrap();
    let (s, _) = simulate_backward(&bev, &trace, None, &SimOptions::default()).unwrap();
    assert!(s.balance_error_rel() < 1e-12);
    assert!((s.distance_m - 20.0 / 3.6 * 20.0).abs() < 1e-9);
    let fast =
        SpeedTrace::from_csv_str(Path::new("c.csv"), "time_s,speed_kmh\n0,0\n10,60\n20,60\n")
            .unwrap();
    let (s, _) = simulate_backward(&car(), &fast, None, &SimOptions::default()).unwrap();
    assert!(
        !s.feasible && s.violations.iter().any(|v| v.contains("full throttle")),
        "{:?}",
        s.violations
    );
}

/// A pack that sags below its cut-off stops the run at the crossing, inside a step, with a
/// violation, and the ledger still closes.
#[test]
fn battery_cut_off_ends_the_run_where_it_is_crossed() {
    // a nearly empty pack (OCV 3.11 V per cell) with a high resistance
    let text = presets::vehicle_toml("sem-uc")
        .unwrap()
        .replace("r0_ohm = 0.035", "r0_ohm = 0.1")
        .replace("initial_soc = 0.9", "initial_soc = 0.05");
    let weak = Vehicle::from_toml_str(Path::new("weak.toml"), &text).unwrap();
    let opts = SimOptions {
        record_trace: true,
        ..SimOptions::default()
    };
    let (s, tr) = simulate(
        &weak,
        &presets::track("sem-london-2017").unwrap(),
        &presets::strategy("reference").unwrap(),
        &opts,
    )
    .unwrap();
    assert_eq!(
        s.end_reason,
        ecotwin::sim::EndReason::Cutoff,
        "{:?}",
        s.violations
    );
    assert!(
        s.violations.iter().any(|v| v.contains("cut-off")),
        "{:?}",
        s.violations
    );
    let u = s.min_cell_voltage_v.unwrap();
    assert!(
        (u - 2.65).abs() < 0.01,
        "stopped at {u} V, not at the crossing"
    );
    // the crossing is inside a step: the last step is shorter than the default
    let n = tr.rows.len();
    assert!(tr.rows[n - 1].time_s - tr.rows[n - 2].time_s < ecotwin::sim::DEFAULT_STEP_S - 1e-9);
    assert!(s.balance_error_rel() < 1e-3);
}

/// A plan's feasibility does not depend on the integration step or on how sharp its
/// throttle ramps are, and neither does the judged battery current (within 2 %): a rotor
/// spun up from rest after a long coast draws a millisecond spike (bounded by the
/// controller's current limit) that counts for its charge in the pulse rating's window.
#[test]
fn feasibility_and_judged_current_do_not_depend_on_the_step() {
    let track = presets::track("sem-london-2017").unwrap();
    let mut plans: Vec<Strategy> = Vec::new();
    for ramp in [0.01, 1.25, 8.0] {
        // launch, then four pulses with coasts long enough for the rotors to stop
        let mut x = vec![0.0, 30.0];
        let mut h = vec![0.4, 0.7];
        for (a, b) in [(250.0, 600.0), (750.0, 900.0), (1150.0, 1300.0)] {
            x.extend([a, a + ramp, b, b + ramp]);
            h.extend([0.7, 0.0, 0.0, 0.7]);
        }
        x.extend([1450.0, 1450.0 + ramp]);
        h.extend([0.7, 0.0]);
        plans.push(Strategy {
            name: format!("ramp-{ramp}m"),
            description: String::new(),
            index: ecotwin::strategy::Index::Distance,
            body: ecotwin::strategy::StrategyBody::Table(x, h),
        });
    }
    plans.push(presets::strategy("reference").unwrap());
    let ga = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ga-best-sem-london-2017.toml");
    plans.push(Strategy::from_file(&ga).unwrap());
    let mut verdicts = Vec::new();
    for plan in &plans {
        for limit in [None, Some(15.0)] {
            let at = |step_s: f64| {
                let o = SimOptions {
                    step_s,
                    current_limit_a: limit,
                    ..SimOptions::default()
                };
                simulate(&car(), &track, plan, &o).unwrap().0
            };
            let (a, b, c) = (at(0.2), at(0.1), at(0.05));
            for s in [&b, &c] {
                assert_eq!(
                    a.feasible, s.feasible,
                    "{} at {limit:?} A: {:?} vs {:?}",
                    plan.name, a.violations, s.violations
                );
                let rel = (a.max_battery_current_a / s.max_battery_current_a - 1.0).abs();
                assert!(
                    rel < 0.02,
                    "{}: judged current {} vs {} A",
                    plan.name,
                    a.max_battery_current_a,
                    s.max_battery_current_a
                );
            }
            verdicts.push(a.feasible);
        }
    }
    // the tight limit separates the plans: the test can fail either way
    assert!(
        verdicts.iter().any(|&f| f) && verdicts.iter().any(|&f| !f),
        "{verdicts:?}"
    );
}

/// The urban-concept stop: once per lap the car brakes to rest at the stop, waits and
/// starts again. The ledger still closes (the kinetic energy at the stop is brake loss),
/// the run takes the dwell longer, and the car passes the stop at rest.
#[test]
fn a_lap_stop_brakes_to_rest_and_the_ledger_closes() {
    let mut track = presets::track("sem-london-2018").unwrap();
    track.meta.laps = 2;
    let plan = Strategy {
        name: "steady".into(),
        description: String::new(),
        index: ecotwin::strategy::Index::Distance,
        body: ecotwin::strategy::StrategyBody::Table(vec![0.0, 2000.0], vec![0.35, 0.35]),
    };
    let run = |stop: Option<ecotwin::sim::LapStop>| {
        let o = SimOptions {
            record_trace: true,
            lap_stop: stop,
            ..SimOptions::default()
        };
        simulate(&car(), &track, &plan, &o).unwrap()
    };
    let (free, _) = run(None);
    let stop = ecotwin::sim::LapStop {
        dwell_s: 10.0,
        ..Default::default()
    };
    let (s, tr) = run(Some(stop));
    assert!(s.balance_error_rel() < 1e-3, "{}", s.balance_error_rel());
    assert!(s.losses_j["brake"] > free.losses_j["brake"]);
    assert!(
        s.time_s > free.time_s + 10.0,
        "{} vs {}",
        s.time_s,
        free.time_s
    );
    let lap = track.meta.lap_length_m;
    assert!(
        tr.rows
            .iter()
            .any(|r| (r.distance_m - lap).abs() < 2e-3 && r.speed_mps == 0.0),
        "no standstill at the stop"
    );
    // it starts again from rest: the car is moving 20 m later
    let later = tr.rows.iter().find(|r| r.distance_m > lap + 20.0).unwrap();
    assert!(later.speed_mps > 1.0);
}

/// The trace's battery power, integrated by trapezoids over its rows, gives the ledger's
/// terminal energy within 0.5 % on every shipped strategy and track, ramps and freewheel
/// spin-ups included: a row reports the current the model drew, not the spike a free rotor
/// would show if the next step's throttle were applied at the row (that spike, integrated,
/// was 4 % of a pulse-and-glide lap on ramped pulses).
#[test]
fn the_traced_battery_power_integrates_to_the_ledger() {
    for (track, _, _) in presets::TRACKS {
        for (strategy, _) in presets::STRATEGIES {
            let (s, tr) = run(track, strategy, ecotwin::sim::DEFAULT_STEP_S, true);
            let trapezoid_j: f64 = tr
                .rows
                .windows(2)
                .map(|w| {
                    0.5 * (w[0].battery_power_w + w[1].battery_power_w)
                        * (w[1].time_s - w[0].time_s)
                })
                .sum();
            let rel = (trapezoid_j - s.energy_j).abs() / s.energy_j;
            assert!(
                rel < 5e-3,
                "{track}/{strategy}: trace {trapezoid_j:.1} J, ledger {:.1} J ({:+.2} %)",
                s.energy_j,
                100.0 * (trapezoid_j - s.energy_j) / s.energy_j
            );
        }
    }
}
