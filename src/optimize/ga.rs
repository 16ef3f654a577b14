//! Genetic algorithm for pulse-and-glide throttle plans (the published GA study of the
//! reference car, PHYSICS.md §A.1; encoding in [`super::encoding`]).
//!
//! # Problem
//!
//! Maximise, over binary genomes x (16 bits per pulse, [`Encoding`]),
//!
//! ```text
//! ψ(x) = e − γ1 · max(0, I_max_seen − I_max) / I_max − γ2 · max(0, D_lap − D(t_end)) / D_lap
//! e    = (D / E) / (D / E)_ref
//! ```
//!
//! | symbol | meaning | here |
//! |---|---|---|
//! | E | battery terminal energy of the run [J] | `Summary::energy_j` (the run stops at t_end) |
//! | D | distance credited to that energy [m] | min(D(t_end), D_lap) |
//! | (D / E)_ref | the same ratio for a reference strategy [km/kWh] | [`Reference`], default the built-in `reference` strategy on the same track and with the same options |
//! | I_max_seen | largest battery current of the run [A] | `Summary::max_battery_current_a` |
//! | I_max | battery current limit [A] | [`LapSettings::current_limit_a`], default the pack limit `Np · I_cell,max` (52 A) |
//! | t_end | fixed lap time [s] | the track's time limit |
//! | D(t_end) | distance covered by t_end [m] (the lap when the car finishes earlier) | `Summary::distance_at_time_limit_m` |
//! | D_lap | required run distance [m] | `Summary::run_distance_m` |
//! | γ1, γ2 | penalty weights | [`LapSettings::gamma_current`], [`LapSettings::gamma_distance`]: 10 and 100 |
//!
//! Each penalty is zero unless its constraint is violated (within the twin's own tolerances:
//! 1e-9 relative on the current, 1e-3 m on the distance). A stalled run or a battery
//! cut-off ends short of the line, so the distance penalty covers it. The pure function is
//! [`fitness`].
//!
//! **Why D = min(D(t_end), D_lap) and not D_lap.** Crediting the whole lap to a run that
//! stops early makes e unbounded as E → 0: one short pulse and a coast to rest would score
//! tens of times the reference and beat every feasible plan whatever γ2. With the distance
//! actually covered, e is bounded by what the physics allows for the distance covered, and
//! for every feasible plan the two definitions agree.
//!
//! **Why γ1 = 10 and γ2 = 100.** Running short pays. A plan that is slightly too slow saves
//! speed-dependent losses (aero, cornering, copper): near the line e grows by about 2 per
//! unit of relative shortfall x. A plan that crawls and stalls saves far more, since it pays
//! little more than rolling resistance and can roll a long way down a descent. Measured on
//! `sem-london-2017` (default runs, seeds 1–3, both indexes), infeasible plans reached
//! e ≈ 6 (1344 km/kWh) covering 78 % of the lap, so x = 0.22. With γ2 = 10 the
//! distance-indexed GA converged on such a plan (ψ = 3.85 against 1.15 for the best feasible
//! one). With γ2 = 100 a shortfall costs 100 x, more than e gained at any x that was
//! measured. To win, e would have to exceed the best feasible ψ (about 1.2) plus 100 x, i.e.
//! 23 at x = 0.22. Every run then ended on a feasible best, and the best infeasible plans
//! (within 1 m of the line) scored below it. Exceeding the current limit buys nothing on
//! this car, because copper loss grows with I²: even with γ1 = 1, no over-current plan
//! reached the best feasible efficiency. So γ1 = 10, under which a 10 % excess costs a whole
//! reference lap of efficiency, leaves a wide margin. Both weights are settings. Re-check
//! them on a new car or track: the largest infeasible fitness in a run's evaluations must
//! stay below the best feasible one.
//!
//! # Algorithm (argmin shape)
//!
//! - problem: [`Evaluator`] (genome → [`Evaluation`]); [`LapProblem`] runs the twin.
//! - solver: [`GeneticAlgorithm`]: [`init`](GeneticAlgorithm::init) builds the initial
//!   population from the Sobol sequence (one dimension per gene, code = ⌊u · 2^bits⌋, the
//!   origin skipped because it is the all-zero genome, a plan with every pulse off; the
//!   population starts at Sobol point 1 = (0.5, …, 0.5)); [`step`](GeneticAlgorithm::step)
//!   makes one generation: the `elites` best are copied, the rest are children of two
//!   tournament winners by single-point crossover (probability `crossover_rate`) and
//!   bit-flip mutation (probability `mutation_rate` per bit).
//! - executor: [`run`] and [`resume`]: the loop, [`Termination`], [`Observer`]s.
//!
//! # Determinism
//!
//! All random numbers are drawn serially; the step that creates generation g draws from
//! ChaCha8 stream g of the key seeded by [`GaSettings::seed`] ([`generation_rng`]), so a
//! generation's draws depend on the seed and g only, never on what ran before or on the
//! thread count. Children are evaluated in parallel with rayon (`par_iter().map().collect()`
//! keeps the order), and every reduction (best, mean, ranking) is serial. The same seed
//! gives the same result at any thread count, and a resumed run continues with the same
//! streams as an uninterrupted one. Only `wall_s` and a wall-time termination depend on the
//! clock.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::optimize::encoding::{genome_from_unit_point, Encoding, Genome};
use crate::optimize::observer::Observer;
use crate::optimize::sobol::Sobol;
use crate::sim::forward::simulate_plan;
use crate::sim::{km_per_kwh, EndReason, SimOptions, Summary, DEFAULT_STEP_S};
use crate::strategy::Strategy;
use crate::track::Track;
use crate::vehicle::{presets, SemCar};

/// Relative tolerance on the current limit (the twin's own).
const CURRENT_TOL_REL: f64 = 1e-9;
/// Distance tolerance of the finish line [m] (the twin's own).
const DISTANCE_TOL_M: f64 = 1e-3;
/// Version of the checkpoint format.
pub const CHECKPOINT_VERSION: u32 = 1;

/// JSON has no infinities or NaN (serde_json writes them as `null`, which does not read
/// back): non-finite values are written as the strings `"inf"`, `"-inf"` and `"NaN"`.
mod json_f64 {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_str(&v.to_string())
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Number {
            Finite(f64),
            Text(String),
        }
        match Number::deserialize(d)? {
            Number::Finite(v) => Ok(v),
            Number::Text(t) => t
                .parse::<f64>()
                .map_err(|_| serde::de::Error::custom(format!("`{t}` is not a number"))),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Problem
// ---------------------------------------------------------------------------------------

/// What an evaluation of one genome returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Fitness ψ (larger is better).
    #[serde(with = "json_f64")]
    pub fitness: f64,
    /// Battery energy of the run [J].
    #[serde(with = "json_f64")]
    pub energy_j: f64,
    /// Distance per energy, min(D(t_end), D_lap) / E [km/kWh] (0 when E ≤ 0).
    #[serde(with = "json_f64")]
    pub km_per_kwh: f64,
    /// Every constraint holds.
    pub feasible: bool,
    /// Largest battery current [A].
    #[serde(with = "json_f64")]
    pub max_current_a: f64,
    /// Distance covered by the time limit [m].
    #[serde(with = "json_f64")]
    pub distance_at_t_end_m: f64,
    /// The twin's constraint violations, in words.
    pub violations: Vec<String>,
}

impl Evaluation {
    /// A feasible evaluation that carries only a fitness (synthetic problems).
    pub fn from_fitness(fitness: f64) -> Self {
        Evaluation {
            fitness,
            energy_j: 0.0,
            km_per_kwh: 0.0,
            feasible: true,
            max_current_a: 0.0,
            distance_at_t_end_m: 0.0,
            violations: Vec::new(),
        }
    }
}

/// The problem: maps a genome to its [`Evaluation`]. Must be a pure function of the genome
/// (the same genome always gives the same evaluation), which determinism and resume rely
/// on, and `Sync` (genomes are evaluated in parallel).
pub trait Evaluator: Sync {
    /// Bit widths of the genes, in genome order; the genome has their sum of bits, and the
    /// initial population takes one Sobol dimension per gene.
    fn gene_widths(&self) -> Vec<u32>;
    /// Evaluates one genome.
    fn evaluate(&self, genome: &Genome) -> Evaluation;
    /// The genome as a strategy named `name`, when the problem has one.
    fn strategy(&self, _genome: &Genome, _name: &str) -> Option<Strategy> {
        None
    }
}

/// Inputs of [`fitness`] besides the run's own numbers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitnessSettings {
    /// D_lap, the required run distance [m].
    pub lap_distance_m: f64,
    /// I_max [A].
    pub current_limit_a: f64,
    /// (D / E)_ref [km/kWh].
    pub reference_km_per_kwh: f64,
    /// γ1, weight of the relative current excess.
    pub gamma_current: f64,
    /// γ2, weight of the relative distance shortfall.
    pub gamma_distance: f64,
}

/// The terms of ψ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitnessTerms {
    /// e, the efficiency relative to the reference.
    pub efficiency: f64,
    /// γ1 · max(0, I − I_max) / I_max.
    pub current_penalty: f64,
    /// γ2 · max(0, D_lap − D(t_end)) / D_lap.
    pub distance_penalty: f64,
    /// ψ = e − the penalties (−∞ for non-finite inputs).
    pub fitness: f64,
    /// Both penalties are zero.
    pub feasible: bool,
}

/// ψ from a run's energy [J], distance at t_end [m] and largest battery current [A]. See the
/// module docs. E ≤ 0 gives e = 0 (no energy drawn: the car did not go anywhere on its
/// own); a non-finite input gives ψ = −∞ and infeasible.
pub fn fitness(
    energy_j: f64,
    distance_at_t_end_m: f64,
    max_current_a: f64,
    s: &FitnessSettings,
) -> FitnessTerms {
    if !(energy_j.is_finite() && distance_at_t_end_m.is_finite() && max_current_a.is_finite()) {
        return FitnessTerms {
            efficiency: 0.0,
            current_penalty: f64::INFINITY,
            distance_penalty: f64::INFINITY,
            fitness: f64::NEG_INFINITY,
            feasible: false,
        };
    }
    let credited_m = distance_at_t_end_m.clamp(0.0, s.lap_distance_m);
    let efficiency = if energy_j > 0.0 {
        km_per_kwh(credited_m, energy_j) / s.reference_km_per_kwh
    } else {
        0.0
    };
    let excess_a = max_current_a - s.current_limit_a * (1.0 + CURRENT_TOL_REL);
    let current_penalty = if excess_a > 0.0 {
        s.gamma_current * (max_current_a - s.current_limit_a) / s.current_limit_a
    } else {
        0.0
    };
    let short_m = s.lap_distance_m - DISTANCE_TOL_M - distance_at_t_end_m;
    let distance_penalty = if short_m > 0.0 {
        s.gamma_distance * (s.lap_distance_m - distance_at_t_end_m) / s.lap_distance_m
    } else {
        0.0
    };
    FitnessTerms {
        efficiency,
        current_penalty,
        distance_penalty,
        fitness: efficiency - current_penalty - distance_penalty,
        feasible: current_penalty == 0.0 && distance_penalty == 0.0,
    }
}

/// What the efficiency is normalised by.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// A built-in strategy (`presets::strategy`) run on the problem's car and track.
    Preset(String),
    /// A strategy run on the problem's car and track.
    Strategy(Strategy),
    /// A fixed value [km/kWh].
    KmPerKwh(f64),
}

/// Settings of [`LapProblem`].
#[derive(Debug, Clone, PartialEq)]
pub struct LapSettings {
    /// Battery current limit I_max [A] (default `None`: the pack limit, 52 A for the
    /// reference car).
    pub current_limit_a: Option<f64>,
    /// γ1 (default 10; see the module docs).
    pub gamma_current: f64,
    /// γ2 (default 100; see the module docs).
    pub gamma_distance: f64,
    /// (D / E)_ref (default: the built-in `reference` strategy on the same car and track,
    /// with the same options. It need not be feasible: it is only a scale, so that e = 1
    /// means "as efficient as the reference lap").
    pub reference: Reference,
    /// Integration step of the twin [s] (default [`DEFAULT_STEP_S`]).
    pub step_s: f64,
}

impl Default for LapSettings {
    fn default() -> Self {
        LapSettings {
            current_limit_a: None,
            gamma_current: 10.0,
            gamma_distance: 100.0,
            reference: Reference::Preset(presets::DEFAULT_STRATEGY.into()),
            step_s: DEFAULT_STEP_S,
        }
    }
}

/// The real problem: one lap of the twin per genome.
///
/// Runs are made with `stop_at_time_limit`, no trace and the current limit I_max.
#[derive(Debug, Clone)]
pub struct LapProblem {
    car: SemCar,
    track: Track,
    encoding: Encoding,
    opts: SimOptions,
    fitness: FitnessSettings,
}

impl LapProblem {
    /// Builds the problem; runs the reference strategy once unless a value is given.
    pub fn new(
        car: SemCar,
        track: Track,
        encoding: Encoding,
        settings: &LapSettings,
    ) -> Result<Self> {
        encoding.validate()?;
        let ctx = "lap problem";
        let current_limit_a = settings
            .current_limit_a
            .unwrap_or_else(|| car.battery.max_pack_current_a());
        crate::error::check_positive(ctx, "current_limit_a", current_limit_a)?;
        crate::error::check_non_negative(ctx, "gamma_current", settings.gamma_current)?;
        crate::error::check_non_negative(ctx, "gamma_distance", settings.gamma_distance)?;
        crate::error::check_positive(ctx, "step_s", settings.step_s)?;
        let opts = SimOptions {
            step_s: settings.step_s,
            stop_at_time_limit: true,
            record_trace: false,
            current_limit_a: Some(current_limit_a),
            ..SimOptions::default()
        };
        let mut p = LapProblem {
            fitness: FitnessSettings {
                lap_distance_m: track.run_distance_m(),
                current_limit_a,
                reference_km_per_kwh: 1.0,
                gamma_current: settings.gamma_current,
                gamma_distance: settings.gamma_distance,
            },
            car,
            track,
            encoding,
            opts,
        };
        let reference = match &settings.reference {
            Reference::KmPerKwh(v) => {
                crate::error::check_positive(ctx, "reference_km_per_kwh", *v)?;
                *v
            }
            Reference::Preset(name) => p.reference_value(&presets::strategy(name)?)?,
            Reference::Strategy(s) => p.reference_value(s)?,
        };
        p.fitness.reference_km_per_kwh = reference;
        Ok(p)
    }

    fn reference_value(&self, s: &Strategy) -> Result<f64> {
        let (sum, _) = simulate_plan(&self.car, &self.track, &s.plan(), &s.name, &self.opts);
        let credited = sum.distance_at_time_limit_m.clamp(0.0, sum.run_distance_m);
        let v = km_per_kwh(credited, sum.energy_j);
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::Optimizer(format!(
                "reference strategy `{}` on track `{}` gives no efficiency to normalise by ({:.1} m for {:.1} J)",
                s.name, self.track.meta.name, credited, sum.energy_j
            )));
        }
        Ok(v)
    }

    /// The fitness inputs (D_lap, I_max, (D/E)_ref, γ1, γ2).
    pub fn fitness_settings(&self) -> &FitnessSettings {
        &self.fitness
    }

    /// (D / E)_ref [km/kWh].
    pub fn reference_km_per_kwh(&self) -> f64 {
        self.fitness.reference_km_per_kwh
    }

    /// The genome encoding.
    pub fn encoding(&self) -> &Encoding {
        &self.encoding
    }

    /// The simulation options of every evaluation.
    pub fn sim_options(&self) -> &SimOptions {
        &self.opts
    }

    /// Evaluates any strategy with the problem's options and fitness (e.g. the reference).
    pub fn evaluate_strategy(&self, s: &Strategy) -> Evaluation {
        let (sum, _) = simulate_plan(&self.car, &self.track, &s.plan(), &s.name, &self.opts);
        self.evaluation(&sum)
    }

    /// The evaluation of a run's summary.
    pub fn evaluation(&self, sum: &Summary) -> Evaluation {
        let mut d = sum.distance_at_time_limit_m;
        if !matches!(sum.end_reason, EndReason::Finished | EndReason::TimeLimit) {
            // stalled, cut off or capped: only the distance actually covered counts
            d = d.min(sum.distance_m);
        }
        let t = fitness(sum.energy_j, d, sum.max_battery_current_a, &self.fitness);
        Evaluation {
            fitness: t.fitness,
            energy_j: sum.energy_j,
            km_per_kwh: if sum.energy_j > 0.0 {
                km_per_kwh(d.clamp(0.0, self.fitness.lap_distance_m), sum.energy_j)
            } else {
                0.0
            },
            feasible: t.feasible && sum.feasible,
            max_current_a: sum.max_battery_current_a,
            distance_at_t_end_m: d,
            violations: sum.violations.clone(),
        }
    }
}

impl Evaluator for LapProblem {
    fn gene_widths(&self) -> Vec<u32> {
        self.encoding.gene_widths()
    }

    fn evaluate(&self, genome: &Genome) -> Evaluation {
        self.evaluate_strategy(&self.encoding.strategy(genome, "ga"))
    }

    fn strategy(&self, genome: &Genome, name: &str) -> Option<Strategy> {
        Some(self.encoding.strategy(genome, name))
    }
}

// ---------------------------------------------------------------------------------------
// Settings, state, termination
// ---------------------------------------------------------------------------------------

/// Settings of the genetic algorithm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaSettings {
    /// Individuals per generation (default 100, as in the published study).
    pub population_size: usize,
    /// Probability that a pair of parents is crossed (default 0.9); otherwise the children
    /// are copies of the parents.
    pub crossover_rate: f64,
    /// Probability that each bit of a child is flipped (default 0.02, the study's 2 %).
    pub mutation_rate: f64,
    /// Individuals per tournament, drawn with replacement (default 2: binary tournament,
    /// mild selection pressure that keeps a 100-member population diverse).
    pub tournament_size: usize,
    /// Best individuals copied unchanged into the next generation (default 2).
    pub elites: usize,
    /// Seed of the random numbers (default 1).
    pub seed: u64,
}

impl Default for GaSettings {
    fn default() -> Self {
        GaSettings {
            population_size: 100,
            crossover_rate: 0.9,
            mutation_rate: 0.02,
            tournament_size: 2,
            elites: 2,
            seed: 1,
        }
    }
}

impl GaSettings {
    /// Checks the settings for genes of `widths`.
    pub fn validate(&self, widths: &[u32]) -> Result<()> {
        let bad = |m: String| Err(Error::Optimizer(m));
        if self.population_size < 2 {
            return bad(format!(
                "`population_size` = {}: expected at least 2",
                self.population_size
            ));
        }
        if self.elites >= self.population_size {
            return bad(format!(
                "`elites` = {}: expected fewer than `population_size` = {}",
                self.elites, self.population_size
            ));
        }
        if self.tournament_size == 0 {
            return bad("`tournament_size` = 0: expected at least 1".into());
        }
        for (key, v) in [
            ("crossover_rate", self.crossover_rate),
            ("mutation_rate", self.mutation_rate),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(format!("`{key}` = {v}: expected a probability in [0, 1]"));
            }
        }
        if widths.is_empty() || widths.len() > Sobol::MAX_DIMENSIONS {
            return bad(format!(
                "the problem has {} genes: expected 1 to {} (one Sobol dimension each)",
                widths.len(),
                Sobol::MAX_DIMENSIONS
            ));
        }
        if let Some((j, w)) = widths.iter().enumerate().find(|(_, &w)| w == 0 || w > 32) {
            return bad(format!("gene {j} has {w} bits: expected 1 to 32"));
        }
        let bits: usize = widths.iter().map(|&w| w as usize).sum();
        if bits < 2 {
            return bad(format!(
                "the genome has {bits} bit: expected at least 2 for a crossover point"
            ));
        }
        Ok(())
    }
}

/// When [`run`] stops. Checked after every generation (the initial one included), in the
/// order: stop flag, generations, stall, wall time.
#[derive(Debug, Clone)]
pub struct Termination {
    /// Last generation (default 200; the initial population is generation 0). Counted
    /// from the start of the run, so a resumed run stops at the same generation.
    pub max_generations: usize,
    /// Stop after this many generations without a strict improvement of the best fitness
    /// (default `None`: off).
    pub stall_generations: Option<usize>,
    /// Stop once this session has run this long (default `None`: off). Results that end
    /// on the wall time are not reproducible.
    pub wall_time: Option<Duration>,
    /// Stop when this flag is set (e.g. by Ctrl-C in the CLI); the generation under way is
    /// completed first (default `None`).
    pub stop: Option<Arc<AtomicBool>>,
}

impl Default for Termination {
    fn default() -> Self {
        Termination {
            max_generations: 200,
            stall_generations: None,
            wall_time: None,
            stop: None,
        }
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminationReason {
    /// The external stop flag was set.
    Stopped,
    /// `max_generations` reached.
    MaxGenerations,
    /// No improvement for `stall_generations`.
    Stall,
    /// `wall_time` elapsed.
    WallTime,
}

impl Termination {
    /// The reason to stop now, if any.
    pub fn reason(&self, state: &GaState, session: Duration) -> Option<TerminationReason> {
        if self.stop.as_ref().is_some_and(|f| f.load(Ordering::SeqCst)) {
            return Some(TerminationReason::Stopped);
        }
        if state.generation >= self.max_generations {
            return Some(TerminationReason::MaxGenerations);
        }
        if self
            .stall_generations
            .is_some_and(|n| state.stall_generations >= n)
        {
            return Some(TerminationReason::Stall);
        }
        if self.wall_time.is_some_and(|w| session >= w) {
            return Some(TerminationReason::WallTime);
        }
        None
    }
}

/// A genome and its evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Individual {
    pub genome: Genome,
    pub evaluation: Evaluation,
}

/// One row of the history.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenerationStats {
    /// Generation (0 = the initial population).
    pub generation: usize,
    /// Evaluations so far.
    pub evaluations: usize,
    /// Best fitness so far.
    #[serde(with = "json_f64")]
    pub best_fitness: f64,
    /// Energy of the best so far [J].
    #[serde(with = "json_f64")]
    pub best_energy_j: f64,
    /// Whether the best so far is feasible.
    pub best_feasible: bool,
    /// Mean fitness of this generation (over its finite fitnesses).
    #[serde(with = "json_f64")]
    pub mean_fitness: f64,
    /// Share of this generation that is feasible, 0–1.
    #[serde(with = "json_f64")]
    pub feasible_share: f64,
    /// Wall time since the start of the run, previous sessions included [s].
    #[serde(with = "json_f64")]
    pub wall_s: f64,
}

/// The whole state of a run: what a checkpoint holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaState {
    /// Format version ([`CHECKPOINT_VERSION`]).
    pub version: u32,
    /// The settings, seed included (the random streams follow from seed and generation).
    pub settings: GaSettings,
    /// Bit widths of the genes.
    pub gene_widths: Vec<u32>,
    /// Current generation.
    pub generation: usize,
    /// Evaluations so far.
    pub evaluations: usize,
    /// Generations since the best fitness last improved.
    pub stall_generations: usize,
    /// Wall time of the run up to the last generation [s].
    pub elapsed_s: f64,
    /// The current population, in order.
    pub population: Vec<Individual>,
    /// The best individual seen.
    pub best: Option<Individual>,
    /// One row per generation.
    pub history: Vec<GenerationStats>,
}

impl GaState {
    fn empty(settings: GaSettings, gene_widths: Vec<u32>) -> Self {
        GaState {
            version: CHECKPOINT_VERSION,
            settings,
            gene_widths,
            generation: 0,
            evaluations: 0,
            stall_generations: 0,
            elapsed_s: 0.0,
            population: Vec::new(),
            best: None,
            history: Vec::new(),
        }
    }

    /// Number of bits of a genome.
    pub fn genome_bits(&self) -> usize {
        self.gene_widths.iter().map(|&w| w as usize).sum()
    }

    /// The checkpoint JSON text.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self)
            .map_err(|e| Error::Optimizer(format!("cannot serialise the GA state: {e}")))
    }

    /// Parses a checkpoint; `path` names it in errors.
    pub fn from_json_str(path: &Path, text: &str) -> Result<Self> {
        if text.trim().is_empty() {
            return Err(Error::EmptyFile {
                path: path.into(),
                expected: "a GA checkpoint (JSON)".into(),
            });
        }
        let s: GaState = serde_json::from_str(text).map_err(|e| Error::Parse {
            path: path.into(),
            message: e.to_string(),
        })?;
        let fail = |m: String| {
            Err(Error::Parse {
                path: path.into(),
                message: m,
            })
        };
        if s.version != CHECKPOINT_VERSION {
            return fail(format!(
                "checkpoint version {} (this build reads version {CHECKPOINT_VERSION})",
                s.version
            ));
        }
        if let Err(e) = s.settings.validate(&s.gene_widths) {
            return fail(e.to_string());
        }
        if s.population.len() != s.settings.population_size {
            return fail(format!(
                "{} individuals, expected `population_size` = {}",
                s.population.len(),
                s.settings.population_size
            ));
        }
        let bits = s.genome_bits();
        let wrong = s
            .population
            .iter()
            .chain(s.best.as_ref())
            .position(|i| i.genome.len() != bits);
        if let Some(i) = wrong {
            return fail(format!(
                "individual {i}: genome length differs from {bits} bits"
            ));
        }
        if s.best.is_none() {
            return fail("no best individual".into());
        }
        Ok(s)
    }

    /// Loads a checkpoint file written by [`super::observer::CheckpointObserver`].
    pub fn from_checkpoint(path: &Path) -> Result<Self> {
        let text = crate::io::read_text(path)?;
        Self::from_json_str(path, &text)
    }
}

/// The random stream of the step that creates generation `generation`: ChaCha8 seeded
/// from `seed` ([`SeedableRng::seed_from_u64`]), stream number `generation`.
pub fn generation_rng(seed: u64, generation: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(generation as u64);
    rng
}

// ---------------------------------------------------------------------------------------
// Operators. Every draw takes exactly one `next_u64`, so scripted RNGs can test them.
// ---------------------------------------------------------------------------------------

/// A uniform number in [0, 1) from the 53 high bits of one `next_u64`.
pub fn unit_draw<R: RngCore + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// An index in `0..n` from one `next_u64`: ⌊x · n / 2^64⌋ (bias below n / 2^64). `n` = 0
/// gives 0.
pub fn index_draw<R: RngCore + ?Sized>(rng: &mut R, n: usize) -> usize {
    ((u128::from(rng.next_u64()) * n as u128) >> 64) as usize
}

/// Fitness as a total order: NaN ranks below everything.
fn key(f: f64) -> f64 {
    if f.is_nan() {
        f64::NEG_INFINITY
    } else {
        f
    }
}

/// Tournament selection: draws `size` indices of `fitness` (with replacement) and returns
/// the fittest; ties go to the first drawn.
pub fn tournament<R: RngCore + ?Sized>(rng: &mut R, fitness: &[f64], size: usize) -> usize {
    let n = fitness.len();
    let mut best = index_draw(rng, n);
    for _ in 1..size {
        let c = index_draw(rng, n);
        if key(fitness[c]) > key(fitness[best]) {
            best = c;
        }
    }
    best
}

/// Single-point crossover. One draw u decides: if u < `rate`, a second draw picks the cut
/// c ∈ [1, L − 1] and the children are a[..c] + b[c..] and b[..c] + a[c..]; otherwise they
/// are copies of a and b. Genomes of different lengths, or shorter than 2 bits, are copied.
pub fn crossover<R: RngCore + ?Sized>(
    rng: &mut R,
    a: &Genome,
    b: &Genome,
    rate: f64,
) -> (Genome, Genome) {
    let (mut x, mut y) = (a.clone(), b.clone());
    let len = a.len();
    if unit_draw(rng) < rate && len >= 2 && b.len() == len {
        let c = 1 + index_draw(rng, len - 1);
        x.bits_mut()[c..].copy_from_slice(&b.bits()[c..]);
        y.bits_mut()[c..].copy_from_slice(&a.bits()[c..]);
    }
    (x, y)
}

/// Bit-flip mutation: one draw per bit, in order; the bit flips when the draw is below
/// `rate`. Returns the number of flips.
pub fn mutate<R: RngCore + ?Sized>(rng: &mut R, genome: &mut Genome, rate: f64) -> usize {
    let mut flips = 0;
    for b in genome.bits_mut() {
        if unit_draw(rng) < rate {
            *b = !*b;
            flips += 1;
        }
    }
    flips
}

/// The initial population: Sobol points 1, 2, …, `n` (the origin skipped) in one
/// dimension per gene, gene j coded ⌊u_j · 2^w_j⌋.
pub fn sobol_population(widths: &[u32], n: usize) -> Result<Vec<Genome>> {
    let mut sobol = Sobol::new(widths.len()).ok_or_else(|| {
        Error::Optimizer(format!(
            "{} genes: the Sobol generator has 1 to {} dimensions",
            widths.len(),
            Sobol::MAX_DIMENSIONS
        ))
    })?;
    sobol.skip(1);
    Ok((0..n)
        .map(|_| genome_from_unit_point(widths, &sobol.next_point()))
        .collect())
}

// ---------------------------------------------------------------------------------------
// Solver
// ---------------------------------------------------------------------------------------

/// The solver: holds the state, makes one generation per [`step`](Self::step).
#[derive(Debug, Clone)]
pub struct GeneticAlgorithm {
    state: GaState,
}

impl GeneticAlgorithm {
    /// A solver for `problem`; checks the settings against the problem's genes.
    pub fn new<P: Evaluator + ?Sized>(settings: GaSettings, problem: &P) -> Result<Self> {
        let widths = problem.gene_widths();
        settings.validate(&widths)?;
        Ok(GeneticAlgorithm {
            state: GaState::empty(settings, widths),
        })
    }

    /// Continues from a saved state. The population and the best individual are evaluated
    /// again (evaluations are pure, so this restores their exact values; the count of
    /// evaluations is not changed), and an error is returned when the fitnesses differ
    /// from the saved ones: the checkpoint belongs to another problem.
    pub fn resume<P: Evaluator + ?Sized>(mut state: GaState, problem: &P) -> Result<Self> {
        let widths = problem.gene_widths();
        if widths != state.gene_widths {
            return Err(Error::Optimizer(format!(
                "checkpoint genes ({} genes, {} bits) do not match the problem ({} genes, {} bits)",
                state.gene_widths.len(),
                state.genome_bits(),
                widths.len(),
                widths.iter().map(|&w| w as usize).sum::<usize>()
            )));
        }
        state.settings.validate(&widths)?;
        let same = |a: f64, b: f64| {
            a == b || (a.is_finite() && b.is_finite() && (a - b).abs() <= 1e-9 * a.abs().max(1.0))
        };
        let genomes: Vec<&Genome> = state
            .population
            .iter()
            .chain(state.best.as_ref())
            .map(|i| &i.genome)
            .collect();
        let fresh: Vec<Evaluation> = genomes.par_iter().map(|g| problem.evaluate(g)).collect();
        let slots = state.population.iter_mut().chain(state.best.as_mut());
        for (k, (ind, e)) in slots.zip(fresh).enumerate() {
            if !same(ind.evaluation.fitness, e.fitness) {
                return Err(Error::Optimizer(format!(
                    "checkpoint individual {k}: saved fitness {} but the problem gives {}: the checkpoint belongs to another problem",
                    ind.evaluation.fitness, e.fitness
                )));
            }
            ind.evaluation = e;
        }
        Ok(GeneticAlgorithm { state })
    }

    /// The state.
    pub fn state(&self) -> &GaState {
        &self.state
    }

    /// Gives up the state.
    pub fn into_state(self) -> GaState {
        self.state
    }

    /// Builds and evaluates generation 0 from the Sobol sequence (no random numbers are
    /// drawn: the start is the same for every seed).
    pub fn init<P: Evaluator + ?Sized>(&mut self, problem: &P) -> Result<GenerationStats> {
        let s = &mut self.state;
        let genomes = sobol_population(&s.gene_widths, s.settings.population_size)?;
        let evals: Vec<Evaluation> = genomes.par_iter().map(|g| problem.evaluate(g)).collect();
        s.population = genomes
            .into_iter()
            .zip(evals)
            .map(|(genome, evaluation)| Individual { genome, evaluation })
            .collect();
        s.generation = 0;
        s.evaluations = s.population.len();
        s.stall_generations = 0;
        s.best = best_of(&s.population).cloned();
        Ok(self.stats())
    }

    /// Makes the next generation: elites, then children of tournament winners by crossover
    /// and mutation, evaluated in parallel. Draws every random number from `rng`, serially.
    pub fn step<R: RngCore + ?Sized, P: Evaluator + ?Sized>(
        &mut self,
        rng: &mut R,
        problem: &P,
    ) -> Result<GenerationStats> {
        let s = &mut self.state;
        if s.population.is_empty() {
            return Err(Error::Optimizer("step called before init".into()));
        }
        let set = &s.settings;
        let n = s.population.len();
        let fit: Vec<f64> = s.population.iter().map(|i| i.evaluation.fitness).collect();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| key(fit[b]).total_cmp(&key(fit[a])));
        let mut next: Vec<Individual> = order
            .iter()
            .take(set.elites)
            .map(|&i| s.population[i].clone())
            .collect();
        let want = n - next.len();
        let mut children: Vec<Genome> = Vec::with_capacity(want + 1);
        while children.len() < want {
            let a = tournament(rng, &fit, set.tournament_size);
            let b = tournament(rng, &fit, set.tournament_size);
            let (mut x, mut y) = crossover(
                rng,
                &s.population[a].genome,
                &s.population[b].genome,
                set.crossover_rate,
            );
            mutate(rng, &mut x, set.mutation_rate);
            mutate(rng, &mut y, set.mutation_rate);
            children.push(x);
            children.push(y);
        }
        children.truncate(want);
        let evals: Vec<Evaluation> = children.par_iter().map(|g| problem.evaluate(g)).collect();
        next.extend(
            children
                .into_iter()
                .zip(evals)
                .map(|(genome, evaluation)| Individual { genome, evaluation }),
        );
        s.population = next;
        s.generation += 1;
        s.evaluations += want;
        let candidate = best_of(&s.population);
        let improved = match (candidate, &s.best) {
            (Some(c), Some(b)) => key(c.evaluation.fitness) > key(b.evaluation.fitness),
            (Some(_), None) => true,
            _ => false,
        };
        if improved {
            s.best = candidate.cloned();
            s.stall_generations = 0;
        } else {
            s.stall_generations += 1;
        }
        Ok(self.stats())
    }

    /// Statistics of the current generation (`wall_s` = the state's elapsed time).
    fn stats(&self) -> GenerationStats {
        let s = &self.state;
        let finite: Vec<f64> = s
            .population
            .iter()
            .map(|i| i.evaluation.fitness)
            .filter(|f| f.is_finite())
            .collect();
        let mean = if finite.is_empty() {
            f64::NEG_INFINITY
        } else {
            finite.iter().sum::<f64>() / finite.len() as f64
        };
        let feasible = s
            .population
            .iter()
            .filter(|i| i.evaluation.feasible)
            .count();
        let best = s.best.as_ref().map(|b| &b.evaluation);
        GenerationStats {
            generation: s.generation,
            evaluations: s.evaluations,
            best_fitness: best.map_or(f64::NEG_INFINITY, |b| b.fitness),
            best_energy_j: best.map_or(f64::NAN, |b| b.energy_j),
            best_feasible: best.is_some_and(|b| b.feasible),
            mean_fitness: mean,
            feasible_share: feasible as f64 / s.population.len().max(1) as f64,
            wall_s: s.elapsed_s,
        }
    }

    /// Stamps the wall time on a generation's row and appends it to the history.
    fn record(&mut self, mut stats: GenerationStats, elapsed_s: f64) -> GenerationStats {
        self.state.elapsed_s = elapsed_s;
        stats.wall_s = elapsed_s;
        self.state.history.push(stats.clone());
        stats
    }
}

/// The fittest individual; ties go to the first.
fn best_of(pop: &[Individual]) -> Option<&Individual> {
    pop.iter()
        .fold(None, |best: Option<&Individual>, i| match best {
            Some(b) if key(b.evaluation.fitness) >= key(i.evaluation.fitness) => Some(b),
            _ => Some(i),
        })
}

// ---------------------------------------------------------------------------------------
// Executor
// ---------------------------------------------------------------------------------------

/// What a run returns.
#[derive(Debug, Clone)]
pub struct GaResult {
    /// The best genome seen.
    pub best_genome: Genome,
    /// It as a strategy named `ga-best` (when the problem has strategies).
    pub best_strategy: Option<Strategy>,
    /// Its evaluation.
    pub best: Evaluation,
    /// One row per generation, from generation 0 (previous sessions included).
    pub history: Vec<GenerationStats>,
    /// Last generation.
    pub generations: usize,
    /// Evaluations made (previous sessions included; resume re-evaluations not counted).
    pub evaluations: usize,
    /// Wall time of the run, previous sessions included.
    pub wall_time: Duration,
    /// Why it ended.
    pub reason: TerminationReason,
    /// The final state (e.g. to write a last checkpoint or to inspect the population).
    pub state: GaState,
}

/// Runs the GA from a fresh Sobol population until `termination`; observers see the start,
/// every generation (generation 0 included) and the finish.
pub fn run<P: Evaluator + ?Sized>(
    problem: &P,
    settings: &GaSettings,
    termination: &Termination,
    observers: &mut [&mut dyn Observer],
) -> Result<GaResult> {
    let clock = Instant::now();
    let mut ga = GeneticAlgorithm::new(settings.clone(), problem)?;
    let stats = ga.init(problem)?;
    let stats = ga.record(stats, clock.elapsed().as_secs_f64());
    for o in observers.iter_mut() {
        o.on_start(ga.state(), termination)?;
    }
    for o in observers.iter_mut() {
        o.on_generation(&stats, ga.state())?;
    }
    execute(ga, problem, termination, observers, clock, 0.0)
}

/// Continues a run from a saved state (see [`GeneticAlgorithm::resume`]). With the same
/// termination it ends exactly where the uninterrupted run would have.
pub fn resume<P: Evaluator + ?Sized>(
    problem: &P,
    state: GaState,
    termination: &Termination,
    observers: &mut [&mut dyn Observer],
) -> Result<GaResult> {
    let clock = Instant::now();
    let before_s = state.elapsed_s;
    let ga = GeneticAlgorithm::resume(state, problem)?;
    for o in observers.iter_mut() {
        o.on_start(ga.state(), termination)?;
    }
    execute(ga, problem, termination, observers, clock, before_s)
}

fn execute<P: Evaluator + ?Sized>(
    mut ga: GeneticAlgorithm,
    problem: &P,
    termination: &Termination,
    observers: &mut [&mut dyn Observer],
    clock: Instant,
    before_s: f64,
) -> Result<GaResult> {
    let reason = loop {
        if let Some(r) = termination.reason(ga.state(), clock.elapsed()) {
            break r;
        }
        let g = ga.state().generation + 1;
        let mut rng = generation_rng(ga.state().settings.seed, g);
        let stats = ga.step(&mut rng, problem)?;
        let stats = ga.record(stats, before_s + clock.elapsed().as_secs_f64());
        for o in observers.iter_mut() {
            o.on_generation(&stats, ga.state())?;
        }
    };
    let elapsed_s = before_s + clock.elapsed().as_secs_f64();
    ga.state.elapsed_s = elapsed_s;
    for o in observers.iter_mut() {
        o.on_finish(ga.state(), reason)?;
    }
    let state = ga.into_state();
    let best = state
        .best
        .clone()
        .ok_or_else(|| Error::Optimizer("no individual was evaluated".into()))?;
    Ok(GaResult {
        best_strategy: problem.strategy(&best.genome, "ga-best"),
        best_genome: best.genome,
        best: best.evaluation,
        history: state.history.clone(),
        generations: state.generation,
        evaluations: state.evaluations,
        wall_time: Duration::from_secs_f64(elapsed_s.max(0.0)),
        reason,
        state,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::encoding::{codes, PulseGenes};
    use crate::optimize::observer::CheckpointObserver;
    use std::collections::VecDeque;

    /// An RNG that returns scripted `next_u64` values and panics when they run out.
    struct ScriptedRng(VecDeque<u64>);

    impl ScriptedRng {
        fn new(v: impl IntoIterator<Item = u64>) -> Self {
            ScriptedRng(v.into_iter().collect())
        }
        fn left(&self) -> usize {
            self.0.len()
        }
    }

    impl RngCore for ScriptedRng {
        fn next_u32(&mut self) -> u32 {
            (self.next_u64() >> 32) as u32
        }
        fn next_u64(&mut self) -> u64 {
            self.0.pop_front().expect("script exhausted")
        }
        fn fill_bytes(&mut self, dest: &mut [u8]) {
            for chunk in dest.chunks_mut(8) {
                let b = self.next_u64().to_le_bytes();
                chunk.copy_from_slice(&b[..chunk.len()]);
            }
        }
        fn try_fill_bytes(&mut self, dest: &mut [u8]) -> std::result::Result<(), rand::Error> {
            self.fill_bytes(dest);
            Ok(())
        }
    }

    /// The `next_u64` that [`unit_draw`] turns into `u` (a multiple of 2^-53).
    fn u(u: f64) -> u64 {
        ((u * (1u64 << 53) as f64) as u64) << 11
    }

    /// The `next_u64` that [`index_draw`] turns into `i` of `n`.
    fn idx(i: usize, n: usize) -> u64 {
        // the middle of the i-th of n equal slices of 2^64
        (((2 * i + 1) as u128) << 64).div_euclid(2 * n as u128) as u64
    }

    #[test]
    fn scripted_draws_decode_as_intended() {
        let mut r = ScriptedRng::new([u(0.25), u(0.019_999), idx(7, 191), idx(0, 3), idx(2, 3)]);
        assert_eq!(unit_draw(&mut r), 0.25);
        assert!(unit_draw(&mut r) < 0.02);
        assert_eq!(index_draw(&mut r, 191), 7);
        assert_eq!(index_draw(&mut r, 3), 0);
        assert_eq!(index_draw(&mut r, 3), 2);
        assert_eq!(index_draw(&mut ScriptedRng::new([u64::MAX]), 5), 4);
        assert_eq!(index_draw(&mut ScriptedRng::new([0]), 5), 0);
    }

    #[test]
    fn crossover_cuts_exactly_at_the_scripted_point() {
        let a = Genome::from_bits(vec![false; 10]);
        let b = Genome::from_bits(vec![true; 10]);
        // u = 0.5 < 0.9: cross; cut index 3 of 9 → c = 4
        let mut r = ScriptedRng::new([u(0.5), idx(3, 9)]);
        let (x, y) = crossover(&mut r, &a, &b, 0.9);
        assert_eq!(x.to_string(), "0000111111");
        assert_eq!(y.to_string(), "1111000000");
        assert_eq!(r.left(), 0);
        // the extreme cuts: c = 1 and c = L − 1
        let mut r = ScriptedRng::new([u(0.0), idx(0, 9), u(0.0), idx(8, 9)]);
        assert_eq!(crossover(&mut r, &a, &b, 0.9).0.to_string(), "0111111111");
        assert_eq!(crossover(&mut r, &a, &b, 0.9).0.to_string(), "0000000001");
    }

    #[test]
    fn crossover_is_skipped_when_the_draw_is_not_below_the_rate() {
        let a = Genome::from_bits(vec![false; 8]);
        let b = Genome::from_bits(vec![true; 8]);
        let mut r = ScriptedRng::new([u(0.9)]);
        let (x, y) = crossover(&mut r, &a, &b, 0.9);
        assert_eq!((x, y), (a.clone(), b.clone()));
        // no cut was drawn
        assert_eq!(r.left(), 0);
        let mut r = ScriptedRng::new([u(0.0)]);
        assert_eq!(crossover(&mut r, &a, &b, 0.0).0, a);
    }

    #[test]
    fn mutation_flips_exactly_the_bits_drawn_below_the_rate() {
        let draws = [0.5, 0.019, 0.020_001, 0.0, 0.99, 0.021, 0.01, 0.3];
        let mut r = ScriptedRng::new(draws.iter().map(|&d| u(d)));
        let mut g = Genome::from_bits(vec![false, false, true, true, false, false, true, true]);
        let flips = mutate(&mut r, &mut g, 0.02);
        // flipped: bits 1 (0.019), 3 (0.0), 6 (0.01); 0.020001, just above the rate, is not
        assert_eq!(flips, 3);
        assert_eq!(g.to_string(), "01100001");
        assert_eq!(r.left(), 0);
    }

    #[test]
    fn tournament_keeps_the_fittest_and_the_first_of_ties() {
        let fit = [0.1, 0.9, 0.5, 0.9, f64::NAN];
        let mut r = ScriptedRng::new([idx(0, 5), idx(2, 5)]);
        assert_eq!(tournament(&mut r, &fit, 2), 2);
        let mut r = ScriptedRng::new([idx(3, 5), idx(1, 5), idx(4, 5)]);
        assert_eq!(tournament(&mut r, &fit, 3), 3);
        let mut r = ScriptedRng::new([idx(4, 5), idx(0, 5)]);
        assert_eq!(tournament(&mut r, &fit, 2), 0, "NaN ranks last");
        assert_eq!(r.left(), 0);
    }

    /// Synthetic problem: the number of bits equal to a hidden target (maximum: all).
    struct HiddenTarget {
        widths: Vec<u32>,
        target: Vec<bool>,
    }

    impl HiddenTarget {
        fn new(pulses: usize, seed: u64) -> Self {
            let enc = Encoding::time(pulses);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let target = (0..enc.genome_bits())
                .map(|_| rng.next_u32() & 1 == 1)
                .collect();
            HiddenTarget {
                widths: enc.gene_widths(),
                target,
            }
        }
    }

    impl Evaluator for HiddenTarget {
        fn gene_widths(&self) -> Vec<u32> {
            self.widths.clone()
        }
        fn evaluate(&self, g: &Genome) -> Evaluation {
            let hits = g
                .bits()
                .iter()
                .zip(&self.target)
                .filter(|(a, b)| a == b)
                .count();
            let mut e = Evaluation::from_fitness(hits as f64 / self.target.len() as f64);
            e.feasible = hits % 2 == 0;
            e
        }
    }

    #[test]
    fn initial_population_is_the_sobol_sequence_without_the_origin() {
        let enc = Encoding::time(3);
        let widths = enc.gene_widths();
        let pop = sobol_population(&widths, 5).unwrap();
        // individual 0 is Sobol point 1 = (0.5, …): δ = 16, r = b = 8, level code 4 (80 %)
        let g0 = enc.genes(&pop[0]);
        assert!(g0.iter().all(|p| *p
            == PulseGenes {
                delay: 16,
                ramp_s: 8,
                hold_s: 8,
                level: 4
            }));
        // individual 1 is point 2 = (0.75, 0.25, 0.25, …) in dimensions 1..3
        let g1 = enc.genes(&pop[1]);
        assert_eq!((g1[0].delay, g1[0].ramp_s, g1[0].hold_s), (24, 4, 4));
        // all of them against the generator itself
        let mut s = Sobol::new(widths.len()).unwrap();
        s.next_point(); // origin
        for g in &pop {
            let p = s.next_point();
            let want: Vec<u32> = p
                .iter()
                .zip(&widths)
                .map(|(&x, &w)| (x * f64::from(1u32 << w)).floor() as u32)
                .collect();
            assert_eq!(codes(&widths, g), want);
        }
        assert!(pop.iter().all(|g| g.count_ones() > 0), "no all-zero genome");
    }

    #[test]
    fn finds_the_hidden_target() {
        let p = HiddenTarget::new(4, 7); // 64 bits
        let settings = GaSettings {
            population_size: 40,
            seed: 3,
            ..GaSettings::default()
        };
        let term = Termination {
            max_generations: 300,
            stall_generations: Some(60),
            ..Termination::default()
        };
        let r = run(&p, &settings, &term, &mut []).unwrap();
        assert_eq!(r.best.fitness, 1.0, "after {} generations", r.generations);
        assert_eq!(r.best_genome.bits(), &p.target[..]);
        assert!(r.generations < 300);
        assert_eq!(r.reason, TerminationReason::Stall);
        // history: one row per generation, best never decreases, evaluations add up
        assert_eq!(r.history.len(), r.generations + 1);
        assert!(r
            .history
            .windows(2)
            .all(|w| w[1].best_fitness >= w[0].best_fitness));
        assert_eq!(r.evaluations, 40 + 38 * r.generations);
        assert!(r.best_strategy.is_none());
    }

    #[test]
    fn zero_generations_and_stop_flag_and_wall_time_end_after_the_start() {
        let p = HiddenTarget::new(1, 1);
        let s = GaSettings {
            population_size: 6,
            ..GaSettings::default()
        };
        let r = run(
            &p,
            &s,
            &Termination {
                max_generations: 0,
                ..Termination::default()
            },
            &mut [],
        )
        .unwrap();
        assert_eq!(
            (r.generations, r.reason),
            (0, TerminationReason::MaxGenerations)
        );
        let stop = Arc::new(AtomicBool::new(true));
        let r = run(
            &p,
            &s,
            &Termination {
                stop: Some(stop),
                ..Termination::default()
            },
            &mut [],
        )
        .unwrap();
        assert_eq!((r.generations, r.reason), (0, TerminationReason::Stopped));
        let r = run(
            &p,
            &s,
            &Termination {
                wall_time: Some(Duration::ZERO),
                ..Termination::default()
            },
            &mut [],
        )
        .unwrap();
        assert_eq!((r.generations, r.reason), (0, TerminationReason::WallTime));
        assert_eq!(r.evaluations, 6);
    }

    /// Sets a stop flag when a generation is reached (a Ctrl-C at a known moment).
    struct StopAt(usize, Arc<AtomicBool>);

    impl Observer for StopAt {
        fn on_generation(&mut self, s: &GenerationStats, _: &GaState) -> Result<()> {
            if s.generation == self.0 {
                self.1.store(true, Ordering::SeqCst);
            }
            Ok(())
        }
    }

    fn without_wall(h: &[GenerationStats]) -> Vec<GenerationStats> {
        h.iter()
            .map(|s| GenerationStats {
                wall_s: 0.0,
                ..s.clone()
            })
            .collect()
    }

    #[test]
    fn checkpoint_and_resume_equal_an_uninterrupted_run() {
        let p = HiddenTarget::new(6, 11); // 96 bits: not solved in 12 generations
        let settings = GaSettings {
            population_size: 20,
            tournament_size: 3,
            seed: 42,
            ..GaSettings::default()
        };
        let full_term = Termination {
            max_generations: 12,
            ..Termination::default()
        };
        let full = run(&p, &settings, &full_term, &mut []).unwrap();
        assert!(full.best.fitness < 1.0);

        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ga.json");
        let stop = Arc::new(AtomicBool::new(false));
        let mut ck = CheckpointObserver::new(&path, 3);
        let mut stopper = StopAt(5, stop.clone());
        let first = run(
            &p,
            &settings,
            &Termination {
                stop: Some(stop),
                ..full_term.clone()
            },
            &mut [&mut stopper, &mut ck],
        )
        .unwrap();
        assert_eq!(
            (first.generations, first.reason),
            (5, TerminationReason::Stopped)
        );

        let state = GaState::from_checkpoint(&path).unwrap();
        assert_eq!(state.generation, 5);
        assert_eq!(state.history.len(), 6);
        let resumed = resume(&p, state, &full_term, &mut []).unwrap();
        assert_eq!(resumed.reason, TerminationReason::MaxGenerations);
        assert_eq!(resumed.best_genome, full.best_genome);
        assert_eq!(resumed.best, full.best);
        assert_eq!(resumed.generations, full.generations);
        assert_eq!(resumed.evaluations, full.evaluations);
        assert_eq!(resumed.state.population, full.state.population);
        assert_eq!(without_wall(&resumed.history), without_wall(&full.history));
        // and a run that was not resumed at the right place would differ
        let other = run(
            &p,
            &GaSettings {
                seed: 43,
                ..settings
            },
            &full_term,
            &mut [],
        )
        .unwrap();
        assert_ne!(other.state.population, full.state.population);
    }

    #[test]
    fn non_finite_numbers_survive_a_checkpoint() {
        let p = HiddenTarget::new(1, 1);
        let s = GaSettings {
            population_size: 4,
            ..GaSettings::default()
        };
        let term = Termination {
            max_generations: 1,
            ..Termination::default()
        };
        let mut st = run(&p, &s, &term, &mut []).unwrap().state;
        st.population[0].evaluation.fitness = f64::NEG_INFINITY;
        st.population[1].evaluation.energy_j = f64::NAN;
        st.history[0].mean_fitness = f64::INFINITY;
        let text = st.to_json().unwrap();
        assert!(
            text.contains("\"-inf\"") && text.contains("\"NaN\""),
            "{text}"
        );
        let back = GaState::from_json_str(Path::new("ck.json"), &text).unwrap();
        assert_eq!(back.population[0].evaluation.fitness, f64::NEG_INFINITY);
        assert!(back.population[1].evaluation.energy_j.is_nan());
        assert_eq!(back.history[0].mean_fitness, f64::INFINITY);
        let bad = text.replacen("\"-inf\"", "\"lots\"", 1);
        let err = GaState::from_json_str(Path::new("ck.json"), &bad).unwrap_err();
        assert!(err.to_string().starts_with("ck.json: "), "{err}");
    }

    #[test]
    fn resume_rejects_a_checkpoint_of_another_problem() {
        let p = HiddenTarget::new(2, 1);
        let q = HiddenTarget::new(2, 2);
        let s = GaSettings {
            population_size: 8,
            ..GaSettings::default()
        };
        let r = run(
            &p,
            &s,
            &Termination {
                max_generations: 1,
                ..Termination::default()
            },
            &mut [],
        )
        .unwrap();
        let err = GeneticAlgorithm::resume(r.state.clone(), &q)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("the checkpoint belongs to another problem"),
            "{err}"
        );
        let err = GeneticAlgorithm::resume(r.state, &HiddenTarget::new(3, 1))
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "optimiser: checkpoint genes (8 genes, 32 bits) do not match the problem (12 genes, 48 bits)"
        );
    }

    #[test]
    fn checkpoint_text_is_checked() {
        let path = Path::new("ck.json");
        let err = GaState::from_json_str(path, " ").unwrap_err().to_string();
        assert_eq!(
            err,
            "ck.json: the file is empty (expected a GA checkpoint (JSON))"
        );
        let p = HiddenTarget::new(1, 1);
        let s = GaSettings {
            population_size: 4,
            ..GaSettings::default()
        };
        let r = run(
            &p,
            &s,
            &Termination {
                max_generations: 1,
                ..Termination::default()
            },
            &mut [],
        )
        .unwrap();
        let mut st = r.state;
        st.version = 99;
        let err = GaState::from_json_str(path, &st.to_json().unwrap())
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "ck.json: checkpoint version 99 (this build reads version 1)"
        );
        st.version = CHECKPOINT_VERSION;
        st.population.pop();
        let err = GaState::from_json_str(path, &st.to_json().unwrap())
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "ck.json: 3 individuals, expected `population_size` = 4"
        );
    }

    #[test]
    fn settings_are_validated() {
        let w = [5, 4, 4, 3];
        let check = |s: GaSettings, w: &[u32]| s.validate(w).unwrap_err().to_string();
        let d = GaSettings::default;
        assert_eq!(
            check(
                GaSettings {
                    population_size: 1,
                    ..d()
                },
                &w
            ),
            "optimiser: `population_size` = 1: expected at least 2"
        );
        assert_eq!(
            check(
                GaSettings {
                    population_size: 4,
                    elites: 4,
                    ..d()
                },
                &w
            ),
            "optimiser: `elites` = 4: expected fewer than `population_size` = 4"
        );
        assert_eq!(
            check(
                GaSettings {
                    tournament_size: 0,
                    ..d()
                },
                &w
            ),
            "optimiser: `tournament_size` = 0: expected at least 1"
        );
        assert_eq!(
            check(
                GaSettings {
                    crossover_rate: 1.5,
                    ..d()
                },
                &w
            ),
            "optimiser: `crossover_rate` = 1.5: expected a probability in [0, 1]"
        );
        assert_eq!(
            check(
                GaSettings {
                    mutation_rate: f64::NAN,
                    ..d()
                },
                &w
            ),
            "optimiser: `mutation_rate` = NaN: expected a probability in [0, 1]"
        );
        assert_eq!(
            check(d(), &[]),
            "optimiser: the problem has 0 genes: expected 1 to 1024 (one Sobol dimension each)"
        );
        assert_eq!(
            check(d(), &[3, 0]),
            "optimiser: gene 1 has 0 bits: expected 1 to 32"
        );
        assert_eq!(
            check(d(), &[1]),
            "optimiser: the genome has 1 bit: expected at least 2 for a crossover point"
        );
        assert!(d().validate(&w).is_ok());
    }

    fn fs() -> FitnessSettings {
        FitnessSettings {
            lap_distance_m: 1000.0,
            current_limit_a: 50.0,
            reference_km_per_kwh: 100.0,
            gamma_current: 10.0,
            gamma_distance: 10.0,
        }
    }

    #[test]
    fn penalties_are_zero_for_feasible_runs() {
        // 1000 m for 36 kJ = 100 km/kWh: e = 1
        let t = fitness(36_000.0, 1000.0, 50.0, &fs());
        assert_eq!(t.efficiency, 1.0);
        assert_eq!((t.current_penalty, t.distance_penalty), (0.0, 0.0));
        assert_eq!(t.fitness, 1.0);
        assert!(t.feasible);
        // within the twin's tolerances, and beyond the lap: still no penalty, no extra credit
        let t = fitness(18_000.0, 999.999_5, 50.0 * (1.0 + 1e-10), &fs());
        assert!(t.feasible && t.current_penalty == 0.0 && t.distance_penalty == 0.0);
        assert_eq!(fitness(36_000.0, 1200.0, 10.0, &fs()).fitness, 1.0);
    }

    #[test]
    fn penalties_grow_monotonically_with_the_violation() {
        let mut last = 0.0;
        for excess in [0.5, 1.0, 5.0, 20.0, 100.0] {
            let t = fitness(36_000.0, 1000.0, 50.0 + excess, &fs());
            assert!(!t.feasible);
            assert!(t.current_penalty > last, "{excess} A");
            assert!((t.current_penalty - 10.0 * excess / 50.0).abs() < 1e-12);
            assert_eq!(t.distance_penalty, 0.0);
            last = t.current_penalty;
        }
        let mut last = 0.0;
        for short in [0.01, 1.0, 50.0, 500.0, 1000.0] {
            let t = fitness(36_000.0, 1000.0 - short, 50.0, &fs());
            assert!(!t.feasible);
            assert!(t.distance_penalty > last, "{short} m");
            assert!((t.distance_penalty - 10.0 * short / 1000.0).abs() < 1e-12);
            last = t.distance_penalty;
        }
        // both at once add up
        let t = fitness(36_000.0, 900.0, 60.0, &fs());
        assert!((t.fitness - (0.9 - 2.0 - 1.0)).abs() < 1e-12);
    }

    #[test]
    fn degenerate_runs_get_no_efficiency_credit() {
        let t = fitness(0.0, 0.0, 0.0, &fs());
        assert_eq!((t.efficiency, t.fitness), (0.0, -10.0));
        let t = fitness(f64::NAN, 1000.0, 0.0, &fs());
        assert_eq!(t.fitness, f64::NEG_INFINITY);
        assert!(!t.feasible);
        // a short run is credited only with what it covered
        let t = fitness(3_600.0, 250.0, 10.0, &fs());
        assert!((t.efficiency - 2.5).abs() < 1e-12);
        assert!(
            t.fitness < 1.0,
            "a coast to rest must not beat the reference"
        );
    }

    fn lap_problem() -> LapProblem {
        LapProblem::new(
            presets::sem_car(),
            presets::track("sem-london-2017").unwrap(),
            Encoding::default(),
            &LapSettings::default(),
        )
        .unwrap()
    }

    #[test]
    fn lap_problem_normalises_by_the_reference() {
        let p = lap_problem();
        let reference = presets::strategy("reference").unwrap();
        let e = p.evaluate_strategy(&reference);
        assert_eq!(e.km_per_kwh, p.reference_km_per_kwh());
        // e = 1 exactly; ψ = 1 − whatever penalties the reference lap incurs
        let t = fitness(
            e.energy_j,
            e.distance_at_t_end_m,
            e.max_current_a,
            p.fitness_settings(),
        );
        assert_eq!(t.efficiency, 1.0);
        assert_eq!(e.fitness, 1.0 - t.current_penalty - t.distance_penalty);
        assert_eq!(p.fitness_settings().current_limit_a, 52.0);
        assert_eq!(p.fitness_settings().lap_distance_m, 1658.628);
        assert!(p.reference_km_per_kwh() > 150.0);
        // a genome with every pulse off stalls at the start: full distance penalty
        let off = p.evaluate(&Genome::zeros(192));
        assert_eq!(off.fitness, -100.0);
        assert_eq!(p.fitness_settings().gamma_distance, 100.0);
        assert!(!off.feasible);
        assert_eq!(
            p.strategy(&Genome::zeros(192), "ga-best").map(|s| s.name),
            Some("ga-best".into())
        );
    }

    #[test]
    fn lap_problem_rejects_bad_settings() {
        let mk = |s: LapSettings| {
            LapProblem::new(
                presets::sem_car(),
                Track::flat("flat", 100.0),
                Encoding::default(),
                &s,
            )
            .unwrap_err()
            .to_string()
        };
        assert_eq!(
            mk(LapSettings {
                current_limit_a: Some(0.0),
                ..LapSettings::default()
            }),
            "lap problem: `current_limit_a` = 0: expected a finite value > 0"
        );
        assert_eq!(
            mk(LapSettings {
                gamma_distance: -1.0,
                ..LapSettings::default()
            }),
            "lap problem: `gamma_distance` = -1: expected a finite value >= 0"
        );
        assert_eq!(
            mk(LapSettings {
                reference: Reference::KmPerKwh(f64::INFINITY),
                ..LapSettings::default()
            }),
            "lap problem: `reference_km_per_kwh` = inf: expected a finite value > 0"
        );
        assert_eq!(
            mk(LapSettings {
                reference: Reference::Strategy(Strategy::pulses(
                    "nothing",
                    crate::strategy::Index::Time,
                    vec![]
                )),
                ..LapSettings::default()
            }),
            "optimiser: reference strategy `nothing` on track `flat` gives no efficiency to normalise by (0.0 m for 0.0 J)"
        );
    }

    #[test]
    fn same_seed_same_result_on_one_and_two_threads() {
        let p = lap_problem();
        let settings = GaSettings {
            population_size: 16,
            seed: 5,
            ..GaSettings::default()
        };
        let term = Termination {
            max_generations: 3,
            ..Termination::default()
        };
        let on = |k: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(k)
                .build()
                .unwrap()
                .install(|| run(&p, &settings, &term, &mut []).unwrap())
        };
        let (a, b) = (on(1), on(2));
        assert_eq!(a.best_genome, b.best_genome);
        assert_eq!(a.best, b.best);
        assert_eq!(a.state.population, b.state.population);
        assert_eq!(without_wall(&a.history), without_wall(&b.history));
        assert_eq!(a.evaluations, 16 + 3 * 14);
        let s = a.best_strategy.unwrap();
        assert_eq!(s.name, "ga-best");
        assert_eq!(p.evaluate_strategy(&s), a.best);
    }
}
