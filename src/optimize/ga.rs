//! Genetic algorithm for pulse-and-glide throttle plans (the published GA study of the
//! "Leto" reference car, cited in docs/model.md §9): the solver. The problem (ψ,
//! [`LapProblem`]) is in [`super::problem`], the loop in [`super::executor`], the encoding in
//! [`super::encoding`].
//!
//! # Algorithm (argmin shape)
//!
//! - problem: [`Evaluator`] (genome → [`Evaluation`]); [`LapProblem`] runs the twin.
//! - solver: [`GeneticAlgorithm`]: generation 0 is the seeded genomes, then the Sobol
//!   sequence ([`super::initial`]); [`step`](Solver::step) makes one generation: the
//!   `elites` best are copied, the rest are children of two tournament winners by
//!   single-point crossover (probability `crossover_rate`) and bit-flip mutation
//!   (probability `mutation_rate` per bit), from [`super::variation`].
//! - executor: [`run`], [`run_from`] and [`resume`] call [`super::executor`]: the loop,
//!   [`Termination`], [`Observer`]s, checkpoints.
//!
//! # Determinism
//!
//! All random numbers are drawn serially; the step that creates generation g draws from
//! ChaCha8 stream g of the key seeded by [`GaSettings::seed`]
//! ([`super::executor::generation_rng`]), so a generation's draws depend on the seed and g
//! only, never on what ran before or on the thread count. Children are evaluated in parallel
//! with rayon (`par_iter().map().collect()` keeps the order), and every reduction (best,
//! mean, ranking) is serial. The same seed gives the same result at any thread count, and a
//! resumed run continues with the same streams as an uninterrupted one. Only `wall_s` and a
//! wall-time termination depend on the clock.

use std::marker::PhantomData;
use std::time::Duration;

use rand::RngCore;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::optimize::encoding::Genome;
use crate::optimize::executor::{self, Observer, Solver, StepReport, Termination};
use crate::optimize::initial::{sobol_population, Start};
use crate::optimize::sobol::Sobol;
use crate::optimize::state::{json_f64, GenerationRow, SolverData, State};
use crate::optimize::variation::{crossover, index_draw, mutate};
use crate::strategy::Strategy;

pub use crate::optimize::executor::TerminationReason;
pub use crate::optimize::problem::{
    fitness, Evaluation, Evaluator, FitnessSettings, FitnessTerms, LapProblem, LapSettings,
    Reference,
};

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
    /// Owen-scramble the Sobol points of generation 0 with the seed (default true: seeds
    /// give independent restarts); false starts from the published unscrambled points,
    /// the same for every seed ([`super::initial`]).
    pub scramble: bool,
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
            scramble: true,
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

impl GenerationRow for GenerationStats {
    fn generation(&self) -> usize {
        self.generation
    }

    fn set_wall_s(&mut self, wall_s: f64) {
        self.wall_s = wall_s;
    }

    fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{:.3}",
            self.generation,
            self.evaluations,
            self.best_fitness,
            self.best_energy_j,
            self.mean_fitness,
            self.feasible_share,
            self.wall_s
        )
    }

    fn message(&self) -> String {
        format!(
            "best {:.0} J ({}) | feasible {:.0} %",
            self.best_energy_j,
            if self.best_feasible {
                "feasible"
            } else {
                "infeasible"
            },
            100.0 * self.feasible_share
        )
    }
}

/// Columns of the GA's history CSV (shortest round-trip numbers, `wall_s` in ms resolution).
pub const HISTORY_COLUMNS: [&str; 7] = [
    "generation",
    "evaluations",
    "best_fitness",
    "best_energy_j",
    "mean_fitness",
    "feasible_share",
    "wall_s",
];

/// The GA's part of the state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaData {
    /// The settings, seed included (the random streams follow from seed and generation).
    pub settings: GaSettings,
    /// Bit widths of the genes.
    pub gene_widths: Vec<u32>,
    /// The current population, in order.
    pub population: Vec<Individual>,
    /// The best individual seen.
    pub best: Option<Individual>,
}

/// The whole state of a GA run: what a checkpoint holds.
pub type GaState = State<GaData>;

impl GaData {
    /// Number of bits of a genome.
    pub fn genome_bits(&self) -> usize {
        self.gene_widths.iter().map(|&w| w as usize).sum()
    }
}

impl SolverData for GaData {
    type Stats = GenerationStats;
    const METHOD: &'static str = "ga";
    const WHAT: &'static str = "a GA checkpoint (JSON)";

    fn seed(&self) -> u64 {
        self.settings.seed
    }

    fn population_size(&self) -> usize {
        self.settings.population_size
    }

    fn check(&self) -> std::result::Result<(), String> {
        self.settings
            .validate(&self.gene_widths)
            .map_err(|e| e.to_string())?;
        if self.population.len() != self.settings.population_size {
            return Err(format!(
                "{} individuals, expected `population_size` = {}",
                self.population.len(),
                self.settings.population_size
            ));
        }
        let bits = self.genome_bits();
        let wrong = self
            .population
            .iter()
            .chain(self.best.as_ref())
            .position(|i| i.genome.len() != bits);
        if let Some(i) = wrong {
            return Err(format!(
                "individual {i}: genome length differs from {bits} bits"
            ));
        }
        if self.best.is_none() {
            return Err("no best individual".into());
        }
        Ok(())
    }

    fn history_header(&self) -> String {
        HISTORY_COLUMNS.join(",")
    }
}

// ---------------------------------------------------------------------------------------
// Selection
// ---------------------------------------------------------------------------------------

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

/// The fittest individual; ties go to the first.
fn best_of(pop: &[Individual]) -> Option<&Individual> {
    pop.iter()
        .fold(None, |best: Option<&Individual>, i| match best {
            Some(b) if key(b.evaluation.fitness) >= key(i.evaluation.fitness) => Some(b),
            _ => Some(i),
        })
}

/// Evaluates genomes in parallel, in order.
fn evaluate_all<P: Evaluator + ?Sized>(problem: &P, genomes: Vec<Genome>) -> Vec<Individual> {
    let evals: Vec<Evaluation> = genomes.par_iter().map(|g| problem.evaluate(g)).collect();
    genomes
        .into_iter()
        .zip(evals)
        .map(|(genome, evaluation)| Individual { genome, evaluation })
        .collect()
}

// ---------------------------------------------------------------------------------------
// Solver
// ---------------------------------------------------------------------------------------

/// The solver: its settings, and how a generation follows the last. The state (population,
/// best) is the executor's [`GaState`].
#[derive(Debug, Clone)]
pub struct GeneticAlgorithm<P: ?Sized> {
    settings: GaSettings,
    problem: PhantomData<fn(&P)>,
}

impl<P: Evaluator + ?Sized> GeneticAlgorithm<P> {
    /// A solver with `settings` (checked against the problem in [`Solver::init`]).
    pub fn new(settings: GaSettings) -> Self {
        GeneticAlgorithm {
            settings,
            problem: PhantomData,
        }
    }
}

/// The genes of `initial` genomes must match the problem, and there may be no more of them
/// than the population.
pub(crate) fn check_initial<G>(
    initial: &[G],
    population_size: usize,
    wrong_len: impl Fn(&G) -> Option<String>,
) -> Result<()> {
    if initial.len() > population_size {
        return Err(Error::Optimizer(format!(
            "{} initial genomes for a population of {population_size}",
            initial.len()
        )));
    }
    if let Some((i, m)) = initial
        .iter()
        .enumerate()
        .find_map(|(i, g)| wrong_len(g).map(|m| (i, m)))
    {
        return Err(Error::Optimizer(format!("initial genome {i}: {m}")));
    }
    Ok(())
}

impl<P: Evaluator + ?Sized> Solver for GeneticAlgorithm<P> {
    type Problem = P;
    type Data = GaData;
    type Genome = Genome;

    fn init(&self, problem: &P, initial: &[Genome]) -> Result<GaState> {
        let widths = problem.gene_widths();
        self.settings.validate(&widths)?;
        let bits: usize = widths.iter().map(|&w| w as usize).sum();
        check_initial(initial, self.settings.population_size, |g| {
            (g.len() != bits).then(|| format!("{} bits, the problem has {bits}", g.len()))
        })?;
        let mut genomes = initial.to_vec();
        genomes.extend(sobol_population(
            &widths,
            self.settings.population_size - initial.len(),
            Start::new(self.settings.scramble, self.settings.seed),
        )?);
        let population = evaluate_all(problem, genomes);
        let best = best_of(&population).cloned();
        let mut state = State::new(GaData {
            settings: self.settings.clone(),
            gene_widths: widths,
            population,
            best,
        });
        state.evaluations = state.data.population.len();
        Ok(state)
    }

    /// The population and the best individual are evaluated again (evaluations are pure, so
    /// this restores their exact values; the count of evaluations is not changed), and an
    /// error is returned when the fitnesses differ from the saved ones: the checkpoint
    /// belongs to another problem.
    fn restore(&self, problem: &P, state: &mut GaState) -> Result<()> {
        let widths = problem.gene_widths();
        let d = &mut state.data;
        if widths != d.gene_widths {
            return Err(Error::Optimizer(format!(
                "checkpoint genes ({} genes, {} bits) do not match the problem ({} genes, {} bits)",
                d.gene_widths.len(),
                d.genome_bits(),
                widths.len(),
                widths.iter().map(|&w| w as usize).sum::<usize>()
            )));
        }
        d.settings.validate(&widths)?;
        let same = |a: f64, b: f64| {
            a == b || (a.is_finite() && b.is_finite() && (a - b).abs() <= 1e-9 * a.abs().max(1.0))
        };
        let genomes: Vec<&Genome> = d
            .population
            .iter()
            .chain(d.best.as_ref())
            .map(|i| &i.genome)
            .collect();
        let fresh: Vec<Evaluation> = genomes.par_iter().map(|g| problem.evaluate(g)).collect();
        let slots = d.population.iter_mut().chain(d.best.as_mut());
        for (k, (ind, e)) in slots.zip(fresh).enumerate() {
            if !same(ind.evaluation.fitness, e.fitness) {
                return Err(Error::Optimizer(format!(
                    "checkpoint individual {k}: saved fitness {} but the problem gives {}: the checkpoint belongs to another problem",
                    ind.evaluation.fitness, e.fitness
                )));
            }
            ind.evaluation = e;
        }
        Ok(())
    }

    /// Elites, then children of tournament winners by crossover and mutation, evaluated in
    /// parallel.
    fn step(&self, problem: &P, state: &mut GaState, rng: &mut ChaCha8Rng) -> Result<StepReport> {
        let d = &mut state.data;
        if d.population.is_empty() {
            return Err(Error::Optimizer("step called before init".into()));
        }
        let set = &d.settings;
        let n = d.population.len();
        let fit: Vec<f64> = d.population.iter().map(|i| i.evaluation.fitness).collect();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| key(fit[b]).total_cmp(&key(fit[a])));
        let mut next: Vec<Individual> = order
            .iter()
            .take(set.elites)
            .map(|&i| d.population[i].clone())
            .collect();
        let want = n - next.len();
        let mut children: Vec<Genome> = Vec::with_capacity(want + 1);
        while children.len() < want {
            let a = tournament(rng, &fit, set.tournament_size);
            let b = tournament(rng, &fit, set.tournament_size);
            let (mut x, mut y) = crossover(
                rng,
                &d.population[a].genome,
                &d.population[b].genome,
                set.crossover_rate,
            );
            mutate(rng, &mut x, set.mutation_rate);
            mutate(rng, &mut y, set.mutation_rate);
            children.push(x);
            children.push(y);
        }
        children.truncate(want);
        next.extend(evaluate_all(problem, children));
        d.population = next;
        let candidate = best_of(&d.population);
        let improved = match (candidate, &d.best) {
            (Some(c), Some(b)) => key(c.evaluation.fitness) > key(b.evaluation.fitness),
            (Some(_), None) => true,
            _ => false,
        };
        if improved {
            d.best = candidate.cloned();
        }
        Ok(StepReport {
            evaluations: want,
            improved,
        })
    }

    fn stats(&self, s: &GaState) -> GenerationStats {
        let pop = &s.data.population;
        let finite: Vec<f64> = pop
            .iter()
            .map(|i| i.evaluation.fitness)
            .filter(|f| f.is_finite())
            .collect();
        let mean = if finite.is_empty() {
            f64::NEG_INFINITY
        } else {
            finite.iter().sum::<f64>() / finite.len() as f64
        };
        let feasible = pop.iter().filter(|i| i.evaluation.feasible).count();
        let best = s.data.best.as_ref().map(|b| &b.evaluation);
        GenerationStats {
            generation: s.generation,
            evaluations: s.evaluations,
            best_fitness: best.map_or(f64::NEG_INFINITY, |b| b.fitness),
            best_energy_j: best.map_or(f64::NAN, |b| b.energy_j),
            best_feasible: best.is_some_and(|b| b.feasible),
            mean_fitness: mean,
            feasible_share: feasible as f64 / pop.len().max(1) as f64,
            wall_s: s.elapsed_s,
        }
    }
}

// ---------------------------------------------------------------------------------------
// Runs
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
    run_from(problem, settings, &[], termination, observers)
}

/// [`run`] with `initial` genomes in generation 0, in order, before the Sobol points (at
/// most `population_size` of them, each of the problem's length).
pub fn run_from<P: Evaluator + ?Sized>(
    problem: &P,
    settings: &GaSettings,
    initial: &[Genome],
    termination: &Termination,
    observers: &mut [&mut dyn Observer],
) -> Result<GaResult> {
    let solver = GeneticAlgorithm::<P>::new(settings.clone());
    let outcome = executor::run(&solver, problem, initial, termination, observers)?;
    result(problem, outcome)
}

/// Continues a run from a saved state (see [`Solver::restore`]). With the same termination
/// it ends exactly where the uninterrupted run would have.
pub fn resume<P: Evaluator + ?Sized>(
    problem: &P,
    state: GaState,
    termination: &Termination,
    observers: &mut [&mut dyn Observer],
) -> Result<GaResult> {
    let solver = GeneticAlgorithm::<P>::new(state.data.settings.clone());
    let outcome = executor::resume(&solver, problem, state, termination, observers)?;
    result(problem, outcome)
}

fn result<P: Evaluator + ?Sized>(
    problem: &P,
    outcome: executor::Outcome<GaData>,
) -> Result<GaResult> {
    let state = outcome.state;
    let best = state
        .data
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
        wall_time: outcome.wall_time,
        reason: outcome.reason,
        state,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::problem::tests::lap_problem;
    use crate::optimize::testing::{ga_run, idx, without_wall, HiddenTarget, ScriptedRng};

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
    fn initial_genomes_go_first_into_generation_0_and_sobol_fills_the_rest() {
        let p = HiddenTarget::new(2, 5);
        let settings = GaSettings {
            population_size: 6,
            seed: 4,
            ..GaSettings::default()
        };
        let term = Termination {
            max_generations: 0,
            ..Termination::default()
        };
        let target = Genome::from_bits(p.target.clone());
        let zeros = Genome::zeros(32);
        let r = run_from(
            &p,
            &settings,
            &[target.clone(), zeros.clone()],
            &term,
            &mut [],
        )
        .unwrap();
        let pop = &r.state.data.population;
        assert_eq!(
            (pop[0].genome.clone(), pop[1].genome.clone()),
            (target, zeros)
        );
        assert_eq!(pop[0].evaluation.fitness, 1.0);
        assert_eq!(r.best_genome.bits(), &p.target[..]);
        let sobol = sobol_population(&p.widths, 4, Start::new(settings.scramble, 4)).unwrap();
        let rest: Vec<Genome> = pop[2..].iter().map(|i| i.genome.clone()).collect();
        assert_eq!(rest, sobol);
        assert_eq!(r.evaluations, 6);
        let err = |initial: &[Genome]| {
            run_from(&p, &settings, initial, &term, &mut [])
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            err(&vec![Genome::zeros(32); 7]),
            "optimiser: 7 initial genomes for a population of 6"
        );
        assert_eq!(
            err(&[Genome::zeros(32), Genome::zeros(31)]),
            "optimiser: initial genome 1: 31 bits, the problem has 32"
        );
    }

    #[test]
    fn resume_rejects_a_checkpoint_of_another_problem() {
        let p = HiddenTarget::new(2, 1);
        let q = HiddenTarget::new(2, 2);
        let r = ga_run(&p, 8, 1);
        let term = Termination {
            max_generations: 2,
            ..Termination::default()
        };
        let err = resume(&q, r.state.clone(), &term, &mut [])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("the checkpoint belongs to another problem"),
            "{err}"
        );
        let err = resume(&HiddenTarget::new(3, 1), r.state, &term, &mut [])
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "optimiser: checkpoint genes (8 genes, 32 bits) do not match the problem (12 genes, 48 bits)"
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
        assert_eq!(a.state.data.population, b.state.data.population);
        assert_eq!(without_wall(&a.history), without_wall(&b.history));
        assert_eq!(a.evaluations, 16 + 3 * 14);
        let s = a.best_strategy.unwrap();
        assert_eq!(s.name, "ga-best");
        assert_eq!(p.evaluate_strategy(&s), a.best);
    }
}
