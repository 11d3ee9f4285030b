//! The state a run needs to continue exactly where it stopped: every particle array in storage
//! order, the positions the pair lists were built at (the lists and the particle order are rebuilt
//! from them bit for bit), the clock, the step counter (the noise stream's counter) and the
//! accumulated bookkeeping. Vectors are stored flat, `DIM` numbers per particle.
//!
//! The per-particle arrays are [`Columns`], apart from the rest: a decomposed run takes each
//! rank's owned run of them, and the checkpoint file puts every rank's runs side by side in rank
//! order, which is the single-process order (see `crate::run` and [`super::decompose`]).

use super::{energy::EnergyTally, Simulation};
use crate::lower::particles::Kind;
use crate::lower::timestep::Limit;
use crate::math::Vector;
use serde::{Deserialize, Serialize};

/// A simulation's restart state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Restart {
    dim: usize,
    /// The particle arrays (this rank's owned run of them, or the whole set).
    pub columns: Columns,
    time: f64,
    steps: u64,
    dt: f64,
    binding: Limit,
    pairs: u64,
    momentum0: Vec<f64>,
    vmax: f64,
    rebuilds: u64,
    energy: Option<EnergyTally>,
    iterations: u64,
    max_iterations: u32,
    unconverged: u64,
    next_id: u32,
    flux: Vec<super::open::Flux>,
    outflow_mean: Vec<Option<f64>>,
    section_gradient: Vec<Option<f64>>,
}

/// What a [`Columns`] visitor does with each array in turn.
pub trait EachColumn {
    /// One array (plain data: integers and floats).
    fn apply<T: Copy + Default>(&mut self, v: &mut Vec<T>);
}

/// The particle arrays of a [`Restart`], in storage order.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Columns {
    id: Vec<u32>,
    kind: Vec<u8>,
    group: Vec<u16>,
    eos_phase: Vec<u16>,
    pos: Vec<f64>,
    vel: Vec<f64>,
    mass: Vec<f64>,
    built: Vec<f64>,
    sigma: Vec<f64>,
    rho: Vec<f64>,
    p: Vec<f64>,
    acc: Vec<f64>,
    vdis: Vec<f64>,
    v2: Vec<f64>,
    pv2: Vec<f64>,
    eta: Vec<f64>,
    drho: Vec<f64>,
    dp: Vec<f64>,
    colour: Vec<f64>,
    surface_normal: Vec<f64>,
    surface_acc: Vec<f64>,
    shift: Vec<f64>,
}

impl Columns {
    /// Visits every array, always in the same order.
    pub fn each(&mut self, f: &mut impl EachColumn) {
        f.apply(&mut self.id);
        f.apply(&mut self.kind);
        f.apply(&mut self.group);
        f.apply(&mut self.eos_phase);
        for v in [
            &mut self.pos,
            &mut self.vel,
            &mut self.mass,
            &mut self.built,
            &mut self.sigma,
            &mut self.rho,
            &mut self.p,
            &mut self.acc,
            &mut self.vdis,
            &mut self.v2,
            &mut self.pv2,
            &mut self.eta,
            &mut self.drho,
            &mut self.dp,
            &mut self.colour,
            &mut self.surface_normal,
            &mut self.surface_acc,
            &mut self.shift,
        ] {
            f.apply(v);
        }
    }
}

fn flat<V: Vector>(v: &[V]) -> Vec<f64> {
    v.iter().flat_map(|x| (0..V::DIM).map(move |a| x.get(a))).collect()
}

fn unflat<V: Vector>(v: &[f64]) -> Vec<V> {
    v.chunks_exact(V::DIM)
        .map(|c| {
            let mut x = V::ZERO;
            for (a, &c) in c.iter().enumerate() {
                x.set(a, c);
            }
            x
        })
        .collect()
}

impl<V: Vector> Simulation<V> {
    /// The state to continue from: the particles this rank owns (all of them on one process),
    /// and the rest, which every rank holds the same. The interface stress is not kept: every step
    /// recomputes it before its first use.
    pub fn restart_state(&self) -> Restart {
        let s = &self.state;
        let d = &self.dissipation;
        let own = self.owned();
        // An array the scene does not use is empty on every rank.
        fn part<'a, T>(v: &'a [T], own: &std::ops::Range<usize>) -> &'a [T] {
            if v.is_empty() {
                v
            } else {
                &v[own.clone()]
            }
        }
        let p = |v: &[f64]| part(v, &own).to_vec();
        let fv = |v: &[V]| flat(part(v, &own));
        let columns = Columns {
            id: part(&s.particles.id, &own).to_vec(),
            kind: part(&s.particles.kind, &own).iter().map(|k| *k as u8).collect(),
            group: part(&s.particles.group, &own).to_vec(),
            eos_phase: part(&s.particles.eos_phase, &own).to_vec(),
            pos: fv(&s.particles.pos),
            vel: fv(&s.particles.vel),
            mass: p(&s.particles.mass),
            built: fv(self.list.built()),
            sigma: p(&s.sigma),
            rho: p(&s.rho),
            p: p(&s.p),
            acc: fv(&s.acc),
            vdis: fv(&s.vdis),
            v2: p(&s.v2),
            pv2: p(&s.pv2),
            eta: p(&s.eta),
            drho: p(&s.drho),
            dp: p(&s.dp),
            colour: fv(&s.colour),
            surface_normal: fv(&s.surface_normal),
            surface_acc: fv(&s.surface_acc),
            shift: fv(&s.shift),
        };
        Restart {
            dim: V::DIM,
            columns,
            time: self.time,
            steps: self.steps,
            dt: self.dt,
            binding: self.binding,
            pairs: self.pairs,
            momentum0: flat(&[self.momentum0]),
            vmax: self.vmax,
            rebuilds: self.list.rebuilds,
            energy: self.energy.clone(),
            iterations: d.iterations,
            max_iterations: d.max_iterations,
            unconverged: d.unconverged,
            next_id: self.next_id,
            flux: self.flux.clone(),
            outflow_mean: self.outflow_mean.clone(),
            section_gradient: self.section_gradient.clone(),
        }
    }

    /// Puts a fresh simulation of the same scene into the state `r` was taken in. The pair lists
    /// are rebuilt from the positions they were built at, in the stored particle order, which
    /// reproduces them exactly; an `Err` says the state does not belong to this scene.
    pub fn restore(&mut self, r: &Restart) -> Result<(), String> {
        // Open boundaries change the particle count: the checkpoint's count is the one to hold.
        let open = !self.openings.is_empty();
        let n = if open { r.columns.id.len() } else { self.state.len() };
        let d = V::DIM;
        let sized = |v: &[f64], per: usize| v.len() == n * per;
        if r.dim != d
            || r.columns.id.len() != n
            || r.columns.kind.len() != n
            || r.flux.len() != self.flux.len()
            || !sized(&r.columns.pos, d)
            || !sized(&r.columns.vel, d)
            || !sized(&r.columns.built, d)
            || !sized(&r.columns.acc, d)
            || !sized(&r.columns.rho, 1)
        {
            return Err(format!(
                "the checkpoint holds {} particles in {}D, the scene {n} in {d}D",
                r.columns.id.len(),
                r.dim
            ));
        }
        let mut ids = r.columns.id.clone();
        ids.sort_unstable();
        let mut own = self.state.particles.id.clone();
        own.sort_unstable();
        if !open && ids != own {
            return Err("the checkpoint's particle ids are not the scene's".into());
        }
        let kind: Option<Vec<Kind>> = r.columns.kind.iter().map(|&k| Kind::from_u8(k)).collect();
        let Some(kind) = kind else {
            return Err("the checkpoint holds a particle kind this version does not know".into());
        };
        let s = &mut self.state;
        s.particles.id = r.columns.id.clone();
        s.particles.kind = kind;
        // The fields a step recomputes before reading them, at the checkpoint's count.
        if !s.no_slip_scale.is_empty() {
            s.no_slip_scale.resize(n, 1.0);
        }
        if !s.stress_v2.is_empty() {
            s.stress_v2.resize(n, V::MAT_ZERO);
        }
        if !s.renormalisation.is_empty() {
            s.renormalisation.resize(n, V::MAT_IDENTITY);
        }
        s.particles.group = r.columns.group.clone();
        s.particles.eos_phase = r.columns.eos_phase.clone();
        s.particles.vel = unflat(&r.columns.vel);
        s.particles.mass = r.columns.mass.clone();
        s.sigma = r.columns.sigma.clone();
        s.rho = r.columns.rho.clone();
        s.p = r.columns.p.clone();
        s.acc = unflat(&r.columns.acc);
        s.vdis = unflat(&r.columns.vdis);
        s.v2 = r.columns.v2.clone();
        s.pv2 = r.columns.pv2.clone();
        s.eta = r.columns.eta.clone();
        s.drho = r.columns.drho.clone();
        s.dp = r.columns.dp.clone();
        s.colour = unflat(&r.columns.colour);
        s.surface_normal = unflat(&r.columns.surface_normal);
        s.surface_acc = unflat(&r.columns.surface_acc);
        s.shift = unflat(&r.columns.shift);
        // The lists as they were built: the stored order is already sorted by those positions'
        // cells, so on one process the rebuild keeps it. Every rank holds the whole state here;
        // the search keeps each rank's part (any number of ranks continues any other's
        // checkpoint: the order is by cell and id either way).
        self.relist(unflat(&r.columns.built), &r.columns.id, &unflat::<V>(&r.columns.pos));
        if self.comm().size() == 1 && self.state.particles.id != r.columns.id {
            return Err("the checkpoint's particle order does not match its pair lists".into());
        }
        self.time = r.time;
        self.steps = r.steps;
        self.dt = r.dt;
        self.binding = r.binding;
        self.pairs = r.pairs;
        self.momentum0 = unflat::<V>(&r.momentum0).first().copied().unwrap_or(V::ZERO);
        self.vmax = r.vmax;
        self.refresh_walls(self.time);
        self.list.rebuilds = r.rebuilds;
        self.energy = r.energy.clone();
        let dis = &mut self.dissipation;
        dis.iterations = r.iterations;
        dis.max_iterations = r.max_iterations;
        dis.unconverged = r.unconverged;
        self.next_id = r.next_id;
        self.flux = r.flux.clone();
        if r.outflow_mean.len() == self.outflow_mean.len() {
            self.outflow_mean = r.outflow_mean.clone();
        }
        if r.section_gradient.len() == self.section_gradient.len() {
            self.section_gradient = r.section_gradient.clone();
        }
        Ok(())
    }
}
