//! The pair-force pass, generic over the combination of scheduled pair terms.
//!
//! The combination is built from the schedule's term list at each call by [`fuse!`]: one line per
//! optional term picks its type (or [`Absent`]), and every combination is one monomorphised loop,
//! so the scheduled terms are fused into one gather over each fluid particle's neighbours and an
//! absent term is neither read nor evaluated. The transport velocity's push, which reads the same
//! pairs, is fused into the same loop where the schedule runs it right after the forces.
//!
//! Adding an explicit pair term: its file in `physics/terms/` implementing [`PairTerm`], its rule in
//! `lower/schedule.rs`, and one line in [`accelerations`] (see `docs/adding-a-term.md`).

use super::neighbours::Shared;
use super::passes::Pairs;
use crate::lower::particles::Kind;
use crate::lower::schedule::{ForceTerm, ViscousOperator};
use crate::math::Vector;
use crate::physics::terms::pressure_gradient::{self, PressureGradient};
use crate::physics::terms::surface_tension_csf::CsfSurfaceTension;
use crate::physics::terms::viscous::{RenormalisedViscous, Viscous};
use crate::physics::terms::{body_force, Absent, Inputs, PairTerm};
use rayon::prelude::*;

/// What the pass reads besides the pair terms' own inputs.
pub struct Context<'a, V: Vector> {
    /// The neighbours and the kernel.
    pub pairs: Pairs<'a, V>,
    /// The fields the pair terms read.
    pub inputs: Inputs<'a, V>,
    /// Particle kinds.
    pub kind: &'a [Kind],
    /// Masses.
    pub mass: &'a [f64],
    /// Each particle's phase (fluid).
    pub group: &'a [u16],
    /// Each particle's equation-of-state phase (walls: their fluid's).
    pub eos_phase: &'a [u16],
    /// Each phase's body force, where the body-force term is scheduled (empty otherwise).
    pub body: &'a [V],
    /// Each particle's, where a phase's varies in space (empty otherwise).
    pub body_at: &'a [V],
    /// The free-surface force per unit mass, where that term is scheduled (empty otherwise).
    pub surface: &'a [V],
    /// Each phase's background pressure for the transport velocity's push, where fused.
    pub background: &'a [f64],
}

/// The selection of the optional pair terms, read off the schedule's term list.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Selection {
    /// The viscous term's operator, where the term is explicit.
    pub viscous: Option<ViscousOperator>,
    /// The interface stress (CSF) between phases.
    pub surface_tension: bool,
    /// The transport velocity's push fused into the loop.
    pub transport: bool,
}

impl Selection {
    /// The terms of a `forces` stage; `transport` where the transport velocity's stage follows it.
    pub fn of(terms: &[ForceTerm], transport: bool) -> Self {
        Selection {
            viscous: terms.iter().find_map(|t| match t {
                ForceTerm::Viscous(op) => Some(*op),
                _ => None,
            }),
            surface_tension: terms.contains(&ForceTerm::SurfaceTension),
            transport,
        }
    }
}

/// Every fluid particle's acceleration (and, fused, its transport push) from the selected terms,
/// plus the body and free-surface forces; returns the number of pair interactions evaluated.
///
/// `names` receives what the loop evaluated: its pair terms, then `body_force` and
/// `free_surface_tension` where applied, then `transport_velocity` where fused (the trace).
pub fn accelerations<V: Vector>(
    sel: Selection,
    c: &Context<V>,
    acc: &mut [V],
    shift: &mut [V],
    names: &mut Vec<&'static str>,
) -> u64 {
    // Nests one `match` per optional term, each arm adding its choice to the fused tuple; at the
    // leaf the monomorphised loop runs.
    macro_rules! fuse {
        ($acc:expr;) => {
            if sel.transport {
                run::<V, _, true>($acc, c, acc, shift, names)
            } else {
                run::<V, _, false>($acc, c, acc, shift, names)
            }
        };
        ($acc:expr; [$sel:expr => { $($pat:pat => $term:expr),+ $(,)? }] $($rest:tt)*) => {
            fuse!(@arms $acc; $sel; [$($rest)*]; $($pat => $term),+)
        };
        (@arms $acc:expr; $sel:expr; $rest:tt; $($pat:pat => $term:expr),+) => {
            match $sel {
                $($pat => fuse!(@then ($acc, $term); $rest),)+
            }
        };
        (@then $acc:expr; [$($rest:tt)*]) => {
            fuse!($acc; $($rest)*)
        };
    }
    // The pressure gradient is always there; one line per optional pair term.
    fuse!(PressureGradient;
        [sel.viscous => {
            None => Absent,
            Some(ViscousOperator::Standard) => Viscous,
            Some(ViscousOperator::Renormalised) => RenormalisedViscous,
        }]
        [sel.surface_tension => { false => Absent, true => CsfSurfaceTension }])
}

/// The fused loop for the term tuple `T`.
fn run<V: Vector, T: PairTerm<V>, const TRANSPORT: bool>(
    term: T,
    c: &Context<V>,
    acc: &mut [V],
    shift: &mut [V],
    names: &mut Vec<&'static str>,
) -> u64 {
    T::names(names);
    if !c.body.is_empty() {
        names.push("body_force");
    }
    if !c.surface.is_empty() {
        names.push("free_surface_tension");
    }
    if TRANSPORT {
        names.push("transport_velocity");
    }
    let x = &c.inputs;
    acc.par_iter_mut().for_each(|a| *a = V::ZERO);
    // Each pair once: the force on `i` and its exact negative on `j`.
    let pairs = if TRANSPORT {
        shift.par_iter_mut().for_each(|a| *a = V::ZERO);
        let pb = |i: usize| c.background[c.eos_phase[i] as usize];
        c.pairs.symmetric((Shared::new(acc), Shared::new(shift)), |i, j, d, _, dwr| {
            let f = term.pair(&term.pack(x, i), &term.pack(x, j), d, dwr);
            let (bi, bj) = (pb(i), pb(j));
            let push_i = pressure_gradient::pair(bi * x.v2[i], bi * x.v2[j], dwr, d);
            let push_j = pressure_gradient::pair(bj * x.v2[j], bj * x.v2[i], dwr, -d);
            ((f, push_i), (-f, push_j))
        })
    } else {
        c.pairs.symmetric(Shared::new(acc), |i, j, d, _, dwr| {
            let f = term.pair(&term.pack(x, i), &term.pack(x, j), d, dwr);
            (f, -f)
        })
    };
    let finish = |i: usize, f: V| -> V {
        if c.kind[i] != Kind::Fluid {
            return V::ZERO;
        }
        let mut a = f / c.mass[i];
        if let Some(g) = c.body_at.get(i).or_else(|| c.body.get(c.group[i] as usize)) {
            a += body_force::acceleration(*g);
        }
        if let Some(s) = c.surface.get(i) {
            a += *s;
        }
        a
    };
    acc.par_iter_mut().enumerate().for_each(|(i, a)| *a = finish(i, *a));
    if TRANSPORT {
        shift.par_iter_mut().enumerate().for_each(|(i, s)| {
            *s = if c.kind[i] == Kind::Fluid { *s / c.mass[i] } else { V::ZERO };
        });
    }
    pairs
}
