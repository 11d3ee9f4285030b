//! Uniform grids of boxed items (triangles, edges): the candidates an inside test's ray meets, so
//! that meshes and outlines of 10^5 pieces answer in a fraction of a microsecond.

use super::Aabb;
use glam::DVec3;

/// A uniform grid over a box holding, per cell, the triangles whose bounding boxes overlap it
/// (compressed rows: `start[c]..start[c + 1]` index `items`).
#[derive(Clone, PartialEq)]
pub(super) struct Grid<const D: usize> {
    lattice: Lattice<D>,
    start: Vec<u32>,
    items: Vec<u32>,
}

/// The cells of a grid.
#[derive(Copy, Clone, PartialEq)]
struct Lattice<const D: usize> {
    min: [f64; D],
    size: [f64; D],
    n: [usize; D],
}

impl<const D: usize> Lattice<D> {
    /// The cell holding a point, clamped into the grid. Triangles and queries use this one
    /// mapping, so a triangle is listed in every cell a point inside its extent maps to.
    fn cell_of(&self, x: impl Fn(usize) -> f64) -> [usize; D] {
        std::array::from_fn(|a| {
            let k = ((x(a) - self.min[a]) / self.size[a]).floor();
            if k.is_nan() || k < 0.0 {
                0
            } else {
                (k as usize).min(self.n[a] - 1)
            }
        })
    }

    fn index(&self, c: [usize; D]) -> usize {
        let mut i = 0;
        for a in (0..D).rev() {
            i = i * self.n[a] + c[a];
        }
        i
    }

    /// Every cell of the block `lo..=hi`, by index.
    fn each_cell(&self, lo: [usize; D], hi: [usize; D], mut f: impl FnMut([usize; D], usize)) {
        let mut c = lo;
        loop {
            f(c, self.index(c));
            let mut a = 0;
            loop {
                if a == D {
                    return;
                }
                if c[a] < hi[a] {
                    c[a] += 1;
                    break;
                }
                c[a] = lo[a];
                a += 1;
            }
        }
    }
}

impl<const D: usize> Grid<D> {
    /// A grid over `bounds` (its first `D` axes) of items by their boxes: about two cells an
    /// item, whatever the proportions.
    pub(super) fn new(boxes: &[(DVec3, DVec3)], bounds: Aabb) -> Grid<D> {
        let ext: Vec<f64> = (0..D).map(|a| (bounds.max[a] - bounds.min[a]).max(0.0)).collect();
        let most = 2 * boxes.len().max(1);
        let cells = |h: f64| -> Vec<usize> { ext.iter().map(|e| ((e / h).ceil() as usize).clamp(1, 4096)).collect() };
        let mut h = ext.iter().copied().fold(0.0, f64::max) / (most as f64).powf(1.0 / D as f64);
        if h.is_nan() || h <= 0.0 {
            h = 1.0;
        }
        while cells(h).iter().product::<usize>() > most {
            h *= 1.25;
        }
        let counts = cells(h);
        let mut lattice = Lattice { min: [0.0; D], size: [1.0; D], n: [1; D] };
        for a in 0..D {
            lattice.n[a] = counts[a];
            lattice.min[a] = bounds.min[a];
            lattice.size[a] = if ext[a] > 0.0 { ext[a] / counts[a] as f64 } else { 1.0 };
        }
        let total: usize = lattice.n.iter().product();
        let ranges: Vec<([usize; D], [usize; D])> =
            boxes.iter().map(|(lo, hi)| (lattice.cell_of(|a| lo[a]), lattice.cell_of(|a| hi[a]))).collect();
        let mut start = vec![0u32; total + 1];
        for (lo, hi) in &ranges {
            lattice.each_cell(*lo, *hi, |_, c| start[c + 1] += 1);
        }
        for c in 0..total {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut items = vec![0; start[total] as usize];
        for (t, (lo, hi)) in ranges.iter().enumerate() {
            lattice.each_cell(*lo, *hi, |_, c| {
                items[fill[c] as usize] = t as u32;
                fill[c] += 1;
            });
        }
        Grid { lattice, start, items }
    }

    /// The items listed in the cell holding `p`.
    pub(super) fn at(&self, p: DVec3) -> &[u32] {
        let l = &self.lattice;
        self.cell(l.index(l.cell_of(|a| p[a])))
    }

    fn cell(&self, i: usize) -> &[u32] {
        &self.items[self.start[i] as usize..self.start[i + 1] as usize]
    }
}
