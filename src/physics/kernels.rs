//! Smoothing kernels `W(r, h)` and their radial derivatives `dW/dr`, in 2D and 3D (physics.md).

use std::f64::consts::PI;

/// The smoothing kernels.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum KernelKind {
    /// Morris (1997) quintic spline, support 3h.
    Quintic,
    /// Wendland C2, support 2h.
    WendlandC2,
    /// Cubic B-spline, support 2h.
    CubicSpline,
}

impl KernelKind {
    /// The language's names, in the order of the enum.
    pub const NAMES: &'static [&'static str] = &["quintic", "wendland_c2", "cubic_spline"];

    /// The language name.
    pub fn name(self) -> &'static str {
        match self {
            KernelKind::Quintic => "quintic",
            KernelKind::WendlandC2 => "wendland_c2",
            KernelKind::CubicSpline => "cubic_spline",
        }
    }

    /// Support radius in units of h.
    pub fn support_factor(self) -> f64 {
        match self {
            KernelKind::Quintic => 3.0,
            KernelKind::WendlandC2 | KernelKind::CubicSpline => 2.0,
        }
    }

    /// The least `h / dx` at which surface tension on a free surface was measured to hold the
    /// seed's square drop at 32 spacings in radius, or `None` where no width was. Narrower, the
    /// curvature of the outermost particles is misread (several times too large at a notch), so
    /// a mode-4 deformation grows with notches along the lattice axes: the quintic at `h = dx`
    /// breaks the square drop up within 3 ms; at `h = 1.2 dx` it holds within 1.2% to 9 ms. A
    /// drop cut round from the lattice is harder: at 32 spacings it deforms at 1.0 to 1.4 (7% to
    /// 85% off) and holds within 1.5% to 4 ms at 1.5. The Wendland C2 at `h = 1.5 dx` holds the
    /// square drop and breaks the round one up within 1.2 ms; the cubic spline was not measured.
    pub fn min_free_surface_smoothing(self) -> Option<f64> {
        match self {
            KernelKind::Quintic => Some(1.2),
            KernelKind::WendlandC2 | KernelKind::CubicSpline => None,
        }
    }
}

/// How many standard deviations of the thermal density fluctuation the density tolerance must
/// leave room for: a run of 10⁷ particle-steps meets 6 of them (the thermal box stopped at 6.1).
pub const THERMAL_DENSITY_DEVIATIONS: f64 = 7.0;

/// A kernel bound to a smoothing length and a dimension.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Kernel {
    /// Which kernel.
    pub kind: KernelKind,
    /// Smoothing length h, m.
    pub h: f64,
    /// Dimension, 2 or 3.
    pub dim: usize,
    norm: f64,
    inv_h: f64,
}

impl Kernel {
    /// The kernel of `kind` with smoothing length `h` in `dim` dimensions.
    pub fn new(kind: KernelKind, h: f64, dim: usize) -> Self {
        let (a2, a3) = match kind {
            KernelKind::Quintic => (7.0 / (478.0 * PI), 1.0 / (120.0 * PI)),
            KernelKind::WendlandC2 => (7.0 / (4.0 * PI), 21.0 / (16.0 * PI)),
            KernelKind::CubicSpline => (10.0 / (7.0 * PI), 1.0 / PI),
        };
        let norm = if dim == 2 { a2 / (h * h) } else { a3 / (h * h * h) };
        Kernel { kind, h, dim, norm, inv_h: 1.0 / h }
    }

    /// `V ∫W² dV` on the lattice of spacing `dx` (`V = dx^d`): the factor by which smoothing with the
    /// kernel shrinks the variance of an uncorrelated field sampled at one particle, so the
    /// thermal variance of the summation density is `k_B T / (ρ c² V)` times it.
    pub fn smoothing_factor(&self, dx: f64) -> f64 {
        let reach = (self.support() / dx).ceil() as i64;
        let r = -reach..=reach;
        let mut sum = 0.0;
        for i in r.clone() {
            for j in r.clone() {
                for k in if self.dim == 3 { r.clone() } else { 0..=0 } {
                    sum += self.w(((i * i + j * j + k * k) as f64).sqrt() * dx).powi(2);
                }
            }
        }
        let volume = dx.powi(self.dim as i32);
        sum * volume * volume
    }

    /// The variance of a particle's summation density at temperature `T`, in units of
    /// `k_B T / (ρ0 c² V)`, as far as it can be told before a run: the larger of
    /// [`Kernel::smoothing_factor`] and 0.22, the value measured in periodic boxes for the quintic
    /// kernel at `h = dx` in 2D (0.217, where the smoothing predicts 0.16) and Wendland C2 at
    /// `h = 1.5 dx` in 3D (0.208, prediction 0.046).
    pub fn density_variance_factor(&self, dx: f64) -> f64 {
        self.smoothing_factor(dx).max(0.22)
    }

    /// The standard deviation of a particle's relative summation density, `δρ/ρ0`, at thermal
    /// energy `kt` in a fluid of bulk modulus `bulk = ρ0 c²` on a lattice of spacing `dx`:
    /// `sqrt(kt / (bulk dx^d) · factor)` (in 2D `kt` per unit depth, as the volume is).
    pub fn thermal_density_deviation(&self, dx: f64, kt: f64, bulk: f64) -> f64 {
        (kt / (bulk * dx.powi(self.dim as i32)) * self.density_variance_factor(dx)).sqrt()
    }

    /// Support radius.
    pub fn support(&self) -> f64 {
        self.kind.support_factor() * self.h
    }

    /// `W(r)`.
    #[inline(always)]
    pub fn w(&self, r: f64) -> f64 {
        let q = r / self.h;
        self.norm
            * match self.kind {
                KernelKind::Quintic => {
                    let t3 = (3.0 - q).max(0.0).powi(5);
                    let t2 = (2.0 - q).max(0.0).powi(5);
                    let t1 = (1.0 - q).max(0.0).powi(5);
                    t3 - 6.0 * t2 + 15.0 * t1
                }
                KernelKind::WendlandC2 => {
                    if q >= 2.0 {
                        0.0
                    } else {
                        (1.0 - 0.5 * q).powi(4) * (2.0 * q + 1.0)
                    }
                }
                KernelKind::CubicSpline => {
                    if q < 1.0 {
                        1.0 - 1.5 * q * q + 0.75 * q * q * q
                    } else if q < 2.0 {
                        0.25 * (2.0 - q).powi(3)
                    } else {
                        0.0
                    }
                }
            }
    }

    /// `dW/dr` (≤ 0).
    #[inline(always)]
    pub fn dw(&self, r: f64) -> f64 {
        let q = r / self.h;
        self.norm / self.h
            * match self.kind {
                KernelKind::Quintic => {
                    let t3 = (3.0 - q).max(0.0).powi(4);
                    let t2 = (2.0 - q).max(0.0).powi(4);
                    let t1 = (1.0 - q).max(0.0).powi(4);
                    -5.0 * (t3 - 6.0 * t2 + 15.0 * t1)
                }
                KernelKind::WendlandC2 => {
                    if q >= 2.0 {
                        0.0
                    } else {
                        // d/dq [(1 - q/2)^4 (2q + 1)] = -5 q (1 - q/2)^3
                        -5.0 * q * (1.0 - 0.5 * q).powi(3)
                    }
                }
                KernelKind::CubicSpline => {
                    if q < 1.0 {
                        -3.0 * q + 2.25 * q * q
                    } else if q < 2.0 {
                        -0.75 * (2.0 - q).powi(2)
                    } else {
                        0.0
                    }
                }
            }
    }
}

/// `max(x, 0)` as a single compare-select (f64::max also orders NaNs, which costs more and is not
/// needed here).
#[inline(always)]
fn ramp(x: f64) -> f64 {
    if x > 0.0 {
        x
    } else {
        0.0
    }
}

impl Kernel {
    /// `(W(r), W'(r) / r)` together, without branches: both vanish at and beyond the support, so a
    /// neighbour-list entry outside it contributes exactly zero. `r` must be positive.
    #[inline(always)]
    pub fn w_and_dw_over_r(&self, r: f64) -> (f64, f64) {
        match self.kind {
            KernelKind::Quintic => self.quintic(r),
            KernelKind::WendlandC2 => self.wendland_c2(r),
            KernelKind::CubicSpline => self.cubic_spline(r),
        }
    }

    #[inline(always)]
    fn quintic(&self, r: f64) -> (f64, f64) {
        let q = r * self.inv_h;
        let t3 = ramp(3.0 - q);
        let t2 = ramp(2.0 - q);
        let t1 = ramp(1.0 - q);
        let (a3, a2, a1) = (t3 * t3 * t3 * t3, t2 * t2 * t2 * t2, t1 * t1 * t1 * t1);
        let w = self.norm * (a3 * t3 - 6.0 * a2 * t2 + 15.0 * a1 * t1);
        let dw = -5.0 * self.norm * self.inv_h * (a3 - 6.0 * a2 + 15.0 * a1);
        (w, dw / r)
    }

    #[inline(always)]
    fn wendland_c2(&self, r: f64) -> (f64, f64) {
        let q = r * self.inv_h;
        let t = ramp(1.0 - 0.5 * q);
        let t3 = t * t * t;
        // dW/dr / r = -5 q t³ / (h r) = -5 t³ / h²: no division by r.
        (self.norm * t3 * t * (2.0 * q + 1.0), -5.0 * self.norm * t3 * self.inv_h * self.inv_h)
    }

    #[inline(always)]
    fn cubic_spline(&self, r: f64) -> (f64, f64) {
        let q = r * self.inv_h;
        let t2 = ramp(2.0 - q);
        let t1 = ramp(1.0 - q);
        let w = self.norm * (0.25 * t2 * t2 * t2 - t1 * t1 * t1);
        let dwdq = self.norm * (-0.75 * t2 * t2 + 3.0 * t1 * t1);
        (w, dwdq * self.inv_h / r)
    }

    /// `(W, W'/r)` of `CHUNK` squared distances at once, each exactly as
    /// [`Kernel::w_and_dw_over_r`], with the kernel's kind chosen once for the chunk: the element
    /// loop has no branch and the compiler vectorises it.
    #[inline(always)]
    pub fn chunk(&self, r2: &[f64; CHUNK], w: &mut [f64; CHUNK], dwr: &mut [f64; CHUNK]) {
        let each = |f: fn(&Kernel, f64) -> (f64, f64), w: &mut [f64; CHUNK], dwr: &mut [f64; CHUNK]| {
            for k in 0..CHUNK {
                (w[k], dwr[k]) = f(self, r2[k].sqrt());
            }
        };
        match self.kind {
            KernelKind::Quintic => each(Kernel::quintic, w, dwr),
            KernelKind::WendlandC2 => each(Kernel::wendland_c2, w, dwr),
            KernelKind::CubicSpline => each(Kernel::cubic_spline, w, dwr),
        }
    }
}

/// Entries per chunk of [`Kernel::chunk`]: a few SIMD registers' worth.
pub const CHUNK: usize = 8;

#[cfg(test)]
mod tests {
    use super::*;

    const KINDS: [KernelKind; 3] = [KernelKind::Quintic, KernelKind::WendlandC2, KernelKind::CubicSpline];

    /// Sum of W over a fine lattice times the cell volume: a quadrature of the integral.
    fn lattice_integral(k: &Kernel, dx: f64) -> f64 {
        let n = (k.support() / dx).ceil() as i64 + 1;
        let mut s = 0.0;
        if k.dim == 2 {
            for i in -n..=n {
                for j in -n..=n {
                    s += k.w(((i * i + j * j) as f64).sqrt() * dx);
                }
            }
            s * dx * dx
        } else {
            for i in -n..=n {
                for j in -n..=n {
                    for l in -n..=n {
                        s += k.w(((i * i + j * j + l * l) as f64).sqrt() * dx);
                    }
                }
            }
            s * dx * dx * dx
        }
    }

    #[test]
    fn kernels_integrate_to_one() {
        for kind in KINDS {
            for dim in [2, 3] {
                let k = Kernel::new(kind, 1.3e-5, dim);
                let dx = k.h / if dim == 2 { 40.0 } else { 12.0 };
                let i = lattice_integral(&k, dx);
                assert!((i - 1.0).abs() < 2e-3, "{kind:?} {dim}d integrates to {i}");
            }
        }
    }

    #[test]
    fn derivative_matches_finite_difference() {
        for kind in KINDS {
            for dim in [2, 3] {
                let k = Kernel::new(kind, 2.0, dim);
                for i in 1..60 {
                    let r = i as f64 * k.support() / 60.0;
                    let e = 1e-6;
                    let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
                    let scale = k.dw(k.h).abs();
                    assert!((fd - k.dw(r)).abs() < 1e-6 * scale, "{kind:?} at r={r}: {fd} vs {}", k.dw(r));
                    assert!(k.dw(r) <= 1e-15 * scale);
                }
                assert_eq!(k.w(k.support() * 1.0001), 0.0);
                for i in 1..80 {
                    let r = i as f64 * k.support() / 60.0;
                    let (w, dwr) = k.w_and_dw_over_r(r);
                    assert!((w - k.w(r)).abs() <= 1e-12 * k.w(0.0), "{kind:?} W at {r}");
                    assert!((dwr - k.dw(r) / r).abs() <= 1e-12 * k.dw(k.h).abs() / k.h, "{kind:?} W'/r at {r}");
                }
            }
        }
    }
}
