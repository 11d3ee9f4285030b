//! The mass through each inlet and outlet, and the fluid mass inside, at every output
//! (`open_boundaries` in the report).

use crate::io::report::OpenFlux;
use crate::io::Snapshot;
use crate::lang::diagnostics::Diagnostic;
use crate::math::Vector;
use crate::run::observer::{Ctx, Observer};
use crate::solver::Simulation;

/// The openings' fluxes: every rank holds the same fluxes and sums its part of the mass inside.
pub(crate) struct OpenFluxes;

impl<V: Vector> Observer<V> for OpenFluxes {
    fn collective(&self) -> bool {
        true
    }

    fn whole_state(&self) -> bool {
        false
    }

    fn on_output(&mut self, sim: &Simulation<V>, _snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let depth = sim.depth();
        let inside = sim.fluid_mass() * depth;
        for (o, f) in sim.openings().iter().zip(sim.fluxes()) {
            let rho0 = sim.phases[o.phase].rho0;
            let net = (f.mass_in - f.mass_out) * depth;
            // The volume rate since the previous output of this opening.
            let last = cx.record.open_boundaries.iter().rev().find(|p| p.opening == o.name);
            let rate =
                last.filter(|p| sim.time > p.t).map(|p| (net - (p.mass_in - p.mass_out)) / (rho0 * (sim.time - p.t)));
            cx.record.open_boundaries.push(OpenFlux {
                t: sim.time,
                opening: o.name.clone(),
                mass_in: f.mass_in * depth,
                mass_out: f.mass_out * depth,
                flow_rate_in: rate,
                fluid_mass: inside,
            });
        }
        Ok(())
    }
}
