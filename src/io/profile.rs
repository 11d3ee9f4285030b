//! Binned profiles (`profile u.x along y`): the mean of a quantity over fluid particles in bins
//! along an axis, with the exact value at each bin centre where a reference gives one.

use super::Snapshot;
use crate::lower::timestep::K_B;
use crate::lower::{Profile, Quantity};
use crate::physics::reference;
use crate::physics::reference::ReferenceKind;
use std::fmt::Write;

/// One profile at one time.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Binned {
    /// Simulated time, s.
    pub time: f64,
    /// Bin centres (m, along the axis).
    pub centre: Vec<f64>,
    /// Mean of the quantity per bin (NaN in an empty bin).
    pub mean: Vec<f64>,
    /// Particles per bin.
    pub count: Vec<usize>,
    /// The exact value at the centre, where a reference applies.
    pub exact: Option<Vec<f64>>,
}

/// The value of an output quantity for particle `i` of a snapshot.
pub fn quantity(s: &Snapshot, q: Quantity, i: usize) -> f64 {
    let comp = |v: &[Vec<f64>], a: usize| v.get(a).map(|c| c[i]).unwrap_or(0.0);
    let v2 = || (0..s.dim).map(|a| s.vel[a][i] * s.vel[a][i]).sum::<f64>();
    match q {
        Quantity::Ux => comp(&s.vel, 0),
        Quantity::Uy => comp(&s.vel, 1),
        Quantity::Uz => comp(&s.vel, 2),
        Quantity::Speed => v2().sqrt(),
        Quantity::Rho => s.rho[i],
        Quantity::P => s.p[i],
        Quantity::Mass => s.mass[i],
        Quantity::Phase => f64::from(s.phase[i]),
        // A 2D mass is per unit depth: the thickness makes it a real one.
        Quantity::TKin => s.mass[i] * s.depth * v2() / (s.dim as f64 * K_B),
        Quantity::Height => s.pos[s.dim - 1][i],
    }
}

/// Bins a snapshot. `lo`/`hi` bound the axis (the space's box), `spacing` sets the default bin count
/// (one bin per particle row). With `at`, only particles within one spacing of that coordinate on
/// the slab axis (the other in-plane axis: x, or y when binning along x) are used.
pub fn bin(s: &Snapshot, spec: &Profile, lo: f64, hi: f64, spacing: f64, reference: Option<&ReferenceKind>) -> Binned {
    let nb = spec.bins.map(|b| b as usize).unwrap_or_else(|| (((hi - lo) / spacing).round() as usize).max(1));
    let width = (hi - lo) / nb as f64;
    let mut sum = vec![0.0; nb];
    let mut count = vec![0usize; nb];
    // For `t_kin`: per bin Σ m, Σ m v and Σ m |v|², so the bin's mean flow is not counted as heat.
    let mut thermal = vec![(0.0, [0.0; 3], 0.0); if spec.quantity == Quantity::TKin { nb } else { 0 }];
    let slab_axis = if spec.along == 0 { 1 } else { 0 };
    for i in 0..s.len() {
        if s.kind[i] != 0 {
            continue;
        }
        if let Some(at) = spec.at {
            if (s.pos[slab_axis][i] - at).abs() > spacing {
                continue;
            }
        }
        let x = s.pos[spec.along][i];
        let b = ((x - lo) / width).floor();
        if b < 0.0 || b >= nb as f64 {
            continue;
        }
        let v = quantity(s, spec.quantity, i);
        let k = b as usize;
        if let Some(t) = thermal.get_mut(k) {
            t.0 += s.mass[i];
            for a in 0..s.dim {
                t.1[a] += s.mass[i] * s.vel[a][i];
                t.2 += s.mass[i] * s.vel[a][i] * s.vel[a][i];
            }
        } else if spec.quantity == Quantity::Height {
            // The top of the column: the highest particle's upper edge.
            let top = v + 0.5 * spacing;
            sum[k] = if count[k] == 0 { top } else { sum[k].max(top) };
        } else {
            sum[k] += v;
        }
        count[k] += 1;
    }

    let centre: Vec<f64> = (0..nb).map(|b| lo + (b as f64 + 0.5) * width).collect();
    let exact = match (reference, spec.quantity, spec.along) {
        // An exact field along a 2D line `at` a slab coordinate.
        (Some(ReferenceKind::Exact { velocity, .. }), Quantity::Ux | Quantity::Uy, _)
            if s.dim == 2 && spec.at.is_some() =>
        {
            let (at, c) = (spec.at.unwrap_or(0.0), if spec.quantity == Quantity::Ux { 0 } else { 1 });
            let point = |x: f64| {
                let mut p = glam::DVec3::ZERO;
                p[spec.along] = x;
                p[slab_axis] = at;
                p
            };
            Some(centre.iter().map(|&x| velocity.at(point(x), s.time)[c]).collect())
        }
        (Some(r), Quantity::Ux, 1) => {
            centre.iter().map(|&y| reference::velocity(r, y - lo, s.time)).collect::<Option<Vec<f64>>>()
        }
        _ => None,
    };
    let mut binned = Binned {
        time: s.time,
        mean: sum
            .iter()
            .zip(&count)
            .map(|(s, &c)| match (c, spec.quantity) {
                (0, _) => f64::NAN,
                // The height is the bin's maximum, not a mean.
                (_, Quantity::Height) => *s,
                _ if spec.quantity == Quantity::TKin => f64::NAN,
                _ => s / c as f64,
            })
            .collect(),
        centre,
        count,
        exact,
    };
    for (k, (m, mv, mv2)) in thermal.iter().enumerate() {
        if binned.count[k] > 0 && *m > 0.0 {
            let flow = mv.iter().map(|p| p * p).sum::<f64>() / m;
            binned.mean[k] = s.depth * (mv2 - flow) / (s.dim as f64 * binned.count[k] as f64 * K_B);
        }
    }
    binned
}

impl Binned {
    /// `∫ mean d(axis)` over the bins, empty bins counting zero: for the velocity component normal
    /// to a slab (`profile u.x along y at X`) the volume flux through that cross-section (per unit
    /// depth in 2D), m²/s.
    pub fn integral(&self) -> f64 {
        let width = if self.centre.len() > 1 { self.centre[1] - self.centre[0] } else { 0.0 };
        self.mean.iter().filter(|m| m.is_finite()).sum::<f64>() * width
    }
}

/// CSV text for a series of binned profiles (long format: one row per bin per time).
pub fn csv(series: &[Binned]) -> String {
    let mut o = String::from("t,bin_centre,mean,count,exact\n");
    for b in series {
        for k in 0..b.centre.len() {
            let exact = b.exact.as_ref().map(|e| format!("{:.10e}", e[k])).unwrap_or_default();
            let mean = if b.mean[k].is_nan() { String::new() } else { format!("{:.10e}", b.mean[k]) };
            let _ = writeln!(o, "{:.10e},{:.10e},{},{},{}", b.time, b.centre[k], mean, b.count[k], exact);
        }
    }
    o
}

/// The volume flux through the section a profile samples (`profile u.x along y at X`: the plane
/// x = X), kernel-weighted: each fluid particle's volume times its normal velocity times the
/// kernel integrated over the section, `∫ W dA`, so that a particle counts smoothly as it crosses
/// instead of entering and leaving a sampling slab. Per unit depth in 2D (m²/s), m³/s in 3D.
/// `None` unless the profile is of the velocity component normal to its slab.
pub fn section_flux(
    s: &Snapshot,
    spec: &Profile,
    kernel: &crate::physics::kernels::Kernel,
    period: [f64; 3],
) -> Option<f64> {
    let at = spec.at?;
    let normal = if spec.along == 0 { 1 } else { 0 };
    let component = match spec.quantity {
        Quantity::Ux => 0,
        Quantity::Uy => 1,
        Quantity::Uz => 2,
        _ => return None,
    };
    if component != normal {
        return None;
    }
    let support = kernel.support();
    let mut q = 0.0;
    for i in 0..s.len() {
        if s.kind[i] != 0 {
            continue;
        }
        let mut d = s.pos[normal][i] - at;
        if period[normal] > 0.0 {
            d -= period[normal] * (d / period[normal]).round();
        }
        if d.abs() < support {
            q += s.mass[i] / s.rho[i] * s.vel[normal][i] * section_weight(kernel, d.abs(), s.dim);
        }
    }
    Some(q)
}

/// `∫ W(sqrt(d² + ρ²)) dA` over the plane at distance `d` from a particle: a line in 2D, a plane in
/// 3D (Simpson's rule on 64 intervals; the kernel is smooth inside its support).
fn section_weight(kernel: &crate::physics::kernels::Kernel, d: f64, dim: usize) -> f64 {
    let support = kernel.support();
    let reach = (support * support - d * d).max(0.0).sqrt();
    const N: usize = 64;
    let step = reach / N as f64;
    let f = |t: f64| {
        let w = kernel.w((d * d + t * t).sqrt());
        if dim == 2 {
            2.0 * w
        } else {
            2.0 * std::f64::consts::PI * t * w
        }
    };
    let mut sum = f(0.0) + f(reach);
    for k in 1..N {
        sum += f(k as f64 * step) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * step / 3.0
}

/// A probe's value: the kernel-weighted (Shepard) mean of a quantity over the fluid particles within
/// the kernel support of `at`, with their number; NaN when none is near.
pub fn probe(
    s: &Snapshot,
    q: Quantity,
    at: glam::DVec3,
    kernel: &crate::physics::kernels::Kernel,
    period: [f64; 3],
) -> (f64, usize) {
    let (mut num, mut den, mut n) = (0.0, 0.0, 0usize);
    let support = kernel.support();
    for i in 0..s.len() {
        if s.kind[i] != 0 {
            continue;
        }
        let mut r2 = 0.0;
        for a in 0..s.dim {
            let mut d = s.pos[a][i] - at[a];
            if period[a] > 0.0 {
                d -= period[a] * (d / period[a]).round();
            }
            r2 += d * d;
        }
        if r2 < support * support {
            let w = kernel.w(r2.sqrt());
            num += w * quantity(s, q, i);
            den += w;
            n += 1;
        }
    }
    (if den > 0.0 { num / den } else { f64::NAN }, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lattice moving uniformly at `u` through a section of height `H`: the kernel-weighted flux is
    /// `u H` wherever the section lies between the particles, in 2D and 3D.
    #[test]
    fn the_section_flux_of_a_uniform_flow_is_its_speed_times_the_section() {
        use crate::physics::kernels::{Kernel, KernelKind};
        for dim in [2usize, 3] {
            let (dx, n, u) = (1e-5, 16usize, 2e-3);
            let mut s = Snapshot::empty(dim);
            let cells = if dim == 2 { n * n } else { n * n * n };
            for c in 0..cells {
                let idx = [c % n, (c / n) % n, c / (n * n)];
                for (a, &i) in idx.iter().enumerate().take(dim) {
                    s.pos[a].push((i as f64 + 0.5) * dx);
                    s.vel[a].push(if a == 0 { u } else { 0.0 });
                }
                s.rho.push(1000.0);
                s.p.push(0.0);
                s.mass.push(1000.0 * dx.powi(dim as i32));
                s.id.push(c as i32);
                s.kind.push(0);
                s.phase.push(0);
            }
            let kernel = Kernel::new(KernelKind::Quintic, dx, dim);
            let side = n as f64 * dx;
            let period = [side, side, side];
            for at in [3.0 * dx, 3.5 * dx, 3.25 * dx] {
                let spec =
                    Profile { quantity: Quantity::Ux, along: 1, at: Some(at), bins: None, origin: Default::default() };
                let q = section_flux(&s, &spec, &kernel, period).unwrap();
                let exact = u * side.powi(dim as i32 - 1);
                assert!((q / exact - 1.0).abs() < 2e-3, "{dim}D at {at:e}: {q:e} vs {exact:e}");
            }
            // Not a flux: the tangential component, or no section.
            let along_x =
                Profile { quantity: Quantity::Ux, along: 0, at: Some(0.0), bins: None, origin: Default::default() };
            assert!(section_flux(&s, &along_x, &kernel, period).is_none());
        }
    }

    /// A bin of particles moving together at `u` with `±δ` on top: its temperature is that of the
    /// `±δ` alone.
    #[test]
    fn a_t_kin_profile_does_not_count_the_mean_flow_as_heat() {
        let (u, delta, m, depth) = (0.5, 1e-3, 2e-15, 1e-6);
        let n = 4;
        let s = Snapshot {
            time: 0.0,
            dim: 2,
            depth,
            pos: vec![vec![0.25; n], vec![0.25; n]],
            vel: vec![(0..n).map(|i| u + if i % 2 == 0 { delta } else { -delta }).collect(), vec![0.0; n]],
            rho: vec![1000.0; n],
            p: vec![0.0; n],
            mass: vec![m; n],
            id: (0..n as i32).collect(),
            kind: vec![0; n],
            phase: vec![0; n],
        };
        let spec = Profile { quantity: Quantity::TKin, along: 1, at: None, bins: Some(1), origin: Default::default() };
        let b = bin(&s, &spec, 0.0, 1.0, 1.0, None);
        let want = m * depth * delta * delta / (2.0 * K_B);
        assert!((b.mean[0] / want - 1.0).abs() < 1e-9, "{} vs {want}", b.mean[0]);
    }
}
