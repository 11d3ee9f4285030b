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

    /// Rebuilds the grid for the current positions and returns the permutation that sorts the
    /// particles by cell (`perm[new] = old`), or `None` when they are already sorted.
    pub fn rebuild<V: Vector>(&mut self, support: f64, min: [f64; 3], max: [f64; 3], pos: &[V]) -> Option<Vec<u32>> {
        let mut lo = min;
        let mut hi = max;
        for a in 0..self.dim {
            if !self.periodic[a] {
                let (mut l, mut h) = (f64::INFINITY, f64::NEG_INFINITY);
                for p in pos {
                    let x = p.get(a);
                    if x.is_finite() {
                        l = l.min(x);
                        h = h.max(x);
                    }
                }
                if l.is_finite() {
                    lo[a] = l;
                    hi[a] = h + 1e-9 * support;
                }
            }
        }
        self.resize(support, lo, hi);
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
        let sorted = self.keys.windows(2).all(|w| w[0] <= w[1]);
        if sorted {
            return None;
        }
        let mut next = self.starts.clone();
        let mut perm = vec![0u32; pos.len()];
        for (old, &k) in self.keys.iter().enumerate() {
            perm[next[k as usize] as usize] = old as u32;
            next[k as usize] += 1;
        }
        Some(perm)
    }

    /// The cell of particle slot `i` after the last rebuild and permutation.
    #[inline]
    pub fn cell_of<V: Vector>(&self, p: V) -> usize {
        self.key(p) as usize
    }

    /// `r_i - r_j` with the minimum image on periodic axes.
    #[inline(always)]
    pub fn delta<V: Vector>(&self, pi: V, pj: V) -> V {
        let mut d = pi - pj;
        for a in 0..V::DIM {
            let l = self.period[a];
            if l > 0.0 {
                let x = d.get(a);
                if x > 0.5 * l {
                    d.set(a, x - l);
                } else if x < -0.5 * l {
                    d.set(a, x + l);
                }
            }
        }
        d
    }
}

/// Verlet neighbour lists with a skin: each particle's candidates within `support + skin`, rebuilt
/// (with a re-sort by cell) only once some particle has moved more than half the skin, so the per-step
/// passes visit about a third of the candidates a cell scan would.
#[derive(Clone, Debug, Default)]
pub struct VerletList<V: Vector> {
    /// `idx[offsets[i]..offsets[i + 1]]` are the candidates of particle `i` (itself excluded), in
    /// cell order.
    pub offsets: Vec<u32>,
    /// Candidate indices.
    pub idx: Vec<u32>,
    /// `W'(r)/r` of each entry at the current positions (0 beyond the support), written by the
    /// density pass and read by the force pass.
    pub dwr: Vec<f64>,
    /// Positions when the list was built.
    built: Vec<V>,
    /// Extra radius beyond the support.
    pub skin: f64,
    /// Number of rebuilds so far.
    pub rebuilds: u64,
}

impl<V: Vector> VerletList<V> {
    /// An empty list with the given skin.
    pub fn new(skin: f64) -> Self {
        VerletList { skin, ..Default::default() }
    }

    /// True when the list must be rebuilt: never built, particle count changed, or some particle
    /// moved more than half the skin since the build.
    pub fn stale(&self, cells: &CellList, pos: &[V]) -> bool {
        use rayon::prelude::*;
        if self.built.len() != pos.len() || self.offsets.is_empty() {
            return true;
        }
        let half2 = 0.25 * self.skin * self.skin;
        pos.par_iter().zip(self.built.par_iter()).any(|(&p, &b)| {
            let d2 = cells.delta(p, b).length_squared();
            d2.is_nan() || d2 > half2
        })
    }

    /// Builds the lists for positions already sorted by `cells`.
    pub fn build(&mut self, cells: &CellList, pos: &[V], radius: f64) {
        use rayon::prelude::*;
        let r2 = radius * radius;
        let lists: Vec<Vec<u32>> = (0..pos.len())
            .into_par_iter()
            .map(|i| {
                let pi = pos[i];
                let mut out = Vec::with_capacity(48);
                for &c in &cells.stencil[cells.cell_of(pi)] {
                    for j in cells.starts[c as usize]..cells.starts[c as usize + 1] {
                        if j as usize != i && cells.delta(pi, pos[j as usize]).length_squared() < r2 {
                            out.push(j);
                        }
                    }
                }
                out
            })
            .collect();
        self.offsets.clear();
        self.offsets.reserve(pos.len() + 1);
        self.offsets.push(0);
        self.idx.clear();
        for l in &lists {
            self.idx.extend_from_slice(l);
            self.offsets.push(self.idx.len() as u32);
        }
        self.dwr.clear();
        self.dwr.resize(self.idx.len(), 0.0);
        self.built = pos.to_vec();
        self.rebuilds += 1;
    }

    /// The candidates of every particle with their mutable `W'/r` slots, for a parallel pass.
    pub fn segments_mut(&mut self) -> Vec<(&[u32], &mut [f64])> {
        let mut out = Vec::with_capacity(self.offsets.len().saturating_sub(1));
        let mut idx: &[u32] = &self.idx;
        let mut dwr: &mut [f64] = &mut self.dwr;
        for w in self.offsets.windows(2) {
            let n = (w[1] - w[0]) as usize;
            let (a, rest_i) = idx.split_at(n);
            let (b, rest_d) = std::mem::take(&mut dwr).split_at_mut(n);
            out.push((a, b));
            idx = rest_i;
            dwr = rest_d;
        }
        out
    }

    /// The candidates of particle `i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.idx[self.offsets[i] as usize..self.offsets[i + 1] as usize]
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
        let perm = cl.rebuild(support, [0.0, 0.0, 0.0], [1.0, 0.6, 0.0], &pos).unwrap();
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
