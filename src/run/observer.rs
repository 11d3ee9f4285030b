//! What a run's outputs have in common: each output is one [`Observer`] with its cadence (after
//! every step, at every output time, once at the end) and the state it keeps in the checkpoint,
//! so that the run only sequences them and a new output is one file.

use super::record::Record;
use crate::io::Snapshot;
use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lang::source::Span;
use crate::lower::Lowered;
use crate::math::Vector;
use crate::solver::Simulation;
use std::path::Path;

/// What every observer sees at an output time or at the end.
pub(crate) struct Ctx<'a, V: Vector> {
    /// The scene.
    pub l: &'a Lowered<V>,
    /// The output folder.
    pub out: &'a Path,
    /// What the report accumulates (errors, measures, files written).
    pub record: &'a mut Record,
}

/// One output of a run.
pub(crate) trait Observer<V: Vector> {
    /// After every step (a step that reaches an output time included). `stepping_s` is the step
    /// loop's wall time so far.
    fn on_step(&mut self, _sim: &Simulation<V>, _record: &Record, _stepping_s: f64) {}

    /// True where [`Observer::on_step`] reads the particles (not only the time and step count):
    /// a decomposed run then gathers them on rank 0 after every step.
    fn samples_steps(&self) -> bool {
        false
    }

    /// True for an output every rank of a decomposed run takes part in: it is built on every rank
    /// and called there with that rank's own part of the simulation (its collective operations
    /// included), before the others. The others run on rank 0 alone.
    fn collective(&self) -> bool {
        false
    }

    /// True where the output reads the particles or the snapshot (the default): rank 0 then
    /// holds the whole state at its calls. An output that reads only the clock, the counters and
    /// the record says false, and sees rank 0's own part (with an empty snapshot).
    fn whole_state(&self) -> bool {
        true
    }

    /// At every output time, in the order the run lists the observers (a measure that sets
    /// [`Record::current`] comes before the progress line that shows it).
    fn on_output(&mut self, sim: &Simulation<V>, snap: &Snapshot, cx: &mut Ctx<V>) -> Result<(), Diagnostic>;

    /// Once, after the last output: the files drawn from the whole run.
    fn finish(&mut self, _sim: &Simulation<V>, _cx: &mut Ctx<V>) -> Result<(), Diagnostic> {
        Ok(())
    }

    /// The state a resumed run needs to continue this output bit for bit.
    fn save(&self) -> Result<Vec<u8>, String> {
        Ok(Vec::new())
    }

    /// Continues from [`Observer::save`]'s bytes.
    fn restore(&mut self, _bytes: &[u8]) -> Result<(), String> {
        Ok(())
    }
}

/// `bincode` for an observer's checkpointed state.
pub(crate) fn encode<T: serde::Serialize>(t: &T) -> Result<Vec<u8>, String> {
    bincode::serialize(t).map_err(|e| e.to_string())
}

/// Reads back what [`encode`] wrote.
pub(crate) fn decode<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    bincode::deserialize(bytes).map_err(|e| format!("unreadable checkpoint ({e})"))
}

/// A file that could not be written.
pub(crate) fn output_error(path: &Path, e: impl std::fmt::Display, origin: Span) -> Diagnostic {
    Diagnostic::error(Code::OutputFailed, origin, format!("cannot write {}: {e}", path.display()), "this output")
        .with_help("check that the output folder is writable and the disk has room")
}

/// Writes `text` to `out/name` atomically.
pub(crate) fn write_file(out: &Path, name: &str, text: &str, origin: Span) -> Result<(), Diagnostic> {
    let path = out.join(name);
    crate::io::write_atomic(&path, text).map_err(|e| output_error(&path, e, origin))
}
