//! In scenes with surface tension: the drop's shape and pressure jump at every output, and, with
//! a `laplace` reference, `|Δp / (α/R) - 1|` as the run's error.

use crate::io::Snapshot;
use crate::lang::diagnostics::Diagnostic;
use crate::math::Vector;
use crate::run::observer::{Ctx, Observer};
use crate::solver::{measure, Simulation};

/// The drop's shape.
pub(crate) struct DropShape {
    /// The `laplace` reference's radius and surface tension.
    pub(crate) laplace: Option<(f64, f64)>,
}

impl<V: Vector> Observer<V> for DropShape {
    fn on_output(&mut self, sim: &Simulation<V>, _snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let Some(shape) = measure::drop_shape(sim, &cx.l.surface_tension, self.laplace.map(|(r, _)| r)) else {
            return Ok(());
        };
        if let Some((_, alpha)) = self.laplace {
            // Against the reference's own α (the scene's first pair may differ when it warns).
            let ratio = shape.laplace_ratio * cx.l.surface_tension[0].2 / alpha;
            let e = (ratio - 1.0).abs();
            cx.record.push_error(
                measure::ProfileError { t: shape.t, l2_rel: Some(e), max_rel: shape.radius_spread },
                "not measurable (no drop interior left to measure)",
            );
        }
        cx.record.interface.push(shape);
        Ok(())
    }
}
