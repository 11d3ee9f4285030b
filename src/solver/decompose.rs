//! Spatial domain decomposition: which rank owns which particles, the halo copies each rank keeps
//! of its neighbours' particles, and the exchanges that keep them current.
//!
//! The cell grid is global (every rank computes the same bounds from the reduced particle extent),
//! and ranks own contiguous runs of the symmetric passes' blocks (pairs of cell planes along the
//! slowest axis of the cell order), chosen at each list rebuild so that the particle counts are
//! even. A rank holds its own particles and a halo of the cell planes next to its run (a plane is a
//! support and a skin wide, so every neighbour of an owned particle is there). Particles sort by
//! cell and then by persistent id on every rank, so a rank's particles are a subsequence of the
//! single-process order, its blocks are the global blocks restricted to them, and each owned
//! particle's sums visit the same terms in the same order as on one process: the result is the
//! same bits for any number of ranks. After each pass that computes from neighbours, the halo
//! copies' arrays it wrote are refreshed from their owners, and only those (the schedule says which:
//! `Stage::halo_writes`); the per-particle passes run on halo copies too, on the same inputs, and
//! give the owner's bits. Global sums are per block partial sums, combined in block order.

use super::comm::{self, put, take, Comm};
use super::neighbours::{block_count, block_of_plane};
use super::{EachField, Simulation, State};
use crate::lower::particles::Kind;
use crate::lower::schedule::Array;
use crate::math::Vector;
use rayon::prelude::*;
use std::ops::Range;

/// Elements per parallel chunk of an ordered sum (within a block).
const CHUNK: usize = 2048;

/// Where this rank's particles are, and what its halo exchanges move.
#[derive(Clone, Debug, Default)]
pub struct Layout {
    /// Slots of the particles this rank owns; the others are halo copies.
    pub owned: Range<usize>,
    /// Slot ranges of the blocks this rank owns, in order.
    pub blocks: Vec<Range<usize>>,
    /// Per rank, the slots whose fields go to it at each refresh, in order.
    send: Vec<Vec<u32>>,
    /// Per rank, the slots its refresh fills, in order.
    recv: Vec<Vec<u32>>,
    /// Every rank holds the whole particle set (at the start, after a restore): the next
    /// partition keeps what it owns without moving anything.
    pub replicated: bool,
    /// Which of the state's arrays are in use, in [`State::each_field`]'s order.
    allocated: Vec<bool>,
    /// Halo refreshes so far, the bytes this rank sent in them, and their wall time.
    pub refreshes: u64,
    /// See `refreshes`.
    pub halo_bytes: u64,
    /// See `refreshes`.
    pub halo_seconds: f64,
    /// Particles that changed rank at rebuilds so far.
    pub migrated: u64,
    /// Times the whole state was gathered on rank 0 so far.
    pub gathers: u64,
    /// Bytes of one particle's record.
    record: usize,
    /// On the gathered whole state, the figures of the rank 0 it was gathered from.
    figures: Option<crate::io::report::HaloStats>,
}

impl Layout {
    /// A layout for a rank holding the whole state, replicated.
    pub(crate) fn replicated<V: Vector>(state: &mut State<V>) -> Self {
        struct Mask(Vec<bool>);
        impl EachField for Mask {
            fn apply<T: Copy>(&mut self, v: &mut Vec<T>) {
                self.0.push(!v.is_empty());
            }
        }
        let mut m = Mask(Vec::new());
        state.each_field(&mut m);
        let mut l = Layout { owned: 0..state.len(), replicated: true, allocated: m.0, ..Default::default() };
        l.record = l.record_bytes(state);
        l
    }

    /// The figures for the report.
    pub fn stats(&self) -> crate::io::report::HaloStats {
        if let Some(f) = &self.figures {
            return f.clone();
        }
        crate::io::report::HaloStats {
            owned: self.owned.len(),
            halo: self.recv.iter().map(Vec::len).sum(),
            record_bytes: self.record,
            refreshes: self.refreshes,
            bytes_sent: self.halo_bytes,
            seconds: self.halo_seconds,
            migrated: self.migrated,
            gathers: self.gathers,
        }
    }

    /// Bytes of one particle's record (every array in use).
    pub(crate) fn record_bytes<V: Vector>(&self, state: &mut State<V>) -> usize {
        let mut p = Pack { slots: &[], allocated: &self.allocated, k: 0, buf: Vec::new(), per: 0 };
        state.each_field(&mut p);
        p.per
    }
}

/// `Σ f(i)` over the owned particles: partial sums per chunk of each block, combined over all
/// ranks in block order. The same bits for any number of ranks and threads.
pub fn ordered_sum<T>(layout: &Layout, comm: &dyn Comm, f: impl Fn(usize) -> T + Sync) -> T
where
    T: Copy + Send + Default + std::ops::Add<Output = T>,
{
    let chunks: Vec<Range<usize>> = layout
        .blocks
        .iter()
        .flat_map(|b| (b.start..b.end).step_by(CHUNK).map(move |s| s..(s + CHUNK).min(b.end)))
        .collect();
    let partial: Vec<T> = chunks.into_par_iter().map(|c| c.fold(T::default(), |acc, i| acc + f(i))).collect();
    comm::gather_all(comm, &partial).into_iter().fold(T::default(), |acc, s| acc + s)
}

/// Refreshes the halo entries of a per-slot vector from their owners (the implicit step's
/// iterates).
pub fn sync_vec<T: Copy>(layout: &Layout, comm: &dyn Comm, v: &mut [T]) {
    if comm.size() == 1 {
        return;
    }
    let send: Vec<Vec<u8>> = layout
        .send
        .iter()
        .map(|s| {
            let mut b = Vec::with_capacity(s.len() * std::mem::size_of::<T>());
            for &i in s {
                put(&mut b, &v[i as usize]);
            }
            b
        })
        .collect();
    for (r, bytes) in comm.exchange(send).iter().enumerate() {
        let mut at = 0;
        for &i in &layout.recv[r] {
            v[i as usize] = take(bytes, &mut at);
        }
    }
}

/// Packs the arrays in use at `slots`, array after array.
struct Pack<'a> {
    slots: &'a [u32],
    allocated: &'a [bool],
    k: usize,
    buf: Vec<u8>,
    /// Bytes per particle.
    per: usize,
}

impl EachField for Pack<'_> {
    fn apply<T: Copy>(&mut self, v: &mut Vec<T>) {
        let on = self.allocated[self.k];
        self.k += 1;
        if !on {
            return;
        }
        self.per += std::mem::size_of::<T>();
        for &s in self.slots {
            put(&mut self.buf, &v[s as usize]);
        }
    }
}

/// Packs one array at `slots` (nothing where it is not in use: the same on every rank).
struct PackOne<'a> {
    slots: &'a [u32],
    buf: &'a mut Vec<u8>,
}

impl EachField for PackOne<'_> {
    fn apply<T: Copy>(&mut self, v: &mut Vec<T>) {
        if v.is_empty() {
            return;
        }
        for &s in self.slots {
            put(self.buf, &v[s as usize]);
        }
    }
}

/// Writes one array packed by [`PackOne`] into `slots`.
struct ScatterOne<'a> {
    slots: &'a [u32],
    bytes: &'a [u8],
    at: &'a mut usize,
}

impl EachField for ScatterOne<'_> {
    fn apply<T: Copy>(&mut self, v: &mut Vec<T>) {
        if v.is_empty() {
            return;
        }
        for &s in self.slots {
            v[s as usize] = take(self.bytes, self.at);
        }
    }
}

/// Appends `count` records packed by [`Pack`].
struct Append<'a> {
    count: usize,
    allocated: &'a [bool],
    k: usize,
    bytes: &'a [u8],
    at: usize,
}

impl EachField for Append<'_> {
    fn apply<T: Copy>(&mut self, v: &mut Vec<T>) {
        let on = self.allocated[self.k];
        self.k += 1;
        if !on {
            return;
        }
        v.reserve(self.count);
        for _ in 0..self.count {
            v.push(take(self.bytes, &mut self.at));
        }
    }
}

/// Keeps the slots where `keep` holds, in order.
struct Retain<'a> {
    keep: &'a [bool],
    allocated: &'a [bool],
    k: usize,
}

impl EachField for Retain<'_> {
    fn apply<T: Copy>(&mut self, v: &mut Vec<T>) {
        let on = self.allocated[self.k];
        self.k += 1;
        if !on {
            return;
        }
        let mut w = 0;
        for r in 0..v.len() {
            if self.keep[r] {
                v[w] = v[r];
                w += 1;
            }
        }
        v.truncate(w);
    }
}

/// The records of `slots`, with their count first.
fn pack<V: Vector>(state: &mut State<V>, allocated: &[bool], slots: &[u32]) -> Vec<u8> {
    let mut p = Pack { slots, allocated, k: 0, buf: Vec::new(), per: 0 };
    p.buf.extend_from_slice(&(slots.len() as u64).to_le_bytes());
    state.each_field(&mut p);
    p.buf
}

/// Appends the records of a message from [`pack`]; returns how many.
fn append<V: Vector>(state: &mut State<V>, allocated: &[bool], bytes: &[u8]) -> usize {
    if bytes.len() < 8 {
        return 0;
    }
    let count = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes")) as usize;
    let mut a = Append { count, allocated, k: 0, bytes, at: 8 };
    state.each_field(&mut a);
    count
}

/// Blocks to ranks: contiguous runs with about equal particle counts (each block to the rank
/// its middle particle falls to), so that the owners ascend with the blocks.
fn partition(counts: &[u64], ranks: usize) -> Vec<u32> {
    let total: u64 = counts.iter().sum();
    let mut acc = 0u64;
    counts
        .iter()
        .map(|&c| {
            let mid = acc as u128 * 2 + c as u128;
            acc += c;
            if total == 0 {
                0
            } else {
                ((mid * ranks as u128 / (2 * total as u128)) as usize).min(ranks - 1) as u32
            }
        })
        .collect()
}

/// The cell planes of rank `r`'s halo: the planes on either side of its run, wrapped where the
/// slowest axis is periodic, that it does not own.
fn halo_planes(owner: &[u32], r: u32, planes: usize, periodic: bool) -> Vec<usize> {
    let mine: Vec<usize> = (0..planes).filter(|&p| owner[block_of_plane(p, planes)] == r).collect();
    let (Some(&first), Some(&last)) = (mine.first(), mine.last()) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for q in [first as i64 - 1, last as i64 + 1] {
        let q = if periodic {
            q.rem_euclid(planes as i64) as usize
        } else if q < 0 || q >= planes as i64 {
            continue;
        } else {
            q as usize
        };
        if owner[block_of_plane(q, planes)] != r && !out.contains(&q) {
            out.push(q);
        }
    }
    out
}

impl<V: Vector> Simulation<V> {
    /// The neighbour search of a decomposed run (one rank is the special case without
    /// exchanges): partition, migration, halo, sort by cell and id, lists.
    pub(super) fn decomposed_search(&mut self, radius: f64) {
        let comm = self.comm.clone();
        let (size, me) = (comm.size(), comm.rank() as u32);
        let allocated = self.layout.allocated.clone();
        // Halo copies are rebuilt below; owned particles only from here.
        if size > 1 && !self.layout.replicated && self.layout.owned != (0..self.state.len()) {
            let owned = self.layout.owned.clone();
            let keep: Vec<bool> = (0..self.state.len()).map(|i| owned.contains(&i)).collect();
            self.state.each_field(&mut Retain { keep: &keep, allocated: &allocated, k: 0 });
        }
        let (min, max) = super::box_arrays(self.domain_min, self.domain_max);
        // Every rank's extent in one gather (finite values: min and max are exact).
        let extents = comm::gather_all(&*comm, &[self.cells.extent(&self.state.particles.pos)]);
        let (l, h) =
            extents.into_iter().fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(mut l, mut h), (a, b)| {
                for k in 0..3 {
                    (l[k], h[k]) = (l[k].min(a[k]), h[k].max(b[k]));
                }
                (l, h)
            });
        let bounds = self.cells.bounds(radius, min, max, l, h);
        self.cells.fit(radius, bounds);
        let planes = self.cells.planes();
        let nblocks = block_count(planes);
        let cells = &self.cells;
        let block: Vec<u32> =
            self.state.particles.pos.par_iter().map(|&p| block_of_plane(cells.plane_of(p), planes) as u32).collect();
        let mut counts = vec![0u64; nblocks];
        for &b in &block {
            counts[b as usize] += 1;
        }
        if !self.layout.replicated {
            counts = comm::sum_counts(&*comm, &counts);
        }
        let owner = partition(&counts, size);
        let dest: Vec<u32> = block.iter().map(|&b| owner[b as usize]).collect();
        // Migration: each particle to its block's owner.
        let keep: Vec<bool> = dest.iter().map(|&d| d == me).collect();
        if self.layout.replicated || size == 1 {
            if keep.iter().any(|k| !k) {
                self.state.each_field(&mut Retain { keep: &keep, allocated: &allocated, k: 0 });
            }
        } else {
            let mut slots = vec![Vec::new(); size];
            for (i, &d) in dest.iter().enumerate().filter(|(_, &d)| d != me) {
                slots[d as usize].push(i as u32);
            }
            self.layout.migrated += slots.iter().map(|s| s.len() as u64).sum::<u64>();
            let send: Vec<Vec<u8>> = slots.iter().map(|s| pack(&mut self.state, &allocated, s)).collect();
            self.state.each_field(&mut Retain { keep: &keep, allocated: &allocated, k: 0 });
            for (r, bytes) in comm.exchange(send).iter().enumerate() {
                if r as u32 != me {
                    append(&mut self.state, &allocated, bytes);
                }
            }
        }
        // Halo: the owned particles in the planes next to another rank's run go to it.
        let n_owned = self.state.len();
        let mut send_slots = vec![Vec::new(); size];
        let mut recv_slots = vec![Vec::new(); size];
        if size > 1 {
            // Per plane, the other ranks whose halo it is.
            let periodic = self.cells.slowest_periodic();
            let mut to: Vec<Vec<usize>> = vec![Vec::new(); planes];
            for r in (0..size).filter(|&r| r as u32 != me) {
                for q in halo_planes(&owner, r as u32, planes, periodic) {
                    to[q].push(r);
                }
            }
            let cells = &self.cells;
            for (i, &p) in self.state.particles.pos.iter().enumerate() {
                for &r in &to[cells.plane_of(p)] {
                    send_slots[r].push(i as u32);
                }
            }
            let send: Vec<Vec<u8>> = send_slots.iter().map(|s| pack(&mut self.state, &allocated, s)).collect();
            for (r, bytes) in comm.exchange(send).iter().enumerate() {
                if r as u32 != me {
                    let from = self.state.len();
                    let count = append(&mut self.state, &allocated, bytes);
                    recv_slots[r] = (from as u32..(from + count) as u32).collect();
                }
            }
        }
        // One order on every rank: by cell, then by id.
        let st = &mut self.state;
        if let Some(perm) = self.cells.rebuild_within(radius, bounds, &st.particles.pos, &st.particles.id) {
            st.permute(&perm);
            let mut inv = vec![0u32; perm.len()];
            for (new, &old) in perm.iter().enumerate() {
                inv[old as usize] = new as u32;
            }
            for s in send_slots.iter_mut().chain(recv_slots.iter_mut()) {
                for x in s.iter_mut() {
                    *x = inv[*x as usize];
                }
            }
            let lo = (0..n_owned).map(|o| inv[o] as usize).min().unwrap_or(0);
            self.layout.owned = lo..lo + n_owned;
            debug_assert!(
                (0..n_owned).all(|o| self.layout.owned.contains(&(inv[o] as usize))),
                "owned slots are one run"
            );
        } else {
            self.layout.owned = 0..n_owned;
        }
        let kind = &self.state.particles.kind;
        self.solid.clear();
        self.solid.extend(kind.iter().map(|k| *k == Kind::Wall));
        self.list.build(&self.cells, &self.state.particles.pos, &self.solid, radius);
        self.layout.blocks = (0..nblocks).filter(|&b| owner[b] == me).map(|b| self.list.blocks[b].clone()).collect();
        self.layout.send = send_slots;
        self.layout.recv = recv_slots;
        self.layout.replicated = false;
    }

    /// Refreshes the arrays `arrays` of the halo copies from their owners (those in use; see
    /// [`Stage::halo_writes`](crate::lower::schedule::Stage::halo_writes)).
    pub(super) fn sync_halo(&mut self, arrays: &[Array]) {
        if self.comm.size() == 1 || arrays.is_empty() {
            return;
        }
        let t0 = std::time::Instant::now();
        let lay = &self.layout;
        let send: Vec<Vec<u8>> = lay
            .send
            .iter()
            .map(|slots| {
                let mut buf = Vec::new();
                for &a in arrays {
                    self.state.each_array(a, &mut PackOne { slots, buf: &mut buf });
                }
                buf
            })
            .collect();
        self.layout.halo_bytes += send.iter().map(|b| b.len() as u64).sum::<u64>();
        let got = self.comm.exchange(send);
        let lay = &self.layout;
        for (r, bytes) in got.iter().enumerate() {
            let mut at = 0;
            for &a in arrays {
                self.state.each_array(a, &mut ScatterOne { slots: &lay.recv[r], bytes, at: &mut at });
            }
        }
        self.layout.refreshes += 1;
        self.layout.halo_seconds += t0.elapsed().as_secs_f64();
    }

    /// The run's state on rank 0, whole and in the single-process order, with its pair lists
    /// (for outputs, measures and checkpoints); `None` on the other ranks. Every rank must call it.
    pub fn gathered(&mut self) -> Option<Simulation<V>> {
        self.layout.gathers += 1;
        let comm = self.comm.clone();
        let owned: Vec<u32> = (self.layout.owned.start as u32..self.layout.owned.end as u32).collect();
        let mut msg = pack(&mut self.state, &self.layout.allocated, &owned);
        for &i in &owned {
            put(&mut msg, &self.list.built()[i as usize]);
        }
        let mut send = vec![Vec::new(); comm.size()];
        send[0] = msg;
        let got = comm.exchange(send);
        if comm.rank() != 0 {
            return None;
        }
        let mut sim = self.clone();
        let (allocated, per) = (&self.layout.allocated, self.layout.record);
        // Its particles come from every rank.
        let keep = vec![false; sim.state.len()];
        sim.state.each_field(&mut Retain { keep: &keep, allocated, k: 0 });
        let mut built: Vec<V> = Vec::new();
        for bytes in &got {
            let count = append(&mut sim.state, allocated, bytes);
            // The built positions follow the records.
            let mut at = 8 + count * per;
            for _ in 0..count {
                built.push(take(bytes, &mut at));
            }
        }
        sim.comm = comm::serial();
        let (ids, pos) = (sim.state.particles.id.clone(), std::mem::take(&mut sim.state.particles.pos));
        let rebuilds = sim.list.rebuilds;
        sim.relist(built, &ids, &pos);
        sim.list.rebuilds = rebuilds;
        // Rank 0's own exchange figures, for the report.
        sim.layout.figures = Some(self.layout.stats());
        Some(sim)
    }

    /// Rebuilds the decomposition and the pair lists as they were built, from the positions
    /// `built` they were built at (in any order: every rank sorts by cell and id), with every rank
    /// holding the whole state; then puts back the current positions `pos` of the particles `ids`.
    pub(super) fn relist(&mut self, built: Vec<V>, ids: &[u32], pos: &[V]) {
        self.state.particles.pos = built;
        self.layout = Layout::replicated(&mut self.state);
        self.decomposed_search(self.kernel.support() + self.list.skin);
        self.stale = false;
        let now = &self.state.particles.id;
        self.state.particles.pos = if now == ids {
            pos.to_vec()
        } else {
            let mut at = vec![usize::MAX; ids.iter().map(|&i| i as usize + 1).max().unwrap_or(0)];
            for (k, &i) in ids.iter().enumerate() {
                at[i as usize] = k;
            }
            now.iter().map(|&i| pos[at[i as usize]]).collect()
        };
    }

    /// The slots of the particles this rank owns (all of them on one process).
    pub fn owned(&self) -> Range<usize> {
        if self.comm.size() == 1 {
            0..self.state.len()
        } else {
            self.layout.owned.clone()
        }
    }

    /// The ranks' communicator.
    pub fn comm(&self) -> &dyn Comm {
        &*self.comm
    }

    /// The decomposition's figures.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }
}
