//! The processes a run is spread over, and the few collective operations the decomposition needs.
//!
//! Every exchange is of bytes, in rank order, and every reduction is computed from an all-gather
//! in rank order: exact for extrema and integer counts, and for floating-point sums a fixed order
//! that does not depend on the number of ranks where the caller hands over per-block partial sums
//! (see [`super::decompose`]). One process is [`Serial`]; `mpiexec` runs use [`Mpi`] (feature `mpi`).

use std::sync::Arc;

/// A group of processes running one simulation.
pub trait Comm: Send + Sync {
    /// This process's rank, `0..size`.
    fn rank(&self) -> usize;
    /// Number of processes.
    fn size(&self) -> usize;
    /// Every rank's `bytes`, in rank order.
    fn all_gather(&self, bytes: &[u8]) -> Vec<Vec<u8>>;
    /// Sends `send[r]` to rank `r`; returns what each rank sent to this one, in rank order.
    fn exchange(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>>;
    /// The MPI communicator underneath, for a library that runs its own collectives on it (the
    /// parallel HDF5 writer); `None` for one process.
    #[cfg(feature = "mpi")]
    fn raw(&self) -> Option<mpi::ffi::MPI_Comm> {
        None
    }
}

/// One process.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Comm for Serial {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_gather(&self, bytes: &[u8]) -> Vec<Vec<u8>> {
        vec![bytes.to_vec()]
    }
    fn exchange(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        send
    }
}

/// The single-process group, shared.
pub fn serial() -> Arc<dyn Comm> {
    Arc::new(Serial)
}

/// Appends the bytes of `v`.
pub(crate) fn put<T: Copy>(buf: &mut Vec<u8>, v: &T) {
    // SAFETY: `T: Copy` values of the particle state (integers, floats, glam vectors and
    // matrices, the `Kind` enum) are plain data; the bytes are read back only as the same `T`.
    let bytes = unsafe { std::slice::from_raw_parts((v as *const T).cast::<u8>(), std::mem::size_of::<T>()) };
    buf.extend_from_slice(bytes);
}

/// Reads a `T` written by [`put`] at `*at`, and moves past it.
pub(crate) fn take<T: Copy>(buf: &[u8], at: &mut usize) -> T {
    let n = std::mem::size_of::<T>();
    assert!(*at + n <= buf.len(), "a message shorter than its layout");
    // SAFETY: the bytes were written by `put::<T>` on a process of the same build (see `put`).
    let v = unsafe { std::ptr::read_unaligned(buf[*at..].as_ptr().cast::<T>()) };
    *at += n;
    v
}

/// The largest of every rank's `x` (NaN where any is NaN).
pub fn max_f64(c: &dyn Comm, x: f64) -> f64 {
    gather_all(c, &[x])
        .into_iter()
        .fold(f64::NEG_INFINITY, |a, b| if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) })
}

/// True where any rank's `b` is.
pub fn any(c: &dyn Comm, b: bool) -> bool {
    gather_all(c, &[b as u8]).contains(&1)
}

/// `r` on every rank, and on a rank where it is `Ok`, `elsewhere()` where any other rank failed:
/// for steps that every rank must take together (collective file writes), so that a failure on
/// one stops all before the next collective call.
pub fn agreed<T, E>(c: &dyn Comm, r: Result<T, E>, elsewhere: impl FnOnce() -> E) -> Result<T, E> {
    let failed = any(c, r.is_err());
    match r {
        Ok(_) if failed => Err(elsewhere()),
        r => r,
    }
}

/// Element-wise sums of every rank's counts (all ranks pass the same length).
pub fn sum_counts(c: &dyn Comm, counts: &[u64]) -> Vec<u64> {
    let all = gather_all(c, counts);
    (0..counts.len()).map(|k| all.iter().skip(k).step_by(counts.len()).sum()).collect()
}

/// Every rank's `items`, concatenated in rank order.
pub fn gather_all<T: Copy>(c: &dyn Comm, items: &[T]) -> Vec<T> {
    if c.size() == 1 {
        return items.to_vec();
    }
    let mut buf = Vec::with_capacity(std::mem::size_of_val(items));
    for x in items {
        put(&mut buf, x);
    }
    let n = std::mem::size_of::<T>().max(1);
    let mut out = Vec::new();
    for b in c.all_gather(&buf) {
        let mut at = 0;
        for _ in 0..b.len() / n {
            out.push(take::<T>(&b, &mut at));
        }
    }
    out
}

/// The processes of `mpiexec`.
#[cfg(feature = "mpi")]
pub struct Mpi {
    world: mpi::topology::SimpleCommunicator,
}

// SAFETY: MPI is initialised with `Threading::Serialized` (see `Mpi::init`), and the solver calls
// the communicator from one thread at a time (the stepping loop's).
#[cfg(feature = "mpi")]
unsafe impl Send for Mpi {}
#[cfg(feature = "mpi")]
unsafe impl Sync for Mpi {}

#[cfg(feature = "mpi")]
impl Mpi {
    /// Initialises MPI (once per process): the universe, to be kept until the process ends, and
    /// its world. `None` where MPI cannot start.
    pub fn init() -> Option<(mpi::environment::Universe, Arc<dyn Comm>)> {
        let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Serialized)?;
        let world = universe.world();
        Some((universe, Arc::new(Mpi { world })))
    }
}

#[cfg(feature = "mpi")]
impl Comm for Mpi {
    fn raw(&self) -> Option<mpi::ffi::MPI_Comm> {
        use mpi::raw::AsRaw;
        Some(self.world.as_raw())
    }
    fn rank(&self) -> usize {
        use mpi::topology::Communicator;
        self.world.rank() as usize
    }
    fn size(&self) -> usize {
        use mpi::topology::Communicator;
        self.world.size() as usize
    }
    fn all_gather(&self, bytes: &[u8]) -> Vec<Vec<u8>> {
        use mpi::datatype::PartitionMut;
        use mpi::traits::*;
        let n = self.size();
        let mut counts = vec![0i32; n];
        self.world.all_gather_into(&(bytes.len() as i32), &mut counts[..]);
        let displs: Vec<i32> = counts.iter().scan(0, |acc, &c| Some(std::mem::replace(acc, *acc + c))).collect();
        let mut buf = vec![0u8; counts.iter().map(|&c| c as usize).sum()];
        {
            let mut part = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
            self.world.all_gather_varcount_into(bytes, &mut part);
        }
        (0..n).map(|r| buf[displs[r] as usize..(displs[r] + counts[r]) as usize].to_vec()).collect()
    }
    fn exchange(&self, send: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        use mpi::datatype::{Partition, PartitionMut};
        use mpi::traits::*;
        let n = self.size();
        let scounts: Vec<i32> = send.iter().map(|b| b.len() as i32).collect();
        let mut rcounts = vec![0i32; n];
        self.world.all_to_all_into(&scounts[..], &mut rcounts[..]);
        let offsets =
            |c: &[i32]| -> Vec<i32> { c.iter().scan(0, |acc, &x| Some(std::mem::replace(acc, *acc + x))).collect() };
        let (sdispls, rdispls) = (offsets(&scounts), offsets(&rcounts));
        let flat: Vec<u8> = send.concat();
        let mut buf = vec![0u8; rcounts.iter().map(|&c| c as usize).sum()];
        {
            let part = Partition::new(&flat[..], &scounts[..], &sdispls[..]);
            let mut rpart = PartitionMut::new(&mut buf[..], &rcounts[..], &rdispls[..]);
            self.world.all_to_all_varcount_into(&part, &mut rpart);
        }
        (0..n).map(|r| buf[rdispls[r] as usize..(rdispls[r] + rcounts[r]) as usize].to_vec()).collect()
    }
}
