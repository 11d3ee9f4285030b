//! The force and, on round walls, the torque the fluid puts on each wall, at every output
//! (`wall_loads` in the report).

use crate::io::report::WallLoad;
use crate::io::Snapshot;
use crate::lang::diagnostics::Diagnostic;
use crate::math::Vector;
use crate::run::observer::{Ctx, Observer};
use crate::solver::{measure, Simulation};

/// The walls' loads: every rank sums its part.
pub(crate) struct WallLoads;

impl<V: Vector> Observer<V> for WallLoads {
    fn collective(&self) -> bool {
        true
    }

    fn whole_state(&self) -> bool {
        false
    }

    fn on_output(&mut self, sim: &Simulation<V>, _snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        for (w, (force, torque)) in sim.walls.iter().zip(measure::wall_loads(sim)) {
            cx.record.wall_loads.push(WallLoad {
                t: sim.time,
                wall: w.name.clone(),
                force: (0..V::DIM).map(|a| force.get(a)).collect(),
                torque,
            });
        }
        Ok(())
    }
}
