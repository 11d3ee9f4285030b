//! `plot particles`: a PNG frame per output and `particles.gif`.

use crate::io::picture::Pictures;
use crate::io::Snapshot;
use crate::lang::diagnostics::Diagnostic;
use crate::lower::Lowered;
use crate::math::Vector;
use crate::run::observer::{decode, encode, output_error, Ctx, Observer};
use crate::solver::Simulation;
use std::path::Path;

/// The particle pictures.
pub(crate) struct Particles(Pictures);

impl Particles {
    /// Pictures of the x-y plane coloured `by`, over the space's box widened to show the walls.
    pub(crate) fn new<V: Vector>(
        l: &Lowered<V>,
        out: &Path,
        by: Option<crate::lower::Quantity>,
    ) -> Result<Self, Diagnostic> {
        let (mut lo, mut hi) = ([l.domain_min.get(0), l.domain_min.get(1)], [l.domain_max.get(0), l.domain_max.get(1)]);
        for x in &l.particles.pos {
            for a in 0..2 {
                lo[a] = lo[a].min(x.get(a) - 0.5 * l.spacing);
                hi[a] = hi[a].max(x.get(a) + 0.5 * l.spacing);
            }
        }
        let names = l.phases.iter().map(|p| p.name.clone()).collect();
        Pictures::new(out, &l.name, by, names, lo, hi, l.spacing)
            .map(Particles)
            .map_err(|e| output_error(&out.join("particles.gif"), e, l.run.origin))
    }
}

impl<V: Vector> Observer<V> for Particles {
    fn on_output(&mut self, _sim: &Simulation<V>, snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let name = self.0.frame(snap).map_err(|e| output_error(&cx.out.join("particles.gif"), e, cx.l.run.origin))?;
        cx.record.outputs.push(name);
        Ok(())
    }

    fn finish(&mut self, _sim: &Simulation<V>, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        cx.record.outputs.push("particles.gif".into());
        Ok(())
    }

    fn save(&self) -> Result<Vec<u8>, String> {
        encode(&self.0.frames())
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        self.0.resume_at(decode(bytes)?);
        Ok(())
    }
}
