//! Energy bookkeeping (validation.md §7, §9): kinetic, potential and stored compression energy of
//! the fluid, the energy the viscous pair forces dissipate between fluid particles, and the work
//! the walls' pair forces do on the fluid. In an exact discretisation
//! `E_kin + E_pot + E_comp + D - W_walls` is constant; with the continuity equation the δ-SPH
//! density diffusion removes compression energy too, and that is counted on its own.

use super::Simulation;
use crate::lower::particles::Kind;
use crate::math::Vector;
use crate::physics::eos;
use crate::physics::terms::{pressure_gradient, viscous};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The budget at one time (per unit depth in 2D), J.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct EnergyPoint {
    /// Simulated time, s.
    pub t: f64,
    /// `Σ ½ m |v|²`.
    pub kinetic: f64,
    /// `-Σ m g · r`.
    pub potential: f64,
    /// `Σ m ∫ p/ρ² dρ` from ρ0.
    pub compression: f64,
    /// `∫ P_visc dt`, the energy the viscous forces between fluid particles dissipated.
    pub dissipated: f64,
    /// `∫ Σ F_wall · v dt`, the work of the walls' pair forces (pressure and viscous) on the fluid.
    pub wall_work: f64,
    /// The compression energy the δ-SPH density diffusion of the continuity equation removed
    /// (numerical dissipation; 0 with the density summation).
    pub diffused: f64,
    /// `E_kin + E_pot + E_comp + D + D_δ - W_walls`.
    pub total: f64,
}

/// What a run accumulates between outputs.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct EnergyTally {
    dissipated: f64,
    wall_work: f64,
    diffused: f64,
    last: Option<(f64, f64)>,
}

impl EnergyTally {
    /// Adds compression energy removed by the density diffusion, J.
    pub(super) fn add_diffusion(&mut self, e: f64) {
        self.diffused += e;
    }

    /// Adds the kinetic energy an implicit dissipative step took out, J: the viscous dissipation
    /// net of the moving walls' viscous work (and, with noise, of the heat the noise put in).
    pub(super) fn add_implicit(&mut self, e: f64) {
        self.dissipated += e;
    }
}

impl<V: Vector> Simulation<V> {
    /// Turns on the energy bookkeeping (one extra pass over the pairs per step).
    pub fn track_energy(&mut self) {
        self.energy = Some(EnergyTally::default());
        let p = self.power();
        if let Some(e) = self.energy.as_mut() {
            e.last = Some(p);
        }
    }

    /// (viscous dissipation rate between fluid particles, power of the walls' pair forces on the
    /// fluid) at the current state, from the same pair quantities the force pass used.
    fn power(&self) -> (f64, f64) {
        let s = &self.state;
        let (kind, vd, v2, eta, pv2) = (&s.particles.kind, &s.vdis, &s.v2, &s.eta, &s.pv2);
        let pairs = super::passes::Pairs::new(&self.list, &self.cells, &s.particles.pos, self.kernel);
        // With an implicit dissipative step the viscous pair force is not in the explicit pass:
        // its energy is counted by the step itself (`dissipation`).
        let explicit_viscous = !self.has_implicit_step();
        let renorm = &s.renormalisation;
        // Per fluid particle in parallel (each fluid pair once, from its lower slot; each wall
        // pair from its fluid side), then summed in a fixed order over the owned particles: the
        // same total for any thread and rank count (a rank's slots order its particles as one
        // process does, so a pair with a halo particle is counted by one rank only).
        let per_particle: Vec<(f64, f64)> = (0..s.len())
            .into_par_iter()
            .map(|i| {
                let mut out = (0.0, 0.0);
                if kind[i] != Kind::Fluid {
                    return out;
                }
                pairs.each(i, |j, d, _, g| {
                    if kind[j] == Kind::Fluid && j < i {
                        return;
                    }
                    let visc = if explicit_viscous {
                        let g = viscous::friction_dw_over_r(g, eta, renorm, i, j, || d);
                        viscous::pair(viscous::pair_viscosity(eta[i], eta[j]), v2[i] + v2[j], g, vd[i] - vd[j])
                    } else {
                        V::ZERO
                    };
                    if kind[j] == Kind::Fluid {
                        out.0 -= visc.dot(vd[i] - vd[j]);
                    } else {
                        let press = pressure_gradient::pair(pv2[i], pv2[j], g, d);
                        // The wall moves at its own velocity, not at the mirrored ṽ.
                        let vw = s.particles.vel[j];
                        out.1 += (press + visc).dot(vd[i] - vw);
                    }
                });
                out
            })
            .collect();
        (self.sum(|i| per_particle[i].0), self.sum(|i| per_particle[i].1))
    }

    /// Adds the last step's dissipation and wall work (trapezoidal in time).
    pub(super) fn account_energy(&mut self, dt: f64) {
        if self.energy.is_none() {
            return;
        }
        let now = self.power();
        if let Some(e) = self.energy.as_mut() {
            let (d0, w0) = e.last.unwrap_or(now);
            e.dissipated += 0.5 * dt * (d0 + now.0);
            e.wall_work += 0.5 * dt * (w0 + now.1);
            e.last = Some(now);
        }
    }

    /// The energy budget now, where [`Simulation::track_energy`] turned it on.
    pub fn energy_point(&self) -> Option<EnergyPoint> {
        let e = self.energy.as_ref()?;
        let s = &self.state;
        let (mut kinetic, mut potential, mut compression) = (0.0, 0.0, 0.0);
        for i in 0..s.len() {
            if s.particles.kind[i] != Kind::Fluid {
                continue;
            }
            let m = s.particles.mass[i];
            let ph = &self.phases[s.particles.group[i] as usize];
            kinetic += 0.5 * m * s.particles.vel[i].length_squared();
            potential -= m * ph.g.dot(s.particles.pos[i]);
            compression += m * eos::compression_energy(&ph.eos, ph.rho0, s.rho[i]);
        }
        Some(EnergyPoint {
            t: self.time,
            kinetic,
            potential,
            compression,
            dissipated: e.dissipated,
            wall_work: e.wall_work,
            diffused: e.diffused,
            total: kinetic + potential + compression + e.dissipated + e.diffused - e.wall_work,
        })
    }
}
