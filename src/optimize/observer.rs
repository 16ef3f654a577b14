//! Observers of an optimiser run: progress bar, history CSV, checkpoints.
//!
//! The optimiser never prints or writes files; it calls the [`Observer`]s given to
//! [`super::ga::run`] at the start, after every generation and at the finish. Every method
//! has a no-op default, and an error from an observer stops the run with that error.

use std::io::Write;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::error::{Error, Result};
use crate::optimize::ga::{GaState, GenerationStats, Termination, TerminationReason};

/// Receives the events of a run.
pub trait Observer {
    /// Once, after the initial population (or the resumed state) is ready.
    fn on_start(&mut self, _state: &GaState, _termination: &Termination) -> Result<()> {
        Ok(())
    }
    /// After every generation, the initial one (generation 0) included.
    fn on_generation(&mut self, _stats: &GenerationStats, _state: &GaState) -> Result<()> {
        Ok(())
    }
    /// Once, when the run ends.
    fn on_finish(&mut self, _state: &GaState, _reason: TerminationReason) -> Result<()> {
        Ok(())
    }
}

/// A progress bar on stderr (indicatif): generation, best energy, feasible share, ETA.
#[derive(Debug)]
pub struct ProgressObserver {
    bar: ProgressBar,
}

impl ProgressObserver {
    /// A bar on stderr, or a hidden one when `enabled` is false (e.g. `--quiet`, or stderr
    /// not a terminal).
    pub fn new(enabled: bool) -> Self {
        let target = if enabled {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        Self::with_draw_target(target)
    }

    /// A bar drawn to `target`.
    pub fn with_draw_target(target: ProgressDrawTarget) -> Self {
        let bar = ProgressBar::with_draw_target(Some(0), target);
        let style = ProgressStyle::with_template(
            "gen {pos}/{len} [{bar:30}] {msg} | {elapsed_precise} ETA {eta_precise}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
        bar.set_style(style);
        ProgressObserver { bar }
    }

    /// The current message (for tests and front-ends).
    pub fn message(&self) -> String {
        self.bar.message()
    }
}

fn message(stats: &GenerationStats) -> String {
    format!(
        "best {:.0} J ({}) fitness {:.4} | feasible {:.0} %",
        stats.best_energy_j,
        if stats.best_feasible {
            "feasible"
        } else {
            "infeasible"
        },
        stats.best_fitness,
        100.0 * stats.feasible_share
    )
}

impl Observer for ProgressObserver {
    fn on_start(&mut self, state: &GaState, termination: &Termination) -> Result<()> {
        self.bar.set_length(termination.max_generations as u64);
        self.bar.set_position(state.generation as u64);
        self.bar.reset_eta();
        if let Some(last) = state.history.last() {
            self.bar.set_message(message(last));
        }
        Ok(())
    }

    fn on_generation(&mut self, stats: &GenerationStats, _state: &GaState) -> Result<()> {
        self.bar.set_position(stats.generation as u64);
        self.bar.set_message(message(stats));
        Ok(())
    }

    fn on_finish(&mut self, _state: &GaState, reason: TerminationReason) -> Result<()> {
        let why = match reason {
            TerminationReason::Stopped => "stopped",
            TerminationReason::MaxGenerations => "done",
            TerminationReason::Stall => "stalled",
            TerminationReason::WallTime => "wall time",
        };
        let msg = format!("{} ({why})", self.bar.message());
        self.bar.abandon_with_message(msg);
        Ok(())
    }
}

/// Columns of the history CSV.
pub const HISTORY_COLUMNS: [&str; 7] = [
    "generation",
    "evaluations",
    "best_fitness",
    "best_energy_j",
    "mean_fitness",
    "feasible_share",
    "wall_s",
];

/// Writes the history as CSV (header, then one row per generation; shortest round-trip
/// numbers, `wall_s` in ms resolution).
pub fn write_history_csv<W: Write>(mut w: W, history: &[GenerationStats]) -> std::io::Result<()> {
    writeln!(w, "{}", HISTORY_COLUMNS.join(","))?;
    for s in history {
        writeln!(
            w,
            "{},{},{},{},{},{},{:.3}",
            s.generation,
            s.evaluations,
            s.best_fitness,
            s.best_energy_j,
            s.mean_fitness,
            s.feasible_share,
            s.wall_s
        )?;
    }
    Ok(())
}

/// Writes the history CSV atomically (`crate::io::write_atomic`) every `every` generations
/// and at the finish. It writes the state's whole history, so a resumed run rewrites the
/// rows of the earlier session too.
#[derive(Debug, Clone)]
pub struct HistoryObserver {
    path: PathBuf,
    every: usize,
}

impl HistoryObserver {
    /// Writes to `path` every `every` generations (0: only at the finish).
    pub fn new(path: impl Into<PathBuf>, every: usize) -> Self {
        HistoryObserver {
            path: path.into(),
            every,
        }
    }

    fn write(&self, state: &GaState) -> Result<()> {
        let mut buf = Vec::new();
        write_history_csv(&mut buf, &state.history).map_err(|source| Error::Io {
            path: self.path.clone(),
            source,
        })?;
        crate::io::write_atomic(&self.path, &buf)
    }
}

impl Observer for HistoryObserver {
    fn on_generation(&mut self, stats: &GenerationStats, state: &GaState) -> Result<()> {
        if self.every > 0 && stats.generation % self.every == 0 {
            self.write(state)?;
        }
        Ok(())
    }

    fn on_finish(&mut self, state: &GaState, _reason: TerminationReason) -> Result<()> {
        self.write(state)
    }
}

/// Writes the whole [`GaState`] as JSON atomically every `every` generations and at the
/// finish; [`GaState::from_checkpoint`] reads it back and [`super::ga::resume`] continues.
#[derive(Debug, Clone)]
pub struct CheckpointObserver {
    path: PathBuf,
    every: usize,
}

impl CheckpointObserver {
    /// Writes to `path` every `every` generations (0: only at the finish).
    pub fn new(path: impl AsRef<Path>, every: usize) -> Self {
        CheckpointObserver {
            path: path.as_ref().to_path_buf(),
            every,
        }
    }

    fn write(&self, state: &GaState) -> Result<()> {
        crate::io::write_atomic(&self.path, state.to_json()?.as_bytes())
    }
}

impl Observer for CheckpointObserver {
    fn on_generation(&mut self, stats: &GenerationStats, state: &GaState) -> Result<()> {
        if self.every > 0 && stats.generation % self.every == 0 {
            self.write(state)?;
        }
        Ok(())
    }

    fn on_finish(&mut self, state: &GaState, _reason: TerminationReason) -> Result<()> {
        self.write(state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::encoding::Genome;
    use crate::optimize::ga::{run, Evaluation, Evaluator, GaSettings};

    /// Fitness = share of ones.
    struct Ones;

    impl Evaluator for Ones {
        fn gene_widths(&self) -> Vec<u32> {
            vec![8, 8]
        }
        fn evaluate(&self, g: &Genome) -> Evaluation {
            let mut e = Evaluation::from_fitness(g.count_ones() as f64 / 16.0);
            e.energy_j = 100.0 - g.count_ones() as f64;
            e
        }
    }

    /// Records what it saw of the history file at every generation.
    struct Peek(PathBuf, Vec<usize>);

    impl Observer for Peek {
        fn on_generation(&mut self, _: &GenerationStats, _: &GaState) -> Result<()> {
            let rows = std::fs::read_to_string(&self.0)
                .map(|t| t.lines().count())
                .unwrap_or(0);
            self.1.push(rows);
            Ok(())
        }
    }

    fn settings() -> GaSettings {
        GaSettings {
            population_size: 6,
            ..GaSettings::default()
        }
    }

    fn term(g: usize) -> Termination {
        Termination {
            max_generations: g,
            ..Termination::default()
        }
    }

    #[test]
    fn history_csv_is_refreshed_periodically_and_written_at_the_end() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out/history.csv");
        let mut h = HistoryObserver::new(&path, 2);
        let mut peek = Peek(path.clone(), Vec::new());
        let r = run(&Ones, &settings(), &term(5), &mut [&mut h, &mut peek]).unwrap();
        // lines in the file after generations 0..=5: header + rows written at 0, 2, 4
        assert_eq!(peek.1, vec![2, 2, 4, 4, 6, 6]);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "generation,evaluations,best_fitness,best_energy_j,mean_fitness,feasible_share,wall_s"
        );
        assert_eq!(lines.len(), 7);
        let last: Vec<&str> = lines[6].split(',').collect();
        assert_eq!(last[0], "5");
        assert_eq!(last[1], (6 + 5 * 4).to_string());
        assert_eq!(last[2].parse::<f64>().unwrap(), r.best.fitness);
        assert_eq!(last[3].parse::<f64>().unwrap(), r.best.energy_j);
        assert_eq!(last[5], "1");
        // no temporary file left behind
        let names: Vec<_> = std::fs::read_dir(dir.path().join("out"))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("history.csv")]);
    }

    #[test]
    fn checkpoint_is_written_every_n_generations_and_at_the_end() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ga.json");
        let mut c = CheckpointObserver::new(&path, 3);
        let mut seen = Vec::new();
        struct Gen<'a>(&'a Path, &'a mut Vec<Option<usize>>);
        impl Observer for Gen<'_> {
            fn on_generation(&mut self, _: &GenerationStats, _: &GaState) -> Result<()> {
                self.1
                    .push(GaState::from_checkpoint(self.0).ok().map(|s| s.generation));
                Ok(())
            }
        }
        let mut g = Gen(&path, &mut seen);
        run(&Ones, &settings(), &term(4), &mut [&mut c, &mut g]).unwrap();
        assert_eq!(seen, vec![Some(0), Some(0), Some(0), Some(3), Some(3)]);
        let st = GaState::from_checkpoint(&path).unwrap();
        assert_eq!(st.generation, 4);
        assert_eq!(st.population.len(), 6);
        assert_eq!(st.history.len(), 5);
    }

    #[test]
    fn progress_bar_reports_generation_best_energy_and_feasible_share() {
        let mut p = ProgressObserver::new(false);
        run(&Ones, &settings(), &term(3), &mut [&mut p]).unwrap();
        let m = p.message();
        assert!(m.starts_with("best "), "{m}");
        assert!(m.contains("J (feasible)"), "{m}");
        assert!(m.contains("feasible 100 %"), "{m}");
        assert!(m.ends_with("(done)"), "{m}");
        assert_eq!(p.bar.position(), 3);
        assert_eq!(p.bar.length(), Some(3));
    }

    #[test]
    fn history_csv_goes_to_any_writer() {
        let rows = [GenerationStats {
            generation: 0,
            evaluations: 10,
            best_fitness: 1.25,
            best_energy_j: 20000.5,
            best_feasible: true,
            mean_fitness: -0.5,
            feasible_share: 0.3,
            wall_s: 0.12345,
        }];
        let mut out = Vec::new();
        write_history_csv(&mut out, &rows).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "generation,evaluations,best_fitness,best_energy_j,mean_fitness,feasible_share,wall_s\n0,10,1.25,20000.5,-0.5,0.3,0.123\n"
        );
    }

    #[test]
    fn write_errors_stop_the_run() {
        let dir = tempfile::tempdir().unwrap();
        // a directory where the file should be
        let path = dir.path().join("taken");
        std::fs::create_dir(&path).unwrap();
        let mut h = HistoryObserver::new(&path, 1);
        let err = run(&Ones, &settings(), &term(2), &mut [&mut h]).unwrap_err();
        assert!(matches!(err, Error::Io { .. }), "{err}");
    }
}
