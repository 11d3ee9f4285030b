//! Open boundaries: the buffer transfers after the drift, and the buffers' pressure and velocity
//! before the walls read them (`lower::open` describes the buffers).
//!
//! Transfers run in slot order on one thread and give new particles ids in that order, so a
//! run is the same for any thread count; any change of the particle count makes the pair lists
//! stale, and the neighbour search that follows rebuilds them.

use super::passes::Pairs;
use super::{EachField, Simulation};
use crate::lower::open::OpeningInfo;
use crate::lower::particles::Kind;
use crate::math::Vector;
use crate::physics::eos;
use glam::DVec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// Mass through one opening so far: in across the face into the box, and out.
#[derive(Copy, Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Flux {
    /// Mass that entered the box (buffer particles that became fluid), kg (per unit depth in 2D).
    pub mass_in: f64,
    /// Mass that left the box (fluid that became buffer).
    pub mass_out: f64,
}

impl<V: Vector> super::State<V> {
    /// Keeps the particles for which `keep` holds, in their order.
    fn retain(&mut self, keep: &[bool]) {
        let perm: Vec<u32> = (0..self.len() as u32).filter(|&i| keep[i as usize]).collect();
        self.permute(&perm);
    }

    /// Appends a copy of particle `i` at `pos` with a new `id` (every field the schedule
    /// allocated, in step).
    fn push_copy(&mut self, i: usize, id: u32, pos: V) {
        struct Copy(usize);
        impl EachField for Copy {
            fn apply<T: std::marker::Copy>(&mut self, v: &mut Vec<T>) {
                if !v.is_empty() {
                    v.push(v[self.0]);
                }
            }
        }
        self.each_field(&mut Copy(i));
        let k = self.len() - 1;
        self.particles.id[k] = id;
        self.particles.pos[k] = pos;
    }
}

/// A buffer particle of the first row (within a spacing of its face) and its fluid neighbours'
/// Shepard averages.
#[derive(Copy, Clone)]
struct First<V> {
    /// Its opening.
    b: u16,
    /// Its phase.
    phase: u16,
    /// Where it is.
    pos: V,
    /// The fluid's kernel weight.
    w: f64,
    /// That of the fluid of the particle's own phase.
    ws: f64,
    /// That fluid's mean pressure, Pa.
    p: f64,
    /// Its mean distance inside the face (at least a quarter spacing), m.
    x: f64,
    /// The fluid's and walls' mean velocity.
    v: V,
}

impl<V: Vector> First<V> {
    /// As plain numbers, for the ranks' gather.
    fn record(&self) -> [f64; 12] {
        let (a, v) = (self.pos.to_dvec3(), self.v.to_dvec3());
        [self.b as f64, self.phase as f64, a.x, a.y, a.z, self.w, self.ws, self.p, self.x, v.x, v.y, v.z]
    }

    fn from_record(r: &[f64; 12]) -> Self {
        First {
            b: r[0] as u16,
            phase: r[1] as u16,
            pos: V::from_dvec3(DVec3::new(r[2], r[3], r[4])),
            w: r[5],
            ws: r[6],
            p: r[7],
            x: r[8],
            v: V::from_dvec3(DVec3::new(r[9], r[10], r[11])),
        }
    }
}

impl<V: Vector> Simulation<V> {
    /// The buffer transfers (the schedule's `open_boundaries`).
    ///
    /// On a decomposed run the kind changes, which depend on a particle's position alone, are
    /// made on halo copies too, so they hold their owners' kinds without a refresh. Everything
    /// that depends on more than one particle is decided from what every rank gathers, in the
    /// single-process slot order (the ranks' owned runs one after another): the fluxes summed in
    /// that order, and the copies made in it with the ids it gives them, each refused where a
    /// buffer particle on any rank, or an earlier copy, is already there.
    pub(super) fn open_boundaries(&mut self) {
        self.ran("open_boundaries");
        let owned = self.owned();
        let n = self.state.len();
        let mut keep = vec![true; n];
        // Per owned particle that changed, in slot order: a flux record (`[0, b, mass]` in,
        // `[1, b, mass]` out), a removal (`[2]`) or a copy to be made (`[3, b, x, y, z, rank]`,
        // after its `in` record), with the slot of its original kept beside it.
        let me = self.comm.rank() as f64;
        let mut mine: Vec<[f64; 6]> = Vec::new();
        let mut originals: Vec<usize> = Vec::new();
        for (i, kept) in keep.iter_mut().enumerate() {
            let st = &mut self.state;
            let at = st.particles.pos[i].to_dvec3();
            let own = owned.contains(&i);
            match st.particles.kind[i] {
                Kind::Open => {
                    let b = st.particles.group[i] as usize;
                    let o = &self.openings[b];
                    let inside = o.inside(at);
                    if inside >= 0.0 {
                        // Into the box: fluid of its phase; a copy starts one depth further out.
                        let phase = st.particles.eos_phase[i];
                        st.particles.kind[i] = Kind::Fluid;
                        st.particles.group[i] = phase;
                        st.eta[i] = self.phases[phase as usize].eta;
                        if own {
                            let mut copy = st.particles.pos[i];
                            copy.set(o.axis, copy.get(o.axis) - o.inward * o.depth);
                            let c = copy.to_dvec3();
                            mine.push([0.0, b as f64, st.particles.mass[i], 0.0, 0.0, me]);
                            mine.push([3.0, b as f64, c.x, c.y, c.z, me]);
                            originals.push(i);
                        }
                    } else if inside < -o.depth {
                        *kept = false;
                        if own {
                            mine.push([2.0, 0.0, 0.0, 0.0, 0.0, me]);
                        }
                    }
                }
                Kind::Fluid => {
                    if let Some(b) = self.openings.iter().position(|o| o.inside(at) < 0.0) {
                        st.particles.kind[i] = Kind::Open;
                        st.particles.group[i] = b as u16;
                        if own {
                            mine.push([1.0, b as f64, st.particles.mass[i], 0.0, 0.0, me]);
                        }
                    }
                }
                Kind::Wall => {}
            }
        }
        let comm = self.comm.clone();
        let all = super::comm::gather_all(&*comm, &mine);
        // The copies to be made, in order, and where this rank's begin.
        let (mut removed, mut first_mine) = (false, 0);
        let mut spawn: Vec<(V, u16)> = Vec::new();
        for r in &all {
            match r[0] as u8 {
                0 => self.flux[r[1] as usize].mass_in += r[2],
                1 => self.flux[r[1] as usize].mass_out += r[2],
                2 => removed = true,
                _ => {
                    first_mine += (r[5] < me) as usize;
                    spawn.push((V::from_dvec3(DVec3::new(r[2], r[3], r[4])), r[1] as u16));
                }
            }
        }
        if spawn.is_empty() && !removed {
            return;
        }
        // The copies are buffer particles of the opening their original came through, where its
        // lane has room: a particle that crossed in after crossing out (fluid jittering across the
        // face beside a wall, or a flow turning back) found its lane full, and a copy would crowd
        // it by one particle each time. Each rank looks among the buffer particles it owns that
        // stay; a copy has room where no rank found one.
        let cells = &self.cells;
        let room2 = 0.25 * self.spacing * self.spacing;
        let p = &self.state.particles;
        let staying: Vec<usize> = owned.clone().filter(|&j| keep[j] && p.kind[j] == Kind::Open).collect();
        let crowded: Vec<u8> = spawn
            .par_iter()
            .map(|&(pos, b)| {
                staying.iter().any(|&j| p.group[j] == b && cells.delta(p.pos[j], pos).length_squared() < room2) as u8
            })
            .collect();
        // Every rank's verdicts, rank after rank: crowded where any rank found a buffer particle.
        let verdicts = if spawn.is_empty() { Vec::new() } else { super::comm::gather_all(&*comm, &crowded) };
        let crowded: Vec<bool> = (0..spawn.len()).map(|k| verdicts.chunks(spawn.len()).any(|c| c[k] != 0)).collect();
        let mut made: Vec<(V, u16)> = Vec::new();
        let mut added = false;
        for (k, &(pos, b)) in spawn.iter().enumerate() {
            if crowded[k] || made.iter().any(|&(q, c)| c == b && cells.delta(q, pos).length_squared() < room2) {
                continue;
            }
            made.push((pos, b));
            let id = self.next_id;
            self.next_id += 1;
            if let Some(&i) = k.checked_sub(first_mine).and_then(|m| originals.get(m)) {
                self.state.push_copy(i, id, pos);
                let k = self.state.len() - 1;
                self.state.particles.kind[k] = Kind::Open;
                self.state.particles.group[k] = b;
                keep.push(true);
            }
            added = true;
        }
        if !added && !removed {
            return;
        }
        // The halo copies go: the neighbour search that follows sends them again.
        if comm.size() > 1 {
            for (i, k) in keep.iter_mut().enumerate().take(n) {
                *k &= owned.contains(&i);
            }
        }
        if keep.iter().any(|k| !k) {
            self.state.retain(&keep);
        }
        self.layout.owned = 0..self.state.len();
        self.stale = true;
    }

    /// The buffers' pressure and velocity (the schedule's `buffer_values`): each prescribed one
    /// at the particle's place and the clock; each extrapolated one as the fluid's Shepard average
    /// at the buffer's first row (within one spacing of the face), carried along the normal to the
    /// rest of the buffer by a kernel average across (zero gradient through the face). The
    /// velocity average includes the walls' no-slip velocities, so that a profile is not biased
    /// up next to a wall.
    pub(super) fn buffer_values(&mut self) {
        self.ran("buffer_values");
        let (t, dim, dx) = (self.clock, V::DIM, self.spacing);
        let gauge = self.transport;
        let st = &self.state;
        let pairs = Pairs::new(&self.list, &self.cells, &st.particles.pos, self.kernel);
        let (kind, group, pos) = (&st.particles.kind, &st.particles.group, &st.particles.pos);
        let phase = &st.particles.eos_phase;
        let openings = &self.openings;
        let buffer: Vec<usize> = (0..st.len()).filter(|&i| kind[i] == Kind::Open).collect();
        let owned = self.owned();
        // The first row's Shepard averages ([`First`]). Where the pressure is prescribed, the
        // buffer continues the fluid's pressure linearly through the prescribed value at the face,
        // `p = p_set - g d` at depth `d`, with the gradient `g = (p̄ - p_set) / x̄` from the
        // fluid's mean pressure `p̄` at its mean distance `x̄` inside: a constant buffer pressure
        // flattens the gradient the fluid next to the face sees, and the pressure-driven channel
        // 10 widths long ran 2% slow.
        //
        // On a decomposed run each rank averages at the first-row particles it owns, and every rank
        // gathers them all in the single-process order: a buffer particle reads the first row
        // across the whole opening, and its depth can reach past the halo.
        let first: Vec<[f64; 12]> = buffer
            .par_iter()
            .filter(|&&i| owned.contains(&i) && -openings[group[i] as usize].inside(pos[i].to_dvec3()) < dx)
            .map(|&i| {
                let o = &openings[group[i] as usize];
                let (mut w, mut ws, mut wp, mut wx, mut wv, mut wv_all) = (0.0, 0.0, 0.0, 0.0, V::ZERO, 0.0);
                pairs.each(i, |j, _, wij, _| match kind[j] {
                    Kind::Fluid => {
                        w += wij;
                        // The pressure from the particle's own phase: across an interface the
                        // other's differs by the Laplace jump.
                        if phase[j] == phase[i] {
                            ws += wij;
                            wp += wij * st.p[j];
                            wx += wij * o.inside(pos[j].to_dvec3());
                        }
                        wv += st.vdis[j] * wij;
                        wv_all += wij;
                    }
                    Kind::Wall => {
                        wv += st.vdis[j] * wij;
                        wv_all += wij;
                    }
                    Kind::Open => {}
                });
                let (b, phase, pos) = (group[i], phase[i], pos[i]);
                if w <= 0.0 {
                    return First { b, phase, pos, w, ws, p: 0.0, x: 0.0, v: st.vdis[i] }.record();
                }
                let (p, x) = if ws > 0.0 { (wp / ws, (wx / ws).max(0.25 * dx)) } else { (0.0, 0.0) };
                First { b, phase, pos, w, ws, p, x, v: wv / wv_all }.record()
            })
            .collect();
        let first: Vec<First<V>> =
            super::comm::gather_all(&*self.comm, &first).iter().map(First::from_record).collect();
        // A non-reflecting outlet adds the outgoing plane wave's pressure to the prescribed one,
        // `ρ0 c (ū_n - <ū_n>)`: `ū_n` the first row's mean outflow speed, `<ū_n>` its running mean
        // (`OpeningInfo::relaxation`). An outgoing wave `p' = ρ0 c u'` then meets its own
        // pressure in the buffer instead of the fixed one that turns it back inverted.
        let mut wave = vec![0.0; openings.len()];
        for (b, o) in openings.iter().enumerate().filter(|(_, o)| o.non_reflecting) {
            let (mut n, mut sum) = (0usize, 0.0);
            for f in &first {
                if f.b as usize == b && f.w > 0.0 {
                    n += 1;
                    sum -= o.inward * f.v.get(o.axis);
                }
            }
            if n == 0 {
                continue;
            }
            let u = sum / n as f64;
            let ph = &self.phases[o.phase];
            let tau = o.relaxation(ph.eos.sound_speed, dim);
            let mean = match self.outflow_mean[b] {
                Some(m) => m + (u - m) * (self.dt / tau).min(1.0),
                None => u,
            };
            self.outflow_mean[b] = Some(mean);
            wave[b] = ph.rho0 * ph.eos.sound_speed * (u - mean);
        }
        let st = &self.state;
        let (group, pos) = (&st.particles.group, &st.particles.pos);
        // The prescribed pressure at a buffer particle of phase `phase` at `at` in opening `b`
        // (with the background's, and the outgoing wave's where non-reflecting).
        let prescribed = |phase: u16, at: V, b: u16| {
            let ph = &self.phases[phase as usize];
            let o = &openings[b as usize];
            o.pressure.as_ref().map(|f| ph.eos.background_pressure + f.at(at.to_dvec3(), t) + wave[b as usize])
        };
        // Where the pressure is prescribed, the gradient through the face is the section's mean
        // (in a fixed order): one crowded corner particle's pressure, carried locally, sent a
        // steep fall through its part of the buffer and pulled the corner apart. The prescribed
        // pressure is the continuous phase's: the mean counts only its particles away from any
        // interface, because a droplet's Laplace excess read as a gradient and continued through
        // the buffer's depth sent its pressure to -2.7 kPa as a droplet left the T-junction, and
        // the outlet turned the flow back. With no such particle in the section (a droplet
        // filling it) the gradient relaxes towards zero.
        let mut section = vec![(0.0, 0usize); openings.len()];
        for f in &first {
            let b = f.b as usize;
            let counted = f.w > 0.0 && f.ws == f.w && f.phase == self.continuous_phase;
            if let (Some(p_set), true) = (prescribed(f.phase, f.pos, f.b), counted) {
                section[b].0 += (f.p - p_set) / f.x;
                section[b].1 += 1;
            }
        }
        // Relaxed over `τ = 2 w / c`: followed at once, the
        // gradient answered the fluid's acoustic pressure next to the face with twice its fall
        // through the buffer, and at c = 28 m/s the outlet's buffer ran away within 0.6 ms.
        let section: Vec<Option<f64>> = section
            .iter()
            .enumerate()
            .map(|(b, &(s, n))| {
                let o = &openings[b];
                // Two sound crossings of the opening (a tenth of the non-reflecting mean's time):
                // at twenty the open channels settled late, 1.0-1.4% off at 1 s.
                let tau = 0.1 * o.relaxation(self.phases[o.phase].eos.sound_speed, dim);
                let rate = if tau > 0.0 { (self.dt / tau).min(1.0) } else { 1.0 };
                let now = (n > 0).then(|| s / n as f64);
                match (self.section_gradient[b], now) {
                    (Some(g), Some(s)) => Some(g + (s - g) * rate),
                    (None, now) => now,
                    // No sample (a droplet fills the section): towards a uniform pressure.
                    (Some(g), None) => Some(g * (1.0 - rate)),
                }
            })
            .collect();
        self.section_gradient.clone_from(&section);
        let kernel = self.kernel;
        // With surface tension an outlet's buffer carries no backflow: its zero-gradient velocity
        // keeps only an outflow through the face. A meniscus held at the face (a droplet's rear
        // leaving, the continuous phase closing behind it) pulls the first row back, the buffer
        // copied the inflow, and the T-junction at flow-rate ratios 0.25, 0.75 and 1.0 stopped at
        // the outlet after two or three droplets (docs/validation.md §14). Scenes without
        // tension keep the two-way buffer that open channels and the pressure pulse were
        // measured with.
        let one_way = self.partners.iter().any(|p| !p.is_empty());
        let values: Vec<(usize, f64, V)> = buffer
            .par_iter()
            .map(|&i| {
                let o: &OpeningInfo = &openings[group[i] as usize];
                let at = pos[i].to_dvec3();
                let across = |q: V| {
                    let mut d = q.to_dvec3() - at;
                    d[o.axis] = 0.0;
                    d.length()
                };
                // The kernel average across of the first row's values, in its fixed order: the
                // velocity from every first-row particle with fluid beside it, the pressure from
                // those with fluid of this particle's phase.
                let (mut w, mut wv, mut wp, mut wq) = (0.0, V::ZERO, 0.0, 0.0);
                for f in &first {
                    if f.b != group[i] || f.w <= 0.0 {
                        continue;
                    }
                    let k = kernel.w(across(f.pos));
                    w += k;
                    wv += f.v * k;
                    if f.ws > 0.0 && f.phase == phase[i] {
                        wp += k;
                        wq += k * f.p;
                    }
                }
                let p = match prescribed(phase[i], pos[i], group[i]) {
                    Some(p_set) => {
                        p_set + if w > 0.0 { section[group[i] as usize].unwrap_or(0.0) * o.inside(at) } else { 0.0 }
                    }
                    None if wp > 0.0 => wq / wp,
                    None => st.p[i],
                };
                let v_x = if w > 0.0 { wv / w } else { st.particles.vel[i] };
                let v = match o.velocity_at(at, t, dim) {
                    Some(v) => V::from_dvec3(v),
                    None if one_way && o.outlet && o.inward * v_x.get(o.axis) > 0.0 => {
                        let mut v = v_x;
                        v.set(o.axis, 0.0);
                        v
                    }
                    None => v_x,
                };
                (i, p, v)
            })
            .collect();
        let st = &mut self.state;
        for (i, p, v) in values {
            let ph = &self.phases[st.particles.eos_phase[i] as usize];
            let rho = eos::density(&ph.eos, ph.rho0, p);
            let vol = st.particles.mass[i] / rho;
            st.p[i] = p;
            st.rho[i] = rho;
            st.sigma[i] = rho / st.particles.mass[i];
            st.v2[i] = vol * vol;
            st.pv2[i] = (p - if gauge { ph.eos.background_pressure } else { 0.0 }) * vol * vol;
            st.particles.vel[i] = v;
            st.vdis[i] = v;
        }
    }

    /// Each particle's phase as the colour field reads it, where that is not its own (`None`:
    /// its own everywhere): in an outlet's buffer, that of the first fluid row's particle nearest
    /// across the face, the colour continued through the face with zero gradient as the buffer's
    /// velocity is. A droplet's front then leaves the colour field as it crosses the face. With
    /// the buffer's own phases the front's meniscus stayed in the buffer, whose prescribed
    /// pressure does not balance its tension: under a droplet that filled the section the
    /// T-junction's outflow stopped, and the run failed at the outlet's face within 0.4 ms
    /// (docs/validation.md §14).
    pub(super) fn outlet_colours(&self) -> Option<Vec<u16>> {
        let p = &self.state.particles;
        let outlets: Vec<usize> = (0..self.openings.len()).filter(|&b| self.openings[b].outlet).collect();
        if outlets.is_empty() {
            return None;
        }
        let dx = self.spacing;
        let dim = V::DIM;
        // The cell across the face (the axes other than the normal) of a point, a spacing wide.
        let cell = |axis: usize, at: DVec3| {
            let mut key = [0i64; 2];
            for (k, a) in (0..dim).filter(|&a| a != axis).enumerate() {
                key[k] = (at[a] / dx).floor() as i64;
            }
            key
        };
        let reach = if dim == 3 { -1..=1 } else { 0..=0 };
        // Each outlet's first fluid row, `[outlet, x, y, z, id, phase]`, from every rank (a buffer
        // particle's nearest may be further along the normal than the halo reaches).
        let owned = self.owned();
        let row: Vec<[f64; 6]> = owned
            .filter(|&j| p.kind[j] == Kind::Fluid)
            .flat_map(|j| {
                let at = p.pos[j].to_dvec3();
                outlets
                    .iter()
                    .filter(move |&&b| (0.0..dx).contains(&self.openings[b].inside(at)))
                    .map(move |&b| [b as f64, at.x, at.y, at.z, p.id[j] as f64, p.eos_phase[j] as f64])
            })
            .collect();
        let row = super::comm::gather_all(&*self.comm, &row);
        let mut colour: Option<Vec<u16>> = None;
        for b in outlets {
            let o = &self.openings[b];
            let buffer: Vec<usize> =
                (0..p.len()).filter(|&j| p.kind[j] == Kind::Open && p.group[j] as usize == b).collect();
            if buffer.is_empty() {
                continue;
            }
            // The row by cell across the face.
            let mut cells: HashMap<[i64; 2], Vec<(DVec3, u32, u16)>> = HashMap::new();
            for r in row.iter().filter(|r| r[0] as usize == b) {
                let at = DVec3::new(r[1], r[2], r[3]);
                cells.entry(cell(o.axis, at)).or_default().push((at, r[4] as u32, r[5] as u16));
            }
            let colour = colour.get_or_insert_with(|| p.eos_phase.clone());
            for i in buffer {
                let at = p.pos[i].to_dvec3();
                let [c0, c1] = cell(o.axis, at);
                let mut nearest: Option<(f64, u32, u16)> = None;
                for d0 in -1..=1 {
                    for d1 in reach.clone() {
                        for &(q, id, phase) in cells.get(&[c0 + d0, c1 + d1]).into_iter().flatten() {
                            let mut d = q - at;
                            d[o.axis] = 0.0;
                            // Nearest, then the lower id: the same choice in any particle order.
                            let key = (d.length_squared(), id, phase);
                            if nearest.is_none_or(|n| (key.0, key.1) < (n.0, n.1)) {
                                nearest = Some(key);
                            }
                        }
                    }
                }
                if let Some((_, _, phase)) = nearest {
                    colour[i] = phase;
                }
            }
        }
        colour
    }

    /// Mass through each opening so far.
    pub fn fluxes(&self) -> &[Flux] {
        &self.flux
    }

    /// The net mass the openings let in so far (in minus out; per unit depth in 2D).
    pub fn net_inflow(&self) -> f64 {
        self.flux.iter().map(|f| f.mass_in - f.mass_out).sum()
    }

    /// The openings.
    pub fn openings(&self) -> &[OpeningInfo] {
        &self.openings
    }
}
