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
struct First<V> {
    i: usize,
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

impl<V: Vector> Simulation<V> {
    /// The buffer transfers (the schedule's `open_boundaries`).
    pub(super) fn open_boundaries(&mut self) {
        self.ran("open_boundaries");
        let n = self.state.len();
        let mut keep = vec![true; n];
        let mut spawn: Vec<(usize, V, u16)> = Vec::new();
        let mut removed = false;
        for (i, kept) in keep.iter_mut().enumerate() {
            let st = &mut self.state;
            let at = st.particles.pos[i].to_dvec3();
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
                        self.flux[b].mass_in += st.particles.mass[i];
                        let mut copy = st.particles.pos[i];
                        copy.set(o.axis, copy.get(o.axis) - o.inward * o.depth);
                        spawn.push((i, copy, b as u16));
                    } else if inside < -o.depth {
                        *kept = false;
                        removed = true;
                    }
                }
                Kind::Fluid => {
                    if let Some(b) = self.openings.iter().position(|o| o.inside(at) < 0.0) {
                        st.particles.kind[i] = Kind::Open;
                        st.particles.group[i] = b as u16;
                        self.flux[b].mass_out += st.particles.mass[i];
                    }
                }
                Kind::Wall => {}
            }
        }
        if spawn.is_empty() && !removed {
            return;
        }
        // The copies are buffer particles of the opening their original came through, where its
        // lane has room: a particle that crossed in after crossing out (fluid jittering across the
        // face beside a wall, or a flow turning back) found its lane full, and a copy would crowd
        // it by one particle each time.
        let mut added = false;
        let cells = &self.cells;
        let room2 = 0.25 * self.spacing * self.spacing;
        // The buffer particles that stay, the copies joining them as they are made.
        let mut buffer: Vec<usize> =
            (0..n).filter(|&j| keep[j] && self.state.particles.kind[j] == Kind::Open).collect();
        for (i, pos, b) in spawn {
            let p = &self.state.particles;
            let crowded =
                buffer.iter().any(|&j| p.group[j] == b && cells.delta(p.pos[j], pos).length_squared() < room2);
            if crowded {
                continue;
            }
            let id = self.next_id;
            self.next_id += 1;
            self.state.push_copy(i, id, pos);
            let k = self.state.len() - 1;
            self.state.particles.kind[k] = Kind::Open;
            self.state.particles.group[k] = b;
            keep.push(true);
            buffer.push(k);
            added = true;
        }
        if !added && !removed {
            return;
        }
        if removed {
            self.state.retain(&keep);
        }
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
        // The first row's Shepard averages ([`First`]). Where the pressure is prescribed, the
        // buffer continues the fluid's pressure linearly through the prescribed value at the face,
        // `p = p_set - g d` at depth `d`, with the gradient `g = (p̄ - p_set) / x̄` from the
        // fluid's mean pressure `p̄` at its mean distance `x̄` inside: a constant buffer pressure
        // flattens the gradient the fluid next to the face sees, and the pressure-driven channel
        // 10 widths long ran 2% slow.
        let first: Vec<First<V>> = buffer
            .par_iter()
            .filter(|&&i| -openings[group[i] as usize].inside(pos[i].to_dvec3()) < dx)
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
                if w <= 0.0 {
                    return First { i, w, ws, p: 0.0, x: 0.0, v: st.vdis[i] };
                }
                let (p, x) = if ws > 0.0 { (wp / ws, (wx / ws).max(0.25 * dx)) } else { (0.0, 0.0) };
                First { i, w, ws, p, x, v: wv / wv_all }
            })
            .collect();
        // A non-reflecting outlet adds the outgoing plane wave's pressure to the prescribed one,
        // `ρ0 c (ū_n - <ū_n>)`: `ū_n` the first row's mean outflow speed, `<ū_n>` its running mean
        // (`OpeningInfo::relaxation`). An outgoing wave `p' = ρ0 c u'` then meets its own
        // pressure in the buffer instead of the fixed one that turns it back inverted.
        let mut wave = vec![0.0; openings.len()];
        for (b, o) in openings.iter().enumerate().filter(|(_, o)| o.non_reflecting) {
            let (mut n, mut sum) = (0usize, 0.0);
            for f in &first {
                if group[f.i] as usize == b && f.w > 0.0 {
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
        // The prescribed pressure at a buffer particle (with the background's, and the outgoing
        // wave's where non-reflecting).
        let prescribed = |i: usize, o: &OpeningInfo| {
            let ph = &self.phases[st.particles.eos_phase[i] as usize];
            o.pressure
                .as_ref()
                .map(|f| ph.eos.background_pressure + f.at(pos[i].to_dvec3(), t) + wave[group[i] as usize])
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
            let b = group[f.i] as usize;
            let counted = f.w > 0.0 && f.ws == f.w && phase[f.i] == self.continuous_phase;
            if let (Some(p_set), true) = (prescribed(f.i, &openings[b]), counted) {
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
                let across = |j: usize| {
                    let mut d = pos[j].to_dvec3() - at;
                    d[o.axis] = 0.0;
                    d.length()
                };
                // The kernel average across of the first row's values, in its fixed order: the
                // velocity from every first-row particle with fluid beside it, the pressure from
                // those with fluid of this particle's phase.
                let (mut w, mut wv, mut wp, mut wq) = (0.0, V::ZERO, 0.0, 0.0);
                for f in &first {
                    if group[f.i] != group[i] || f.w <= 0.0 {
                        continue;
                    }
                    let k = kernel.w(across(f.i));
                    w += k;
                    wv += f.v * k;
                    if f.ws > 0.0 && phase[f.i] == phase[i] {
                        wp += k;
                        wq += k * f.p;
                    }
                }
                let p = match prescribed(i, o) {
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
        let mut colour: Option<Vec<u16>> = None;
        for b in outlets {
            let o = &self.openings[b];
            // One sweep: the outlet's buffer, and its first fluid row by cell across the face.
            let mut buffer: Vec<usize> = Vec::new();
            let mut row: HashMap<[i64; 2], Vec<usize>> = HashMap::new();
            for j in 0..p.len() {
                match p.kind[j] {
                    Kind::Open if p.group[j] as usize == b => buffer.push(j),
                    Kind::Fluid => {
                        let at = p.pos[j].to_dvec3();
                        if (0.0..dx).contains(&o.inside(at)) {
                            row.entry(cell(o.axis, at)).or_default().push(j);
                        }
                    }
                    _ => {}
                }
            }
            if buffer.is_empty() {
                continue;
            }
            let colour = colour.get_or_insert_with(|| p.eos_phase.clone());
            for i in buffer {
                let at = p.pos[i].to_dvec3();
                let [c0, c1] = cell(o.axis, at);
                let mut nearest: Option<(f64, u32, usize)> = None;
                for d0 in -1..=1 {
                    for d1 in reach.clone() {
                        for &j in row.get(&[c0 + d0, c1 + d1]).into_iter().flatten() {
                            let mut d = p.pos[j].to_dvec3() - at;
                            d[o.axis] = 0.0;
                            // Nearest, then the lower id: the same choice in any particle order.
                            let key = (d.length_squared(), p.id[j], j);
                            if nearest.is_none_or(|n| (key.0, key.1) < (n.0, n.1)) {
                                nearest = Some(key);
                            }
                        }
                    }
                }
                if let Some((_, _, j)) = nearest {
                    colour[i] = p.eos_phase[j];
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

    /// The fluid mass inside (per unit depth in 2D; fixed-order sum).
    pub fn fluid_mass(&self) -> f64 {
        let s = &self.state;
        (0..s.len()).filter(|&i| s.particles.kind[i] == Kind::Fluid).map(|i| s.particles.mass[i]).sum()
    }

    /// The openings.
    pub fn openings(&self) -> &[OpeningInfo] {
        &self.openings
    }
}
