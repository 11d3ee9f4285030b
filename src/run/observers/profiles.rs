//! `profile QUANTITY along AXIS`: the binned profile at every output (`profile_<q>_<axis>.csv`,
//! with `_2`, `_3`, ... for further profiles of the same kind at other slabs), its integral in the
//! report (the flux through the slab for a normal velocity component), and, with `plot profile`,
//! its plot against the exact one.

use crate::io::profile::{self, Binned};
use crate::io::report::ProfileIntegral;
use crate::io::{plot, Snapshot};
use crate::lang::diagnostics::Diagnostic;
use crate::lower::{Lowered, Plot};
use crate::math::Vector;
use crate::physics::reference::ReferenceKind;
use crate::run::observer::{decode, encode, output_error, write_file, Ctx, Observer};
use crate::solver::Simulation;

/// Every profile of the scene.
pub(crate) struct Profiles {
    names: Vec<String>,
    series: Vec<Vec<Binned>>,
    reference: Option<ReferenceKind>,
}

impl Profiles {
    /// The scene's profiles, binned against the flow `reference` where there is one.
    pub(crate) fn new<V: Vector>(l: &Lowered<V>, reference: Option<ReferenceKind>) -> Self {
        let bases: Vec<String> =
            l.output.profiles.iter().map(|p| format!("profile_{}_{}", p.quantity, ["x", "y", "z"][p.along])).collect();
        let names = (0..bases.len())
            .map(|k| match bases[..k].iter().filter(|b| **b == bases[k]).count() {
                0 => bases[k].clone(),
                earlier => format!("{}_{}", bases[k], earlier + 1),
            })
            .collect();
        Profiles { names, series: vec![Vec::new(); l.output.profiles.len()], reference }
    }
}

impl<V: Vector> Observer<V> for Profiles {
    fn on_output(&mut self, _sim: &Simulation<V>, snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let l = cx.l;
        for ((p, s), name) in l.output.profiles.iter().zip(self.series.iter_mut()).zip(&self.names) {
            let (lo, hi) = (l.domain_min.get(p.along), l.domain_max.get(p.along));
            let b = profile::bin(snap, p, lo, hi, l.spacing, self.reference.as_ref());
            let flux = profile::section_flux(snap, p, &l.kernel, l.periods());
            cx.record.integrals.push(ProfileIntegral {
                profile: name.clone(),
                t: b.time,
                integral: b.integral(),
                flux,
            });
            s.push(b);
            write_file(cx.out, &format!("{name}.csv"), &profile::csv(s), p.origin)?;
        }
        Ok(())
    }

    fn finish(&mut self, _sim: &Simulation<V>, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let l = cx.l;
        for ((p, s), name) in l.output.profiles.iter().zip(&self.series).zip(&self.names) {
            cx.record.outputs.push(format!("{name}.csv"));
            if l.output.plots.contains(&Plot::Profile) {
                let path = cx.out.join(format!("{name}.svg"));
                let axis = ["x", "y", "z"][p.along];
                plot::profiles(
                    &path,
                    &format!("{}: {} along {axis} (markers: sdpd, lines: exact)", l.name, p.quantity),
                    &p.quantity.label(V::DIM),
                    &format!("{axis} (mm)"),
                    1e3,
                    s,
                )
                .map_err(|e| output_error(&path, e, p.origin))?;
                cx.record.outputs.push(format!("{name}.svg"));
            }
        }
        Ok(())
    }

    fn save(&self) -> Result<Vec<u8>, String> {
        encode(&self.series)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        self.series = decode(bytes)?;
        Ok(())
    }
}
