//! Measurements of a running simulation against its references: relative L2 and max error of the
//! flow velocity against a channel solution, evaluated at the particle positions.

use super::Simulation;
use crate::field::VectorField;
use crate::lower::particles::Kind;
use crate::math::Vector;
use crate::physics::reference;
use crate::physics::reference::ReferenceKind;
use rayon::prelude::*;
use serde::Serialize;

/// Error of the flow velocity against an exact profile at one time.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ProfileError {
    /// Simulated time, s.
    pub t: f64,
    /// `sqrt(Σ (u_i - u(y_i,t))²) / sqrt(Σ u(y_i,t)²)`; `None` while the exact flow is zero.
    pub l2_rel: Option<f64>,
    /// `max |u_i - u(y_i,t)|` relative to the reference's peak speed.
    pub max_rel: f64,
}

/// Error of `u.x` against a channel reference (`y` from the space's lower edge). `None` for
/// references that are not a velocity profile.
pub fn profile_error<V: Vector>(sim: &Simulation<V>, kind: &ReferenceKind) -> Option<ProfileError> {
    if let ReferenceKind::Exact { velocity, peak, scaled } = kind {
        return Some(field_error(sim, velocity, (*scaled).then_some(*peak)));
    }
    let peak = reference::peak_speed(kind)?;
    let s = &sim.state;
    let y0 = sim.domain_min.get(1);
    let (mut num, mut den, mut max, mut n) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    for i in 0..s.len() {
        if s.particles.kind[i] != Kind::Fluid {
            continue;
        }
        let exact = reference::velocity(kind, s.particles.pos[i].get(1) - y0, sim.time)?;
        let e = s.particles.vel[i].get(0) - exact;
        num += e * e;
        den += exact * exact;
        max = max.max(e.abs());
        n += 1;
    }
    // While the exact flow is (numerically) still at rest, a relative error has no meaning.
    let at_rest = den <= (1e-9 * peak).powi(2) * n as f64;
    Some(ProfileError {
        t: sim.time,
        l2_rel: if at_rest { None } else { Some((num / den).sqrt()) },
        max_rel: max / peak,
    })
}

/// Error of the fluid's velocity against an exact field at the particles: the relative L2
/// `sqrt(Σ |u_i - u(x_i,t)|² / Σ |u(x_i,t)|²)` and the largest `|u_i - u(x_i,t)|` over `scale`, or
/// without one over the field's largest speed at the particles now (the decaying vortex's
/// amplitude, as PySPH and SPHinXsys normalise).
pub fn field_error<V: Vector>(sim: &Simulation<V>, exact: &VectorField, scale: Option<f64>) -> ProfileError {
    let s = &sim.state;
    let (mut num, mut den, mut max, mut top) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for i in 0..s.len() {
        if s.particles.kind[i] != Kind::Fluid {
            continue;
        }
        let u = V::from_dvec3(exact.at(s.particles.pos[i].to_dvec3(), sim.time));
        let e = (s.particles.vel[i] - u).length();
        num += e * e;
        den += u.length_squared();
        max = max.max(e);
        top = top.max(u.length());
    }
    let scale = scale.unwrap_or(top);
    ProfileError {
        t: sim.time,
        l2_rel: (den > 0.0).then(|| (num / den).sqrt()),
        max_rel: if scale > 0.0 { max / scale } else { 0.0 },
    }
}

/// The fluid's kinetic energy over the exact field's at the same particles (`None` while the exact
/// one is zero): how far the decay of a vortex has run ahead or behind.
pub fn energy_ratio<V: Vector>(sim: &Simulation<V>, exact: &VectorField) -> Option<f64> {
    let s = &sim.state;
    let (mut ke, mut ke_exact) = (0.0, 0.0);
    for i in (0..s.len()).filter(|&i| s.particles.kind[i] == Kind::Fluid) {
        let u = exact.at(s.particles.pos[i].to_dvec3(), sim.time);
        ke += s.particles.mass[i] * s.particles.vel[i].length_squared();
        ke_exact += s.particles.mass[i] * u.length_squared();
    }
    (ke_exact > 0.0).then(|| ke / ke_exact)
}

/// The fluid's velocity at each of Ghia's table points ([`reference::ghia_points`]) in the cavity
/// `[0, size]²` from the space's lower corner: the component at the point from a straight-line fit,
/// along the line, to the fluid particles within 1.5 spacings of it along the line and one spacing
/// across (the table's points fall between particle rows: a plain mean of the nearest row read
/// the lid's steep profile 4% of U off); NaN where there are none.
pub fn ghia_samples<V: Vector>(sim: &Simulation<V>, reynolds: f64, size: f64) -> Vec<f64> {
    let s = &sim.state;
    let (x0, y0) = (sim.domain_min.get(0), sim.domain_min.get(1));
    let dx = sim.spacing;
    reference::ghia_points(reynolds)
        .iter()
        .map(|&(px, py, c, _)| {
            let (px, py) = (x0 + px * size, y0 + py * size);
            // `u` is sampled along the vertical line (x = L/2), `v` along the horizontal one.
            let (along, across, at, line) = if c == 0 { (1, 0, py, px) } else { (0, 1, px, py) };
            // Least squares of u = a + b s, s the offset along the line: a is the value at the point.
            let (mut n, mut ss, mut su, mut sss, mut ssu) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for i in 0..s.len() {
                let p = s.particles.pos[i];
                let off = p.get(along) - at;
                if s.particles.kind[i] == Kind::Fluid && off.abs() <= 1.5 * dx && (p.get(across) - line).abs() <= dx {
                    let u = s.particles.vel[i].get(c);
                    n += 1.0;
                    ss += off;
                    su += u;
                    sss += off * off;
                    ssu += off * u;
                }
            }
            let det = n * sss - ss * ss;
            if n == 0.0 {
                f64::NAN
            } else if det.abs() <= 1e-12 * (n * sss).max(f64::MIN_POSITIVE) {
                su / n
            } else {
                (su * sss - ss * ssu) / det
            }
        })
        .collect()
}

/// The shape and pressure jump of a drop at one time (scenes with surface tension).
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct DropShape {
    /// Simulated time, s.
    pub t: f64,
    /// The drop's phase.
    pub phase: String,
    /// Centroid, m (periodic axes by circular mean).
    pub centroid: Vec<f64>,
    /// Mean interface radius over angular sectors, m.
    pub radius: f64,
    /// Standard deviation over mean of the sector radii.
    pub radius_spread: f64,
    /// Mean pressure well inside minus that of the pair's other phase well outside (empty space: the
    /// EOS background pressure), over particles off every interface, Pa.
    pub pressure_jump: f64,
    /// `Δp / (α/R)` in 2D, `Δp / (2α/R)` in 3D, with the reference's R (or the measured one).
    pub laplace_ratio: f64,
    /// `(a - b)/(a + b)` from the principal second moments of the drop (in the plane of the
    /// first two axes).
    pub deformation: f64,
    /// Angle of the long axis from x, degrees, in (-90, 90].
    pub angle_deg: f64,
    /// `M_xx - M_yy`, the second-moment difference, m² (its sign changes once per half period of a
    /// mode-2 oscillation).
    pub moment_difference: f64,
    /// Peak fluid speed times the largest viscosity over α: the spurious-current measure.
    pub spurious_speed: f64,
    /// Connected regions of the drop's particles (neighbours closer than 1.5 spacings): 1 while
    /// the drop holds together.
    pub components: usize,
    /// Where the drop sits on a wall with a contact angle for its pair: its cap.
    // Written even when absent: the checkpoint's format has no optional fields.
    #[serde(default)]
    pub sessile: Option<Sessile>,
}

/// A drop sitting on a flat wall: a circle (sphere) fitted to its interface clear of the wall's
/// band, against the spherical cap of the same volume at the wall's contact angle.
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct Sessile {
    /// The wall it sits on.
    pub wall: String,
    /// The contact angle of the fitted cap, through the drop, degrees.
    pub contact_angle_deg: f64,
    /// The wall's angle for the drop's pair (Young's law from its tensions), degrees.
    pub target_deg: f64,
    /// Cap height above the wall's surface, m.
    pub height: f64,
    /// Base radius (half-width in 2D) on the wall, m.
    pub base: f64,
    /// The height of the cap of the drop's volume at the target angle, m.
    pub exact_height: f64,
    /// Its base radius, m.
    pub exact_base: f64,
    /// Interface points the fit used.
    pub points: usize,
}

/// Measures the drop of a scene with surface tension: the phase on the inside of the first
/// surface-tension pair (with empty space: that phase; else the one with fewer particles).
/// `reference_radius` and `alpha` come from a `laplace` reference when there is one.
pub fn drop_shape<V: Vector>(
    sim: &Simulation<V>,
    pairs: &[(usize, Option<usize>, f64)],
    reference_radius: Option<f64>,
) -> Option<DropShape> {
    let &(a, b, alpha) = pairs.first()?;
    let s = &sim.state;
    let count = |ph: usize| {
        (0..s.len()).filter(|&i| s.particles.kind[i] == Kind::Fluid && s.particles.group[i] as usize == ph).count()
    };
    let drop = match b {
        None => a,
        Some(b) => {
            if count(b) < count(a) {
                b
            } else {
                a
            }
        }
    };
    // The phase on the other side of the pair (none for empty space).
    let outside = b.map(|b| if drop == b { a } else { b });
    let members: Vec<usize> =
        (0..s.len()).filter(|&i| s.particles.kind[i] == Kind::Fluid && s.particles.group[i] as usize == drop).collect();
    if members.is_empty() {
        return None;
    }
    let d = V::DIM;
    // Centroid: the circular mean on periodic axes, so a drop across the seam is measured whole.
    let mut c = V::ZERO;
    for ax in 0..d {
        let lo = sim.domain_min.get(ax);
        let len = sim.domain_max.get(ax) - lo;
        let v = if sim.periodic[ax] {
            let (mut cs, mut sn) = (0.0, 0.0);
            for &i in &members {
                let th = 2.0 * std::f64::consts::PI * (s.particles.pos[i].get(ax) - lo) / len;
                cs += th.cos();
                sn += th.sin();
            }
            lo + (sn.atan2(cs) / (2.0 * std::f64::consts::PI)).rem_euclid(1.0) * len
        } else {
            members.iter().map(|&i| s.particles.pos[i].get(ax)).sum::<f64>() / members.len() as f64
        };
        c.set(ax, v);
    }
    let rel = |i: usize| sim.cells.delta(s.particles.pos[i], c);
    // Sector radii: the farthest drop particle per sector, plus half a spacing to its surface.
    let dx = sim.spacing;
    // About two spacings of interface per sector, so that every sector holds a surface particle.
    let r_est = if d == 2 {
        (members.len() as f64 / std::f64::consts::PI).sqrt() * dx
    } else {
        (members.len() as f64 * 3.0 / (4.0 * std::f64::consts::PI)).cbrt() * dx
    };
    let around = (std::f64::consts::PI * r_est / dx).round().clamp(8.0, 256.0) as usize;
    let (nt, np) = if d == 2 { (1usize, around) } else { ((around / 2).clamp(2, 32), around) };
    let mut sector = vec![0.0f64; nt * np];
    let mut moments = [0.0f64; 3];
    for &i in &members {
        let r = rel(i).to_dvec3();
        let len = r.length();
        let phi = r.y.atan2(r.x);
        let kp = (((phi + std::f64::consts::PI) / (2.0 * std::f64::consts::PI) * np as f64) as usize).min(np - 1);
        let kt = if d == 2 { 0 } else { ((((r.z / len.max(1e-300)) + 1.0) * 0.5 * nt as f64) as usize).min(nt - 1) };
        let k = kt * np + kp;
        sector[k] = sector[k].max(len + 0.5 * dx);
        moments[0] += r.x * r.x;
        moments[1] += r.y * r.y;
        moments[2] += r.x * r.y;
    }
    let radii: Vec<f64> = sector.into_iter().filter(|&r| r > 0.0).collect();
    let mean = radii.iter().sum::<f64>() / radii.len() as f64;
    let var = radii.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / radii.len() as f64;
    let radius = reference_radius.unwrap_or(mean);
    // Pressure well inside and well outside: one kernel support clear of the interface.
    let support = sim.kernel.support();
    let (mut pin, mut nin, mut pout, mut nout) = (0.0, 0usize, 0.0, 0usize);
    for i in 0..s.len() {
        if s.particles.kind[i] != Kind::Fluid {
            continue;
        }
        let r = rel(i).length();
        let g = s.particles.group[i] as usize;
        // Away from every interface (other drops' layers too), where the pressure is the bulk's.
        if s.colour.get(i).is_some_and(|c| c.length() * sim.kernel.h > 1e-3) {
            continue;
        }
        if g == drop && r < radius - support {
            pin += s.p[i];
            nin += 1;
        } else if Some(g) == outside && r > radius + support {
            pout += s.p[i];
            nout += 1;
        }
    }
    let p_out = match b {
        None => sim.phases[drop].eos.background_pressure,
        Some(_) => {
            if nout > 0 {
                pout / nout as f64
            } else {
                f64::NAN
            }
        }
    };
    let jump = if nin > 0 { pin / nin as f64 - p_out } else { f64::NAN };
    let curvature = (d - 1) as f64 / radius;
    let n = members.len() as f64;
    let (mxx, myy, mxy) = (moments[0] / n, moments[1] / n, moments[2] / n);
    let half = 0.5 * (mxx + myy);
    let root = (0.25 * (mxx - myy).powi(2) + mxy * mxy).sqrt();
    let (l1, l2) = ((half + root).max(0.0).sqrt(), (half - root).max(0.0).sqrt());
    let eta = sim.phases.iter().map(|p| p.eta).fold(0.0, f64::max);
    let umax = (0..s.len())
        .filter(|&i| s.particles.kind[i] == Kind::Fluid)
        .map(|i| s.particles.vel[i].length())
        .fold(0.0, f64::max);
    let components = connected_components(sim, drop, 1.5 * dx);
    Some(DropShape {
        t: sim.time,
        phase: sim.phases[drop].name.clone(),
        centroid: (0..d).map(|a| c.get(a)).collect(),
        radius: mean,
        radius_spread: var.sqrt() / mean,
        pressure_jump: jump,
        laplace_ratio: jump / (alpha * curvature),
        deformation: if l1 + l2 > 0.0 { (l1 - l2) / (l1 + l2) } else { 0.0 },
        angle_deg: 0.5 * (2.0 * mxy).atan2(mxx - myy).to_degrees(),
        moment_difference: mxx - myy,
        spurious_speed: if alpha > 0.0 { umax * eta / alpha } else { f64::NAN },
        components,
        sessile: outside.and_then(|o| sessile(sim, drop, o, &members, c, alpha)),
    })
}

/// The cap of a drop of phase `drop` (particles `members`) in `outside` on the wall with a contact
/// angle for the pair that it comes closest to, if it comes within a kernel support.
fn sessile<V: Vector>(
    sim: &Simulation<V>,
    drop: usize,
    outside: usize,
    members: &[usize],
    centroid: V,
    alpha: f64,
) -> Option<Sessile> {
    let s = &sim.state;
    let d = V::DIM;
    let support = sim.kernel.support();
    let dx = sim.spacing;
    // The nearest wall with tensions for both phases, by the drop's closest particle.
    let (wall, (gap, at, normal)) = sim
        .walls
        .iter()
        .enumerate()
        .filter(|(_, w)| w.adhesion.len() > drop.max(outside))
        .filter_map(|(k, w)| {
            members
                .iter()
                .filter_map(|&i| {
                    let p = s.particles.pos[i].to_dvec3();
                    w.shape.signed_distance(p, d).map(|(g, n)| (g, p, n))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|m| (k, m))
        })
        .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))?;
    if gap > support {
        return None;
    }
    let w = &sim.walls[wall];
    // Young: cos θ (through the drop) = (γ_outside - γ_drop) / α.
    let cos_target = ((w.adhesion[outside] - w.adhesion[drop]) / alpha).clamp(-1.0, 1.0);
    // The frame's origin under the drop's centroid (the shape's, whole across a periodic seam):
    // from the wall point under its closest particle, a flat cap wider than half the period had
    // its far side wrapped to the near one.
    let centroid = centroid.to_dvec3();
    let (origin, normal) = match w.shape.signed_distance(centroid, d) {
        Some((g, n)) => (centroid - n * g, n),
        None => (at - normal * gap, normal),
    };
    let origin = V::from_dvec3(origin);
    let n = V::from_dvec3(normal);
    // Interface points: midpoints of drop/outside pairs closer than 1.5 spacings, one band
    // half-width clear of the wall, in the frame of the wall's surface point under the drop.
    let pairs = crate::solver::passes::Pairs::new(&sim.list, &sim.cells, &s.particles.pos, sim.kernel);
    let mut pts: Vec<V> = Vec::new();
    for &i in members {
        pairs.each(i, |j, dr, _, _| {
            if s.particles.kind[j] == Kind::Fluid && s.particles.group[j] as usize == outside && dr.length() < 1.5 * dx
            {
                let mid = sim.cells.delta(s.particles.pos[i], origin) - dr * 0.5;
                if mid.dot(n) > 0.5 * support {
                    pts.push(mid);
                }
            }
        });
    }
    let (centre, radius) = fit_sphere(&pts)?;
    let zc = centre.dot(n);
    let cos_fit = (-zc / radius).clamp(-1.0, 1.0);
    let volume = members.len() as f64 * dx.powi(d as i32);
    let theta = cos_target.acos();
    let r_exact = if d == 2 {
        (volume / (theta - theta.sin() * cos_target)).sqrt()
    } else {
        (3.0 * volume / (std::f64::consts::PI * (2.0 - 3.0 * cos_target + cos_target.powi(3)))).cbrt()
    };
    Some(Sessile {
        wall: w.name.clone(),
        contact_angle_deg: cos_fit.acos().to_degrees(),
        target_deg: theta.to_degrees(),
        height: radius + zc,
        base: (radius * radius - zc * zc).max(0.0).sqrt(),
        exact_height: r_exact * (1.0 - cos_target),
        exact_base: r_exact * theta.sin(),
        points: pts.len(),
    })
}

/// The least-squares circle (sphere) `|x - c|² = R²` through points, by the algebraic fit of Kåsa
/// (1976): `|x|² = 2 c·x + k` is linear in `(c, k)`, `R² = k + |c|²`. `None` with fewer points
/// than unknowns or a degenerate set.
fn fit_sphere<V: Vector>(pts: &[V]) -> Option<(V, f64)> {
    let d = V::DIM;
    let m = d + 1;
    if pts.len() < 2 * m {
        return None;
    }
    // Normal equations A^T A u = A^T b, rows (2 x, 1), b = |x|².
    let (mut k, mut rhs) = ([[0.0; 6]; 6], [0.0; 6]);
    for p in pts {
        let mut row = [0.0; 6];
        for (a, r) in row.iter_mut().enumerate().take(d) {
            *r = 2.0 * p.get(a);
        }
        row[d] = 1.0;
        let b = p.length_squared();
        for r in 0..m {
            for c in 0..m {
                k[r][c] += row[r] * row[c];
            }
            rhs[r] += row[r] * b;
        }
    }
    let u = crate::math::solve_small(&mut k, &mut rhs, m)?;
    let mut centre = V::ZERO;
    for (a, &x) in u.iter().enumerate().take(d) {
        centre.set(a, x);
    }
    let r2 = u[d] + centre.length_squared();
    (r2 > 0.0).then(|| (centre, r2.sqrt()))
}

/// Disjoint sets over particle slots (union-find with path halving): the connected regions of a
/// phase, for the drop count here and the droplet tracker.
pub(super) struct Regions {
    parent: Vec<usize>,
}

impl Regions {
    /// Every slot of `n` its own region.
    pub(super) fn new(n: usize) -> Self {
        Regions { parent: (0..n).collect() }
    }

    /// The root of `i`'s region: its lowest slot.
    pub(super) fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] != i {
            self.parent[i] = self.parent[self.parent[i]];
            i = self.parent[i];
        }
        i
    }

    /// Joins the regions of `a` and `b` (the lower root stays root, so roots do not depend on
    /// the order of joins).
    pub(super) fn join(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.parent[ra.max(rb)] = ra.min(rb);
        }
    }
}

/// The number of connected regions of a phase's particles, linking neighbours closer than `link`
/// (union-find over the pair lists, which reach beyond `link`).
fn connected_components<V: Vector>(sim: &Simulation<V>, phase: usize, link: f64) -> usize {
    let s = &sim.state;
    let n = s.len();
    let member = |i: usize| s.particles.kind[i] == Kind::Fluid && s.particles.group[i] as usize == phase;
    let mut regions = Regions::new(n);
    let pos = &s.particles.pos;
    for (a, b) in (0..n).flat_map(|a| sim.list.row(a).iter().map(move |&b| (a, b as usize))).filter(|&(a, b)| a < b) {
        if member(a) && member(b) && sim.cells.delta(pos[a], pos[b]).length() < link {
            regions.join(a, b);
        }
    }
    (0..n).filter(|&i| member(i) && regions.find(i) == i).count()
}

/// Error of a noisy flow: `u.x - exact` and `exact` averaged per particle row (one bin per spacing
/// along y) over every step since `from`, so that thermal noise averages out of the comparison
/// (an instantaneous per-particle error of a flow ten times slower than the thermal speed is
/// mostly noise). The exact flow is taken at each step's own time, so start-up transients are
/// compared correctly.
#[derive(Clone, Debug, Serialize, serde::Deserialize)]
pub struct AveragedProfileError {
    from: f64,
    bins: usize,
    y0: f64,
    width: f64,
    error: Vec<f64>,
    exact: Vec<f64>,
    count: Vec<u64>,
    /// Steps averaged.
    pub steps: u64,
}

impl AveragedProfileError {
    /// Rows of `spacing` over the space's y extent; samples from time `from` on.
    pub fn new<V: Vector>(sim: &Simulation<V>, from: f64) -> Self {
        let (y0, y1) = (sim.domain_min.get(1), sim.domain_max.get(1));
        let bins = (((y1 - y0) / sim.spacing).round() as usize).max(1);
        AveragedProfileError {
            from,
            bins,
            y0,
            width: (y1 - y0) / bins as f64,
            error: vec![0.0; bins],
            exact: vec![0.0; bins],
            count: vec![0; bins],
            steps: 0,
        }
    }

    /// Adds the state after a step.
    pub fn sample<V: Vector>(&mut self, sim: &Simulation<V>, kind: &ReferenceKind) {
        if sim.time < self.from {
            return;
        }
        let s = &sim.state;
        for i in 0..s.len() {
            if s.particles.kind[i] != Kind::Fluid {
                continue;
            }
            let y = s.particles.pos[i].get(1) - self.y0;
            let Some(exact) = reference::velocity(kind, y, sim.time) else { return };
            let b = ((y / self.width).floor().max(0.0) as usize).min(self.bins - 1);
            self.error[b] += s.particles.vel[i].get(0) - exact;
            self.exact[b] += exact;
            self.count[b] += 1;
        }
        self.steps += 1;
    }

    /// The relative L2 error of the averaged rows, and the largest row error over the peak speed.
    pub fn error(&self, t: f64, peak: f64) -> Option<ProfileError> {
        let (mut num, mut den, mut max) = (0.0f64, 0.0f64, 0.0f64);
        for b in 0..self.bins {
            if self.count[b] == 0 {
                continue;
            }
            let (e, x) = (self.error[b] / self.count[b] as f64, self.exact[b] / self.count[b] as f64);
            num += e * e;
            den += x * x;
            max = max.max(e.abs());
        }
        (den > 0.0).then(|| ProfileError { t, l2_rel: Some((num / den).sqrt()), max_rel: max / peak })
    }
}

/// The load the fluid puts on each wall through the pair terms at this moment: the force (per
/// unit depth in 2D), and about the centre of a round wall's circle the torque (2D: its z
/// component). `F_W = Σ_f Σ_{w∈W} F_{f→w}`, each pair's pressure term with the pressures the force
/// pass read (with the evolved pressure, less the fluid particle's local mean, as the force pass
/// takes it) and its viscous term in the standard form, with the fluid's velocity and the wall
/// particle's no-slip `ṽ_w`: the force the step applies to the fluid, reversed. On a decomposed
/// run every rank calls it: each rank sums over its own fluid particles.
pub fn wall_loads<V: Vector>(sim: &Simulation<V>) -> Vec<(V, Option<f64>)> {
    use super::passes::Pairs;
    use crate::lower::schedule::ForceTerm;
    use crate::physics::terms::{pressure_gradient, viscous};
    let s = &sim.state;
    let pairs = Pairs::new(&sim.list, &sim.cells, &s.particles.pos, sim.kernel);
    let (kind, group, pos) = (&s.particles.kind, &s.particles.group, &s.particles.pos);
    let own = sim.owned();
    let mine = |f: usize| kind[f] == Kind::Fluid && own.contains(&f);
    // Each owned fluid particle's local mean gauge pressure, where the force pass takes it out.
    let mean: Vec<f64> = if sim.schedule.has_term(ForceTerm::MeanPressure) {
        (0..s.len())
            .into_par_iter()
            .map(|i| {
                if mine(i) {
                    super::passes::local_mean_pressure(s, pairs, &sim.phases, sim.transport, i).0
                } else {
                    0.0
                }
            })
            .collect()
    } else {
        Vec::new()
    };
    // Each round wall's circle and its centre now (the wall has moved by ∫ V dt).
    let rounds: Vec<Option<(crate::geometry::Round, glam::DVec3)>> =
        sim.walls.iter().map(|w| w.shape.round(V::DIM).map(|r| (r, r.center + w.motion.integral(sim.time)))).collect();
    // Each owned fluid particle's load on each wall and torque about its centre (`walls` of them
    // a particle), from the fluid particle's own row in one pass: its partners, its local mean
    // pressure and its arrays are all on its rank, and the wall particles' arrays on halo copies
    // are their owners' (the same terms in the same order on any number of ranks).
    let walls = sim.walls.len();
    if walls == 0 {
        return Vec::new();
    }
    let mut each = vec![(V::ZERO, 0.0); s.len() * walls];
    each.par_chunks_mut(walls).enumerate().for_each(|(f, on)| {
        if !mine(f) {
            return;
        }
        let m = mean.get(f).copied().unwrap_or(0.0);
        pairs.each(f, |w, d, _, dwr| {
            if kind[w] != Kind::Wall {
                return;
            }
            let g = group[w] as usize;
            // On the fluid particle from the wall particle, with `d` = r_f - r_w.
            let pressure = pressure_gradient::pair(s.pv2[f] - m * s.v2[f], s.pv2[w] - m * s.v2[w], dwr, d);
            let eta = viscous::pair_viscosity(s.eta[f], s.eta[w]);
            let friction = viscous::pair(eta, s.v2[f] + s.v2[w], dwr, s.particles.vel[f] - s.vdis[w]);
            let load = -(pressure + friction);
            on[g].0 += load;
            if let Some((round, c)) = rounds[g] {
                // The traction acts at the surface: the lever arm is the radius.
                let r = (pos[w].to_dvec3() - c).normalize_or_zero() * round.radius;
                let f = load.to_dvec3();
                on[g].1 += r.x * f.y - r.y * f.x;
            }
        });
    });
    // Per wall, fixed-order sums over every rank (see `Simulation::sum`).
    (0..walls)
        .map(|g| {
            let force = sim.sum(|f| each[f * walls + g].0);
            let torque = rounds[g]
                .map(|(round, centre)| sim.sum(|f| each[f * walls + g].1) + rotation_torque(sim, g, round, centre));
            (force, torque)
        })
        .collect()
}

/// The torque the pair sum leaves out on a round wall turning at `Ω` (its surface velocity's mean
/// angular speed along the circle): the pair terms' traction is the viscous operator's `η ∂u/∂n`,
/// the fluid's stress `η (∇u + ∇uᵀ)·n`, and on a circle with no slip and no flow through it the
/// difference is the tangential `-η u_θ / R` (the rotation's share of the velocity gradient, which
/// moves no fluid but loads the wall): `∓ 2π η Ω R²` (an obstacle, fluid outside; a bore, inside).
/// Without it a turning cylinder's torque in circular Couette flow came out at 0.60 of `4π η B`,
/// the fixed one's at 1.00.
fn rotation_torque<V: Vector>(
    sim: &Simulation<V>,
    g: usize,
    round: crate::geometry::Round,
    centre: glam::DVec3,
) -> f64 {
    let wall = &sim.walls[g];
    let s = &sim.state;
    // The viscosity of the wall's first particle in the single-process order: the first rank's
    // first that has one.
    let first = sim.owned().find(|&i| s.particles.kind[i] == Kind::Wall && s.particles.group[i] as usize == g);
    let mine = first.map_or(f64::NAN, |w| sim.phases[s.particles.eos_phase[w] as usize].eta);
    let Some(eta) = super::comm::gather_all(sim.comm(), &[mine]).into_iter().find(|e| !e.is_nan()) else {
        return 0.0;
    };
    let n = 64;
    let omega = (0..n)
        .map(|k| {
            let th = std::f64::consts::TAU * k as f64 / n as f64;
            let e = glam::DVec3::new(th.cos(), th.sin(), 0.0);
            let u = wall.surface.at(centre + e * round.radius, sim.time);
            (e.x * u.y - e.y * u.x) / round.radius
        })
        .sum::<f64>()
        / n as f64;
    let sign = if round.solid { -1.0 } else { 1.0 };
    sign * std::f64::consts::TAU * eta * omega * round.radius * round.radius
}

#[cfg(test)]
mod tests {
    use super::fit_sphere;
    use glam::{DVec2, DVec3};

    /// Points on an arc of a circle (a cap's interface, not the whole circle) give back its centre
    /// and radius; so do points on a spherical cap.
    #[test]
    fn the_fit_recovers_a_circle_and_a_sphere_from_a_cap() {
        let (c, r) = (DVec2::new(0.3, -0.4), 1.7);
        let arc: Vec<DVec2> = (0..40)
            .map(|k| {
                let a = 0.5 + 2.0 * k as f64 / 39.0;
                c + DVec2::new(a.cos(), a.sin()) * r
            })
            .collect();
        let (fc, fr) = fit_sphere(&arc).unwrap();
        assert!((fc - c).length() < 1e-9 && (fr - r).abs() < 1e-9, "{fc:?} {fr}");
        let (c3, r3) = (DVec3::new(0.1, 0.2, -0.5), 0.8);
        let mut cap = Vec::new();
        for i in 0..10 {
            for j in 0..12 {
                let th = 0.2 + 0.1 * i as f64;
                let ph = j as f64 * 0.5;
                cap.push(c3 + DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()) * r3);
            }
        }
        let (fc, fr) = fit_sphere(&cap).unwrap();
        assert!((fc - c3).length() < 1e-9 && (fr - r3).abs() < 1e-9, "{fc:?} {fr}");
        assert!(fit_sphere(&arc[..5]).is_none());
    }
}
