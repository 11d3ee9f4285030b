//! Cell-list neighbour search with periodic wrap-around.
//!
//! Cells are at least one kernel support wide, so a particle's neighbours lie in its own and the
//! adjacent cells. Each rebuild sorts the particles by cell (a stable counting sort), so neighbours are
//! close in memory and every sum visits its terms in one fixed order: results do not depend on the
//! thread count. Periodic axes use the minimum-image distance (the lowering guarantees a periodic length
//! of at least two supports, so one image per pair suffices) instead of ghost copies.

use crate::math::Vector;

/// The grid and the particles' order in it.
#[derive(Clone, Debug, Default)]
pub struct CellList {
    dim: usize,
    /// Cells per axis.
    pub n: [usize; 3],
    lo: [f64; 3],
    inv_size: [f64; 3],
    periodic: [bool; 3],
    /// Periodic lengths (0 on open axes).
    pub period: [f64; 3],
    /// `starts[c]..starts[c + 1]` are the particles of cell `c` (after sorting).
    pub starts: Vec<u32>,
    /// For each cell, the distinct cells to visit (itself included), in a fixed order.
    pub stencil: Vec<Vec<u32>>,
    keys: Vec<u32>,
}

impl CellList {
    /// A grid for `dim` axes with cells at least `support` wide. `lo`/`hi` bound open axes (the
    /// particles' extent is used there); periodic axes span exactly `[min, max)`.
    pub fn new(dim: usize, support: f64, min: [f64; 3], max: [f64; 3], periodic: [bool; 3]) -> Self {
        let mut c = CellList { dim, periodic, ..Default::default() };
        c.resize(support, min, max);
        c
    }

    fn resize(&mut self, support: f64, min: [f64; 3], max: [f64; 3]) {
        let mut n = [1usize; 3];
        for a in 0..self.dim {
            let len = (max[a] - min[a]).max(support);
            // Bound the grid so that a runaway particle cannot make it enormous.
            n[a] = ((len / support).floor() as usize).clamp(1, 1 << 16);
            self.lo[a] = min[a];
            self.inv_size[a] = n[a] as f64 / len;
            self.period[a] = if self.periodic[a] { max[a] - min[a] } else { 0.0 };
        }
        if n != self.n || self.stencil.is_empty() {
            self.n = n;
            self.stencil = (0..n[0] * n[1] * n[2]).map(|c| self.neighbour_cells(c)).collect();
        }
    }

    fn neighbour_cells(&self, c: usize) -> Vec<u32> {
        let ix = [c % self.n[0], (c / self.n[0]) % self.n[1], c / (self.n[0] * self.n[1])];
        let mut out = Vec::with_capacity(27);
        let r = |a: usize| if a < self.dim { 1i64 } else { 0 };
        for dz in -r(2)..=r(2) {
            for dy in -r(1)..=r(1) {
                for dx in -r(0)..=r(0) {
                    let mut j = [0usize; 3];
                    let mut ok = true;
                    for (a, d) in [dx, dy, dz].into_iter().enumerate() {
                        let n = self.n[a] as i64;
                        let v = ix[a] as i64 + d;
                        j[a] = if self.periodic[a] {
                            v.rem_euclid(n) as usize
                        } else if v < 0 || v >= n {
                            ok = false;
                            0
                        } else {
                            v as usize
                        };
                    }
                    if ok {
                        let k = (j[0] + self.n[0] * (j[1] + self.n[1] * j[2])) as u32;
                        if !out.contains(&k) {
                            out.push(k);
                        }
                    }
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// Bytes held (cell starts, stencils, the particles' cell keys).
    pub fn bytes(&self) -> usize {
        (self.starts.capacity() + self.keys.capacity()) * 4
            + self.stencil.iter().map(|s| s.capacity() * 4 + std::mem::size_of::<Vec<u32>>()).sum::<usize>()
    }

    /// The cell of a position.
    #[inline(always)]
    fn key<V: Vector>(&self, p: V) -> u32 {
        let mut k = 0usize;
        let mut stride = 1usize;
        for a in 0..self.dim {
            let f = ((p.get(a) - self.lo[a]) * self.inv_size[a]).floor();
            let n = self.n[a];
            let i = if self.periodic[a] {
                (f as i64).rem_euclid(n as i64) as usize
            } else {
                (f.max(0.0) as usize).min(n - 1)
            };
            k += i * stride;
            stride *= n;
        }
        k as u32
    }

    /// The extent of the finite positions on each open axis, `(lowest, highest)` (infinite
    /// where there are none): the grid's bounds, once every rank's are combined.
    pub fn extent<V: Vector>(&self, pos: &[V]) -> ([f64; 3], [f64; 3]) {
        let (mut l, mut h) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for a in (0..self.dim).filter(|&a| !self.periodic[a]) {
            for p in pos {
                let x = p.get(a);
                if x.is_finite() {
                    l[a] = l[a].min(x);
                    h[a] = h[a].max(x);
                }
            }
        }
        (l, h)
    }

    /// The grid's bounds: the box on periodic axes, the particles' extent `(l, h)` (from
    /// [`CellList::extent`]) on open ones.
    pub fn bounds(&self, support: f64, min: [f64; 3], max: [f64; 3], l: [f64; 3], h: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let (mut lo, mut hi) = (min, max);
        for a in (0..self.dim).filter(|&a| !self.periodic[a]) {
            if l[a].is_finite() {
                lo[a] = l[a];
                hi[a] = h[a] + 1e-9 * support;
            }
        }
        (lo, hi)
    }

    /// Sizes the grid for `bounds` (see [`CellList::bounds`]).
    pub fn fit(&mut self, support: f64, bounds: ([f64; 3], [f64; 3])) {
        self.resize(support, bounds.0, bounds.1);
    }

    /// Rebuilds the grid for the current positions and returns the permutation that sorts the
    /// particles by cell and, within a cell, by id (`perm[new] = old`), or `None` when they are
    /// already sorted. The order is a function of the positions and ids alone, so that any subset
    /// of the particles (one rank's) sorts as a subsequence of the whole.
    pub fn rebuild<V: Vector>(
        &mut self,
        support: f64,
        min: [f64; 3],
        max: [f64; 3],
        pos: &[V],
        ids: &[u32],
    ) -> Option<Vec<u32>> {
        let (l, h) = self.extent(pos);
        let b = self.bounds(support, min, max, l, h);
        self.rebuild_within(support, b, pos, ids)
    }

    /// [`CellList::rebuild`] on a grid with the given bounds (every rank's the same).
    pub fn rebuild_within<V: Vector>(
        &mut self,
        support: f64,
        bounds: ([f64; 3], [f64; 3]),
        pos: &[V],
        ids: &[u32],
    ) -> Option<Vec<u32>> {
        self.fit(support, bounds);
        let ncells = self.n[0] * self.n[1] * self.n[2];
        let mut keys = std::mem::take(&mut self.keys);
        keys.clear();
        keys.extend(pos.iter().map(|&p| self.key(p)));
        self.keys = keys;
        let mut counts = vec![0u32; ncells + 1];
        for &k in &self.keys {
            counts[k as usize + 1] += 1;
        }
        for c in 0..ncells {
            counts[c + 1] += counts[c];
        }
        self.starts = counts;
        let keys = &self.keys;
        let sorted = (1..keys.len()).all(|i| keys[i - 1] < keys[i] || (keys[i - 1] == keys[i] && ids[i - 1] < ids[i]));
        if sorted {
            return None;
        }
        let mut next = self.starts.clone();
        let mut perm = vec![0u32; pos.len()];
        for (old, &k) in self.keys.iter().enumerate() {
            perm[next[k as usize] as usize] = old as u32;
            next[k as usize] += 1;
        }
        for c in 0..ncells {
            let cell = &mut perm[self.starts[c] as usize..self.starts[c + 1] as usize];
            if cell.len() > 1 {
                cell.sort_unstable_by_key(|&o| ids[o as usize]);
            }
        }
        Some(perm)
    }

    /// The cell plane along the slowest axis of the cell order that a position lies in.
    #[inline]
    pub fn plane_of<V: Vector>(&self, p: V) -> usize {
        self.key(p) as usize / self.plane_cells()
    }

    /// Cells per plane of the slowest axis.
    pub fn plane_cells(&self) -> usize {
        self.n[..self.dim - 1].iter().product()
    }

    /// Number of cell planes along the slowest axis.
    pub fn planes(&self) -> usize {
        self.n[self.dim - 1]
    }

    /// True where the slowest axis is periodic.
    pub fn slowest_periodic(&self) -> bool {
        self.periodic[self.dim - 1]
    }

    /// The cell of particle slot `i` after the last rebuild and permutation.
    #[inline]
    pub fn cell_of<V: Vector>(&self, p: V) -> usize {
        self.key(p) as usize
    }

    /// `r_i - r_j` with the minimum image on periodic axes.
    #[inline(always)]
    pub fn delta<V: Vector>(&self, pi: V, pj: V) -> V {
        (pi - pj).minimum_image(&self.period)
    }
}

/// Verlet neighbour lists with a skin, in compressed rows: each particle's neighbours within
/// `support + skin` (itself and wall-wall pairs left out: they never interact), by ascending slot,
/// rebuilt with a re-sort by cell only once some particle has moved more than half the skin.
///
/// Kernel values are computed where they are used, so there is no per-pair buffer. The hot passes
/// are symmetric ([`VerletList::symmetric`]: each pair once, its two contributions added to both
/// particles in an order fixed by the list); the others gather over each particle's row in its
/// fixed order. Either way the result does not depend on the thread count, and momentum is
/// conserved to round-off (a pair's two contributions are exact negatives).
#[derive(Clone, Debug, Default)]
pub struct VerletList<V: Vector> {
    /// `entries[offsets[i]..offsets[i + 1]]` is particle `i`'s row.
    pub offsets: Vec<u32>,
    /// The rows' neighbour slots, ascending within each row.
    pub entries: Vec<u32>,
    /// Per row: the first entry with `j > i` (the row's upper half starts there).
    upper: Vec<u32>,
    /// Per row: the first entry whose partner lies outside the row's block.
    outside: Vec<u32>,
    /// The blocks of the symmetric passes: slot ranges of whole cell planes along the slowest
    /// axis, at least two planes each (see [`VerletList::symmetric`]).
    pub blocks: Vec<std::ops::Range<usize>>,
    /// Positions when the list was built.
    built: Vec<V>,
    /// Extra radius beyond the support.
    pub skin: f64,
    /// Number of rebuilds so far.
    pub rebuilds: u64,
}

/// The blocks of the symmetric passes: slot ranges of two or more whole cell planes along the
/// slowest axis of the cell order (one block where there are fewer than four planes).
fn blocks_of(cells: &CellList, n: usize) -> Vec<std::ops::Range<usize>> {
    let planes = cells.planes();
    let plane_cells: usize = cells.n[..cells.dim - 1].iter().product();
    if planes < 4 || cells.starts.len() < planes * plane_cells + 1 {
        return std::iter::once(0..n).collect();
    }
    let start = |p: usize| cells.starts[p * plane_cells] as usize;
    let count = planes / 2;
    (0..count).map(|b| start(2 * b)..if b + 1 == count { n } else { start(2 * b + 2) }).collect()
}

/// Number of blocks of the symmetric passes for `planes` cell planes (see [`blocks_of`]).
pub fn block_count(planes: usize) -> usize {
    if planes < 4 {
        1
    } else {
        planes / 2
    }
}

/// The block of the symmetric passes that cell plane `plane` of `planes` belongs to.
pub fn block_of_plane(plane: usize, planes: usize) -> usize {
    (plane / 2).min(block_count(planes) - 1)
}

/// Where a symmetric pass adds its contributions: one per-particle slice, or two side by side.
pub trait Sink: Sync {
    /// One particle's contribution.
    type Item: Copy + Send;
    /// `a += b`.
    fn accumulate(a: &mut Self::Item, b: Self::Item);
    /// `out[i] += v`.
    ///
    /// # Safety
    /// No other task may access slot `i` during the call.
    unsafe fn add(&self, i: usize, v: Self::Item);
    /// `out[i]`.
    ///
    /// # Safety
    /// As for [`Sink::add`].
    unsafe fn get(&self, i: usize) -> Self::Item;
    /// `out[i] = v`.
    ///
    /// # Safety
    /// As for [`Sink::add`].
    unsafe fn set(&self, i: usize, v: Self::Item);
}

/// A slice written from several tasks at slots that the caller proves disjoint.
pub struct Shared<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: access goes through `add`, whose callers guarantee that no two tasks touch one slot.
unsafe impl<T: Send> Sync for Shared<'_, T> {}
unsafe impl<T: Send> Send for Shared<'_, T> {}

impl<'a, T> Shared<'a, T> {
    /// Borrows `s` for a symmetric pass.
    pub fn new(s: &'a mut [T]) -> Self {
        Shared { ptr: s.as_mut_ptr(), len: s.len(), _borrow: std::marker::PhantomData }
    }
}

impl<T: Copy + Send + std::ops::AddAssign> Sink for Shared<'_, T> {
    type Item = T;
    #[inline(always)]
    fn accumulate(a: &mut T, b: T) {
        *a += b;
    }
    #[inline(always)]
    unsafe fn add(&self, i: usize, v: T) {
        assert!(i < self.len);
        *self.ptr.add(i) += v;
    }
    #[inline(always)]
    unsafe fn get(&self, i: usize) -> T {
        assert!(i < self.len);
        *self.ptr.add(i)
    }
    #[inline(always)]
    unsafe fn set(&self, i: usize, v: T) {
        assert!(i < self.len);
        *self.ptr.add(i) = v;
    }
}

impl<A: Sink, B: Sink> Sink for (A, B) {
    type Item = (A::Item, B::Item);
    #[inline(always)]
    fn accumulate(a: &mut Self::Item, b: Self::Item) {
        A::accumulate(&mut a.0, b.0);
        B::accumulate(&mut a.1, b.1);
    }
    #[inline(always)]
    unsafe fn add(&self, i: usize, v: Self::Item) {
        self.0.add(i, v.0);
        self.1.add(i, v.1);
    }
    #[inline(always)]
    unsafe fn get(&self, i: usize) -> Self::Item {
        (self.0.get(i), self.1.get(i))
    }
    #[inline(always)]
    unsafe fn set(&self, i: usize, v: Self::Item) {
        self.0.set(i, v.0);
        self.1.set(i, v.1);
    }
}

/// Rows per task of the parallel build (below it a range is filled serially).
const ROWS_PER_TASK: usize = 512;

/// Calls `fill(i, row_i)` for every particle `i` in `range`, in parallel over halves of the range:
/// the rows are disjoint slices of a per-entry buffer `entries` (the list's own, or one indexed
/// like it), split at their offsets (no allocation).
pub fn for_each_row<T: Send>(
    entries: &mut [T],
    offsets: &[u32],
    range: std::ops::Range<usize>,
    fill: &(impl Fn(usize, &mut [T]) + Sync),
) {
    // A zero-sized second buffer: no allocation, and one splitting routine for both.
    let mut none = vec![(); entries.len()];
    for_each_row2(entries, &mut none, offsets, range, &|i, row: &mut [T], _: &mut [()]| fill(i, row));
}

/// [`for_each_row`] over two per-entry buffers at once: `fill(i, row_a, row_b)`.
pub fn for_each_row2<A: Send, B: Send>(
    a: &mut [A],
    b: &mut [B],
    offsets: &[u32],
    range: std::ops::Range<usize>,
    fill: &(impl Fn(usize, &mut [A], &mut [B]) + Sync),
) {
    if range.len() <= ROWS_PER_TASK {
        let (mut ra, mut rb) = (a, b);
        for i in range {
            let len = offsets[i + 1] as usize - offsets[i] as usize;
            let (xa, ta) = ra.split_at_mut(len);
            let (xb, tb) = rb.split_at_mut(len);
            fill(i, xa, xb);
            (ra, rb) = (ta, tb);
        }
        return;
    }
    let mid = range.start + range.len() / 2;
    let at = offsets[mid] as usize - offsets[range.start] as usize;
    let (a0, a1) = a.split_at_mut(at);
    let (b0, b1) = b.split_at_mut(at);
    rayon::join(
        || for_each_row2(a0, b0, offsets, range.start..mid, fill),
        || for_each_row2(a1, b1, offsets, mid..range.end, fill),
    );
}

impl<V: Vector> VerletList<V> {
    /// An empty list with the given skin.
    pub fn new(skin: f64) -> Self {
        VerletList { skin, ..Default::default() }
    }

    /// Visits particle `i`'s candidates within `r2` in ascending slot order. Stencil cells are
    /// ascending and hold ascending slots (particles are sorted by cell), so the row comes out
    /// sorted without a sort.
    #[inline(always)]
    fn visit(cells: &CellList, pos: &[V], solid: &[bool], r2: f64, i: usize, mut f: impl FnMut(u32)) {
        let pi = pos[i];
        for &c in &cells.stencil[cells.cell_of(pi)] {
            for j in cells.starts[c as usize]..cells.starts[c as usize + 1] {
                let ju = j as usize;
                if ju != i && !(solid[i] && solid[ju]) && cells.delta(pi, pos[ju]).length_squared() < r2 {
                    f(j);
                }
            }
        }
    }

    /// Builds the rows for positions already sorted by `cells`; `solid[i]` marks particles that
    /// never interact with each other (walls). Two parallel passes, count then fill, into the
    /// list's own buffers.
    pub fn build(&mut self, cells: &CellList, pos: &[V], solid: &[bool], radius: f64) {
        use rayon::prelude::*;
        let r2 = radius * radius;
        let n = pos.len();
        self.offsets.resize(n + 1, 0);
        self.offsets[0] = 0;
        self.offsets[1..].par_iter_mut().enumerate().for_each(|(i, c)| {
            let mut count = 0u32;
            Self::visit(cells, pos, solid, r2, i, |_| count += 1);
            *c = count;
        });
        for i in 0..n {
            self.offsets[i + 1] += self.offsets[i];
        }
        self.entries.resize(self.offsets[n] as usize, 0);
        for_each_row(&mut self.entries, &self.offsets, 0..n, &|i, row: &mut [u32]| {
            let mut k = 0;
            Self::visit(cells, pos, solid, r2, i, |j| {
                row[k] = j;
                k += 1;
            });
            debug_assert!(row.windows(2).all(|w| w[0] < w[1]), "rows ascend");
        });
        self.blocks = blocks_of(cells, n);
        let mut block_end = vec![0u32; n];
        for b in &self.blocks {
            block_end[b.clone()].fill(b.end as u32);
        }
        self.upper.resize(n, 0);
        self.outside.resize(n, 0);
        let (entries, offsets) = (&self.entries, &self.offsets);
        self.upper.par_iter_mut().zip(self.outside.par_iter_mut()).enumerate().for_each(|(i, (up, out))| {
            let row = &entries[offsets[i] as usize..offsets[i + 1] as usize];
            *up = offsets[i] + row.partition_point(|&j| (j as usize) < i) as u32;
            *out = offsets[i] + row.partition_point(|&j| j < block_end[i]) as u32;
        });
        self.built.clear();
        self.built.extend_from_slice(pos);
        self.rebuilds += 1;
    }

    /// One block's rows in ascending order, with their upper partners inside the block or
    /// (`outside`) those outside it; the number of pairs that contributed.
    fn sweep<S: Sink, R: Rows<S>>(&self, rows: std::ops::Range<usize>, outside: bool, shared: &S, visit: &R) -> u64 {
        let mut count = 0;
        for i in rows {
            let (a, m, b) = (self.upper[i] as usize, self.outside[i] as usize, self.offsets[i + 1] as usize);
            let range = if outside { m..b } else { a..m };
            if range.is_empty() {
                continue;
            }
            // SAFETY: inside: `i` and its partners lie in this block, which only this task
            // touches. Outside: the slots one block's task writes, its own rows with partners
            // outside it and those partners, are written by no other task (see `symmetric`;
            // `blocks_of` keeps two planes a block). Row `i`'s own sum is kept in a register
            // while the row is walked: its partners are all above `i`, so nothing else writes
            // slot `i` meanwhile, and the additions are the same in the same order.
            let mut own = unsafe { shared.get(i) };
            count += unsafe { visit.row(i, range.start, &self.entries[range], &mut own, shared) };
            unsafe { shared.set(i, own) };
        }
        count
    }

    /// Positions at the last build.
    pub fn built(&self) -> &[V] {
        &self.built
    }

    /// Number of entries (each pair counted from both sides, fluid-wall pairs included).
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when there is no entry.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The entry range of particle `i`'s row.
    #[inline(always)]
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }

    /// Particle `i`'s neighbour slots, ascending.
    #[inline(always)]
    pub fn row(&self, i: usize) -> &[u32] {
        &self.entries[self.range(i)]
    }

    /// Particle `i`'s partners with their entry index, `(j, k)`, in the fixed gather order
    /// (ascending `j`): per-entry buffers are indexed by `k`.
    #[inline(always)]
    pub fn partners(&self, i: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        let r = self.range(i);
        self.entries[r.clone()].iter().zip(r).map(|(&j, k)| (j as usize, k))
    }

    /// Bytes held (rows, offsets and the positions at the last build).
    pub fn bytes(&self) -> usize {
        self.entries.capacity() * 4
            + (self.offsets.capacity() + self.upper.capacity() + self.outside.capacity()) * 4
            + self.built.capacity() * std::mem::size_of::<V>()
    }

    /// A symmetric pass: `pair(i, j, k)` (`k` the pair's entry in row `i`) is evaluated once for
    /// each pair `i < j` and returns the
    /// contributions `(to_i, to_j)`, added to `out[i]` and `out[j]` (which start as they are).
    ///
    /// Each particle's sum is made in an order that depends on the list alone, never on the thread
    /// count. First, in parallel over the blocks, each block's rows in ascending order with their
    /// partners inside the block: a particle receives its lower partners' contributions by
    /// ascending slot, then its own row's, as a gather would. Then, in parallel over the blocks,
    /// each block's rows with their partners outside it. The partners of a block's rows lie at
    /// most one cell plane away (cells are a support wide), in the next block's first plane or,
    /// across a periodic wrap, in the last block's last plane; with at least two planes a block,
    /// the cells one block writes in this second phase are written by no other.
    pub fn symmetric<S: Sink>(
        &self,
        shared: S,
        pair: &(impl Fn(usize, usize, usize) -> Option<(S::Item, S::Item)> + Sync),
    ) -> u64 {
        self.symmetric_rows(shared, &EachPair(pair))
    }

    /// [`VerletList::symmetric`] with the rows handed whole to `visit` (which may, say, compute
    /// a chunk of kernel values at once), in the same order.
    pub fn symmetric_rows<S: Sink, R: Rows<S>>(&self, shared: S, visit: &R) -> u64 {
        use rayon::prelude::*;
        let blocks = &self.blocks;
        let inside: u64 = blocks.par_iter().map(|b| self.sweep(b.clone(), false, &shared, visit)).sum();
        let outside: u64 = blocks.par_iter().map(|b| self.sweep(b.clone(), true, &shared, visit)).sum();
        inside + outside
    }
}

/// What a symmetric pass does with a row's upper partners (see [`VerletList::symmetric_rows`]).
pub trait Rows<S: Sink>: Sync {
    /// Adds the contributions of the pairs of `i` with `partners` (its row's entries from
    /// `first` on, in order) to `own` (row `i`'s sum) and, through `shared`, to each partner's;
    /// returns how many pairs contributed.
    ///
    /// # Safety
    /// The caller guarantees that no other task touches `i` or `partners` during the call; the
    /// implementation writes `shared` at `partners` only.
    unsafe fn row(&self, i: usize, first: usize, partners: &[u32], own: &mut S::Item, shared: &S) -> u64;
}

/// A row visitor from a per-pair function `pair(i, j, k)`, `k` the pair's entry.
struct EachPair<'f, F>(&'f F);

impl<S: Sink, F: Fn(usize, usize, usize) -> Option<(S::Item, S::Item)> + Sync> Rows<S> for EachPair<'_, F> {
    #[inline(always)]
    unsafe fn row(&self, i: usize, first: usize, partners: &[u32], own: &mut S::Item, shared: &S) -> u64 {
        let mut count = 0;
        for (k, &j) in (first..).zip(partners) {
            if let Some((ci, cj)) = (self.0)(i, j as usize, k) {
                count += 1;
                S::accumulate(own, ci);
                shared.add(j as usize, cj);
            }
        }
        count
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn finds_exactly_the_brute_force_pairs_with_periodic_wrap() {
        let mut pos = Vec::new();
        let mut s = 12345u64;
        for _ in 0..400 {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let x = (s >> 11) as f64 / (1u64 << 53) as f64;
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let y = (s >> 11) as f64 / (1u64 << 53) as f64;
            pos.push(DVec2::new(x * 1.0, y * 0.7 - 0.1));
        }
        let support = 0.13;
        let mut cl = CellList::new(2, support, [0.0, 0.0, 0.0], [1.0, 0.6, 0.0], [true, false, false]);
        let ids: Vec<u32> = (0..pos.len() as u32).collect();
        let perm = cl.rebuild(support, [0.0, 0.0, 0.0], [1.0, 0.6, 0.0], &pos, &ids).unwrap();
        let sorted: Vec<DVec2> = perm.iter().map(|&o| pos[o as usize]).collect();
        for i in 0..sorted.len() {
            let c = cl.cell_of(sorted[i]);
            let mut found = Vec::new();
            for &nc in &cl.stencil[c] {
                for j in cl.starts[nc as usize]..cl.starts[nc as usize + 1] {
                    if cl.delta(sorted[i], sorted[j as usize]).length() < support {
                        found.push(j as usize);
                    }
                }
            }
            found.sort_unstable();
            let brute: Vec<usize> = (0..sorted.len())
                .filter(|&j| {
                    let mut d = sorted[i] - sorted[j];
                    d.x -= d.x.round();
                    d.length() < support
                })
                .collect();
            assert_eq!(found, brute, "particle {i}");
        }
    }
}
