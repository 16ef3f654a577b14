//! The optimum of the twin: lower bound ≤ DP ≤ every feasible plan, each plan re-simulated by
//! the forward twin on the same track with the same constraints.

use std::path::Path;

use ecotwin::optimize::dp::{optimize_run, DpSettings, Plant};
use ecotwin::optimize::planner::pulse::{pulse_plan, PulseSettings};
use ecotwin::optimize::planner::{plan_speed, PlannerSettings};
use ecotwin::sim::forward::simulate_plan;
use ecotwin::sim::{LapStop, SimOptions};
use ecotwin::strategy::Strategy;
use ecotwin::vehicle::presets;

fn resim(track: &ecotwin::track::Track, s: &Strategy, opts: &SimOptions) -> ecotwin::sim::Summary {
    simulate_plan(&presets::sem_car(), track, &s.plan(), &s.name, opts).0
}

/// bound ≤ DP ≤ the re-simulated energy of every feasible plan, on two tracks; the DP plan,
/// re-simulated, is feasible and within 0.5 % of the DP's own value.
#[test]
fn bound_below_dp_below_every_feasible_plan() {
    let car = presets::sem_car();
    let ga = Strategy::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ga-best-sem-london-2017.toml"),
    )
    .unwrap();
    for (name, reference) in [
        ("sem-london-2017", "reference"),
        ("brooklands-like", "reference-brooklands"),
    ] {
        let track = presets::track(name).unwrap();
        let opts = SimOptions::default();
        let dp = optimize_run(&car, &track, &DpSettings::default(), &mut |_| {}).unwrap();
        assert!(dp.resim.feasible, "{name}: {:?}", dp.resim.violations);
        assert!(
            dp.resim_gap_rel().abs() < 0.005,
            "{name}: DP {} J, re-simulated {} J",
            dp.path.energy_j,
            dp.resim.energy_j
        );
        let plan = plan_speed(Plant::Sem(&car), &track, &PlannerSettings::default()).unwrap();
        assert!(
            plan.bound_j <= dp.path.energy_j && plan.bound_j <= dp.resim.energy_j,
            "{name}: bound {} J above the DP {} J",
            plan.bound_j,
            dp.path.energy_j
        );
        let pulse = pulse_plan(&car, &track, &plan, &PulseSettings::default(), &opts).unwrap();
        let mut plans = vec![
            ("planner pulse-and-glide", pulse.strategy.clone()),
            ("reference", presets::strategy(reference).unwrap()),
        ];
        if name == "sem-london-2017" {
            plans.push(("GA best", ga.clone()));
        }
        let mut feasible = 0;
        for (label, s) in &plans {
            let r = resim(&track, s, &opts);
            if r.feasible {
                feasible += 1;
                assert!(
                    dp.resim.energy_j <= r.energy_j && dp.path.energy_j <= r.energy_j,
                    "{name}: the DP ({} J) is above the {label} plan ({} J)",
                    dp.path.energy_j,
                    r.energy_j
                );
            }
        }
        assert!(feasible >= 2, "{name}: the comparison needs feasible plans");
    }
}

/// The DP's plan is an ordinary strategy file: written as TOML, read back and run by the
/// twin, it gives the re-simulated energy.
#[test]
fn the_dp_plan_is_a_strategy_file_simulate_runs() {
    let car = presets::sem_car();
    let track = presets::track("sem-london-2018").unwrap();
    let dp = optimize_run(&car, &track, &DpSettings::default(), &mut |_| {}).unwrap();
    let text = dp.strategy.to_toml().unwrap();
    let back = Strategy::from_toml_str(Path::new("dp.toml"), &text).unwrap();
    let r = resim(&track, &back, &SimOptions::default());
    assert!(r.feasible, "{:?}", r.violations);
    assert!((r.energy_j - dp.resim.energy_j).abs() < 1e-6 * r.energy_j);
}

/// A race of two laps with the urban-concept stop in each: the DP carries the battery and
/// the time across the laps, stops where the rule says, and its plan re-simulates feasibly
/// within 0.5 %.
#[test]
fn a_two_lap_race_with_a_stop_per_lap() {
    let car = presets::sem_car();
    let mut track = presets::track("sem-london-2018").unwrap();
    track.meta.laps = 2;
    let stop = LapStop {
        dwell_s: 5.0,
        ..LapStop::default()
    };
    let settings = DpSettings {
        lap_stop: Some(stop),
        ..DpSettings::default()
    };
    let dp = optimize_run(&car, &track, &settings, &mut |_| {}).unwrap();
    assert!(dp.resim.feasible, "{:?}", dp.resim.violations);
    assert!(
        dp.resim_gap_rel().abs() < 0.005,
        "{} vs {}",
        dp.path.energy_j,
        dp.resim.energy_j
    );
    // the stop costs its dwell: the race takes at most its limit and includes 5 s standing
    let limit = track.time_limit_s().unwrap();
    assert!(dp.resim.time_s <= limit + 1e-9);
    // the path stands still at the start of lap 2
    let lap = track.meta.lap_length_m;
    let after = dp
        .path
        .stages
        .iter()
        .find(|s| s.s0_m >= lap - 1e-6)
        .unwrap();
    assert_eq!(after.v0_mps, 0.0);
    // and the plan of a lap that starts and ends with a stop is the same both times: the two
    // laps' energies agree within 2 % (the battery is 1 % of SoC lower in the second)
    let e: Vec<f64> = (0..2)
        .map(|j| {
            dp.path
                .stages
                .iter()
                .filter(|s| ((s.s0_m + 1e-6) / lap) as usize == j)
                .map(|s| s.step.energy_j + s.spin_up_j)
                .sum()
        })
        .collect();
    assert!((e[0] / e[1] - 1.0).abs() < 0.02, "{e:?}");
}

/// A race with a stop in mid-lap (not on a grid node, not on the line): the bound with the
/// stops is below the DP, and the DP at or below the planner's feasible pulse plan; the
/// bound with stops is above the bound without (the stops cost energy).
#[test]
fn bound_below_dp_below_planner_with_mid_lap_stops() {
    let car = presets::sem_car();
    let mut track = presets::track("sem-london-2018").unwrap();
    track.meta.laps = 2;
    let stop = LapStop {
        position_m: 333.3,
        dwell_s: 4.0,
        ..LapStop::default()
    };
    let dp = optimize_run(
        &car,
        &track,
        &DpSettings {
            lap_stop: Some(stop),
            ..DpSettings::default()
        },
        &mut |_| {},
    )
    .unwrap();
    assert!(dp.resim.feasible, "{:?}", dp.resim.violations);
    let bound = |lap_stop| {
        plan_speed(
            Plant::Sem(&car),
            &track,
            &PlannerSettings {
                lap_stop,
                ..PlannerSettings::default()
            },
        )
        .unwrap()
    };
    let with = bound(Some(stop));
    let without = bound(None);
    assert!(
        with.bound_j <= dp.resim.energy_j,
        "{} > {}",
        with.bound_j,
        dp.resim.energy_j
    );
    assert!(with.bound_j <= dp.path.energy_j);
    assert!(
        with.bound_j > without.bound_j,
        "{} <= {}",
        with.bound_j,
        without.bound_j
    );
    let opts = SimOptions {
        lap_stop: Some(stop),
        ..SimOptions::default()
    };
    let pulse = pulse_plan(&car, &track, &with, &PulseSettings::default(), &opts).unwrap();
    assert!(pulse.resim.feasible, "{:?}", pulse.resim.violations);
    assert!(
        pulse.resim.energy_j >= dp.resim.energy_j && pulse.resim.energy_j >= dp.path.energy_j,
        "the DP ({} J, re-simulated {} J) is above the planner's plan ({} J)",
        dp.path.energy_j,
        dp.resim.energy_j,
        pulse.resim.energy_j
    );
}
