//! Tests of the forward fit: a car whose mass, motor constant and C_rr differ from the preset
//! by known amounts drives a known throttle; its trace, logged at 2 Hz with noise, is fitted
//! from the preset.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::measure::forward::forward_compare;
use crate::measure::telemetry::Channel;
use crate::sim::{simulate, SimOptions};
use crate::strategy::{Index, Strategy, StrategyBody};
use crate::track::Track;
use crate::vehicle::{presets, Vehicle};

/// Logging period [s] and noise of the log: speed [m/s] and current [A].
const DT_LOG_S: f64 = 0.5;
const NOISE_SPEED_MPS: f64 = 0.05;
const NOISE_CURRENT_A: f64 = 0.3;

/// The true car: 25 kg heavier, k × 1.15, C_rr 0.0035 (the preset: 162 kg, 0.0934, 0.002).
fn true_car() -> SemCarParams {
    let mut p = presets::sem_car_params();
    p.body.vehicle_mass_kg += 25.0;
    p.motor.torque_constant_nm_per_a *= 1.15;
    p.body.crr = 0.0035;
    p
}

/// A test-day throttle on the log's time grid: a full-throttle standing start (current
/// limited, then on the motor line), glides, and pulses at 50 % and 80 %.
fn throttle_program() -> (Vec<f64>, Vec<f64>) {
    let level = |t: f64| match t {
        t if t < 25.0 => 1.0,
        t if t < 55.0 => 0.0,
        t if t < 75.0 => 0.5,
        t if t < 100.0 => 0.0,
        t if t < 115.0 => 0.8,
        _ => 0.0,
    };
    let t: Vec<f64> = (0..=300).map(|k| k as f64 * DT_LOG_S).collect();
    let h = t.iter().map(|&t| level(t)).collect();
    (t, h)
}

/// Gaussian noise by Box–Muller.
fn gauss(rng: &mut ChaCha8Rng, sd: f64) -> f64 {
    let (u1, u2): (f64, f64) = (rng.gen::<f64>().max(1e-300), rng.gen());
    sd * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// The true car's run on a flat straight, logged at the program's rows with noise (no
/// voltage logged).
fn noisy_log(car: &SemCarParams, seed: u64) -> Telemetry {
    noisy_log_on(car, seed, &Track::flat("flat", 5000.0))
}

/// The true car's run on `track`, logged at the program's rows with noise (no voltage
/// logged); with the track's positions (as latitude and longitude) when it has them.
fn noisy_log_on(car: &SemCarParams, seed: u64, track: &Track) -> Telemetry {
    let (t, h) = throttle_program();
    let vehicle = Vehicle::SemCar(Box::new(SemCar::new(car.clone(), "true car").unwrap()));
    let strategy = Strategy {
        name: "test day".into(),
        description: String::new(),
        index: Index::Time,
        body: StrategyBody::Table(t.clone(), h.clone()),
    };
    let opts = SimOptions {
        record_trace: true,
        max_time_s: Some(*t.last().unwrap()),
        ..SimOptions::default()
    };
    let (_, trace) = simulate(&vehicle, track, &strategy, &opts).unwrap();
    let tt: Vec<f64> = trace.rows.iter().map(|r| r.time_s).collect();
    let at = |f: &dyn Fn(&crate::sim::TraceRow) -> f64| -> Vec<f64> {
        let y: Vec<f64> = trace.rows.iter().map(f).collect();
        t.iter()
            .map(|&x| crate::track::interp_clamped(&tt, &y, x))
            .collect()
    };
    let s_m = at(&|r| r.distance_m);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let v: Vec<f64> = at(&|r| r.speed_mps)
        .into_iter()
        .map(|v| (v + gauss(&mut rng, NOISE_SPEED_MPS)).max(0.0))
        .collect();
    let i: Vec<f64> = at(&|r| r.battery_current_a)
        .into_iter()
        .map(|i| i + gauss(&mut rng, NOISE_CURRENT_A))
        .collect();
    let tel = Telemetry::new("test-day", t, v)
        .unwrap()
        .with_channel(Channel::Throttle, h)
        .unwrap()
        .with_channel(Channel::BatteryCurrentA, i)
        .unwrap();
    let Some((x, y)) = track.raw_xy_m() else {
        return tel;
    };
    // positions at the true distance, as on a local tangent plane at 52° N
    let raw_s = &track.raw_distance_m;
    let (r_earth, cos_lat0) = (6_378_137.0, 52f64.to_radians().cos());
    let (lat, lon): (Vec<f64>, Vec<f64>) = s_m
        .iter()
        .map(|&s| {
            let (xe, yn) = (
                crate::track::interp_clamped(raw_s, x, s),
                crate::track::interp_clamped(raw_s, y, s),
            );
            (
                52.0 + (yn / r_earth).to_degrees(),
                (xe / (r_earth * cos_lat0)).to_degrees(),
            )
        })
        .unzip();
    tel.with_channel(Channel::LatDeg, lat)
        .unwrap()
        .with_channel(Channel::LonDeg, lon)
        .unwrap()
}

fn fit_of(params: &[ForwardParam], tel: &Telemetry) -> ForwardFit {
    let problem = ForwardFitProblem::new(
        &presets::sem_car_params(),
        params,
        std::slice::from_ref(tel),
    )
    .unwrap();
    fit_forward(&problem, &ForwardFitSettings::default())
}

/// Mass, motor constant and C_rr are recovered within 3 stated standard deviations, each
/// determined to better than 10 %, and the noise scales estimated from the log are those
/// that were added (within 25 %).
#[test]
fn recovers_mass_motor_constant_and_crr() {
    let truth = true_car();
    let tel = noisy_log(&truth, 7);
    let params = [
        ForwardParam::MassKg,
        ForwardParam::TorqueConstantNmPerA,
        ForwardParam::Crr,
    ];
    let fit = fit_of(&params, &tel);
    assert!(
        (fit.sigma_speed_mps / NOISE_SPEED_MPS - 1.0).abs() < 0.25,
        "σ_v {}",
        fit.sigma_speed_mps
    );
    let sigma_i = fit.sigma_current_a.unwrap();
    assert!(
        (sigma_i / NOISE_CURRENT_A - 1.0).abs() < 0.25,
        "σ_I {sigma_i}"
    );
    for (p, f) in params.iter().zip(&fit.params) {
        let want = p.value(&truth);
        assert!(f.written, "{}: {:?}\n{:?}", f.name, f.reason, fit.warnings);
        assert!(
            (f.value - want).abs() <= 3.0 * f.sd,
            "{}: {} ± {} against the true {want}",
            f.name,
            f.value,
            f.sd
        );
        assert!(f.sd < 0.1 * want, "{}: ± {} of {want}", f.name, f.sd);
        // the start was the preset's value, off by more than 3 sd
        assert!((f.initial - want).abs() > 3.0 * f.sd, "{}", f.name);
    }
    assert!(fit.cost_after < fit.cost_before);
}

/// k and G enter only as a product: fitted together, one of them is not written, with the
/// correlation named; the other still carries the product (k·G of the true car).
#[test]
fn motor_constant_and_gear_are_flagged_as_one_combination() {
    let truth = true_car();
    let tel = noisy_log(&truth, 11);
    let params = [
        ForwardParam::MassKg,
        ForwardParam::TorqueConstantNmPerA,
        ForwardParam::GearRatio,
        ForwardParam::Crr,
    ];
    let fit = fit_of(&params, &tel);
    let (k, g) = (&fit.params[1], &fit.params[2]);
    assert!(
        k.written != g.written,
        "exactly one of k and G written: {k:?} {g:?}"
    );
    let unwritten = if k.written { g } else { k };
    let reason = unwritten.reason.as_deref().unwrap_or("");
    assert!(
        reason.contains("correlated with"),
        "{}: {reason}",
        unwritten.name
    );
    let partner = if k.written { k.name } else { g.name };
    assert!(reason.contains(partner), "{reason}");
    let written_kg = if k.written {
        k.value * presets::sem_car_params().transmission.ratio()
    } else {
        presets::sem_car_params().motor.torque_constant_nm_per_a * g.value
    };
    let true_kg = truth.motor.torque_constant_nm_per_a * truth.transmission.ratio();
    assert!(
        (written_kg / true_kg - 1.0).abs() < 0.03,
        "{written_kg} vs {true_kg}"
    );
}

/// The fitted car, run through the forward comparison, follows the log: its speed RMSE is
/// below the preset's and near the noise, its current RMSE near the current's noise.
#[test]
fn the_fitted_car_compares_better_than_the_preset() {
    let tel = noisy_log(&true_car(), 3);
    let fit = fit_of(&DEFAULT, &tel);
    let fitted = SemCar::new(fit.car.clone(), "fitted").unwrap();
    let before = &forward_compare(&presets::sem_car(), &tel).unwrap()[0];
    let after = &forward_compare(&fitted, &tel).unwrap()[0];
    assert!(
        after.speed_rmse_mps < 0.5 * before.speed_rmse_mps,
        "{} vs {}",
        after.speed_rmse_mps,
        before.speed_rmse_mps
    );
    assert!(after.speed_rmse_mps < 3.0 * NOISE_SPEED_MPS, "{after:?}");
    assert!(
        after.current_rmse_a.unwrap() < 1.5 * NOISE_CURRENT_A,
        "{after:?}"
    );
}

/// A parameter named twice, and a name that is not a parameter, are refused with the name.
#[test]
fn a_parameter_named_twice_or_unknown_is_refused() {
    let tel = noisy_log(&true_car(), 5);
    let e = ForwardFitProblem::new(
        &presets::sem_car_params(),
        &[ForwardParam::Crr, ForwardParam::Crr],
        &[tel],
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("`crr` is named twice"), "{e}");
    let e = ForwardParam::by_name("mass").unwrap_err().to_string();
    assert!(e.contains("mass") && e.contains("mass_kg"), "{e}");
}

/// The noise scale of white noise on a smooth signal is its σ; a constant channel gets the
/// floor, not zero.
#[test]
fn noise_scale_of_white_noise_and_of_a_constant() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let x: Vec<f64> = (0..4000)
        .map(|k| (k as f64 * 0.01).sin() * 5.0 + gauss(&mut rng, 0.2))
        .collect();
    let s = noise_scale(&[&x]);
    assert!((s / 0.2 - 1.0).abs() < 0.05, "{s}");
    let c = vec![3.0; 100];
    assert!(noise_scale(&[&c]) > 0.0);
}

/// The Huber transformation is continuous at ±c and its square is 2ρ_H.
#[test]
fn huber_psi_squared_is_twice_the_huber_loss() {
    for z in [-5.0, -1.345, -0.5, 0.0, 0.7, 1.345, 2.0, 40.0] {
        let rho = if f64::abs(z) <= HUBER_C {
            0.5 * z * z
        } else {
            HUBER_C * f64::abs(z) - 0.5 * HUBER_C * HUBER_C
        };
        assert!((huber(z, HUBER_C).powi(2) - 2.0 * rho).abs() < 1e-12, "{z}");
    }
}

/// The cornering compliance 1/C_α is recovered from a log on the flat oval (40 m bends)
/// with positions: the true car's tyres have 4 000 N/rad, the preset's 9 000. The stiffness
/// written is the fitted compliance's inverse.
#[test]
fn recovers_the_cornering_stiffness_from_a_log_with_positions() {
    let mut truth = true_car();
    truth.body.cornering_stiffness_n_per_rad = 4000.0;
    let tel = noisy_log_on(&truth, 11, &presets::track("flat-oval").unwrap());
    let params = [
        ForwardParam::MassKg,
        ForwardParam::TorqueConstantNmPerA,
        ForwardParam::Crr,
        ForwardParam::CorneringDragPerN,
    ];
    let fit = fit_of(&params, &tel);
    let c = fit
        .params
        .iter()
        .find(|f| f.name == "cornering_drag_per_n")
        .unwrap();
    let want = 1.0 / 4000.0;
    assert!(c.written, "{:?}\n{:?}", c.reason, fit.warnings);
    assert!(
        (c.value - want).abs() <= 3.0 * c.sd && c.sd < 0.15 * want,
        "c = {} ± {} against the true {want}",
        c.value,
        c.sd
    );
    // the preset's 1/9000 was off by more than 3 sd
    assert!((c.initial - want).abs() > 3.0 * c.sd);
    let written = fit.car.body.cornering_stiffness_n_per_rad;
    assert!((written * c.value - 1.0).abs() < 1e-9, "{written}");
}
