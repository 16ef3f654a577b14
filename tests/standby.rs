//! The SEM car's standby draw (docs/model.md §4, "Standby draw"): a constant pack current I_s
//! beside the controller, in the forward simulation, the backward one, the DP and the bound.

use ecotwin::optimize::dp::{optimize_run, DpSettings, Plant};
use ecotwin::optimize::planner::{plan_speed, PlannerSettings};
use ecotwin::sim::{simulate, simulate_backward, LapStop, SimOptions, SpeedTrace, Summary};
use ecotwin::strategy::Strategy;
use ecotwin::vehicle::{presets, SemCar, Vehicle};

/// The preset car with standby current `i_s` [A].
fn car_with(i_s: f64) -> SemCar {
    let mut p = presets::sem_car_params();
    p.controller.standby_current_a = i_s;
    SemCar::new(p, "standby test").unwrap()
}

fn run(car: &SemCar, track: &str, strategy: &Strategy, opts: &SimOptions) -> Summary {
    let v = Vehicle::SemCar(Box::new(car.clone()));
    simulate(&v, &presets::track(track).unwrap(), strategy, opts)
        .unwrap()
        .0
}

fn steady() -> Strategy {
    Strategy {
        name: "steady".into(),
        description: String::new(),
        index: ecotwin::strategy::Index::Distance,
        body: ecotwin::strategy::StrategyBody::Table(vec![0.0, 2000.0], vec![0.35, 0.35]),
    }
}

/// With I_s the ledger still closes on every shipped track and strategy, the standby draw is
/// booked as `aux`, and it is V_b·I_s·T with V_b within the pack's range (N_s·cut-off to
/// N_s·4.2 V).
#[test]
fn the_ledger_closes_with_a_standby_draw_and_books_it_as_aux() {
    let i_s = 0.5;
    let car = car_with(i_s);
    let ns = car.battery.series_cells;
    for (track, _, _) in presets::TRACKS {
        for (name, _) in presets::STRATEGIES {
            let s = run(
                &car,
                track,
                &presets::strategy(name).unwrap(),
                &SimOptions::default(),
            );
            assert!(
                s.balance_error_rel() < 1e-3,
                "{track}/{name}: balance {} J",
                s.balance_error_j
            );
            let internal = s.losses_j["battery_internal"];
            assert!(
                (s.battery_chemical_energy_j - internal - s.energy_j).abs() < 1e-6 * s.energy_j
            );
            let v_mean = s.losses_j["aux"] / (i_s * s.time_s);
            assert!(
                v_mean > ns * car.battery.cutoff_cell_v && v_mean < ns * 4.2,
                "{track}/{name}: aux {} J over {} s is {v_mean} V",
                s.losses_j["aux"],
                s.time_s
            );
        }
    }
}

/// The draw adds about its own energy: E(I_s) − E(0) equals the booked aux within 3 % (the
/// rest is the drive's current under the slightly lower voltage), and the SoC falls by
/// I_s·T/(3600·N_p·Q) more.
#[test]
fn the_standby_draw_adds_its_own_energy_and_charge() {
    let opts = SimOptions::default();
    let reference = presets::strategy("reference").unwrap();
    let (a, b) = (car_with(0.0), car_with(0.4));
    let s0 = run(&a, "sem-london-2017", &reference, &opts);
    let s1 = run(&b, "sem-london-2017", &reference, &opts);
    assert_eq!(s0.losses_j["aux"], 0.0);
    let aux = s1.losses_j["aux"];
    let extra = s1.energy_j - s0.energy_j;
    assert!(
        (extra / aux - 1.0).abs() < 0.03,
        "extra {extra} J, aux {aux} J"
    );
    let q_ah = b.battery.pack_capacity_ah();
    let dsoc = s0.final_soc - s1.final_soc;
    let expect = 0.4 * s1.time_s / (3600.0 * q_ah);
    assert!(
        (dsoc / expect - 1.0).abs() < 0.05,
        "ΔSoC {dsoc} vs {expect}"
    );
}

/// A car standing at a stop draws only I_s: a longer dwell costs V_b·I_s per extra second,
/// booked as aux, and the SoC falls by I_s/(3600·N_p·Q) per second.
#[test]
fn a_stop_costs_the_standby_draw_per_second() {
    let car = car_with(0.3);
    let mut track = presets::track("sem-london-2018").unwrap();
    track.meta.laps = 2;
    let v = Vehicle::SemCar(Box::new(car.clone()));
    let go = |dwell_s: f64| {
        let o = SimOptions {
            lap_stop: Some(LapStop {
                dwell_s,
                ..LapStop::default()
            }),
            max_time_s: Some(2000.0),
            ..SimOptions::default()
        };
        simulate(&v, &track, &steady(), &o).unwrap().0
    };
    let (short, long) = (go(5.0), go(105.0));
    assert!(long.balance_error_rel() < 1e-3);
    let d_aux = long.losses_j["aux"] - short.losses_j["aux"];
    let sb = car.standby(long.final_soc, 0.0);
    let expect = sb.power_w * 100.0;
    assert!(
        (d_aux / expect - 1.0).abs() < 0.01,
        "{d_aux} J vs {expect} J"
    );
    let dsoc = short.final_soc - long.final_soc;
    let expect_soc = 0.3 * 100.0 / (3600.0 * car.battery.pack_capacity_ah());
    assert!(
        (dsoc / expect_soc - 1.0).abs() < 0.02,
        "{dsoc} vs {expect_soc}"
    );
}

/// Halving the step changes neither the energy (by more than 0.1 %) nor the standby's share.
#[test]
fn the_standby_draw_does_not_depend_on_the_step() {
    let car = car_with(0.5);
    let reference = presets::strategy("reference").unwrap();
    let at = |step_s: f64| {
        run(
            &car,
            "sem-london-2017",
            &reference,
            &SimOptions {
                step_s,
                ..SimOptions::default()
            },
        )
    };
    let (a, b) = (
        at(ecotwin::sim::DEFAULT_STEP_S),
        at(0.5 * ecotwin::sim::DEFAULT_STEP_S),
    );
    assert!((a.energy_j / b.energy_j - 1.0).abs() < 1e-3);
    assert!((a.losses_j["aux"] / b.losses_j["aux"] - 1.0).abs() < 1e-3);
}

/// Backward mode at rest: over a logged standstill the pack gives V_b·I_s·T, booked as aux,
/// and the balance closes (it scored −100 % when the draw was not modelled).
#[test]
fn backward_mode_at_a_standstill_draws_the_standby_current() {
    let car = car_with(0.09);
    let n = 601;
    let trace = SpeedTrace {
        name: "standstill".into(),
        time_s: (0..n).map(|k| k as f64 * 0.1).collect(),
        speed_mps: vec![0.0; n],
        elevation_m: None,
    };
    let v = Vehicle::SemCar(Box::new(car.clone()));
    let track = ecotwin::track::Track::flat("flat", 1000.0);
    let (s, _) = simulate_backward(&v, &trace, Some(&track), &SimOptions::default()).unwrap();
    let sb = car.standby(car.battery.initial_soc, 0.0);
    assert!(
        (s.energy_j / (sb.power_w * 60.0) - 1.0).abs() < 1e-3,
        "{}",
        s.energy_j
    );
    assert!((s.losses_j["aux"] - s.energy_j).abs() < 1e-9 * s.energy_j);
    assert!(s.balance_error_rel() < 1e-6);
}

/// The DP books the standby draw as the forward twin does: its plan, re-simulated, is
/// within 0.5 % of its own value, and the convex bound (standby at the cut-off voltage)
/// stays below both.
#[test]
fn the_dp_and_the_bound_agree_with_the_twin_on_a_standby_draw() {
    let car = car_with(1.0);
    let track = presets::track("sem-london-2018").unwrap();
    let dp = optimize_run(&car, &track, &DpSettings::default(), &mut |_| {}).unwrap();
    assert!(dp.resim.feasible, "{:?}", dp.resim.violations);
    assert!(
        dp.resim_gap_rel().abs() < 0.005,
        "DP {} J, re-simulated {} J",
        dp.path.energy_j,
        dp.resim.energy_j
    );
    let base = optimize_run(
        &presets::sem_car(),
        &track,
        &DpSettings::default(),
        &mut |_| {},
    )
    .unwrap();
    assert!(dp.path.energy_j > base.path.energy_j);
    let plan = plan_speed(Plant::Sem(&car), &track, &PlannerSettings::default()).unwrap();
    let plan0 = plan_speed(
        Plant::Sem(&presets::sem_car()),
        &track,
        &PlannerSettings::default(),
    )
    .unwrap();
    assert!(plan.bound_j <= dp.path.energy_j && plan.bound_j <= dp.resim.energy_j);
    assert!(plan.bound_j > plan0.bound_j);
}

/// The trace's battery power and current carry the standby draw too: integrated over the
/// rows, the power gives the ledger's terminal energy within 0.5 %, and a gliding row reads
/// I_s.
#[test]
fn the_trace_carries_the_standby_draw() {
    let i_s = 0.5;
    let v = Vehicle::SemCar(Box::new(car_with(i_s)));
    let opts = SimOptions {
        record_trace: true,
        ..SimOptions::default()
    };
    let track = presets::track("sem-london-2017").unwrap();
    let (s, tr) = simulate(&v, &track, &presets::strategy("reference").unwrap(), &opts).unwrap();
    let trapezoid_j: f64 = tr
        .rows
        .windows(2)
        .map(|w| 0.5 * (w[0].battery_power_w + w[1].battery_power_w) * (w[1].time_s - w[0].time_s))
        .sum();
    assert!(
        (trapezoid_j / s.energy_j - 1.0).abs() < 5e-3,
        "{trapezoid_j} vs {}",
        s.energy_j
    );
    let gliding: Vec<f64> = tr
        .rows
        .iter()
        .filter(|r| r.throttle == 0.0 && r.speed_mps > 1.0)
        .map(|r| r.battery_current_a)
        .collect();
    assert!(gliding.len() > 100);
    assert!(
        gliding.iter().all(|&i| (i - i_s).abs() < 1e-12),
        "{gliding:?}"
    );
}
