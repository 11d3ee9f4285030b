//! `snapshots.h5` (H5Part) and the `snapshots.xmf` that lets ParaView read it, one step per output.
//! Every rank of a decomposed run writes its part of the file (see [`Snapshot::part_of`]); rank 0
//! writes the XDMF.

use crate::io::{xdmf, Snapshot};
use crate::lang::diagnostics::Diagnostic;
use crate::math::Vector;
use crate::run::observer::{decode, encode, output_error, write_file, Ctx, Observer};
use crate::solver::Simulation;

/// The HDF5 snapshot series.
pub(crate) struct Snapshots {
    phase_names: Vec<String>,
    /// Opened at the first output: created, or reopened at `resumed_steps` when continuing.
    writer: Option<crate::io::hdf5::H5Writer>,
    resumed_steps: Option<usize>,
    xmf_steps: Vec<xdmf::XdmfStep>,
}

impl Snapshots {
    /// Snapshots of a scene whose phases are `phase_names`; lists its two files in the record.
    pub(crate) fn new(phase_names: Vec<String>, outputs: &mut Vec<String>) -> Self {
        outputs.push("snapshots.h5".into());
        outputs.push("snapshots.xmf".into());
        Snapshots { phase_names, writer: None, resumed_steps: None, xmf_steps: Vec::new() }
    }
}

impl<V: Vector> Observer<V> for Snapshots {
    fn collective(&self) -> bool {
        true
    }

    fn on_output(&mut self, sim: &Simulation<V>, _snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let origin = cx.l.run.origin;
        let path = cx.out.join("snapshots.h5");
        let comm = sim.comm();
        // Every rank makes the same calls, so a failure on one must stop all before the next.
        let elsewhere = || "another rank could not write its part".to_string();
        if self.writer.is_none() {
            let opened = match self.resumed_steps {
                Some(steps) => crate::io::hdf5::H5Writer::reopen(&path, steps, comm),
                None => crate::io::hdf5::H5Writer::create(&path, &self.phase_names, comm),
            };
            let w = crate::solver::comm::agreed(comm, opened, elsewhere).map_err(|e| match self.resumed_steps {
                Some(_) => crate::run::checkpoint::error(&path, e, origin),
                None => output_error(&path, e, origin),
            })?;
            self.writer = Some(w);
        }
        let Some(w) = self.writer.as_mut() else { return Ok(()) };
        let group = format!("Step#{}", w.steps());
        let part = Snapshot::part_of(sim);
        crate::solver::comm::agreed(comm, w.write(&part), elsewhere).map_err(|e| output_error(&path, e, origin))?;
        if comm.rank() != 0 {
            return Ok(());
        }
        self.xmf_steps.push(xdmf::XdmfStep { group, time: part.snap.time, count: part.total });
        write_file(cx.out, "snapshots.xmf", &xdmf::render("snapshots.h5", V::DIM, &self.xmf_steps), origin)
    }

    fn save(&self) -> Result<Vec<u8>, String> {
        let steps = self.writer.as_ref().map(|w| w.steps()).or(self.resumed_steps).unwrap_or(0);
        encode(&(steps, &self.xmf_steps))
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        let (steps, xmf): (usize, Vec<xdmf::XdmfStep>) = decode(bytes)?;
        self.resumed_steps = Some(steps);
        self.xmf_steps = xmf;
        Ok(())
    }
}
