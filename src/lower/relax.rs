//! Particle relaxation (`particles { relaxation on }`): before the run, the particles next to a
//! curved wall or a curved free surface leave the lattice's staircase for an arrangement in
//! equilibrium with that surface, after Zhu, Zhang & Hu (2021)'s level-set relaxation.
//!
//! A particle `i` moves down the gradient of its kernel sum, `g_i = V Σ_j ∇W_ij + A(d_i) n_i`, the
//! sum over the fluid and wall particles around it (a uniform packing has `g = 0`; a staircase
//! does not), the second term standing for a side no particle stands for, as a continuum: empty
//! space beyond a free surface, and a wall's deep edge (its layers end there). `d_i` is the
//! distance inside to that surface, `n_i` the normal out of it, and `A(d)` the kernel integrated
//! over the plane at distance `d`, the gradient of the kernel's volume beyond a plane. Fluid and
//! wall particles relax together, each kept on its side of the wall's surface: one that steps
//! across is put back a quarter spacing inside. (Relaxing each side against the other as a
//! continuum, with the planar `A`, crowded the fluid around a cylinder of five spacings' radius,
//! whose wall covers much less of the kernel than the plane does: 6% over its density.)
//!
//! Only particles within a kernel support of a curved surface move (flat walls and the lattice far
//! from any surface are already in equilibrium), and they stay on their side, so no particle
//! changes its wall, phase or mass. Deterministic: each iteration reads the previous positions
//! only, in a fixed order.

use crate::geometry::Shape;
use crate::lang::scene::Scene;
use crate::lower::particles::{Kind, ParticleSet};
use crate::math::Vector;
use crate::physics::kernels::Kernel;
use glam::DVec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// What the relaxation did, for `sdpd lower`.
#[derive(Clone, Debug, PartialEq)]
pub struct Relaxed {
    /// Particles that were free to move.
    pub moved: usize,
    /// Iterations run.
    pub iterations: usize,
    /// The root-mean-square of `|g_i| dx` over the moved particles before and after.
    pub residual: (f64, f64),
    /// The largest and the mean displacement, m.
    pub shift: (f64, f64),
}

/// Iterations: each moves a particle at most a twentieth of a spacing, so 200 allow the half
/// spacing a staircase is off by, with room to settle.
const ITERATIONS: usize = 200;

/// Which side of which surface a particle sits on.
#[derive(Copy, Clone, PartialEq)]
enum Side {
    Fluid,
    Wall(usize),
}

/// The level set of each side: the distance inside its region to its nearest boundary and the
/// normal out of it there, and whether that boundary is curved; `None` far from any boundary.
struct Regions<'a> {
    scene: &'a Scene,
    /// The fluid's free surface: the union of the fills, where none is `everywhere`.
    fills: Option<Shape>,
    dim: usize,
}

fn flat(s: &Shape) -> bool {
    match s {
        Shape::HalfSpace { .. } | Shape::Box { .. } | Shape::Everywhere => true,
        Shape::Union(v) | Shape::Difference(v) => v.iter().all(flat),
        _ => false,
    }
}

impl Regions<'_> {
    /// The fluid's free surface, where there is one: its distance inside and normal out.
    fn free(&self, p: DVec3) -> Option<(f64, DVec3, bool)> {
        let f = self.fills.as_ref()?;
        let (d, n) = f.signed_distance(p, self.dim)?;
        Some((-d, n, !flat(f)))
    }

    /// The distance inside a side's region to its nearest wall surface, the normal out, and
    /// whether that surface is curved.
    fn level(&self, side: Side, p: DVec3) -> Option<(f64, DVec3, bool)> {
        match side {
            Side::Wall(w) => {
                let shape = &self.scene.walls[w].shape;
                let (d, n) = shape.signed_distance(p, self.dim)?;
                Some((-d, n, !flat(shape)))
            }
            Side::Fluid => {
                let mut best: Option<(f64, DVec3, bool)> = None;
                let mut take = |d: f64, n: DVec3, curved: bool| {
                    if best.is_none_or(|b| d < b.0) {
                        best = Some((d, n, curved));
                    }
                };
                for w in &self.scene.walls {
                    if let Some((d, n)) = w.shape.signed_distance(p, self.dim) {
                        take(d, -n, !flat(&w.shape));
                    }
                }
                best
            }
        }
    }
}

/// `A(d)`: the kernel integrated over a plane at distance `d` from its centre, tabulated.
struct PlaneIntegral {
    step: f64,
    values: Vec<f64>,
}

impl PlaneIntegral {
    fn new(k: &Kernel, dim: usize) -> PlaneIntegral {
        let r = k.support();
        let n = 400;
        let step = r / n as f64;
        let values = (0..=n)
            .map(|i| {
                let d = i as f64 * step;
                // Midpoint rule over the plane's disc (3D: rings) or line (2D) of radius √(r² - d²).
                let reach = (r * r - d * d).max(0.0).sqrt();
                let m = 400;
                let ds = reach / m as f64;
                (0..m)
                    .map(|j| {
                        let s = (j as f64 + 0.5) * ds;
                        let w = k.w((d * d + s * s).sqrt());
                        if dim == 2 {
                            2.0 * w * ds
                        } else {
                            std::f64::consts::TAU * s * w * ds
                        }
                    })
                    .sum()
            })
            .collect();
        PlaneIntegral { step, values }
    }

    fn at(&self, d: f64) -> f64 {
        let x = (d / self.step).max(0.0);
        let i = x.floor() as usize;
        if i + 1 >= self.values.len() {
            return 0.0;
        }
        let f = x - i as f64;
        self.values[i] * (1.0 - f) + self.values[i + 1] * f
    }
}

/// Relaxes the set's fluid and wall particles next to curved surfaces in place. `None` where no
/// particle is next to one.
pub fn relax<V: Vector>(scene: &Scene, layers: &[u32], ps: &mut ParticleSet<V>) -> Option<Relaxed> {
    let dim = scene.dim();
    let pp = &scene.particles;
    let dx = pp.spacing;
    let kernel = Kernel::new(pp.kernel, pp.h(), dim);
    let support = kernel.support();
    let fills = (!scene.fills.iter().any(|f| f.shape == Shape::Everywhere))
        .then(|| Shape::Union(scene.fills.iter().map(|f| f.shape.clone()).collect()));
    let regions = Regions { scene, fills, dim };
    let side = |i: usize| match ps.kind[i] {
        Kind::Fluid => Some(Side::Fluid),
        Kind::Wall if !scene.walls[ps.group[i] as usize].body_fitted => Some(Side::Wall(ps.group[i] as usize)),
        _ => None,
    };
    let n = ps.len();
    let sides: Vec<Option<Side>> = (0..n).map(side).collect();
    // Fluid within a support of a curved surface; walls in their first layer and a half, since
    // a wall's deep edge (its last layer) is no surface and stays where the lattice put it.
    let reach = |s: Side| match s {
        Side::Fluid => support,
        Side::Wall(_) => 1.5 * dx,
    };
    let movable: Vec<usize> = (0..n)
        .filter(|&i| {
            let Some(s) = sides[i] else { return false };
            let at = ps.pos[i].to_dvec3();
            let near = |l: Option<(f64, DVec3, bool)>| matches!(l, Some((d, _, true)) if d < reach(s));
            near(regions.level(s, at)) || (s == Side::Fluid && near(regions.free(at)))
        })
        .collect();
    if movable.is_empty() {
        return None;
    }
    let plane = PlaneIntegral::new(&kernel, dim);
    let volume = dx.powi(dim as i32);
    let sp = &scene.space;
    let period: [Option<f64>; 3] = std::array::from_fn(|a| (a < dim && sp.periodic[a]).then(|| sp.max[a] - sp.min[a]));
    let wrap = |mut d: DVec3| {
        for (a, per) in period.iter().enumerate() {
            if let Some(l) = per {
                d[a] -= l * (d[a] / l).round();
            }
        }
        d
    };
    // Cells at least a support wide, a whole number of them along each periodic axis.
    let count: [Option<i64>; 3] = std::array::from_fn(|a| period[a].map(|l| ((l / support).floor() as i64).max(1)));
    let size: [f64; 3] = std::array::from_fn(|a| match (period[a], count[a]) {
        (Some(l), Some(m)) => l / m as f64,
        _ => support,
    });
    let mut pos: Vec<DVec3> = ps.pos.iter().map(|p| p.to_dvec3()).collect();
    let start = pos.clone();
    // The gradient on each movable particle, in their fixed order.
    let gradients = |pos: &[DVec3]| -> Vec<DVec3> {
        let cell = |p: DVec3| -> [i64; 3] {
            std::array::from_fn(|a| if a < dim { ((p[a] - sp.min[a]) / size[a]).floor() as i64 } else { 0 })
        };
        let mut cells: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        for (j, p) in pos.iter().enumerate() {
            if sides[j].is_some() {
                cells.entry(cell(*p)).or_default().push(j as u32);
            }
        }
        movable
            .par_iter()
            .map(|&i| {
                let c = cell(pos[i]);
                let mut g = DVec3::ZERO;
                let reach = |a: usize| if a < dim { -1..=1 } else { 0..=0 };
                let mut seen: Vec<[i64; 3]> = Vec::with_capacity(27);
                for ox in reach(0) {
                    for oy in reach(1) {
                        for oz in reach(2) {
                            let mut k = [c[0] + ox, c[1] + oy, c[2] + oz];
                            // Periodic axes wrap onto their whole number of cells (a box three
                            // cells long lists a neighbour cell twice: skip repeats).
                            for a in 0..3 {
                                if let Some(m) = count[a] {
                                    k[a] = k[a].rem_euclid(m);
                                }
                            }
                            if seen.contains(&k) {
                                continue;
                            }
                            seen.push(k);
                            let Some(list) = cells.get(&k) else { continue };
                            for &j in list {
                                let j = j as usize;
                                if j == i {
                                    continue;
                                }
                                let d = wrap(pos[i] - pos[j]);
                                let r = d.length();
                                if r > 0.0 && r < support {
                                    g += d * (kernel.dw(r) / r) * volume;
                                }
                            }
                        }
                    }
                }
                // The sides no particle stands for: empty space beyond a free surface, and the
                // deep edge of a wall, a slab its layers deep.
                match sides[i] {
                    Some(Side::Fluid) => {
                        if let Some((d, n, _)) = regions.free(pos[i]) {
                            g += n * plane.at(d);
                        }
                    }
                    Some(Side::Wall(w)) => {
                        if let Some((d, n, _)) = regions.level(Side::Wall(w), pos[i]) {
                            g -= n * plane.at(layers[w] as f64 * dx - d);
                        }
                    }
                    None => {}
                }
                g
            })
            .collect()
    };
    let rms = |g: &[DVec3]| (g.iter().map(|v| v.length_squared()).sum::<f64>() / g.len() as f64).sqrt() * dx;
    let first = gradients(&pos);
    let before = rms(&first);
    let mut g = first;
    for _ in 0..ITERATIONS {
        let top = g.iter().map(|v| v.length()).fold(0.0, f64::max);
        if top == 0.0 {
            break;
        }
        // At most a twentieth of a spacing an iteration; a fixed rate where the gradients are
        // small, so the arrangement settles instead of hopping.
        let rate = (0.05 * dx / top).min(0.02 * dx * dx);
        for (k, &i) in movable.iter().enumerate() {
            let mut p = pos[i] - g[k] * rate;
            if let Some(s) = sides[i] {
                let free = if s == Side::Fluid { regions.free(p) } else { None };
                for (d, n, _) in [regions.level(s, p), free].into_iter().flatten() {
                    if d < 0.25 * dx {
                        p -= n * (0.25 * dx - d);
                    }
                }
            }
            for (a, per) in period.iter().enumerate() {
                if let Some(l) = per {
                    p[a] = sp.min[a] + (p[a] - sp.min[a]).rem_euclid(*l);
                }
            }
            pos[i] = p;
        }
        g = gradients(&pos);
    }
    let after = rms(&g);
    let shifts: Vec<f64> = movable.iter().map(|&i| wrap(pos[i] - start[i]).length()).collect();
    for &i in &movable {
        ps.pos[i] = V::from_dvec3(pos[i]);
    }
    Some(Relaxed {
        moved: movable.len(),
        iterations: ITERATIONS,
        residual: (before, after),
        shift: (shifts.iter().copied().fold(0.0, f64::max), shifts.iter().sum::<f64>() / shifts.len() as f64),
    })
}
