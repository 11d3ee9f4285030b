//! The progress line on stderr: a bar on a terminal (updated every 256 steps), one line per
//! output otherwise.

use crate::io::Snapshot;
use crate::lang::diagnostics::Diagnostic;
use crate::math::Vector;
use crate::run::observer::{Ctx, Observer};
use crate::run::record::Record;
use crate::solver::Simulation;
use std::io::IsTerminal;

/// The progress line.
pub(crate) struct Progress {
    bar: Option<indicatif::ProgressBar>,
    until: f64,
    quiet: bool,
}

impl Progress {
    /// Progress towards `until` (s); a quiet one prints nothing but keeps its place among the
    /// run's observers, so that a checkpoint resumes with or without `--quiet`.
    pub(crate) fn new(until: f64, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:30} {percent:>3}% t={msg} eta {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Progress { bar, until, quiet }
    }

    fn update(&self, t: f64, steps: u64, rate: f64, err: Option<&str>, at_output: bool) {
        let err = err.map(|e| format!("  error {e}")).unwrap_or_default();
        let msg = format!("{t:.4e} s  step {steps}  {rate:.0} steps/s{err}");
        match &self.bar {
            Some(b) => {
                b.set_position((1000.0 * t / self.until).clamp(0.0, 1000.0) as u64);
                b.set_message(msg);
            }
            None if at_output && !self.quiet => eprintln!("{:5.1}%  {msg}", 100.0 * t / self.until),
            None => {}
        }
    }
}

/// The error as the progress line shows it: a percentage, or what is missing.
fn error_text(e: f64, missing: &str) -> String {
    if e.is_finite() {
        format!("{:.3}%", 100.0 * e)
    } else {
        missing.to_string()
    }
}

impl<V: Vector> Observer<V> for Progress {
    fn whole_state(&self) -> bool {
        false
    }

    fn on_step(&mut self, sim: &Simulation<V>, _record: &Record, stepping_s: f64) {
        if self.bar.is_some() && sim.steps.is_multiple_of(256) {
            self.update(sim.time, sim.steps, sim.steps as f64 / stepping_s.max(1e-9), None, false);
        }
    }

    fn on_output(&mut self, sim: &Simulation<V>, _snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let r = &cx.record;
        let rate = if r.stepping > 0.0 { sim.steps as f64 / r.stepping } else { 0.0 };
        let err = r.current.as_ref().and_then(|e| e.l2_rel).map(|v| error_text(v, r.missing));
        self.update(sim.time, sim.steps, rate, err.as_deref(), true);
        Ok(())
    }

    fn finish(&mut self, _sim: &Simulation<V>, _cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
        Ok(())
    }
}
