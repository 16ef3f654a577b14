//! Optimisers, in the argmin shape: problem, solver, executor, state and observers kept
//! apart, with no import circle (observers see only the state and the executor).
//!
//! - [`problem`]: what is optimised. [`problem::Evaluator`] (genome → fitness, the GA's);
//!   [`problem::LapProblem`] runs the twin over a lap.
//! - [`state`]: the state of a run (what a checkpoint holds) and [`state::RunView`], the
//!   observers' view of it.
//! - [`executor`]: the loop of every solver: [`executor::run`], [`executor::resume`],
//!   termination, Ctrl-C flag, seed rules, observers.
//! - [`ga`]: the genetic algorithm of the published study for pulse-and-glide plans.
//! - [`nsga2`]: NSGA-II for problems with several objectives
//!   ([`problem::MultiObjective`]); Pareto ranking in [`sorting`]; front quality (hypervolume,
//!   IGD, knee) in [`metrics`]; the ZDT and DTLZ2 problems with analytic fronts in
//!   [`test_problems`]; the lap with objectives (energy, lap time, peak current) in
//!   [`lap_pareto`].
//! - [`initial`]: generation 0 from the Sobol sequence ([`sobol`]).
//! - [`variation`]: crossover and mutation operators and the random draws.
//! - [`encoding`]: the plans as bit strings.
//! - [`observer`]: progress bar, history CSV and checkpoints of a run.

pub mod bus_pareto;
pub mod dp;
pub mod encoding;
pub mod executor;
pub mod ga;
pub mod initial;
pub mod lap_pareto;
pub mod metrics;
pub mod nsga2;
pub mod observer;
pub mod planner;
pub mod problem;
pub mod project;
pub mod sobol;
pub mod sorting;
pub mod state;
pub mod test_problems;
pub mod variation;

#[cfg(test)]
pub(crate) mod testing;
