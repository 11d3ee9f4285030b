//! The `expect` block's windowed bounds, watched as the run goes: the first output that breaks
//! one says so on stderr at once (the verdicts themselves are taken at the end, from the report).

use crate::expect::{series, worst};

use crate::io::Snapshot;
use crate::lang::diagnostics::Diagnostic;
use crate::lang::expect::{Bound, When};
use crate::math::Vector;
use crate::run::observer::{Ctx, Observer};
use crate::solver::Simulation;

/// The watch.
pub(crate) struct Expectations {
    bounds: Vec<(Bound, bool)>,
}

impl Expectations {
    /// Watches the windowed ones of `bounds`.
    pub(crate) fn new(bounds: Vec<&Bound>) -> Self {
        Expectations {
            bounds: bounds
                .into_iter()
                .filter(|b| matches!(b.when, When::Window { .. }))
                .map(|b| (b.clone(), false))
                .collect(),
        }
    }
}

impl<V: Vector> Observer<V> for Expectations {
    fn whole_state(&self) -> bool {
        false
    }

    fn on_output(&mut self, sim: &Simulation<V>, _snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let r = &cx.record;
        for (b, told) in self.bounds.iter_mut().filter(|(_, told)| !*told) {
            // The same window as the verdict's at the end.
            if !b.when.covers(sim.time) {
                continue;
            }
            let now: Vec<(f64, f64)> = series(b.measure, &r.errors, &r.interface, &r.integrals, &r.energy_ratio)
                .into_iter()
                .filter(|p| (p.0 - sim.time).abs() <= 1e-9 * sim.time.abs().max(1e-300))
                .collect();
            if let Some((t, v)) = worst(b, &now).filter(|p| !b.holds(p.1)) {
                *told = true;
                eprintln!("expect: `{}` fails at t = {t:.4e} s ({})", b.text, crate::expect::show(b, v));
            }
        }
        Ok(())
    }
}
