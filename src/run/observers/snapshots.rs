//! `snapshots.h5` (H5Part) and the `snapshots.xmf` that lets ParaView read it, one step per output.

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
    fn on_output(&mut self, _sim: &Simulation<V>, snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        let origin = cx.l.run.origin;
        let path = cx.out.join("snapshots.h5");
        if self.writer.is_none() {
            self.writer = Some(match self.resumed_steps {
                Some(steps) => crate::io::hdf5::H5Writer::reopen(&path, steps)
                    .map_err(|e| crate::run::checkpoint::error(&path, e, origin))?,
                None => crate::io::hdf5::H5Writer::create(&path, &self.phase_names)
                    .map_err(|e| output_error(&path, e, origin))?,
            });
        }
        let Some(w) = self.writer.as_mut() else { return Ok(()) };
        let group = format!("Step#{}", w.steps());
        w.write(snap).map_err(|e| output_error(&path, e, origin))?;
        self.xmf_steps.push(xdmf::XdmfStep { group, time: snap.time, count: snap.len() });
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
