//! The pair-force pass, generic over the combination of scheduled pair terms.
//!
//! The combination is chosen once per run ([`Forces::for_terms`]): each variant is one
//! monomorphised loop, so the scheduled terms are fused into one pass over the pairs and an absent
//! term is neither packed nor evaluated. Adding a pair term means adding the variants that hold it.

use super::neighbours::{CellList, VerletList};
use crate::lower::schedule::ForceTerm;
use crate::math::Vector;
use crate::physics::terms::pressure_gradient::PressureGradient;
use crate::physics::terms::surface_tension_csf::CsfSurfaceTension;
use crate::physics::terms::viscous::{RenormalisedViscous, Viscous};
use crate::physics::terms::{Inputs, PairTerm};
use rayon::prelude::*;

/// One combination of pair terms with its packed per-particle values.
pub struct ForcePass<V: Vector, T: PairTerm<V>> {
    term: T,
    hot: Vec<(V, T::Packed)>,
}

impl<V: Vector, T: PairTerm<V>> ForcePass<V, T> {
    fn new(term: T) -> Self {
        ForcePass { term, hot: Vec::new() }
    }

    /// Packs every particle's values, then computes the force of every pair once, on its first
    /// particle (`fpair[u]` acts on `pairs[u][0]`, its negative on `pairs[u][1]`).
    fn run(&mut self, x: &Inputs<V>, pos: &[V], list: &VerletList<V>, dwr: &[f64], cells: &CellList, fpair: &mut [V]) {
        let term = self.term;
        (0..pos.len()).into_par_iter().map(|i| (pos[i], term.pack(x, i))).collect_into_vec(&mut self.hot);
        let hot = &self.hot;
        fpair.par_iter_mut().zip(list.pairs.par_iter()).zip(dwr.par_iter()).for_each(|((f, &[i, j]), &dwr)| {
            let (a, b) = (&hot[i as usize], &hot[j as usize]);
            *f = term.pair(&a.1, &b.1, cells.delta(a.0, b.0), dwr);
        });
    }

    fn packed_bytes(&self) -> usize {
        std::mem::size_of::<(V, T::Packed)>()
    }
}

/// The pair-term combinations the solver runs.
pub enum Forces<V: Vector> {
    /// Pressure and viscous forces.
    Fluid(ForcePass<V, (PressureGradient, Viscous)>),
    /// Pressure, viscous and interface (CSF) forces.
    Capillary(ForcePass<V, ((PressureGradient, Viscous), CsfSurfaceTension)>),
    /// Pressure and renormalised viscous forces.
    FluidRenormalised(ForcePass<V, (PressureGradient, RenormalisedViscous)>),
    /// Pressure, renormalised viscous and interface (CSF) forces.
    CapillaryRenormalised(ForcePass<V, ((PressureGradient, RenormalisedViscous), CsfSurfaceTension)>),
    /// Pressure forces only (the viscous term is in the implicit dissipative step).
    Pressure(ForcePass<V, PressureGradient>),
    /// Pressure and interface forces (the viscous term is in the implicit dissipative step).
    PressureCapillary(ForcePass<V, (PressureGradient, CsfSurfaceTension)>),
}

impl<V: Vector> Forces<V> {
    /// The combination for the scheduled terms. Terms that are not pair terms (the body force) are
    /// applied per particle by the caller; those the solver does not run yet are refused before.
    /// `renormalised` picks the renormalised viscous term.
    pub fn for_terms(terms: &[ForceTerm], renormalised: bool) -> Self {
        let viscous = terms.contains(&ForceTerm::Viscous);
        match (viscous, terms.contains(&ForceTerm::SurfaceTension), renormalised) {
            (true, true, false) => Forces::Capillary(ForcePass::new(((PressureGradient, Viscous), CsfSurfaceTension))),
            (true, false, false) => Forces::Fluid(ForcePass::new((PressureGradient, Viscous))),
            (true, true, true) => Forces::CapillaryRenormalised(ForcePass::new((
                (PressureGradient, RenormalisedViscous),
                CsfSurfaceTension,
            ))),
            (true, false, true) => Forces::FluidRenormalised(ForcePass::new((PressureGradient, RenormalisedViscous))),
            (false, true, _) => Forces::PressureCapillary(ForcePass::new((PressureGradient, CsfSurfaceTension))),
            (false, false, _) => Forces::Pressure(ForcePass::new(PressureGradient)),
        }
    }

    /// Runs the pass (see [`ForcePass`]).
    pub fn run(
        &mut self,
        x: &Inputs<V>,
        pos: &[V],
        list: &VerletList<V>,
        dwr: &[f64],
        cells: &CellList,
        fpair: &mut [V],
    ) {
        match self {
            Forces::Fluid(p) => p.run(x, pos, list, dwr, cells, fpair),
            Forces::Capillary(p) => p.run(x, pos, list, dwr, cells, fpair),
            Forces::FluidRenormalised(p) => p.run(x, pos, list, dwr, cells, fpair),
            Forces::CapillaryRenormalised(p) => p.run(x, pos, list, dwr, cells, fpair),
            Forces::Pressure(p) => p.run(x, pos, list, dwr, cells, fpair),
            Forces::PressureCapillary(p) => p.run(x, pos, list, dwr, cells, fpair),
        }
    }

    /// Bytes per particle of the packed values.
    pub fn packed_bytes(&self) -> usize {
        match self {
            Forces::Fluid(p) => p.packed_bytes(),
            Forces::Capillary(p) => p.packed_bytes(),
            Forces::FluidRenormalised(p) => p.packed_bytes(),
            Forces::CapillaryRenormalised(p) => p.packed_bytes(),
            Forces::Pressure(p) => p.packed_bytes(),
            Forces::PressureCapillary(p) => p.packed_bytes(),
        }
    }
}
