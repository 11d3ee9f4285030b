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

/// Verlet pair lists with a skin: every unordered pair within `support + skin` once (wall-wall pairs
/// left out: they never interact), rebuilt with a re-sort by cell only once some particle has moved
/// more than half the skin. Pair quantities (kernel values, pair forces) are computed once per pair
/// into per-pair buffers, and each particle then gathers its pairs in one fixed order: the lower
/// partners (`j < i`) by ascending `j`, then the upper ones by ascending `j`. The result does not
/// depend on the thread count, and the pair terms are exactly antisymmetric.
#[derive(Clone, Debug, Default)]
pub struct VerletList<V: Vector> {
    /// The pairs `[i, j]`, `i < j`, sorted by `(i, j)`.
    pub pairs: Vec<[u32; 2]>,
    /// `pairs[upper_off[i]..upper_off[i + 1]]` are the pairs whose first particle is `i`.
    pub upper_off: Vec<u32>,
    /// `lower[lower_off[i]..lower_off[i + 1]]` are the slots of the pairs whose second particle is `i`.
    pub lower_off: Vec<u32>,
    /// Pair slots, grouped by second particle, ascending first particle.
    pub lower: Vec<u32>,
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

    /// Builds the pairs for positions already sorted by `cells`; `solid[i]` marks particles that
    /// never interact with each other (walls).
    pub fn build(&mut self, cells: &CellList, pos: &[V], solid: &[bool], radius: f64) {
        use rayon::prelude::*;
        let r2 = radius * radius;
        let n = pos.len();
        let upper: Vec<Vec<u32>> = (0..n)
            .into_par_iter()
            .map(|i| {
                let pi = pos[i];
                let mut out = Vec::with_capacity(24);
                for &c in &cells.stencil[cells.cell_of(pi)] {
                    for j in cells.starts[c as usize]..cells.starts[c as usize + 1] {
                        let ju = j as usize;
                        if ju > i && !(solid[i] && solid[ju]) && cells.delta(pi, pos[ju]).length_squared() < r2 {
                            out.push(j);
                        }
                    }
                }
                // Stencil cells are visited in ascending order and hold ascending slots, but a
                // periodic stencil can wrap: sort so the gather order is ascending `j`.
                out.sort_unstable();
                out
            })
            .collect();
        self.pairs.clear();
        self.upper_off.clear();
        self.upper_off.push(0);
        let mut lower_count = vec![0u32; n + 1];
        for (i, l) in upper.iter().enumerate() {
            for &j in l {
                self.pairs.push([i as u32, j]);
                lower_count[j as usize + 1] += 1;
            }
            self.upper_off.push(self.pairs.len() as u32);
        }
        for i in 0..n {
            lower_count[i + 1] += lower_count[i];
        }
        self.lower_off = lower_count;
        let mut next = self.lower_off.clone();
        self.lower = vec![0; self.pairs.len()];
        for (u, p) in self.pairs.iter().enumerate() {
            let j = p[1] as usize;
            self.lower[next[j] as usize] = u as u32;
            next[j] += 1;
        }
        self.built = pos.to_vec();
        self.rebuilds += 1;
    }

    /// Positions at the last build.
    pub fn built(&self) -> &[V] {
        &self.built
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// True when there is no pair.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// The slots of particle `i`'s lower pairs (partner `pairs[u][0] < i`).
    #[inline(always)]
    pub fn lower_of(&self, i: usize) -> &[u32] {
        &self.lower[self.lower_off[i] as usize..self.lower_off[i + 1] as usize]
    }

    /// Particle `i`'s partners with their pair slots, `(j, u)`, in the fixed gather order: the
    /// lower partners by ascending `j`, then the upper ones.
    #[inline(always)]
    pub fn partners(&self, i: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        let lower = self.lower_of(i).iter().map(move |&u| (self.pairs[u as usize][0] as usize, u as usize));
        lower.chain(self.upper_of(i).map(move |u| (self.pairs[u][1] as usize, u)))
    }

    /// `Σ` over particle `i`'s pairs of a per-pair quantity that acts on the pair's first particle
    /// and, negated, on its second (a pair force or impulse), in the fixed gather order.
    #[inline(always)]
    pub fn gather_antisymmetric(&self, i: usize, per_pair: &[V]) -> V {
        let mut f = V::ZERO;
        for &u in self.lower_of(i) {
            f -= per_pair[u as usize];
        }
        for u in self.upper_of(i) {
            f += per_pair[u];
        }
        f
    }

    /// The number of particle `i`'s pairs.
    #[inline(always)]
    pub fn count_of(&self, i: usize) -> usize {
        self.lower_of(i).len() + self.upper_of(i).len()
    }

    /// The slot range of particle `i`'s upper pairs (partner `pairs[u][1] > i`).
    #[inline(always)]
    pub fn upper_of(&self, i: usize) -> std::ops::Range<usize> {
        self.upper_off[i] as usize..self.upper_off[i + 1] as usize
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
