//! `error.svg`: the run's error against the exact answer, against simulated and wall time.

use crate::io::{plot, Snapshot};
use crate::lang::diagnostics::Diagnostic;
use crate::math::Vector;
use crate::run::observer::{output_error, Ctx, Observer};
use crate::solver::Simulation;

/// The error plot, drawn once at the end from the report's error series.
pub(crate) struct ErrorPlot {
    /// The error is the Laplace pressure's, not a flow's.
    pub(crate) laplace: bool,
}

impl<V: Vector> Observer<V> for ErrorPlot {
    fn whole_state(&self) -> bool {
        false
    }

    fn on_output(&mut self, _sim: &Simulation<V>, _snap: &Snapshot, _cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        Ok(())
    }

    fn finish(&mut self, _sim: &Simulation<V>, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let errors = &cx.record.errors;
        if errors.is_empty() {
            return Ok(());
        }
        let path = cx.out.join("error.svg");
        let pts: Vec<(f64, f64)> = errors.iter().filter_map(|e| e.l2_rel.map(|v| (e.t, v))).collect();
        let wall: Vec<(f64, f64)> =
            errors.iter().filter_map(|e| e.l2_rel.map(|v| (e.wall_s, v))).filter(|p| p.0 > 0.0).collect();
        let label = if self.laplace { "|Δp / (α/R) - 1|" } else { "relative L2 error" };
        plot::error_vs_time(&path, &cx.l.name, label, &pts, &wall)
            .map_err(|e| output_error(&path, e, cx.l.run.origin))?;
        cx.record.outputs.push("error.svg".into());
        Ok(())
    }
}
