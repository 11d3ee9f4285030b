//! `checkpoint.bin`, written at every output and replaced atomically: the simulation's restart
//! state, the report so far and each observer's own state, so that `--resume` continues bit for
//! bit, on any number of ranks.
//!
//! The file is a header and then the particle arrays ([`Columns`]), each whole in the
//! single-process order: `MAGIC`, the header's length (u64), the header (bincode: everything but
//! the arrays, and each array's length), then each array's elements as plain little-endian data.
//! Every rank of a decomposed run writes its owned run of each array at its place in the file, so
//! no rank holds the whole particle set to write it; the file is the one a single process writes.

use super::record::Record;
use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lang::source::Span;
use crate::solver::comm::{self, Comm};
use crate::solver::restart::{Columns, EachColumn, Restart};
use std::path::Path;

/// The checkpoint's content (`R`: written from a borrowed [`Record`], read back as an owned one).
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct Checkpoint<R> {
    /// The lowered scene's fingerprint: a checkpoint continues only the scene it was taken from.
    pub checksum: u64,
    /// The output index reached.
    pub k: u64,
    /// The restart state: in the header, without its arrays (those follow it).
    pub restart: Restart,
    pub record: R,
    /// Each observer's [`super::observer::Observer::save`], in the run's order.
    pub observers: Vec<Vec<u8>>,
    /// The length of each of the restart state's arrays, in [`Columns::each`]'s order.
    pub lengths: Vec<u64>,
}

/// The checkpoint file's first bytes.
const MAGIC: &[u8] = b"sdpd checkpoint 5\n";

/// A checkpoint that cannot be continued.
pub(crate) fn error(path: &Path, e: impl std::fmt::Display, origin: Span) -> Diagnostic {
    Diagnostic::error(Code::OutputFailed, origin, format!("cannot resume from {}: {e}", path.display()), "this run")
        .with_help("resume a run in the folder it wrote, of the same scenario and `--set` values; or run it again without `--resume`")
}

/// Each array's element count and element size, in order.
fn shape(c: &mut Columns) -> Vec<(u64, u64)> {
    struct Shape(Vec<(u64, u64)>);
    impl EachColumn for Shape {
        fn apply<T: Copy + Default>(&mut self, v: &mut Vec<T>) {
            self.0.push((v.len() as u64, std::mem::size_of::<T>() as u64));
        }
    }
    let mut s = Shape(Vec::new());
    c.each(&mut s);
    s.0
}

/// The bytes of a plain-data array.
fn bytes_of<T: Copy>(v: &[T]) -> &[u8] {
    // SAFETY: the columns are integers and floats (plain data, no padding), read back as the same
    // types by `read`.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<u8>(), std::mem::size_of_val(v)) }
}

/// Writes the checkpoint, every rank of `comm` together: rank 0 passes the header `c` (its
/// restart state without its arrays), the others `None`, and every rank its own arrays `mine`. The file is streamed to a temporary name and renamed once every
/// rank's part is on disk, so a reader never sees a half-written checkpoint.
pub(crate) fn write(
    path: &Path,
    c: Option<Checkpoint<&Record>>,
    mut mine: Columns,
    comm: &dyn Comm,
) -> std::io::Result<()> {
    use std::io::Write;
    use std::os::unix::fs::FileExt;
    let tmp = path.with_extension("tmp");
    let local = shape(&mut mine);
    // Every rank's counts, rank by rank: each array's length, and where each rank's run starts.
    let counts = comm::gather_all(comm, &local.iter().map(|l| l.0).collect::<Vec<_>>());
    let ranks = comm.size();
    let ncol = local.len();
    let total = |k: usize| (0..ranks).map(|r| counts[r * ncol + k]).sum::<u64>();
    let before = |k: usize| (0..comm.rank()).map(|r| counts[r * ncol + k]).sum::<u64>();
    let lengths: Vec<u64> = (0..ncol).map(total).collect();
    // Rank 0 writes the header and sizes the file; its length places every array.
    let mut head_len = 0u64;
    let first: std::io::Result<()> = (|| {
        if let Some(mut c) = c {
            c.restart.columns = Columns::default();
            c.lengths = lengths.clone();
            let head = bincode::serialize(&c).map_err(std::io::Error::other)?;
            head_len = head.len() as u64;
            let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
            w.write_all(MAGIC)?;
            w.write_all(&head_len.to_le_bytes())?;
            w.write_all(&head)?;
            let f = w.into_inner().map_err(|e| e.into_error())?;
            let body: u64 = lengths.iter().zip(&local).map(|(n, l)| n * l.1).sum();
            f.set_len(MAGIC.len() as u64 + 8 + head_len + body)?;
        }
        Ok(())
    })();
    agreed(comm, first)?;
    let head_len = comm::gather_all(comm, &[head_len]).into_iter().max().unwrap_or(0);
    let mut at = MAGIC.len() as u64 + 8 + head_len;
    let mut place = Vec::with_capacity(ncol);
    for (k, l) in local.iter().enumerate() {
        place.push(at + before(k) * l.1);
        at += lengths[k] * l.1;
    }
    let mine_written: std::io::Result<()> = (|| {
        let f = std::fs::OpenOptions::new().write(true).open(&tmp)?;
        struct Put<'a> {
            f: &'a std::fs::File,
            place: &'a [u64],
            k: usize,
            res: std::io::Result<()>,
        }
        impl EachColumn for Put<'_> {
            fn apply<T: Copy + Default>(&mut self, v: &mut Vec<T>) {
                if self.res.is_ok() && !v.is_empty() {
                    self.res = self.f.write_all_at(bytes_of(v), self.place[self.k]);
                }
                self.k += 1;
            }
        }
        let mut put = Put { f: &f, place: &place, k: 0, res: Ok(()) };
        mine.each(&mut put);
        put.res?;
        f.sync_all()
    })();
    agreed(comm, mine_written)?;
    if comm.rank() == 0 {
        std::fs::rename(&tmp, path)?;
    }
    agreed(comm, Ok(()))
}

/// `r` on every rank, turned into an error on all of them where any rank failed.
fn agreed(comm: &dyn Comm, r: std::io::Result<()>) -> std::io::Result<()> {
    comm::agreed(comm, r, || std::io::Error::other("another rank could not write its part"))
}

/// Reads a checkpoint back, whole (every rank reads it all: a resumed run starts, as a new one
/// does, with every rank holding the scene).
pub(crate) fn read(path: &Path) -> Result<Checkpoint<Record>, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let body = bytes.strip_prefix(MAGIC).ok_or("not an sdpd checkpoint of this version")?;
    let short = || "the checkpoint is shorter than its header says".to_string();
    let head_len = body.get(..8).and_then(|b| b.try_into().ok()).map(u64::from_le_bytes).ok_or_else(short)?;
    let head = body.get(8..8 + head_len as usize).ok_or_else(short)?;
    let mut c: Checkpoint<Record> = bincode::deserialize(head).map_err(|e| format!("unreadable checkpoint ({e})"))?;
    struct Get<'a> {
        data: &'a [u8],
        at: usize,
        lengths: &'a [u64],
        k: usize,
        ok: bool,
    }
    impl EachColumn for Get<'_> {
        fn apply<T: Copy + Default>(&mut self, v: &mut Vec<T>) {
            let n = self.lengths.get(self.k).copied().unwrap_or(0) as usize;
            self.k += 1;
            let size = n * std::mem::size_of::<T>();
            let Some(src) = self.data.get(self.at..self.at + size) else {
                self.ok = false;
                return;
            };
            *v = vec![T::default(); n];
            // SAFETY: `v` holds `n` plain-data `T`s, `src` their `size` bytes as `write` put them.
            unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), v.as_mut_ptr().cast::<u8>(), size) };
            self.at += size;
        }
    }
    let lengths = std::mem::take(&mut c.lengths);
    let mut get = Get { data: &body[8 + head_len as usize..], at: 0, lengths: &lengths, k: 0, ok: true };
    c.restart.columns.each(&mut get);
    if !get.ok || get.k != lengths.len() {
        return Err(short());
    }
    c.lengths = lengths;
    Ok(c)
}
