//! `checkpoint.bin`, written at every output and replaced atomically: the simulation's restart
//! state, the report so far and each observer's own state, so that `--resume` continues bit for
//! bit.

use super::record::Record;
use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lang::source::Span;
use std::path::Path;

/// The checkpoint's content (`R`: written from a borrowed [`Record`], read back as an owned one).
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct Checkpoint<R> {
    /// The lowered scene's fingerprint: a checkpoint continues only the scene it was taken from.
    pub checksum: u64,
    /// The output index reached.
    pub k: u64,
    pub restart: crate::solver::restart::Restart,
    pub record: R,
    /// Each observer's [`super::observer::Observer::save`], in the run's order.
    pub observers: Vec<Vec<u8>>,
}

/// The checkpoint file's first bytes.
const MAGIC: &[u8] = b"sdpd checkpoint 4\n";

/// A checkpoint that cannot be continued.
pub(crate) fn error(path: &Path, e: impl std::fmt::Display, origin: Span) -> Diagnostic {
    Diagnostic::error(Code::OutputFailed, origin, format!("cannot resume from {}: {e}", path.display()), "this run")
        .with_help("resume a run in the folder it wrote, of the same scenario and `--set` values; or run it again without `--resume`")
}

/// Streams the checkpoint into a temporary file, then renames it: no copy of the serialised
/// state is held in memory (it would be the run's largest allocation at every output).
pub(crate) fn write(path: &Path, c: &Checkpoint<&Record>) -> std::io::Result<()> {
    use std::io::Write;
    let tmp = path.with_extension("tmp");
    let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
    w.write_all(MAGIC)?;
    bincode::serialize_into(&mut w, c).map_err(std::io::Error::other)?;
    w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    std::fs::rename(&tmp, path)
}

/// Reads a checkpoint back.
pub(crate) fn read(path: &Path) -> Result<Checkpoint<Record>, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let body = bytes.strip_prefix(MAGIC).ok_or("not an sdpd checkpoint of this version")?;
    bincode::deserialize(body).map_err(|e| format!("unreadable checkpoint ({e})"))
}
