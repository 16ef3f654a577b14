//! A vehicle file's `[[effect]]`s in the backward simulation (docs/measurement.md, "Effects
//! in the simulations"): the run with effects must close its energy balance, agree with the
//! run without effects when the effects are zero, match analytic cases (a constant load, a
//! payload that is the same as a heavier vehicle), and name what it leaves out.

use ecotwin::driver::reference::builtin_cycle;
use ecotwin::effects::{by_name, EffectSpec};
use ecotwin::sim::{simulate_backward, SimOptions, Summary};
use ecotwin::track::Track;
use ecotwin::vehicle::{presets, SimpleEv, Vehicle};

fn simple(name: &str) -> SimpleEv {
    match presets::vehicle(name).unwrap() {
        Vehicle::SimpleEv(ev) => ev,
        _ => unreachable!("{name} is a simple EV"),
    }
}

fn spec(effect: &str, values: &[f64]) -> EffectSpec {
    EffectSpec::new(by_name(effect).unwrap(), values)
}

fn with_effects(mut ev: SimpleEv, effects: &[EffectSpec]) -> Vehicle {
    ev.effects = effects.to_vec();
    Vehicle::SimpleEv(ev)
}

fn run_on(v: &Vehicle, cycle: &str, road: Option<&Track>, ambient_c: Option<f64>) -> Summary {
    let opts = SimOptions {
        ambient_c,
        ..SimOptions::default()
    };
    simulate_backward(v, &builtin_cycle(cycle).unwrap(), road, &opts)
        .unwrap()
        .0
}

fn run(v: &Vehicle, ambient_c: Option<f64>) -> Summary {
    run_on(v, "udds", None, ambient_c)
}

fn hilly() -> Track {
    presets::track("hilly-test").unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-9)
}

/// Zero-sized effects take the effects path (a fold per interval through
/// `SimpleEv::interval_power`) and must give the drivetrain path's results: every energy,
/// every loss and the final state of charge, on a flat road and on a hilly one.
#[test]
fn zero_effects_reproduce_the_run_without_effects() {
    for name in ["compact-bev", "minibus-ev"] {
        for road in [None, Some(hilly())] {
            let bare = run_on(
                &Vehicle::SimpleEv(simple(name)),
                "udds",
                road.as_ref(),
                None,
            );
            let zero = with_effects(
                simple(name),
                &[spec("aux", &[0.0]), spec("payload", &[0.0])],
            );
            let z = run_on(&zero, "udds", road.as_ref(), None);
            assert_eq!(z.effects_modelled, ["aux", "payload"]);
            assert!(bare.effects_modelled.is_empty());
            let pairs = [
                (z.energy_j, bare.energy_j),
                (z.battery_chemical_energy_j, bare.battery_chemical_energy_j),
                (z.delta_potential_j, bare.delta_potential_j),
                (z.final_soc, bare.final_soc),
                (z.max_battery_current_a, bare.max_battery_current_a),
            ];
            for (a, b) in pairs {
                assert!(
                    rel(a, b) < 1e-9,
                    "{name} {:?}: {a} against {b}",
                    road.is_some()
                );
            }
            for (k, b) in &bare.losses_j {
                let a = z.losses_j[k];
                assert!(
                    (a - b).abs() < 1e-6 * bare.energy_j,
                    "{name} loss {k}: {a} against {b}"
                );
            }
            assert!((z.delta_kinetic_j - bare.delta_kinetic_j).abs() < 1e-6);
        }
    }
}

/// A constant auxiliary load adds exactly P·T to the terminal energy; the heater adds
/// k·(20 °C − T_amb)·T at the ambient it is told, and is left out, and so named, without it.
#[test]
fn constant_loads_add_power_times_duration() {
    let bare = run(&Vehicle::SimpleEv(simple("compact-bev")), None);
    let duration_s = bare.time_s;
    let aux = with_effects(simple("compact-bev"), &[spec("aux", &[1500.0])]);
    let a = run(&aux, None);
    assert!((a.energy_j - bare.energy_j - 1500.0 * duration_s).abs() < 1e-6 * bare.energy_j);
    assert!((a.losses_j["aux"] - bare.losses_j["aux"] - 1500.0 * duration_s).abs() < 1e-3);

    let heater = with_effects(
        simple("compact-bev"),
        &[spec("aux", &[1500.0]), spec("heater", &[80.0, 40.0])],
    );
    let cold = run(&heater, Some(-5.0));
    let expected = bare.energy_j + (1500.0 + 80.0 * 25.0) * duration_s;
    assert!(
        rel(cold.energy_j, expected) < 1e-9,
        "{} against {expected}",
        cold.energy_j
    );
    assert_eq!(cold.effects_modelled, ["aux", "heater"]);
    let hot = run(&heater, Some(30.0));
    let expected = bare.energy_j + (1500.0 + 40.0 * 10.0) * duration_s;
    assert!(rel(hot.energy_j, expected) < 1e-9);
    let untold = run(&heater, None);
    assert_eq!(untold.energy_j, a.energy_j);
    assert_eq!(untold.effects_modelled, ["aux"]);
    assert_eq!(untold.effects_left_out.len(), 1);
    assert!(untold.effects_left_out[0].starts_with("heater: "));
    assert!(untold.effects_left_out[0].contains("--ambient-c"));
}

/// A payload Δm is a heavier vehicle whose rotating parts are not heavier: the same run as
/// mass m + Δm with f_rot' = m·f_rot/(m + Δm), on a hilly road.
#[test]
fn a_payload_is_a_heavier_vehicle() {
    let ev = simple("minibus-ev");
    let dm = 450.0;
    let payload = with_effects(ev.clone(), &[spec("payload", &[dm])]);
    let mut heavy = ev.clone();
    heavy.rotating_mass_factor = ev.mass_kg * ev.rotating_mass_factor / (ev.mass_kg + dm);
    heavy.mass_kg += dm;
    let road = hilly();
    let p = run_on(&payload, "udds", Some(&road), None);
    let h = run_on(&Vehicle::SimpleEv(heavy), "udds", Some(&road), None);
    assert!(
        rel(p.energy_j, h.energy_j) < 1e-9,
        "{} against {}",
        p.energy_j,
        h.energy_j
    );
    assert!(rel(p.delta_potential_j, h.delta_potential_j) < 1e-9);
    assert!(p.energy_j > run_on(&Vehicle::SimpleEv(ev), "udds", Some(&road), None).energy_j);
}

/// The same on the SEM car: a payload is a heavier driver (its rolling, cornering and
/// climbing grow with the mass, its rotors do not), through `SemCar::interval_power`.
#[test]
fn a_sem_car_payload_is_a_heavier_driver() {
    let Vehicle::SemCar(car) = presets::vehicle("sem-uc").unwrap() else {
        unreachable!()
    };
    let dm = 12.0;
    let mut params = car.params.clone();
    params.effects = vec![spec("payload", &[dm])];
    let with = Vehicle::SemCar(Box::new(
        ecotwin::vehicle::SemCar::new(params.clone(), "with payload").unwrap(),
    ));
    params.effects.clear();
    params.body.driver_mass_kg += dm;
    let heavy = Vehicle::SemCar(Box::new(
        ecotwin::vehicle::SemCar::new(params, "heavy").unwrap(),
    ));
    let road = presets::track("sem-london-2018").unwrap();
    // the cycle cut where it is fastest, so that the run ends with kinetic energy to book
    let mut trace = builtin_cycle("wltc3-low").unwrap();
    let (fastest, _) = trace
        .speed_mps
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
    trace.time_s.truncate(fastest + 1);
    trace.speed_mps.truncate(fastest + 1);
    let opts = SimOptions::default();
    let a = simulate_backward(&with, &trace, Some(&road), &opts)
        .unwrap()
        .0;
    let b = simulate_backward(&heavy, &trace, Some(&road), &opts)
        .unwrap()
        .0;
    assert_eq!(a.effects_modelled, ["payload"]);
    assert!(
        rel(a.energy_j, b.energy_j) < 1e-9,
        "{} against {}",
        a.energy_j,
        b.energy_j
    );
    assert!(a.delta_kinetic_j > 0.01 * a.energy_j, "{a:?}");
    assert!(rel(a.delta_kinetic_j, b.delta_kinetic_j) < 1e-9);
    assert!(rel(a.delta_potential_j, b.delta_potential_j) < 1e-9);
    assert!(
        a.balance_error_rel() < 1e-9,
        "balance {}",
        a.balance_error_j
    );
}

/// Every effect that is a property of the vehicle, stacked, on a road with grades and
/// curves: the balance E_chemical = ΔKE + ΔPE + Σ losses closes, and the extra forces are
/// booked as the `effects` flow. The wind is left out (a cycle has no heading), and so is
/// the cornering drag on a cycle without a track.
#[test]
fn stacked_effects_close_the_energy_balance() {
    let effects = [
        spec("aux", &[800.0]),
        spec("payload", &[300.0]),
        spec("cornering", &[4e-5]),
        spec("crr_speed", &[2e-4]),
        spec("regen_decel", &[0.3]),
        spec("regen_limit", &[15_000.0]),
        spec("drive_efficiency", &[0.95]),
        spec("battery_resistance", &[0.02]),
        spec("ambient_road_load", &[0.006]),
        spec("climate", &[150.0, 60.0, 0.3, 22.0]),
        spec("wind", &[4.0, 200.0]),
    ];
    let v = with_effects(simple("minibus-ev"), &effects);
    let road = presets::track("sem-london-2017").unwrap();
    let s = run_on(&v, "udds", Some(&road), Some(3.0));
    assert!(
        s.balance_error_rel() < 1e-9,
        "balance {} J",
        s.balance_error_j
    );
    assert_eq!(
        s.effects_modelled.len(),
        effects.len() - 1,
        "{:?}",
        s.effects_modelled
    );
    assert_eq!(s.effects_left_out.len(), 1);
    assert!(s.effects_left_out[0].starts_with("wind: "));
    assert!(s.losses_j["effects"] > 0.0, "{:?}", s.losses_j);
    // the regeneration cap sends hard braking to the friction brakes
    assert!(s.losses_j["brake"] > 0.0, "{:?}", s.losses_j);
    // the terminal energy is the chemical energy less the internal loss
    let internal = s.losses_j["battery_internal"];
    assert!(rel(s.battery_chemical_energy_j - internal, s.energy_j) < 1e-9);
    // a cycle alone is straight: the cornering drag is left out, and so named
    let straight = run_on(&v, "udds", None, Some(3.0));
    let left: Vec<&str> = straight
        .effects_left_out
        .iter()
        .map(|l| l.split(':').next().unwrap_or(""))
        .collect();
    assert_eq!(
        left,
        ["cornering", "wind"],
        "{:?}",
        straight.effects_left_out
    );
    assert!(straight.balance_error_rel() < 1e-9);
}
