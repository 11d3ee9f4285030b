//! The flat particle set: structure of arrays, persistent ids.
//!
//! Arrays are indexed by slot; `id` is the particle's persistent identity, which survives the
//! reordering the neighbour search does and is what the noise stream and the outputs key on. A set
//! can be split into the particles inside a region (`select`), which is the operation domain
//! decomposition across ranks builds on.

use crate::math::Vector;

/// Reorders one array: slot `k` receives the value that was in slot `perm[k]`.
pub fn permute<T: Copy>(v: &mut Vec<T>, perm: &[u32]) {
    // A field the schedule does not need stays empty, and stays so.
    if v.is_empty() {
        return;
    }
    let out: Vec<T> = perm.iter().map(|&o| v[o as usize]).collect();
    *v = out;
}

/// Fluid, wall or open-boundary buffer.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    /// Moves with the flow.
    Fluid = 0,
    /// Moves with its wall's prescribed velocity.
    Wall = 1,
    /// In an inlet's or outlet's buffer beyond a face of the box: moves with its own prescribed
    /// or extrapolated velocity, and its pressure is prescribed or extrapolated; the fluid sees
    /// it as fluid of its phase (`eos_phase`).
    Open = 2,
}

impl Kind {
    /// From its number in snapshots and checkpoints.
    pub fn from_u8(k: u8) -> Option<Kind> {
        match k {
            0 => Some(Kind::Fluid),
            1 => Some(Kind::Wall),
            2 => Some(Kind::Open),
            _ => None,
        }
    }
}

/// Particles as parallel arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleSet<V: Vector> {
    /// Persistent id.
    pub id: Vec<u32>,
    /// Fluid or wall.
    pub kind: Vec<Kind>,
    /// Phase index (fluid), wall index (wall) or opening index (open).
    pub group: Vec<u16>,
    /// The phase whose equation of state applies: its own for fluid, the nearest fluid's for a wall
    /// particle (Adami 2012 inverts the neighbouring fluid's EOS).
    pub eos_phase: Vec<u16>,
    /// Position, m.
    pub pos: Vec<V>,
    /// Velocity, m/s.
    pub vel: Vec<V>,
    /// Mass: kg in 3D, kg/m (per unit depth) in 2D.
    pub mass: Vec<f64>,
}

impl<V: Vector> ParticleSet<V> {
    /// An empty set with room for `n` particles.
    pub fn with_capacity(n: usize) -> Self {
        ParticleSet {
            id: Vec::with_capacity(n),
            kind: Vec::with_capacity(n),
            group: Vec::with_capacity(n),
            eos_phase: Vec::with_capacity(n),
            pos: Vec::with_capacity(n),
            vel: Vec::with_capacity(n),
            mass: Vec::with_capacity(n),
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Appends one particle; its id is its position in creation order.
    pub fn push(&mut self, kind: Kind, group: u16, eos_phase: u16, pos: V, vel: V, mass: f64) {
        self.id.push(self.id.len() as u32);
        self.kind.push(kind);
        self.group.push(group);
        self.eos_phase.push(eos_phase);
        self.pos.push(pos);
        self.vel.push(vel);
        self.mass.push(mass);
    }

    /// Reorders the particles: slot `k` receives the particle that was in slot `perm[k]`.
    pub fn permute(&mut self, perm: &[u32]) {
        permute(&mut self.id, perm);
        permute(&mut self.kind, perm);
        permute(&mut self.group, perm);
        permute(&mut self.eos_phase, perm);
        permute(&mut self.pos, perm);
        permute(&mut self.vel, perm);
        permute(&mut self.mass, perm);
    }

    /// The particles for which `keep(position)` holds, ids preserved.
    pub fn select(&self, keep: impl Fn(V) -> bool) -> Self {
        let mut out = ParticleSet::with_capacity(0);
        for i in 0..self.len() {
            if keep(self.pos[i]) {
                out.id.push(self.id[i]);
                out.kind.push(self.kind[i]);
                out.group.push(self.group[i]);
                out.eos_phase.push(self.eos_phase[i]);
                out.pos.push(self.pos[i]);
                out.vel.push(self.vel[i]);
                out.mass.push(self.mass[i]);
            }
        }
        out
    }

    /// Bytes per particle of the arrays held here.
    pub const BYTES_PER_PARTICLE: usize = 4 + 1 + 2 + 2 + 2 * 8 * V::DIM + 8;
}
