//! In open scenes with two liquid phases under surface tension: the droplets of the dispersed
//! phase (`droplets` in the report), from pinch-off to the outlet.

use crate::io::Snapshot;
use crate::lang::diagnostics::Diagnostic;
use crate::math::Vector;
use crate::run::observer::{decode, encode, Ctx, Observer};
use crate::solver::droplets::Droplets;
use crate::solver::Simulation;

/// The droplet tracker.
pub(crate) struct DropletCount {
    pub(crate) droplets: Droplets,
    pub(crate) phase: String,
}

impl<V: Vector> Observer<V> for DropletCount {
    fn on_output(&mut self, sim: &Simulation<V>, _snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        self.droplets.observe(sim);
        cx.record.droplets = Some(self.droplets.summary(&self.phase));
        Ok(())
    }

    fn save(&self) -> Result<Vec<u8>, String> {
        encode(&self.droplets)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        self.droplets = decode(bytes)?;
        Ok(())
    }
}
