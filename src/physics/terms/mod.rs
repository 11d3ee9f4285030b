//! The terms of the momentum and density equations, one file per term, each named after its method
//! with the formula and the reference in its doc comment.
//!
//! Pair force terms implement [`PairTerm`]: the per-particle values the term reads (packed together
//! for the pair loop) and its pair function. The solver builds one pair loop for the combination
//! the schedule holds, a tuple of terms chosen once per run, so the compiler fuses the present terms
//! and an absent term costs nothing per pair.

pub mod body_force;
pub mod colour_gradient;
pub mod continuity;
pub mod density_summation;
pub mod edac;
pub mod pressure_gradient;
pub mod surface_tension_csf;
pub mod thermal_noise;
pub mod viscous;
pub mod wall_adami2012;
pub mod wall_adhesion;

use crate::math::Vector;

/// The per-particle fields pair terms may read, as slices over all particles (fluid and wall).
#[derive(Copy, Clone)]
pub struct Inputs<'a, V: Vector> {
    /// `p V²`.
    pub pv2: &'a [f64],
    /// `V²`.
    pub v2: &'a [f64],
    /// The velocity the dissipative terms see (ṽ for walls).
    pub vdis: &'a [V],
    /// Dynamic viscosity (0 for walls: they take their partner's).
    pub eta: &'a [f64],
    /// `Π V²`, where the interface stress is scheduled (empty otherwise).
    pub stress_v2: &'a [V::Mat],
    /// Each particle's viscous renormalisation tensor, where scheduled (empty otherwise).
    pub renormalisation: &'a [V::Mat],
}

/// A pair force term: what it reads of a particle, and the force of one pair.
pub trait PairTerm<V: Vector>: Copy + Send + Sync {
    /// False only for [`Absent`]: a fused tuple then skips its (zero) contribution at compile time.
    const PRESENT: bool = true;
    /// The term's name in the execution trace (the schedule's name for it).
    const NAME: &'static str;
    /// The names of the terms this (fused) term evaluates, in order.
    fn names(out: &mut Vec<&'static str>) {
        if Self::PRESENT {
            out.push(Self::NAME);
        }
    }
    /// The values of one particle the pair function reads.
    type Packed: Copy + Send + Sync;
    /// Packs particle `i`.
    fn pack(&self, x: &Inputs<V>, i: usize) -> Self::Packed;
    /// The contribution of pair (i, j) to `m_i a_i`, with `dr = r_i - r_j` and `dw_over_r = W'(r)/r`.
    /// The contribution to `m_j a_j` is its negative.
    fn pair(&self, a: &Self::Packed, b: &Self::Packed, dr: V, dw_over_r: f64) -> V;
}

/// Two terms fused: their packed values side by side, their pair forces summed.
impl<V: Vector, A: PairTerm<V>, B: PairTerm<V>> PairTerm<V> for (A, B) {
    const NAME: &'static str = "";
    fn names(out: &mut Vec<&'static str>) {
        A::names(out);
        B::names(out);
    }
    type Packed = (A::Packed, B::Packed);
    #[inline(always)]
    fn pack(&self, x: &Inputs<V>, i: usize) -> Self::Packed {
        (self.0.pack(x, i), self.1.pack(x, i))
    }
    #[inline(always)]
    fn pair(&self, a: &Self::Packed, b: &Self::Packed, dr: V, dw_over_r: f64) -> V {
        let first = self.0.pair(&a.0, &b.0, dr, dw_over_r);
        if B::PRESENT {
            first + self.1.pair(&a.1, &b.1, dr, dw_over_r)
        } else {
            first
        }
    }
}

/// The slot of an optional term the schedule does not hold: reads nothing, adds nothing.
#[derive(Copy, Clone, Debug, Default)]
pub struct Absent;

impl<V: Vector> PairTerm<V> for Absent {
    const PRESENT: bool = false;
    const NAME: &'static str = "";
    type Packed = ();
    #[inline(always)]
    fn pack(&self, _: &Inputs<V>, _: usize) {}
    #[inline(always)]
    fn pair(&self, _: &(), _: &(), _: V, _: f64) -> V {
        V::ZERO
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    //! A small lattice with random values, for the antisymmetry and uniform-state tests of every
    //! pair term.
    use super::*;
    use glam::DVec2;

    /// A deterministic pseudo-random number in [0, 1).
    pub fn rnd(s: &mut u64) -> f64 {
        *s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*s >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Owned fields behind an [`Inputs`].
    pub struct Fields {
        pub pv2: Vec<f64>,
        pub v2: Vec<f64>,
        pub vdis: Vec<DVec2>,
        pub eta: Vec<f64>,
        pub stress_v2: Vec<glam::DMat2>,
        pub renormalisation: Vec<glam::DMat2>,
    }

    impl Fields {
        /// Two particles with random values.
        pub fn random(seed: u64) -> Fields {
            let mut s = seed;
            let mut f = Fields {
                pv2: vec![],
                v2: vec![],
                vdis: vec![],
                eta: vec![],
                stress_v2: vec![],
                renormalisation: vec![],
            };
            for _ in 0..2 {
                f.pv2.push(rnd(&mut s));
                f.v2.push(0.5 + rnd(&mut s));
                f.vdis.push(DVec2::new(rnd(&mut s) - 0.5, rnd(&mut s) - 0.5));
                f.eta.push(0.1 + rnd(&mut s));
                let (a, b, c) = (rnd(&mut s), rnd(&mut s), rnd(&mut s));
                f.stress_v2.push(glam::DMat2::from_cols(DVec2::new(a, b), DVec2::new(b, c)));
                let (a, b, c) = (1.0 + 0.1 * rnd(&mut s), 0.05 * rnd(&mut s), 1.0 - 0.1 * rnd(&mut s));
                f.renormalisation.push(glam::DMat2::from_cols(DVec2::new(a, b), DVec2::new(b, c)));
            }
            f
        }

        /// The view.
        pub fn inputs(&self) -> Inputs<'_, DVec2> {
            Inputs {
                pv2: &self.pv2,
                v2: &self.v2,
                vdis: &self.vdis,
                eta: &self.eta,
                stress_v2: &self.stress_v2,
                renormalisation: &self.renormalisation,
            }
        }
    }

    /// Asserts `F_ij = -F_ji` for a term on random pairs.
    pub fn assert_antisymmetric<T: PairTerm<DVec2>>(t: T) {
        for seed in 1..20u64 {
            let f = Fields::random(seed);
            let x = f.inputs();
            let (a, b) = (t.pack(&x, 0), t.pack(&x, 1));
            let mut s = seed;
            let dr = DVec2::new(rnd(&mut s) - 0.5, rnd(&mut s) - 0.5);
            let dwr = -rnd(&mut s);
            let fij = t.pair(&a, &b, dr, dwr);
            let fji = t.pair(&b, &a, -dr, dwr);
            assert!((fij + fji).length() <= 1e-14 * fij.length().max(1e-300), "{fij:?} vs {fji:?}");
            assert!(fij.length() > 0.0, "a random pair feels a force");
        }
    }
}
