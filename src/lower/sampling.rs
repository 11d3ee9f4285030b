//! Lattice sampling: fills in file order (later override earlier), walls carving fluid, wall layers
//! trimmed to what the kernel support can see.
//!
//! Lattice points sit at `min + (i + ½) dx` on every axis, so a wall surface at the edge of the space
//! lies half a spacing outside the last fluid row. Non-periodic axes are extended by the thickest
//! wall's layer count so that walls outside the space get their layers; periodic axes hold exactly
//! `L / dx` points.

use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lang::scene::Scene;
use glam::DVec3;

/// Nothing at this lattice point.
pub const EMPTY: u16 = 0;
/// Flag bit marking a wall point; the low bits hold the wall index.
pub const WALL_BIT: u16 = 0x8000;

/// The sampling lattice.
#[derive(Clone, Debug)]
pub struct Lattice {
    /// 2 or 3.
    pub dim: usize,
    /// Spacing, m.
    pub dx: f64,
    /// First index on each axis (negative where walls extend below the space).
    pub lo: [i64; 3],
    /// Points per axis.
    pub n: [usize; 3],
    /// Space lower corner.
    pub min: DVec3,
    /// Periodic axes.
    pub periodic: [bool; 3],
}

impl Lattice {
    /// Total number of points.
    pub fn len(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// True when the lattice has no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Axis indices of a linear index.
    pub fn split(&self, l: usize) -> [usize; 3] {
        [l % self.n[0], (l / self.n[0]) % self.n[1], l / (self.n[0] * self.n[1])]
    }

    /// Linear index of axis indices.
    pub fn join(&self, ix: [usize; 3]) -> usize {
        ix[0] + self.n[0] * (ix[1] + self.n[1] * ix[2])
    }

    /// Position of a point.
    pub fn position(&self, ix: [usize; 3]) -> DVec3 {
        let mut p = DVec3::ZERO;
        for a in 0..self.dim {
            p[a] = self.min[a] + ((ix[a] as i64 + self.lo[a]) as f64 + 0.5) * self.dx;
        }
        p
    }

    /// The point nearest to `p` (clamped to the lattice).
    pub fn nearest(&self, p: DVec3) -> [usize; 3] {
        let mut ix = [0usize; 3];
        for a in 0..self.dim {
            let k = ((p[a] - self.min[a]) / self.dx - 0.5).round() as i64 - self.lo[a];
            ix[a] = k.clamp(0, self.n[a] as i64 - 1) as usize;
        }
        ix
    }

    /// The neighbour `off` steps along `axis`, wrapping on periodic axes.
    pub fn step(&self, ix: [usize; 3], axis: usize, off: i64) -> Option<[usize; 3]> {
        let n = self.n[axis] as i64;
        let mut v = ix[axis] as i64 + off;
        if self.periodic[axis] {
            v = v.rem_euclid(n);
        } else if v < 0 || v >= n {
            return None;
        }
        let mut out = ix;
        out[axis] = v as usize;
        Some(out)
    }
}

/// What sampling produced: a class per lattice point and the diagnostics met on the way.
pub struct Sampled {
    /// The lattice.
    pub lattice: Lattice,
    /// `EMPTY`, `phase + 1`, or `WALL_BIT | wall`.
    pub class: Vec<u16>,
    /// Lattice (Chebyshev) distance to the nearest open point of the space (fluid or unfilled), capped.
    pub fluid_distance: Vec<u8>,
    /// Points each fill won (after later fills and walls took theirs).
    pub fill_wins: Vec<usize>,
    /// The buffer points of the open boundaries: lattice index and opening, in lattice order.
    pub buffer: Vec<(usize, u16)>,
}

/// Builds the lattice for a scene with `ext` extra layers on non-periodic axes, or says why not.
pub fn lattice(scene: &Scene, ext: usize) -> Result<Lattice, (f64, usize)> {
    let sp = &scene.space;
    let dx = scene.particles.spacing;
    let mut lo = [0i64; 3];
    let mut n = [1usize; 3];
    for a in 0..sp.dim {
        let cells = (sp.max[a] - sp.min[a]) / dx;
        if sp.periodic[a] {
            let k = cells.round();
            if (cells - k).abs() > 1e-6 * cells.max(1.0) || k < 1.0 {
                return Err((cells, a));
            }
            n[a] = k as usize;
        } else {
            n[a] = (cells - 1e-9).ceil().max(1.0) as usize + 2 * ext;
            lo[a] = -(ext as i64);
        }
    }
    Ok(Lattice { dim: sp.dim, dx, lo, n, min: sp.min, periodic: sp.periodic })
}

/// Classifies every lattice point. Overlapping walls with different velocities are reported once
/// per pair.
///
/// An open boundary's buffer is the points beyond its face, up to `buffer_layers` deep, that lie
/// across the box on the other axes and that no wall covers; walls keep their layers next to it.
pub fn classify(
    scene: &Scene,
    lattice: Lattice,
    max_layers: usize,
    buffer_layers: usize,
    diags: &mut Vec<Diagnostic>,
) -> Sampled {
    let dim = scene.dim();
    let sp = &scene.space;
    let mut class = vec![EMPTY; lattice.len()];
    let mut overlaps: Vec<(usize, usize)> = Vec::new();
    let mut fill_wins = vec![0usize; scene.fills.len()];
    let mut buffer = Vec::new();
    let depth = buffer_layers as f64 * lattice.dx;
    // Points of the space that no wall covers: fluid may reach them later (a splash climbing a
    // wall) even where none is filled at t = 0, so walls keep their layers next to all of them.
    let mut open = vec![false; lattice.len()];
    for (l, c) in class.iter_mut().enumerate() {
        let ix = lattice.split(l);
        let p = lattice.position(ix);
        let mut wall = None;
        for (w, wl) in scene.walls.iter().enumerate() {
            if wl.shape.contains(p, dim) {
                match wall {
                    None => wall = Some(w),
                    Some(first) => {
                        if scene.walls[first].velocity != wl.velocity && !overlaps.contains(&(first, w)) {
                            overlaps.push((first, w));
                        }
                    }
                }
            }
        }
        if let Some(w) = wall {
            *c = WALL_BIT | w as u16;
            continue;
        }
        let within = |a: usize| sp.periodic[a] || (p[a] >= sp.min[a] && p[a] < sp.max[a]);
        let inside = (0..dim).all(within);
        if !inside {
            let beyond = scene.openings.iter().position(|o| {
                let out = (o.plane - p[o.axis]) * o.inward;
                out > 0.0 && out < depth && (0..dim).all(|a| a == o.axis || within(a))
            });
            if let Some(b) = beyond {
                buffer.push((l, b as u16));
                open[l] = true;
            }
            continue;
        }
        open[l] = true;
        if let Some(f) = scene.fills.iter().rposition(|f| f.shape.contains(p, dim)) {
            fill_wins[f] += 1;
            *c = scene.fills[f].phase as u16 + 1;
        }
    }
    for (a, b) in overlaps {
        let (wa, wb) = (&scene.walls[a], &scene.walls[b]);
        diags.push(
            Diagnostic::error(
                Code::OverlappingWalls,
                wb.origin,
                format!("walls `{}` and `{}` overlap but move at different velocities", wa.name, wb.name),
                format!("`{}` overlaps `{}`", wb.name, wa.name),
            )
            .with_label(wa.origin, format!("`{}`", wa.name))
            .with_help("a particle cannot belong to two walls: make the shapes disjoint, or give them one velocity"),
        );
    }
    let fluid_distance = fluid_distance(&lattice, &open, max_layers);
    Sampled { lattice, class, fluid_distance, fill_wins, buffer }
}

/// Chebyshev distance (in lattice steps, capped at `cap + 1`) from each point to the nearest open
/// point of the space (fluid or not yet filled). The L∞ distance transform is separable: one
/// capped min-max pass per axis.
fn fluid_distance(lat: &Lattice, open: &[bool], cap: usize) -> Vec<u8> {
    let far = (cap + 1).min(254) as u8;
    let mut d: Vec<u8> = open.iter().map(|&o| if o { 0 } else { far }).collect();
    let reach = far as i64;
    for axis in 0..lat.dim {
        let prev = d.clone();
        for (l, out) in d.iter_mut().enumerate() {
            let ix = lat.split(l);
            let mut best = prev[l];
            for off in -reach..=reach {
                if off == 0 {
                    continue;
                }
                if let Some(j) = lat.step(ix, axis, off) {
                    let cand = prev[lat.join(j)].max(off.unsigned_abs() as u8);
                    best = best.min(cand);
                }
            }
            *out = best;
        }
    }
    d
}
