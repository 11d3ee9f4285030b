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
    /// No particles, in `dim` dimensions.
    pub fn empty(dim: usize) -> Snapshot {
        Snapshot {
            time: 0.0,
            dim,
            depth: 1.0,
            pos: vec![Vec::new(); dim],
            vel: vec![Vec::new(); dim],
            rho: Vec::new(),
            p: Vec::new(),
            mass: Vec::new(),
            id: Vec::new(),
            kind: Vec::new(),
            phase: Vec::new(),
        }
    }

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

    /// This rank's share of the snapshot of a decomposed run, for a writer that puts each rank's
    /// rows into the one file (every rank calls it). The id range `0..id_bound` is cut into one
    /// equal range per rank, each particle's row goes from its owner to the rank of its id's range,
    /// and each rank sorts what it received by id: rank by rank, the rows are the single-process
    /// snapshot's, and no rank holds more than its range. On one process, the whole snapshot.
    pub fn part_of<V: Vector>(sim: &Simulation<V>) -> SnapshotPart {
        use crate::solver::comm::{gather_all, put, take};
        let comm = sim.comm();
        let size = comm.size();
        if size == 1 {
            let snap = Snapshot::of(sim);
            let total = snap.len();
            return SnapshotPart { snap, offset: 0, total };
        }
        let s = &sim.state;
        let d = V::DIM;
        let bound = u64::from(sim.id_bound()).max(1);
        let mut send = vec![Vec::new(); size];
        for i in sim.owned() {
            let id = s.particles.id[i];
            let buf = &mut send[(u64::from(id) * size as u64 / bound).min(size as u64 - 1) as usize];
            put(buf, &id);
            put(buf, &(s.particles.kind[i] as i32));
            put(buf, &(s.particles.eos_phase[i] as i32));
            for a in 0..d {
                put(buf, &s.particles.pos[i].get(a));
            }
            for a in 0..d {
                put(buf, &s.particles.vel[i].get(a));
            }
            put(buf, &s.rho[i]);
            put(buf, &s.p[i]);
            put(buf, &s.particles.mass[i]);
        }
        let got = comm.exchange(send);
        let row = 12 + 8 * (2 * d + 3);
        // (id, message, offset of the row in it), sorted by id.
        let mut rows: Vec<(u32, usize, usize)> = Vec::new();
        for (m, bytes) in got.iter().enumerate() {
            for at in (0..bytes.len() / row).map(|k| k * row) {
                let mut a = at;
                rows.push((take::<u32>(bytes, &mut a), m, at));
            }
        }
        rows.sort_unstable_by_key(|r| r.0);
        let n = rows.len();
        let mut snap = Snapshot { time: sim.time, depth: sim.depth(), ..Snapshot::empty(d) };
        for &(id, m, at) in &rows {
            let (b, mut a) = (&got[m], at + 4);
            snap.id.push(id as i32);
            snap.kind.push(take(b, &mut a));
            snap.phase.push(take(b, &mut a));
            for c in snap.pos.iter_mut().chain(snap.vel.iter_mut()) {
                c.push(take(b, &mut a));
            }
            snap.rho.push(take(b, &mut a));
            snap.p.push(take(b, &mut a));
            snap.mass.push(take(b, &mut a));
        }
        let counts = gather_all(comm, &[n as u64]);
        let offset = counts[..comm.rank()].iter().sum::<u64>() as usize;
        SnapshotPart { snap, offset, total: counts.iter().sum::<u64>() as usize }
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

/// One rank's rows of a snapshot: rows `offset..offset + snap.len()` of the whole one's `total`.
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotPart {
    /// The rows, in id order.
    pub snap: Snapshot,
    /// Where they start in the whole snapshot.
    pub offset: usize,
    /// The whole snapshot's particle count.
    pub total: usize,
}

/// Writes `text` to `path` through a temporary file and a rename, so a reader never sees half a file.
pub fn write_atomic(path: &std::path::Path, text: &str) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}
