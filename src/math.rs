//! The dimension-generic vector: one trait over glam's `DVec2` and `DVec3`, so that lowering and
//! the solver are written once for 2D and 3D.

use glam::{DMat2, DMat3, DVec2, DVec3};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// A position or velocity in a `DIM`-dimensional space.
pub trait Vector:
    Copy
    + Debug
    + PartialEq
    + Send
    + Sync
    + Default
    + Add<Output = Self>
    + Sub<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + 'static
{
    /// Number of components.
    const DIM: usize;
    /// The zero vector.
    const ZERO: Self;

    /// Component `i`.
    fn get(self, i: usize) -> f64;
    /// Sets component `i`.
    fn set(&mut self, i: usize, v: f64);
    /// Dot product.
    fn dot(self, o: Self) -> f64;
    /// Euclidean length.
    #[inline(always)]
    fn length(self) -> f64 {
        self.dot(self).sqrt()
    }
    /// Squared length.
    #[inline(always)]
    fn length_squared(self) -> f64 {
        self.dot(self)
    }
    /// The first `DIM` components of a 3-vector.
    fn from_dvec3(v: DVec3) -> Self;
    /// As a 3-vector (z = 0 in 2D).
    fn to_dvec3(self) -> DVec3;
    /// Componentwise minimum.
    fn min(self, o: Self) -> Self;
    /// Componentwise maximum.
    fn max(self, o: Self) -> Self;

    /// A `DIM × DIM` matrix (the interface stress).
    type Mat: Copy + Debug + Send + Sync + Add<Output = Self::Mat> + Mul<f64, Output = Self::Mat> + 'static;
    /// The zero matrix.
    const MAT_ZERO: Self::Mat;
    /// The identity matrix.
    const MAT_IDENTITY: Self::Mat;
    /// `self ⊗ o`.
    fn outer(self, o: Self) -> Self::Mat;
    /// `m · self`.
    fn mat_mul(m: Self::Mat, v: Self) -> Self;
    /// Entry (row, column).
    fn mat_get(m: Self::Mat, r: usize, c: usize) -> f64;
    /// Determinant.
    fn mat_det(m: Self::Mat) -> f64;
    /// Inverse (of a matrix with a non-zero determinant).
    fn mat_inverse(m: Self::Mat) -> Self::Mat;
    /// The minimum image of a separation on the periodic axes (`period[a] > 0`, one period at
    /// most away).
    fn minimum_image(self, period: &[f64; 3]) -> Self;
}

/// One component's minimum image (`l = 0`: not periodic, unchanged). Branches, not selects: the
/// first is the same for every pair and a wrap is rare, so both are predicted.
#[inline(always)]
fn wrap1(x: f64, l: f64) -> f64 {
    if l > 0.0 {
        if x > 0.5 * l {
            return x - l;
        } else if x < -0.5 * l {
            return x + l;
        }
    }
    x
}

/// The inverse of a renormalisation matrix `Σ_j V_j ∇W_ij ⊗ r_ji`, or `None` where its neighbours
/// are too few or too nearly in a line to trust it (determinant below 1e-6 of its trace to the
/// power `DIM`).
pub fn conditioned_inverse<V: Vector>(m: V::Mat) -> Option<V::Mat> {
    let trace: f64 = (0..V::DIM).map(|a| V::mat_get(m, a, a)).sum();
    (V::mat_det(m).abs() > 1e-6 * trace.powi(V::DIM as i32)).then(|| V::mat_inverse(m))
}

/// Solves the `n × n` system `k x = b` (`n <= 6`) by Gaussian elimination with partial pivoting;
/// `None` where a pivot falls below 1e-12 of the largest entry (singular).
pub fn solve_small(k: &mut [[f64; 6]; 6], b: &mut [f64; 6], n: usize) -> Option<[f64; 6]> {
    // The sizes the renormalisation solves (2D, 3D) unrolled; the same operations in the same order.
    match n {
        3 => solve_n::<3>(k, b),
        6 => solve_n::<6>(k, b),
        _ => solve_dyn(k, b, n),
    }
}

#[inline(always)]
fn solve_n<const N: usize>(k: &mut [[f64; 6]; 6], b: &mut [f64; 6]) -> Option<[f64; 6]> {
    solve_dyn(k, b, N)
}

#[inline(always)]
fn solve_dyn(k: &mut [[f64; 6]; 6], b: &mut [f64; 6], n: usize) -> Option<[f64; 6]> {
    let scale = k.iter().take(n).flat_map(|r| r.iter().take(n)).fold(0.0_f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return None;
    }
    for c in 0..n {
        let p = (c..n).max_by(|&x, &y| k[x][c].abs().total_cmp(&k[y][c].abs()))?;
        if k[p][c].abs() < 1e-12 * scale {
            return None;
        }
        k.swap(c, p);
        b.swap(c, p);
        let (pivot_row, rest) = k.split_at_mut(c + 1);
        let pivot = &pivot_row[c];
        for (r, row) in rest.iter_mut().take(n - c - 1).enumerate() {
            let f = row[c] / pivot[c];
            for (x, p) in row[c..n].iter_mut().zip(&pivot[c..n]) {
                *x -= f * p;
            }
            b[c + 1 + r] -= f * b[c];
        }
    }
    let mut x = [0.0; 6];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|q| k[r][q] * x[q]).sum();
        x[r] = (b[r] - s) / k[r][r];
    }
    Some(x)
}

impl Vector for DVec2 {
    const DIM: usize = 2;
    const ZERO: Self = DVec2::ZERO;

    #[inline(always)]
    fn get(self, i: usize) -> f64 {
        self[i]
    }
    #[inline(always)]
    fn set(&mut self, i: usize, v: f64) {
        self[i] = v;
    }
    #[inline(always)]
    fn dot(self, o: Self) -> f64 {
        DVec2::dot(self, o)
    }
    #[inline(always)]
    fn from_dvec3(v: DVec3) -> Self {
        v.truncate()
    }
    #[inline(always)]
    fn to_dvec3(self) -> DVec3 {
        self.extend(0.0)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        DVec2::min(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        DVec2::max(self, o)
    }
    type Mat = DMat2;
    const MAT_ZERO: DMat2 = DMat2::ZERO;
    const MAT_IDENTITY: DMat2 = DMat2::IDENTITY;
    #[inline(always)]
    fn outer(self, o: Self) -> DMat2 {
        DMat2::from_cols(self * o.x, self * o.y)
    }
    #[inline(always)]
    fn mat_mul(m: DMat2, v: Self) -> Self {
        m * v
    }
    #[inline(always)]
    fn mat_get(m: DMat2, r: usize, c: usize) -> f64 {
        m.col(c)[r]
    }
    #[inline(always)]
    fn mat_det(m: DMat2) -> f64 {
        m.determinant()
    }
    #[inline(always)]
    fn minimum_image(self, period: &[f64; 3]) -> Self {
        DVec2::new(wrap1(self.x, period[0]), wrap1(self.y, period[1]))
    }
    #[inline(always)]
    fn mat_inverse(m: DMat2) -> DMat2 {
        m.inverse()
    }
}

impl Vector for DVec3 {
    const DIM: usize = 3;
    const ZERO: Self = DVec3::ZERO;

    #[inline(always)]
    fn get(self, i: usize) -> f64 {
        self[i]
    }
    #[inline(always)]
    fn set(&mut self, i: usize, v: f64) {
        self[i] = v;
    }
    #[inline(always)]
    fn dot(self, o: Self) -> f64 {
        DVec3::dot(self, o)
    }
    #[inline(always)]
    fn from_dvec3(v: DVec3) -> Self {
        v
    }
    #[inline(always)]
    fn to_dvec3(self) -> DVec3 {
        self
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        DVec3::min(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        DVec3::max(self, o)
    }
    type Mat = DMat3;
    const MAT_ZERO: DMat3 = DMat3::ZERO;
    const MAT_IDENTITY: DMat3 = DMat3::IDENTITY;
    #[inline(always)]
    fn outer(self, o: Self) -> DMat3 {
        DMat3::from_cols(self * o.x, self * o.y, self * o.z)
    }
    #[inline(always)]
    fn mat_mul(m: DMat3, v: Self) -> Self {
        m * v
    }
    #[inline(always)]
    fn mat_get(m: DMat3, r: usize, c: usize) -> f64 {
        m.col(c)[r]
    }
    #[inline(always)]
    fn mat_det(m: DMat3) -> f64 {
        m.determinant()
    }
    #[inline(always)]
    fn minimum_image(self, period: &[f64; 3]) -> Self {
        DVec3::new(wrap1(self.x, period[0]), wrap1(self.y, period[1]), wrap1(self.z, period[2]))
    }
    #[inline(always)]
    fn mat_inverse(m: DMat3) -> DMat3 {
        m.inverse()
    }
}
