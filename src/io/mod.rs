//! Outputs at the edge: snapshots (HDF5 in the H5Part layout with an XDMF sidecar), profiles (CSV and
//! SVG plots), the JSON run report, and comparison of two outputs.

pub mod compare;
#[cfg(feature = "hdf5")]
pub mod hdf5;
pub mod picture;
pub mod plot;
pub mod profile;
pub mod report;
pub mod xdmf;

use crate::math::Vector;
use crate::solver::Simulation;

/// One output time's particle data, ordered by persistent id.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// Simulated time, s.
    pub time: f64,
    /// Dimension.
    pub dim: usize,
    /// What turns a particle's mass into a real one: the out-of-plane thickness in 2D (m), 1 in 3D.
    pub depth: f64,
    /// Positions, one vector per axis.
    pub pos: Vec<Vec<f64>>,
    /// Velocities, one vector per axis.
    pub vel: Vec<Vec<f64>>,
    /// Density.
    pub rho: Vec<f64>,
    /// Pressure.
    pub p: Vec<f64>,
    /// Mass.
    pub mass: Vec<f64>,
    /// Persistent id.
    pub id: Vec<i32>,
    /// 0 fluid, 1 wall.
    pub kind: Vec<i32>,
    /// Phase index (fluid) or the phase whose EOS a wall particle uses.
    pub phase: Vec<i32>,
}

impl Snapshot {
    /// The state of a simulation, ordered by id.
    pub fn of<V: Vector>(sim: &Simulation<V>) -> Snapshot {
        let s = &sim.state;
        let order = {
            let mut o: Vec<usize> = (0..s.len()).collect();
            o.sort_unstable_by_key(|&i| s.particles.id[i]);
            o
        };
        let d = V::DIM;
        Snapshot {
            time: sim.time,
            dim: d,
            depth: sim.depth(),
            pos: (0..d).map(|a| order.iter().map(|&i| s.particles.pos[i].get(a)).collect()).collect(),
            vel: (0..d).map(|a| order.iter().map(|&i| s.particles.vel[i].get(a)).collect()).collect(),
            rho: order.iter().map(|&i| s.rho[i]).collect(),
            p: order.iter().map(|&i| s.p[i]).collect(),
            mass: order.iter().map(|&i| s.particles.mass[i]).collect(),
            id: order.iter().map(|&i| s.particles.id[i] as i32).collect(),
            kind: order.iter().map(|&i| s.particles.kind[i] as i32).collect(),
            phase: order.iter().map(|&i| s.particles.eos_phase[i] as i32).collect(),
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

    /// The named scalar fields, in file order (`x y [z] vx vy [vz] rho p mass`).
    pub fn float_fields(&self) -> Vec<(&'static str, &[f64])> {
        let mut f: Vec<(&'static str, &[f64])> = Vec::new();
        for (a, n) in ["x", "y", "z"].iter().enumerate().take(self.dim) {
            f.push((n, &self.pos[a]));
        }
        for (a, n) in ["vx", "vy", "vz"].iter().enumerate().take(self.dim) {
            f.push((n, &self.vel[a]));
        }
        f.push(("rho", &self.rho));
        f.push(("p", &self.p));
        f.push(("mass", &self.mass));
        f
    }

    /// The integer fields (`id kind phase`).
    pub fn int_fields(&self) -> Vec<(&'static str, &[i32])> {
        vec![("id", &self.id), ("kind", &self.kind), ("phase", &self.phase)]
    }
}

/// Writes `text` to `path` through a temporary file and a rename, so a reader never sees half a file.
pub fn write_atomic(path: &std::path::Path, text: &str) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}
