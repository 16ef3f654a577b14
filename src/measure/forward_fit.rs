//! Forward-mode fit of a SEM car to its own test-day log: the parameters θ of the car for
//! which the logged throttle, driven through the forward simulation, reproduces the logged
//! speed and battery current (docs/measurement.md, "Forward-mode fit"; docs/model.md §18).
//!
//! ```text
//! minimise  Σ_pieces Σ_rows  ψ((v_model,k(θ) − v_k)/σ_v)² + ψ((I_model,k(θ) − I_k)/σ_I)²
//! over      θ_lower ≤ θ ≤ θ_upper
//! ψ(z) = z                        (weighted least squares, the default), or
//! ψ(z) = z for |z| ≤ c,  sign(z)·√(2c|z| − c²) otherwise   (Huber 1964, c = 1.345; ψ² = 2ρ_H)
//! σ = 1.4826·MAD(Δ²x)/√6      (noise of each logged channel; the current's on driven rows)
//! ```
//!
//! The model rows come from [`ForwardPiece::simulate`], the one forward simulation: nothing of
//! the car is computed here. The problem ([`ForwardFitProblem`]: parameters, residuals) is
//! kept apart from the solver (the bounded Levenberg–Marquardt of [`crate::measure::fit`],
//! in parameters scaled to order one, from several starts) and from the executor
//! ([`fit_forward`]: the starts, the uncertainty, and the rounds that fix at the file's value
//! every parameter the data do not determine and fit the others again).
//!
//! The uncertainty is the linearised Cov = s²·(JᵀJ)⁻¹ of [`crate::measure::fit`], with every
//! standard deviation multiplied by √((1 + ρ)/(1 − ρ)), ρ the lag-1 autocorrelation of the
//! weighted residuals (the larger of the two channels'): residuals of a simulated trace are
//! not independent row to row, and n(1 − ρ)/(1 + ρ) is the effective number of rows of an
//! AR(1) series (Bayley & Hammersley 1946, *JRSS Suppl.* 8, 184–197).

use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::measure::fit::{fit_params, warnings_for, FitResult};
use crate::measure::forward::{prepare_pieces, ForwardPiece};
use crate::measure::forward_idle::{self, IdleEstimate, MIN_IDLE_ROWS};
use crate::measure::telemetry::Telemetry;
use crate::vehicle::{SemCar, SemCarParams};

/// Huber's tuning constant c (in units of σ): 95 % efficiency under Gaussian noise.
pub const HUBER_C: f64 = 1.345;

/// A parameter of the SEM car that the forward fit can adjust. Each changes the map from
/// throttle to current, wheel force and speed (the keys each writes: docs/measurement.md,
/// "Forward-mode fit").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ForwardParam {
    /// Total mass m [kg] (written as `body.vehicle_mass_kg` = m − driver).
    MassKg,
    /// Motor torque (= back-EMF) constant k [N·m/A].
    TorqueConstantNmPerA,
    /// Gear ratio G [-]. k and G enter the electrical model only as k·G/r (and the rotors
    /// as J·G²/r²), so G is simulated exactly as k' = s·k, J' = s²·J with s = G/G_file.
    GearRatio,
    /// The controller's armature current limit per channel [A].
    MaxCurrentA,
    /// Maximum PWM duty d_max [-] (the throttle-to-duty scale, d = h·d_max).
    DutyMax,
    /// Rolling-resistance coefficient C_rr [-].
    Crr,
    /// Drag area C_d·A [m²].
    CdaM2,
    /// Scale s on every motor, gear and controller loss (the `drivetrain_loss` effect's
    /// absorption into the car, src/effects/drivetrain_loss.rs).
    DrivetrainLossScale,
    /// Cornering compliance c = 1/C_α [rad/N] of the tyres' drag c·F_y² in curves (written
    /// as `body.cornering_stiffness_n_per_rad` = 1/c; c = 0 is no cornering drag). Fitted
    /// as the compliance, in which the drag is linear, rather than the stiffness.
    CorneringDragPerN,
    /// The standby current I_s [A] that the car's electronics draw from the pack whenever
    /// it is on, at any throttle (written as `controller.standby_current_a`; docs/model.md
    /// §4, "Standby draw"). Seen in the logged current while coasting and at rest.
    StandbyCurrentA,
}

/// The parameters a user can name, in the order of this list.
pub const ALL: [ForwardParam; 10] = [
    ForwardParam::MassKg,
    ForwardParam::TorqueConstantNmPerA,
    ForwardParam::GearRatio,
    ForwardParam::MaxCurrentA,
    ForwardParam::DutyMax,
    ForwardParam::Crr,
    ForwardParam::CdaM2,
    ForwardParam::DrivetrainLossScale,
    ForwardParam::CorneringDragPerN,
    ForwardParam::StandbyCurrentA,
];

/// The default set: what a team is most often wrong about and what one session with
/// accelerations, full-throttle runs and coasting can separate.
pub const DEFAULT: [ForwardParam; 4] = [
    ForwardParam::MassKg,
    ForwardParam::TorqueConstantNmPerA,
    ForwardParam::MaxCurrentA,
    ForwardParam::Crr,
];

impl ForwardParam {
    /// The name used on the command line and in reports (with its unit).
    pub fn name(self) -> &'static str {
        match self {
            ForwardParam::MassKg => "mass_kg",
            ForwardParam::TorqueConstantNmPerA => "torque_constant_nm_per_a",
            ForwardParam::GearRatio => "gear_ratio",
            ForwardParam::MaxCurrentA => "max_current_a",
            ForwardParam::DutyMax => "duty_max",
            ForwardParam::Crr => "crr",
            ForwardParam::CdaM2 => "cda_m2",
            ForwardParam::DrivetrainLossScale => "drivetrain_loss_scale",
            ForwardParam::CorneringDragPerN => "cornering_drag_per_n",
            ForwardParam::StandbyCurrentA => "standby_current_a",
        }
    }

    /// The parameter called `name`; the error lists the known ones.
    pub fn by_name(name: &str) -> Result<Self> {
        ALL.iter()
            .copied()
            .find(|p| p.name() == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "forward-fit parameter".into(),
                name: name.into(),
                known: ALL.map(|p| p.name()).join(", "),
            })
    }

    /// The value in the car file `car` (the start of the fit).
    pub fn value(self, car: &SemCarParams) -> f64 {
        match self {
            ForwardParam::MassKg => car.body.mass_kg(),
            ForwardParam::TorqueConstantNmPerA => car.motor.torque_constant_nm_per_a,
            ForwardParam::GearRatio => car.transmission.ratio(),
            ForwardParam::MaxCurrentA => car.controller.max_current_a.unwrap_or(200.0).min(200.0),
            ForwardParam::DutyMax => car.controller.duty_max,
            ForwardParam::Crr => car.body.crr,
            ForwardParam::CdaM2 => car.body.cda_m2,
            ForwardParam::DrivetrainLossScale => 1.0,
            ForwardParam::CorneringDragPerN => compliance(car.body.cornering_stiffness_n_per_rad),
            ForwardParam::StandbyCurrentA => car.controller.standby_current_a,
        }
    }

    /// Physical bounds [lower, upper], given the file `car` (the masses of an SEM car with its
    /// driver; a motor constant and a gear within a factor of 5 of the file's; a current limit
    /// above the no-load current; the duty of a real chopper; C_rr from the lab value of
    /// eco-marathon tyres to a car tyre on gravel; C_d·A from a streamliner to an upright
    /// bicycle; a cornering compliance from none to a stiffness of 1 000 N/rad, under a
    /// tenth of a car tyre's, the `cornering` effect's range; a standby current within the
    /// controller file's own range, 0 to 5 A).
    pub fn bounds(self, car: &SemCarParams) -> (f64, f64) {
        let v0 = self.value(car);
        match self {
            ForwardParam::MassKg => (car.body.driver_mass_kg + 10.0, 600.0),
            ForwardParam::TorqueConstantNmPerA | ForwardParam::GearRatio => (0.2 * v0, 5.0 * v0),
            ForwardParam::MaxCurrentA => ((5.0 * car.motor.no_load_current_a).max(0.5), 200.0),
            ForwardParam::DutyMax => (0.2, 1.0),
            ForwardParam::Crr => (5e-4, 0.03),
            ForwardParam::CdaM2 => (0.02, 1.0),
            ForwardParam::DrivetrainLossScale => (0.2, 5.0),
            ForwardParam::CorneringDragPerN => (0.0, 1e-3),
            ForwardParam::StandbyCurrentA => (0.0, 5.0),
        }
    }

    /// The solver's scale (θ/scale is of order one): the file's value, or for a compliance
    /// the file has none of, that of a 10 000 N/rad car (the preset has 9 000).
    fn scale(self, car: &SemCarParams) -> f64 {
        let v = self.value(car).abs();
        match self {
            _ if v > 0.0 => v,
            ForwardParam::CorneringDragPerN => 1e-4,
            _ => 1.0,
        }
    }
}

/// Writes the parameter values `x` (one per `params`) into a copy of `base`; a gear ratio
/// is applied as the equivalent motor (k·s, J·s²), then a loss scale, last.
fn apply(base: &SemCarParams, params: &[ForwardParam], x: &[f64]) -> SemCarParams {
    let mut car = base.clone();
    let mut gear_scale = 1.0;
    let mut loss_scale = None;
    for (&p, &v) in params.iter().zip(x) {
        match p {
            ForwardParam::MassKg => car.body.vehicle_mass_kg = v - car.body.driver_mass_kg,
            ForwardParam::TorqueConstantNmPerA => car.motor.torque_constant_nm_per_a = v,
            ForwardParam::GearRatio => gear_scale = v / base.transmission.ratio(),
            ForwardParam::MaxCurrentA => car.controller.max_current_a = Some(v),
            ForwardParam::DutyMax => car.controller.duty_max = v,
            ForwardParam::Crr => car.body.crr = v,
            ForwardParam::CdaM2 => car.body.cda_m2 = v,
            ForwardParam::DrivetrainLossScale => loss_scale = Some(v),
            ForwardParam::CorneringDragPerN => {
                car.body.cornering_stiffness_n_per_rad = if v > 0.0 { 1.0 / v } else { 0.0 }
            }
            ForwardParam::StandbyCurrentA => car.controller.standby_current_a = v.max(0.0),
        }
    }
    car.motor.torque_constant_nm_per_a *= gear_scale;
    car.motor.rotor_inertia_kg_m2 *= gear_scale * gear_scale;
    if let Some(s) = loss_scale {
        absorb_loss_scale(&mut car, s);
    }
    car
}

/// The cornering compliance 1/C_α [rad/N] of a stiffness C_α (0: no cornering drag).
fn compliance(stiffness_n_per_rad: f64) -> f64 {
    if stiffness_n_per_rad > 0.0 {
        1.0 / stiffness_n_per_rad
    } else {
        0.0
    }
}

/// The loss scale as the `drivetrain_loss` effect writes it into a SEM car (one definition).
fn absorb_loss_scale(car: &mut SemCarParams, scale: f64) {
    if let Ok(e) = crate::effects::by_name("drivetrain_loss") {
        e.absorb(&[scale], car);
    }
}

/// One log's piece with its logged speed and current, ready for the residuals.
struct FitPiece {
    piece: ForwardPiece,
    /// Rows with the throttle open (> 2 %).
    driven: Vec<bool>,
    /// Rows at zero throttle with zero-throttle neighbours ([`forward_idle::idle_rows`]).
    idle: Vec<bool>,
    speed_mps: Vec<f64>,
    current_a: Option<Vec<f64>>,
}

/// The loss on each weighted residual z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Loss {
    /// z² (weighted least squares; the default). The logged current of a chopper-driven car
    /// samples a current whose ripple and pulses are faster than the logger: its large
    /// deviations are signal, whose mean is the energy, not outliers.
    #[default]
    SquaredError,
    /// Huber's ψ(z)² with c = [`HUBER_C`]: residuals beyond c·σ grow linearly, so single-row
    /// glitches weigh less (and so does every large deviation of a spiky current).
    Huber,
}

/// The fit problem: which parameters, the pieces they are judged on, the noise scales.
pub struct ForwardFitProblem {
    /// The loss on the weighted residuals.
    pub loss: Loss,
    base: SemCarParams,
    params: Vec<ForwardParam>,
    pieces: Vec<FitPiece>,
    /// Noise scale of the logged speed [m/s] and current [A].
    pub sigma_speed_mps: f64,
    pub sigma_current_a: Option<f64>,
    /// `standby_current_a` when it was asked for: identified from the idle rows before the
    /// least-squares fit, which then runs on the other parameters with it in the car
    /// (src/measure/forward_idle.rs).
    standby: Option<StandbyFit>,
}

/// The standby current as identified, with the file's value and the place it was asked at.
struct StandbyFit {
    position: usize,
    file_a: f64,
    estimate: Option<IdleEstimate>,
    /// Why it was not written, when it was not.
    reason: Option<String>,
}

/// The robust noise scale of a logged channel from its second differences: for white noise
/// of σ, Δ²x has variance 6σ², and 1.4826·MAD estimates a Gaussian's σ (Hampel 1974). A
/// floor of 0.1 % of the channel's spread keeps a quantised, piecewise-constant channel from
/// getting a zero (infinite-weight) scale.
pub fn noise_scale(series: &[&[f64]]) -> f64 {
    let mut d2: Vec<f64> = series
        .iter()
        .flat_map(|x| x.windows(3).map(|w| (w[2] - 2.0 * w[1] + w[0]).abs()))
        .collect();
    let all: Vec<f64> = series.iter().flat_map(|x| x.iter().copied()).collect();
    let spread = all.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - all.iter().cloned().fold(f64::INFINITY, f64::min);
    let floor = (1e-3 * spread).max(1e-6);
    if d2.is_empty() {
        return floor;
    }
    d2.sort_by(f64::total_cmp);
    let mad = d2[d2.len() / 2];
    (1.4826 * mad / 6f64.sqrt()).max(floor)
}

/// The runs of at least 3 consecutive rows of `x` whose `driven` flag is set (all of `x` when
/// fewer than 10 rows are driven).
fn driven_runs<'a>(x: &'a [f64], driven: &[bool]) -> Vec<&'a [f64]> {
    if driven.iter().filter(|&&d| d).count() < 10 {
        return vec![x];
    }
    let mut out = Vec::new();
    let mut start = None;
    for k in 0..=x.len() {
        let on = driven.get(k).copied().unwrap_or(false);
        match (on, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                if k - s >= 3 {
                    out.push(&x[s..k]);
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// ψ(z) of Huber's loss (ψ² = 2ρ_H): linear residuals inside ±c, square-root growth outside.
fn huber(z: f64, c: f64) -> f64 {
    if z.abs() <= c {
        z
    } else {
        z.signum() * (2.0 * c * z.abs() - c * c).sqrt()
    }
}

impl ForwardFitProblem {
    /// The problem of fitting `params` of `base` to the logs `logs`; errors name the log that
    /// has no throttle or no piece, or a parameter named twice.
    pub fn new(base: &SemCarParams, params: &[ForwardParam], logs: &[Telemetry]) -> Result<Self> {
        for (i, p) in params.iter().enumerate() {
            if params[..i].contains(p) {
                return Err(Error::Simulation(format!(
                    "forward fit: parameter `{}` is named twice",
                    p.name()
                )));
            }
        }
        if params.is_empty() {
            return Err(Error::Simulation("forward fit: no parameter to fit".into()));
        }
        let mut base = base.clone();
        let mut params = params.to_vec();
        let standby_at = params
            .iter()
            .position(|&p| p == ForwardParam::StandbyCurrentA);
        if let Some(j) = standby_at {
            params.remove(j);
        }
        let mut pieces = Vec::new();
        for tel in logs {
            for piece in prepare_pieces(tel)? {
                let rows = piece.rows.clone();
                pieces.push(FitPiece {
                    driven: tel.throttle.as_ref().map_or(Vec::new(), |h| {
                        h[rows.clone()].iter().map(|&h| h > 0.02).collect()
                    }),
                    idle: tel
                        .throttle
                        .as_ref()
                        .map_or(Vec::new(), |h| forward_idle::idle_rows(&h[rows.clone()])),
                    speed_mps: tel.speed_mps[rows.clone()].to_vec(),
                    current_a: tel.battery_current_a.as_ref().map(|c| c[rows].to_vec()),
                    piece,
                });
            }
        }
        let speeds: Vec<&[f64]> = pieces.iter().map(|p| p.speed_mps.as_slice()).collect();
        // the current's noise where current flows: the chopper's ripple is absent while gliding
        let currents: Vec<&[f64]> = pieces
            .iter()
            .filter_map(|p| p.current_a.as_deref().map(|c| driven_runs(c, &p.driven)))
            .flatten()
            .collect();
        let with_current = pieces.iter().all(|p| p.current_a.is_some());
        let standby = standby_at.map(|position| {
            let logged: Vec<(&[f64], &[bool])> = pieces
                .iter()
                .filter_map(|p| p.current_a.as_deref().map(|c| (c, p.idle.as_slice())))
                .collect();
            let estimate = forward_idle::estimate(&logged);
            let file_a = base.controller.standby_current_a;
            let (lo, hi) = ForwardParam::StandbyCurrentA.bounds(&base);
            let reason = match estimate {
                None if logged.is_empty() => Some(
                    "not determined: the log has no battery current; kept at the file's value"
                        .to_string(),
                ),
                None => Some(format!(
                    "not determined: fewer than {MIN_IDLE_ROWS} logged rows at zero throttle (with zero throttle either side), where the standby current is the model's only current; kept at the file's value"
                )),
                Some(e) if !(lo..=hi).contains(&e.current_a) => Some(format!(
                    "the zero-throttle rows read {:.4} A, outside [{lo}, {hi}] A (a current sensor's offset?); kept at the file's value",
                    e.current_a
                )),
                Some(e) => {
                    base.controller.standby_current_a = e.current_a;
                    None
                }
            };
            StandbyFit {
                position,
                file_a,
                estimate,
                reason,
            }
        });
        Ok(ForwardFitProblem {
            loss: Loss::default(),
            base,
            params,
            standby,
            sigma_speed_mps: noise_scale(&speeds),
            sigma_current_a: with_current.then(|| noise_scale(&currents)),
            pieces,
        })
    }

    /// The problem with the loss `loss`.
    pub fn with_loss(mut self, loss: Loss) -> Self {
        self.loss = loss;
        self
    }

    /// The parameters of the least-squares fit (`standby_current_a`, when asked for, is
    /// identified apart, from the idle rows).
    pub fn params(&self) -> &[ForwardParam] {
        &self.params
    }

    /// The pieces the fit is judged on.
    pub fn piece_count(&self) -> usize {
        self.pieces.len()
    }

    /// The car with the values `x`, validated.
    pub fn car(&self, x: &[f64]) -> Result<SemCar> {
        SemCar::new(apply(&self.base, &self.params, x), "forward fit")
    }

    /// The car file with the values `x` (not validated).
    pub fn car_params(&self, x: &[f64]) -> SemCarParams {
        apply(&self.base, &self.params, x)
    }

    /// Number of residuals: one per row for the speed, one per row for the current.
    fn residual_count(&self) -> usize {
        self.pieces
            .iter()
            .map(|p| p.speed_mps.len() * (1 + usize::from(p.current_a.is_some())))
            .sum()
    }

    /// The weighted residuals, the speed rows of every piece then their current rows, each
    /// without the Huber transformation (z) and with it (ψ(z)). A car the simulation refuses
    /// (or a non-finite row) gives large residuals, so the solver steps back.
    fn weighted_residuals(&self, x: &[f64]) -> (Vec<f64>, Vec<f64>) {
        self.weighted_residuals_of(self.car(x))
    }

    /// [`ForwardFitProblem::weighted_residuals`] of a car built elsewhere.
    fn weighted_residuals_of(&self, car: Result<SemCar>) -> (Vec<f64>, Vec<f64>) {
        let n = self.residual_count();
        let failed = || (vec![1e3; n], vec![1e3; n]);
        let Ok(car) = car else {
            return failed();
        };
        let mut z = Vec::with_capacity(n);
        for p in &self.pieces {
            let Ok(run) = p.piece.simulate(&car) else {
                return failed();
            };
            z.extend(
                run.speed_mps
                    .iter()
                    .zip(&p.speed_mps)
                    .map(|(m, l)| (m - l) / self.sigma_speed_mps),
            );
            if let (Some(c), Some(s)) = (&p.current_a, self.sigma_current_a) {
                z.extend(
                    run.battery_current_a
                        .iter()
                        .zip(c)
                        .map(|(m, l)| (m - l) / s),
                );
            }
        }
        if z.len() != n || z.iter().any(|r| !r.is_finite()) {
            return failed();
        }
        let psi = match self.loss {
            Loss::SquaredError => z.clone(),
            Loss::Huber => z.iter().map(|&r| huber(r, HUBER_C)).collect(),
        };
        (z, psi)
    }

    /// The solver's residuals: ψ of the weighted residuals.
    pub fn residuals(&self, x: &[f64]) -> Vec<f64> {
        self.weighted_residuals(x).1
    }

    /// Σψ² of the car file as given (its own standby current, whatever was identified).
    fn file_cost(&self, x_file: &[f64]) -> f64 {
        let mut file = apply(&self.base, &self.params, x_file);
        if let Some(s) = &self.standby {
            file.controller.standby_current_a = s.file_a;
        }
        let car = SemCar::new(file, "forward fit");
        self.weighted_residuals_of(car)
            .1
            .iter()
            .map(|r| r * r)
            .sum()
    }

    /// √((1 + ρ)/(1 − ρ)) for the larger lag-1 autocorrelation ρ of the two channels'
    /// weighted residuals at `x` (lags taken within a piece only); 1 for white residuals.
    pub fn sd_inflation(&self, x: &[f64]) -> f64 {
        let (z, _) = self.weighted_residuals(x);
        let mut rho_max: f64 = 0.0;
        let mut at = 0;
        let mut channels: Vec<Vec<&[f64]>> = vec![Vec::new(), Vec::new()];
        for p in &self.pieces {
            let m = p.speed_mps.len();
            channels[0].push(&z[at..at + m]);
            at += m;
            if p.current_a.is_some() && self.sigma_current_a.is_some() {
                channels[1].push(&z[at..at + m]);
                at += m;
            }
        }
        for ch in channels.iter().filter(|c| !c.is_empty()) {
            rho_max = rho_max.max(lag1_autocorrelation(ch));
        }
        let rho = rho_max.clamp(0.0, 0.999);
        ((1.0 + rho) / (1.0 - rho)).sqrt()
    }
}

/// Lag-1 autocorrelation of residual series (each about its own mean, lags within a series).
fn lag1_autocorrelation(series: &[&[f64]]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for x in series {
        let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
        for k in 0..x.len() {
            let a = x[k] - mean;
            den += a * a;
            if k > 0 {
                num += a * (x[k - 1] - mean);
            }
        }
    }
    if den > 0.0 {
        num / den
    } else {
        0.0
    }
}

/// One fitted parameter.
#[derive(Debug, Clone, Serialize)]
pub struct FittedParam {
    pub name: &'static str,
    /// The car file's value (the start).
    pub initial: f64,
    /// The fitted value (the file's when the parameter was fixed).
    pub value: f64,
    /// Its standard deviation (inflated for correlated residuals; `null` when fixed or not
    /// identifiable).
    #[serde(serialize_with = "crate::io::finite::null_if_not_finite")]
    pub sd: f64,
    pub lower: f64,
    pub upper: f64,
    /// Written into the car (false: fixed at the file's value, see `reason`).
    pub written: bool,
    /// Why it was not written, when it was not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// The result of [`fit_forward`].
#[derive(Debug, Clone, Serialize)]
pub struct ForwardFit {
    /// Every parameter asked for, in the order asked.
    pub params: Vec<FittedParam>,
    /// The names and correlation matrix of the parameters of the last round (those written).
    pub correlation_names: Vec<&'static str>,
    #[serde(serialize_with = "crate::io::finite::matrix_null_if_not_finite")]
    pub correlation: Vec<Vec<f64>>,
    /// Warnings of the last round (bounds, identifiability, correlations, conditioning);
    /// why an earlier round's parameter was fixed is in its `reason`.
    pub warnings: Vec<String>,
    /// The loss used.
    pub loss: Loss,
    /// The noise scales that weight the residuals [m/s], [A].
    pub sigma_speed_mps: f64,
    pub sigma_current_a: Option<f64>,
    /// The factor applied to the Jacobian's standard deviations (autocorrelated residuals).
    pub sd_inflation: f64,
    /// Robust cost Σψ² at the start (the file's car) and at the end.
    pub cost_before: f64,
    pub cost_after: f64,
    /// The rows and pieces the fit was judged on.
    pub rows: usize,
    pub pieces: usize,
    /// The fitted car file (every parameter not written keeps the file's value).
    #[serde(skip)]
    pub car: SemCarParams,
}

/// Solver settings: the starts of the multi-start.
#[derive(Debug, Clone)]
pub struct ForwardFitSettings {
    /// Each start multiplies every file value by one factor (clamped to the bounds); the
    /// first start should be 1 (the file's car).
    pub start_factors: Vec<f64>,
}

impl Default for ForwardFitSettings {
    fn default() -> Self {
        ForwardFitSettings {
            start_factors: vec![1.0, 0.6, 1.6],
        }
    }
}

/// One round's result: the fit of `active` (indices into the problem's full list).
struct Round {
    active: Vec<usize>,
    fit: FitResult,
    inflation: f64,
}

/// Why parameter `j` of a round cannot be written, if it cannot, with a badness (larger:
/// fixed first): on a bound; not identifiable; its 95 % interval containing zero (2·sd above
/// its value); or correlated beyond 0.95 with another parameter of the round (the data fix a
/// combination of the pair: the later one in the list is fixed).
fn rejection(round: &Round, names: &[&str], j: usize) -> Option<(f64, String)> {
    let f = &round.fit;
    let sd = f.sd[j] * round.inflation;
    let partner = (0..f.params.len())
        .filter(|&i| i != j)
        .map(|i| (i, f.correlation[i][j]))
        .filter(|(_, c)| c.is_finite() && c.abs() > 0.95)
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
    let with = |why: String| match partner {
        Some((i, c)) => format!("{why}; correlated with `{}` ({c:+.3})", names[i]),
        None => why,
    };
    if f.at_bound[j] {
        return Some((
            f64::INFINITY,
            with("on its bound: the data push it beyond the physical range".into()),
        ));
    }
    if !sd.is_finite() {
        return Some((
            f64::INFINITY,
            with("not identifiable from these data".into()),
        ));
    }
    let rel = sd / f.params[j].abs().max(1e-300);
    if 2.0 * rel > 1.0 {
        return Some((
            rel,
            with(format!(
                "not determined: ± {sd:.3e} is more than half its value {:.3e}",
                f.params[j]
            )),
        ));
    }
    match partner {
        Some((i, c)) if i < j => Some((
            rel,
            format!(
                "correlated with `{}` ({c:+.3}): the data fix a combination of the two, not each; kept at the file's value",
                names[i]
            ),
        )),
        _ => None,
    }
}

/// Fits `problem`: solve, fix at the file's value every parameter that cannot be written
/// ([`rejection`]: per round the worst, a parameter on its bound or not identifiable
/// before one merely undetermined) and solve again, until every
/// remaining one is determined (or none remains).
pub fn fit_forward(problem: &ForwardFitProblem, settings: &ForwardFitSettings) -> ForwardFit {
    let all = problem.params.clone();
    let x_file: Vec<f64> = all.iter().map(|p| p.value(&problem.base)).collect();
    let cost_before = problem.file_cost(&x_file);
    let mut active: Vec<usize> = (0..all.len()).collect();
    let mut reasons: Vec<Option<String>> = vec![None; all.len()];
    let mut warnings = Vec::new();
    let mut last: Option<Round> = None;
    while !active.is_empty() {
        let fit = solve(problem, &active, settings);
        let inflation = problem.sd_inflation(&full_x(problem, &active, &fit.params));
        let round = Round {
            active: active.clone(),
            fit,
            inflation,
        };
        let names: Vec<&str> = round.active.iter().map(|&j| all[j].name()).collect();
        let names_owned: Vec<String> = names.iter().map(|s| s.to_string()).collect();
        // the warnings of the round that is kept (earlier rounds' are in the reasons)
        warnings = warnings_for(&names_owned, &round.fit);
        let bad = (0..round.active.len())
            .filter_map(|j| rejection(&round, &names, j).map(|(badness, r)| (j, badness, r)))
            .fold(None, |worst: Option<(usize, f64, String)>, b| match worst {
                Some(w) if w.1 >= b.1 => Some(w),
                _ => Some(b),
            });
        match bad {
            Some((j, _, r)) => {
                reasons[round.active[j]] = Some(r);
                active.remove(j);
                last = None;
            }
            None => {
                last = Some(round);
                break;
            }
        }
    }
    finish(problem, &all, &x_file, reasons, warnings, last, cost_before)
}

/// The values of every parameter of `problem`: `x` for the `active` ones, the file's for
/// the others.
fn full_x(problem: &ForwardFitProblem, active: &[usize], x: &[f64]) -> Vec<f64> {
    let mut full: Vec<f64> = problem
        .params
        .iter()
        .map(|p| p.value(&problem.base))
        .collect();
    for (&j, &v) in active.iter().zip(x) {
        full[j] = v;
    }
    full
}

/// The solver on the `active` parameters (the others at the file's values): bounded
/// Levenberg–Marquardt in scaled parameters from every start, the best taken (in the starts'
/// order, the first of equal ones; the starts run in parallel with the same result).
fn solve(
    problem: &ForwardFitProblem,
    active: &[usize],
    settings: &ForwardFitSettings,
) -> FitResult {
    let params: Vec<crate::effects::Param> = active
        .iter()
        .map(|&j| {
            let p = problem.params[j];
            let (lo, hi) = p.bounds(&problem.base);
            crate::effects::Param::new(
                p.name(),
                lo,
                hi,
                p.value(&problem.base).clamp(lo, hi),
                p.scale(&problem.base),
            )
        })
        .collect();
    let residuals = |x: &[f64]| problem.residuals(&full_x(problem, active, x));
    let fits: Vec<FitResult> = settings
        .start_factors
        .par_iter()
        .map(|&f| {
            let start: Vec<crate::effects::Param> = params
                .iter()
                .map(|p| crate::effects::Param {
                    initial: (p.initial * f).clamp(p.lower, p.upper),
                    ..*p
                })
                .collect();
            fit_params(residuals, &start)
        })
        .collect();
    fits.into_iter()
        .reduce(|best, f| if f.sse < best.sse { f } else { best })
        .unwrap_or_else(|| fit_params(residuals, &params))
}

/// The report of the last round, every parameter in the order asked.
fn finish(
    problem: &ForwardFitProblem,
    all: &[ForwardParam],
    x_file: &[f64],
    reasons: Vec<Option<String>>,
    warnings: Vec<String>,
    last: Option<Round>,
    cost_before: f64,
) -> ForwardFit {
    let mut x = x_file.to_vec();
    let mut sd = vec![f64::NAN; all.len()];
    let (mut names, mut correlation, mut inflation) = (Vec::new(), Vec::new(), 1.0);
    if let Some(r) = &last {
        for (i, &j) in r.active.iter().enumerate() {
            x[j] = r.fit.params[i];
            sd[j] = r.fit.sd[i] * r.inflation;
        }
        names = r.active.iter().map(|&j| all[j].name()).collect();
        correlation = r.fit.correlation.clone();
        inflation = r.inflation;
    }
    let is_written = |j: usize| reasons[j].is_none() && last.is_some();
    let written: Vec<(ForwardParam, f64)> = (0..all.len())
        .filter(|&j| is_written(j))
        .map(|j| (all[j], x[j]))
        .collect();
    let mut params: Vec<FittedParam> = all
        .iter()
        .enumerate()
        .map(|(j, &p)| {
            let (lower, upper) = p.bounds(&problem.base);
            FittedParam {
                name: p.name(),
                initial: x_file[j],
                value: x[j],
                sd: sd[j],
                lower,
                upper,
                written: is_written(j),
                reason: reasons[j].clone(),
            }
        })
        .collect();
    if let Some(sb) = &problem.standby {
        let p = ForwardParam::StandbyCurrentA;
        let (lower, upper) = p.bounds(&problem.base);
        let written = sb.reason.is_none();
        params.insert(
            sb.position.min(params.len()),
            FittedParam {
                name: p.name(),
                initial: sb.file_a,
                value: problem.base.controller.standby_current_a,
                sd: match (written, sb.estimate) {
                    (true, Some(e)) => e.sd_a,
                    _ => f64::NAN,
                },
                lower,
                upper,
                written,
                reason: sb.reason.clone(),
            },
        );
    }
    let cost_after = problem.residuals(&x).iter().map(|r| r * r).sum();
    ForwardFit {
        params,
        correlation_names: names,
        correlation,
        warnings,
        loss: problem.loss,
        sigma_speed_mps: problem.sigma_speed_mps,
        sigma_current_a: problem.sigma_current_a,
        sd_inflation: inflation,
        cost_before,
        cost_after,
        rows: problem.pieces.iter().map(|p| p.speed_mps.len()).sum(),
        pieces: problem.pieces.len(),
        car: written_car(problem, &written),
    }
}

/// The car file with the `written` values only (every other key as in the file); a gear
/// ratio as teeth (the pinion kept, the nearest crown), not as the equivalent motor the fit
/// simulated.
fn written_car(problem: &ForwardFitProblem, written: &[(ForwardParam, f64)]) -> SemCarParams {
    let (gear, others): (Vec<_>, Vec<_>) = written
        .iter()
        .partition(|(p, _)| *p == ForwardParam::GearRatio);
    let params: Vec<ForwardParam> = others.iter().map(|(p, _)| *p).collect();
    let values: Vec<f64> = others.iter().map(|(_, v)| *v).collect();
    let mut car = apply(&problem.base, &params, &values);
    if let Some((_, g)) = gear.first() {
        let pinion = car.transmission.pinion_teeth as f64;
        car.transmission.crown_teeth = (g * pinion).round().clamp(1.0, 10_000.0) as u32;
    }
    car
}

#[cfg(test)]
#[path = "forward_fit_tests.rs"]
mod tests;
