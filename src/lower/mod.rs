//! Checked scene → lowered scene: the particle set, the force schedule, the time-step plan, the
//! memory estimate, and the output plan. A pure, deterministic function of the scene.

pub mod open;
pub mod particles;
pub mod relax;
pub mod sampling;
pub mod schedule;
pub mod summary;
pub mod timestep;

/// The scene types the lowered scene carries on, so that later stages read lowered types only.
pub use crate::lang::scene::{
    DensityMethod, Integrator, Output, Plot, Probe, Profile, Quantity, Reference, Run, Thermal, TimeStep,
};

use crate::field::VectorField;
use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lang::scene::{Eos, Layers, Scene};
use crate::lang::source::Sources;
use crate::math::Vector;
use crate::physics::kernels::Kernel;
use glam::{DVec2, DVec3};
use particles::{Kind, ParticleSet};
use sampling::{EMPTY, WALL_BIT};
use schedule::Schedule;
use std::sync::Arc;
use timestep::TimeStepPlan;

/// Caps that protect the machine; both can be raised by the user.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LowerOptions {
    /// Most particles a scene may have.
    pub max_particles: usize,
    /// Most memory the particle data may take, bytes.
    pub max_memory: u64,
}

impl Default for LowerOptions {
    fn default() -> Self {
        LowerOptions { max_particles: 50_000_000, max_memory: 8 << 30 }
    }
}

/// Constants of one phase, as the solver needs them.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseInfo {
    /// Name.
    pub name: String,
    /// ρ0, kg/m³.
    pub density: f64,
    /// η, Pa·s.
    pub viscosity: f64,
    /// Equation of state.
    pub eos: Eos,
    /// Particle mass (per unit depth in 2D).
    pub mass: f64,
    /// Total body force on this phase, m/s²: a field of `x y z t`.
    pub body_force: VectorField,
    /// Particles placed.
    pub count: usize,
    /// The `phase` statement.
    pub origin: crate::lang::source::Span,
    /// The `eos` entry (where a too-low sound speed is fixed).
    pub eos_origin: crate::lang::source::Span,
}

/// A wall as lowered.
#[derive(Clone, Debug, PartialEq)]
pub struct WallInfo {
    /// Name.
    pub name: String,
    /// Velocity of the wall as a body, m/s: a field of time.
    pub velocity: VectorField,
    /// Velocity of its surface along itself, m/s: a field of position and time.
    pub surface_velocity: VectorField,
    /// Particle layers.
    pub layers: u32,
    /// Particles placed.
    pub count: usize,
    /// The region it occupies at t = 0 (it translates with `velocity`).
    pub shape: crate::geometry::Shape,
    /// Its particles on rings along its circle rather than on the lattice.
    pub body_fitted: bool,
    /// Its tension with each phase, N/m, from its contact angles (`Wall::adhesion`); empty where
    /// it has no angle or wetting is not scheduled (neutral wetting: it takes no part).
    pub adhesion: Vec<f64>,
    /// The `wall` statement.
    pub origin: crate::lang::source::Span,
}

/// The memory the run's particle data will take.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryEstimate {
    /// Bytes per particle: core arrays plus the fields the schedule needs.
    pub bytes_per_particle: usize,
    /// Total, bytes.
    pub total: u64,
    /// The cap it was checked against.
    pub cap: u64,
}

/// A lowered scene in `V`'s dimension.
#[derive(Clone, Debug)]
pub struct Lowered<V: Vector> {
    /// `scenario "NAME"`.
    pub name: String,
    /// The particles, fluid first, then walls, then the open boundaries' buffers.
    pub particles: ParticleSet<V>,
    /// Phases in file order.
    pub phases: Vec<PhaseInfo>,
    /// Walls in file order.
    pub walls: Vec<WallInfo>,
    /// Open boundaries in file order.
    pub openings: Vec<open::OpeningInfo>,
    /// Lattice spacing, m.
    pub spacing: f64,
    /// The kernel, with h.
    pub kernel: Kernel,
    /// 2D out-of-plane thickness t_z, m.
    pub thickness: f64,
    /// The space's box.
    pub domain_min: V,
    /// The space's box.
    pub domain_max: V,
    /// Periodic axes.
    pub periodic: [bool; 3],
    /// Surface tension α per pair (a, b, α) where it is scheduled; `b = None` is empty space.
    pub surface_tension: Vec<(usize, Option<usize>, f64)>,
    /// Each fluid particle's initial pressure above the background, Pa, in particle order, where
    /// a fill sets one (empty otherwise).
    pub initial_pressure: Vec<f64>,
    /// The stages of one step.
    pub schedule: Schedule,
    /// Time-step limits.
    pub time_step: TimeStepPlan,
    /// Memory estimate.
    pub memory: MemoryEstimate,
    /// The guard's bound on a fluid particle's density deviation (fraction of the rest density).
    pub density_tolerance: f64,
    /// The run.
    pub run: Run,
    /// The output plan.
    pub output: Output,
    /// References.
    pub references: Vec<Reference>,
    /// What the run must show.
    pub expect: Option<crate::lang::expect::Expect>,
    /// The texts the origins point into.
    pub sources: Arc<Sources>,
    /// What `particles { relaxation on }` did, where it moved anything.
    pub relaxation: Option<relax::Relaxed>,
}

/// A lowered scene of either dimension.
#[derive(Clone, Debug)]
pub enum AnyLowered {
    /// 2D.
    D2(Lowered<DVec2>),
    /// 3D.
    D3(Lowered<DVec3>),
}

impl<V: Vector> Lowered<V> {
    /// The space's length on each periodic axis (0 on the others), for minimum-image distances.
    pub fn periods(&self) -> [f64; 3] {
        let mut period = [0.0; 3];
        for (a, p) in period.iter_mut().enumerate().take(V::DIM) {
            if self.periodic[a] {
                *p = self.domain_max.get(a) - self.domain_min.get(a);
            }
        }
        period
    }
}

impl AnyLowered {
    /// The stable text form (`sdpd lower`).
    pub fn summary(&self) -> String {
        match self {
            AnyLowered::D2(l) => summary::summary(l),
            AnyLowered::D3(l) => summary::summary(l),
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        match self {
            AnyLowered::D2(l) => l.particles.len(),
            AnyLowered::D3(l) => l.particles.len(),
        }
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Lowers a scene. Returns the lowered scene with any warnings, or every diagnostic found.
pub fn lower(scene: &Scene, opts: &LowerOptions) -> Result<(AnyLowered, Vec<Diagnostic>), Vec<Diagnostic>> {
    if scene.dim() == 2 {
        lower_dim::<DVec2>(scene, opts).map(|(l, w)| (AnyLowered::D2(l), w))
    } else {
        lower_dim::<DVec3>(scene, opts).map(|(l, w)| (AnyLowered::D3(l), w))
    }
}

fn lower_dim<V: Vector>(scene: &Scene, opts: &LowerOptions) -> Result<(Lowered<V>, Vec<Diagnostic>), Vec<Diagnostic>> {
    let mut diags = Vec::new();
    let dim = scene.dim();
    let pp = &scene.particles;
    let dx = pp.spacing;
    let needed = (pp.support() / dx - 1e-9).ceil().max(1.0) as u32;

    let mut layers = Vec::new();
    for w in &scene.walls {
        let n = match w.layers {
            Layers::Auto => needed,
            Layers::Fixed(n) => {
                if n < needed {
                    diags.push(
                        Diagnostic::error(
                            Code::TooFewLayers,
                            w.layers_span,
                            format!("wall `{}` has {n} layers, but the kernel support needs {needed}", w.name),
                            "too few layers",
                        )
                        .with_help(format!(
                            "fluid near the wall would see a truncated kernel; use `layers auto` or `layers {needed}`"
                        )),
                    );
                }
                n.max(1)
            }
        };
        layers.push(n);
    }
    let wall_ext = layers.iter().copied().max().unwrap_or(0) as usize;
    // Open boundaries' buffers are as deep as the support; walls beside them keep their layers.
    let buffer_layers = if scene.openings.is_empty() { 0 } else { needed as usize };
    let ext = wall_ext + buffer_layers;

    // Refuse absurd lattices before allocating anything for them.
    let sp = &scene.space;
    let mut points: f64 = 1.0;
    for a in 0..dim {
        let extra = if sp.periodic[a] { 0.0 } else { 2.0 * ext as f64 };
        points *= (sp.max[a] - sp.min[a]) / dx + extra;
    }
    let core_bytes = ParticleSet::<V>::BYTES_PER_PARTICLE;
    if points > 4.0 * opts.max_particles as f64 || points * 3.0 > opts.max_memory as f64 {
        diags.push(too_many(scene, points, opts, core_bytes));
        return Err(diags);
    }
    let lattice = match sampling::lattice(scene, ext) {
        Ok(l) => l,
        Err((cells, axis)) => {
            diags.push(
                Diagnostic::error(
                    Code::PeriodicMismatch,
                    sp.origin,
                    format!(
                        "the periodic length along {} is {cells:.4} spacings; it must be a whole number",
                        ["x", "y", "z"][axis]
                    ),
                    "the space",
                )
                .with_label(pp.origin, "the spacing")
                .with_help("make the periodic length a multiple of the spacing, e.g. `20 * spacing`, so the lattice closes on itself"),
            );
            return Err(diags);
        }
    };
    for a in 0..dim {
        let len = sp.max[a] - sp.min[a];
        if sp.periodic[a] && len < 2.0 * pp.support() {
            diags.push(
                Diagnostic::error(
                    Code::PeriodicTooShort,
                    sp.origin,
                    format!(
                        "the periodic length along {} ({len:.4e} m) is shorter than two kernel supports ({:.4e} m)",
                        ["x", "y", "z"][a],
                        2.0 * pp.support()
                    ),
                    "the space",
                )
                .with_help("a particle would interact with two images of the same neighbour: make the box longer along that axis"),
            );
            return Err(diags);
        }
    }
    let sampled = sampling::classify(scene, lattice, wall_ext, buffer_layers, &mut diags);

    // Count what each fill and wall won.
    let nphases = scene.phases.len();
    let mut fluid_count = vec![0usize; nphases];
    let mut wall_count = vec![0usize; scene.walls.len()];
    // Body-fitted walls lay their particles on rings instead of the lattice's points.
    let rings: Vec<Vec<(DVec3, f64)>> = scene
        .walls
        .iter()
        .zip(&layers)
        .map(|(w, &n)| match w.shape.round(dim).filter(|_| w.body_fitted) {
            Some(round) => ring_particles(round, n, dx, scene),
            None => Vec::new(),
        })
        .collect();
    for (w, r) in rings.iter().enumerate() {
        wall_count[w] += r.len();
    }
    for (l, &c) in sampled.class.iter().enumerate() {
        if c == EMPTY {
            continue;
        }
        if c & WALL_BIT != 0 {
            let w = (c & !WALL_BIT) as usize;
            if !scene.walls[w].body_fitted && u32::from(sampled.fluid_distance[l]) <= layers[w] {
                wall_count[w] += 1;
            }
        } else {
            fluid_count[(c - 1) as usize] += 1;
        }
    }
    let total_fluid: usize = fluid_count.iter().sum();
    let total = total_fluid + wall_count.iter().sum::<usize>() + sampled.buffer.len();
    if total_fluid == 0 {
        let mut d = Diagnostic::error(
            Code::NoFluid,
            scene.fills.first().map(|f| f.origin).unwrap_or(sp.origin),
            "no fluid particle is left",
            "this fill places nothing",
        );
        for w in &scene.walls {
            d = d.with_label(w.origin, format!("wall `{}` covers the fluid", w.name));
        }
        diags
            .push(d.with_help("walls carve fluid out of fills: check the walls' shapes and sides (`below` / `above`)"));
        return Err(diags);
    }
    for (f, &won) in scene.fills.iter().zip(&sampled.fill_wins) {
        // A fill that wins no point is almost always a mistake.
        if won == 0 {
            diags.push(
                Diagnostic::warning(Code::EmptyFill, f.origin, "this fill places no particle", "empty fill")
                    .with_help("a later fill or a wall covers it, or it is smaller than the spacing"),
            );
        }
    }
    let fluid_phases: Vec<bool> = fluid_count.iter().map(|&n| n > 0).collect();
    let schedule = Schedule::for_scene(scene, &fluid_phases);
    for c in &schedule.choices {
        if let (Some(span), Some(cost)) = (c.explicit, &c.against_rule) {
            diags.push(
                Diagnostic::warning(
                    Code::OptionAgainstRule,
                    span,
                    format!("`{} {}` where the scene needs it on: {cost}", c.option, c.value()),
                    "off against the rule",
                )
                .with_help(format!("leave `{}` out and the lowering chooses it ({})", c.option, c.why)),
            );
        }
    }
    let st_scheduled = schedule.has_surface_tension();
    if st_scheduled {
        phases_meet(scene, &sampled, &mut diags);
    }

    // Neighbour-list entries per particle: the lattice points within the support and the solver's
    // 10% skin.
    let k = 1.1 * pp.support() / dx;
    let neighbours = if dim == 2 { std::f64::consts::PI * k * k } else { 4.0 / 3.0 * std::f64::consts::PI * k * k * k };
    let field_bytes: usize = schedule.fields().iter().map(|f| f.bytes(dim, neighbours.ceil() as usize)).sum();
    // The lowered particle set stays alive beside the solver's own copy of it (a run reads the
    // lowered scene for its outputs), hence the core arrays twice.
    let bpp = 2 * core_bytes + field_bytes;
    let memory = MemoryEstimate { bytes_per_particle: bpp, total: (total as u64) * bpp as u64, cap: opts.max_memory };
    if total > opts.max_particles || memory.total > opts.max_memory {
        diags.push(too_many(scene, total as f64, opts, bpp));
        return Err(diags);
    }

    let cell_volume = dx.powi(dim as i32);
    let mass: Vec<f64> = scene.phases.iter().map(|p| p.density * cell_volume).collect();
    let mut ps = ParticleSet::<V>::with_capacity(total);
    let with_pressure = scene.fills.iter().any(|f| f.pressure.is_some());
    let mut initial_pressure = Vec::new();
    let lat = &sampled.lattice;
    for (l, &c) in sampled.class.iter().enumerate() {
        if c != EMPTY && c & WALL_BIT == 0 {
            let ph = (c - 1) as usize;
            let p3 = lat.position(lat.split(l));
            let (v, p) = fluid_start(scene, ph, p3, with_pressure)?;
            initial_pressure.extend(p);
            ps.push(Kind::Fluid, ph as u16, ph as u16, V::from_dvec3(p3), V::from_dvec3(v), mass[ph]);
        }
    }
    for (l, &c) in sampled.class.iter().enumerate() {
        if c & WALL_BIT != 0 {
            let w = (c & !WALL_BIT) as usize;
            if !scene.walls[w].body_fitted && u32::from(sampled.fluid_distance[l]) <= layers[w] {
                let ix = lat.split(l);
                let ph = nearest_phase(&sampled, ix, layers[w] as i64).unwrap_or(0);
                let at = lat.position(ix);
                let v = wall_start(&scene.walls[w], at, dim)?;
                ps.push(Kind::Wall, w as u16, ph as u16, V::from_dvec3(at), V::from_dvec3(v), mass[ph]);
            }
        }
    }
    for (w, ring) in rings.iter().enumerate() {
        let wall = &scene.walls[w];
        for &(at, arc) in ring {
            let ph = nearest_phase(&sampled, lat.nearest(at), layers[w] as i64 + 2).unwrap_or(0);
            let v = wall_start(wall, at, dim)?;
            let m = scene.phases[ph].density * arc * dx;
            ps.push(Kind::Wall, w as u16, ph as u16, V::from_dvec3(at), V::from_dvec3(v), m);
        }
    }
    // The relaxed particles take their fill's and wall's fields where they now are.
    let relaxation = if pp.relaxation { relax::relax(scene, &layers, &mut ps) } else { None };
    if relaxation.is_some() {
        initial_pressure.clear();
        for i in 0..ps.len() {
            let at = ps.pos[i].to_dvec3();
            match ps.kind[i] {
                Kind::Fluid => {
                    let (v, p) = fluid_start(scene, ps.group[i] as usize, at, with_pressure)?;
                    initial_pressure.extend(p);
                    ps.vel[i] = V::from_dvec3(v);
                }
                Kind::Wall => ps.vel[i] = V::from_dvec3(wall_start(&scene.walls[ps.group[i] as usize], at, dim)?),
                Kind::Open => {}
            }
        }
    }
    let openings = match buffer_particles(scene, &sampled, buffer_layers, &mass, &mut ps) {
        Ok(o) => o,
        Err(d) => return Err(vec![d]),
    };

    let min_real_mass = mass.iter().copied().fold(f64::INFINITY, f64::min) * if dim == 2 { pp.thickness } else { 1.0 };
    let time_step = timestep::plan(scene, &schedule, min_real_mass);
    if let TimeStep::Fixed(v, span) = scene.run.time_step {
        if v > time_step.stable {
            let name = time_step.binding.name();
            diags.push(
                Diagnostic::error(
                    Code::UnstableTimeStep,
                    span,
                    format!("time step {v:.4e} s is above the {name} stability limit {:.4e} s", time_step.stable),
                    format!("{:.1}× the {name} limit", v / time_step.stable),
                )
                .with_help(if name == "viscous" {
                    format!(
                        "use `time_step auto`, a step of at most {:.4e} s, or `integrator splitting`, which the viscous limit does not bind",
                        time_step.stable
                    )
                } else {
                    format!("use `time_step auto` or a step of at most {:.4e} s", time_step.stable)
                }),
            );
        }
    }
    diags.extend(timestep::rule_splitting_would_save(scene, &time_step));
    if diags.iter().any(Diagnostic::is_error) {
        return Err(diags);
    }

    let phases = scene
        .phases
        .iter()
        .enumerate()
        .map(|(i, p)| PhaseInfo {
            name: p.name.clone(),
            density: p.density,
            viscosity: p.viscosity,
            eos: p.eos,
            mass: mass[i],
            body_force: scene.body_force_on(i),
            count: fluid_count[i],
            origin: p.origin,
            eos_origin: p.eos_origin,
        })
        .collect();
    let walls = scene
        .walls
        .iter()
        .enumerate()
        .map(|(i, w)| WallInfo {
            name: w.name.clone(),
            velocity: w.velocity.clone(),
            surface_velocity: w.surface_velocity.clone(),
            layers: layers[i],
            count: wall_count[i],
            shape: w.shape.clone(),
            body_fitted: w.body_fitted,
            // A wall with angles mirrors the interface stress even where they are all 90 degrees.
            adhesion: match w.adhesion(scene.phases.len(), &scene.surface_tension) {
                Ok(g) if schedule.wetting() && !w.contact_angles.is_empty() => g,
                _ => Vec::new(),
            },
            origin: w.origin,
        })
        .collect();
    let surface_tension = if st_scheduled {
        scene
            .surface_tension
            .iter()
            .filter(|s| s.alpha > 0.0 && fluid_phases[s.a] && s.b.is_none_or(|b| fluid_phases[b]))
            .map(|s| (s.a, s.b, s.alpha))
            .collect()
    } else {
        Vec::new()
    };
    let lowered = Lowered {
        name: scene.name.clone(),
        particles: ps,
        phases,
        walls,
        openings,
        spacing: dx,
        kernel: Kernel::new(pp.kernel, pp.h(), dim),
        thickness: pp.thickness,
        domain_min: V::from_dvec3(sp.min),
        domain_max: V::from_dvec3(sp.max),
        periodic: sp.periodic,
        surface_tension,
        density_tolerance: scene.run.density_tolerance,
        initial_pressure,
        schedule,
        time_step,
        memory,
        run: scene.run.clone(),
        output: scene.output.clone(),
        references: scene.references.clone(),
        expect: scene.expect.clone(),
        sources: scene.sources.clone(),
        relaxation,
    };
    Ok((lowered, diags))
}

/// A fluid particle's initial velocity (and pressure, where a fill sets one) from the last fill
/// of its phase that holds it.
fn fluid_start(
    scene: &Scene,
    ph: usize,
    p3: DVec3,
    with_pressure: bool,
) -> Result<(DVec3, Option<f64>), Vec<Diagnostic>> {
    let dim = scene.dim();
    let fill = scene.fills.iter().rev().find(|f| f.phase == ph && f.shape.contains(p3, dim));
    let v = match fill.map(|f| (f.velocity.at(p3, 0.0), f.origin)) {
        Some((v, origin)) if !v.is_finite() => {
            return Err(vec![not_finite(origin, "the fill's velocity", p3, dim)]);
        }
        Some((v, _)) => v,
        None => DVec3::ZERO,
    };
    if !with_pressure {
        return Ok((v, None));
    }
    match fill.and_then(|f| Some((f.pressure.as_ref()?.0.at(p3, 0.0), f.origin))) {
        Some((p, origin)) if !p.is_finite() => Err(vec![not_finite(origin, "the fill's pressure", p3, dim)]),
        Some((p, _)) => Ok((v, Some(p))),
        None => Ok((v, Some(0.0))),
    }
}

/// A wall particle's prescribed velocity: the wall's body velocity plus its surface's at the
/// nearest surface point.
fn wall_start(wall: &crate::lang::scene::Wall, at: DVec3, dim: usize) -> Result<DVec3, Vec<Diagnostic>> {
    let v = wall.velocity.at(at, 0.0) + wall.surface_velocity.at(wall.shape.surface_point(at, dim), 0.0);
    if !v.is_finite() {
        return Err(vec![not_finite(wall.origin, "the wall's velocity", at, dim)]);
    }
    Ok(v)
}

fn too_many(scene: &Scene, count: f64, opts: &LowerOptions, bpp: usize) -> Diagnostic {
    let bytes = count * bpp as f64;
    let code = if count > opts.max_particles as f64 { Code::TooManyParticles } else { Code::OutOfMemory };
    Diagnostic::error(
        code,
        scene.particles.origin,
        format!(
            "this scene needs about {count:.3e} particles ({:.1} GiB), more than the cap of {} particles / {:.1} GiB",
            bytes / (1u64 << 30) as f64,
            opts.max_particles,
            opts.max_memory as f64 / (1u64 << 30) as f64
        ),
        "this spacing",
    )
    .with_label(scene.space.origin, "over this space")
    .with_help(
        "use a coarser `spacing` or a smaller space, or raise the caps with `--max-particles N` and `--max-memory GiB`",
    )
}

/// The lattice points within `reach` steps (per axis) of `ix`, wrapping on periodic axes, with their
/// squared step distance, in a fixed order.
fn cube(lat: &sampling::Lattice, ix: [usize; 3], reach: i64) -> impl Iterator<Item = ([usize; 3], i64)> + '_ {
    let r = move |a: usize| if a < lat.dim { reach } else { 0 };
    (-r(2)..=r(2)).flat_map(move |dz| {
        (-r(1)..=r(1)).flat_map(move |dy| {
            (-r(0)..=r(0)).filter_map(move |dx| {
                let mut j = Some(ix);
                for (axis, off) in [(0, dx), (1, dy), (2, dz)] {
                    j = j.and_then(|j| if off == 0 { Some(j) } else { lat.step(j, axis, off) });
                }
                j.map(|j| (j, dx * dx + dy * dy + dz * dz))
            })
        })
    })
}

/// The particles of a body-fitted wall (2D): `layers` rings at depths `(k + ½) dx` below its
/// circle, each with as many particles as whole spacings fit along it (every other ring turned by
/// half a step, so that rows do not line up radially), with the arc each stands for; wrapped into
/// the space on periodic axes. A ring that would fall within half a spacing of an obstacle's
/// centre is one particle there.
fn ring_particles(round: crate::geometry::Round, layers: u32, dx: f64, scene: &Scene) -> Vec<(DVec3, f64)> {
    use std::f64::consts::TAU;
    let sp = &scene.space;
    let wrap = |mut p: DVec3| {
        for a in 0..2 {
            if sp.periodic[a] {
                let len = sp.max[a] - sp.min[a];
                p[a] = sp.min[a] + (p[a] - sp.min[a]).rem_euclid(len);
            }
        }
        p
    };
    let mut out = Vec::new();
    for k in 0..layers {
        let depth = (k as f64 + 0.5) * dx;
        let r = if round.solid { round.radius - depth } else { round.radius + depth };
        if r < 0.5 * dx {
            if r > -0.5 * dx {
                out.push((wrap(round.center), dx));
            }
            break;
        }
        let n = ((TAU * r / dx).round() as usize).max(3);
        let arc = TAU * r / n as f64;
        let turn = 0.5 * (k % 2) as f64;
        for j in 0..n {
            let th = TAU * (j as f64 + turn) / n as f64;
            out.push((wrap(round.center + DVec3::new(r * th.cos(), r * th.sin(), 0.0)), arc));
        }
    }
    out
}

/// The phase of the nearest fluid point within `reach` lattice steps (ties: the first in `cube`'s
/// order).
/// Each opening's buffer particles (appended to `ps`, in lattice order) and its lowered form.
fn buffer_particles<V: Vector>(
    scene: &Scene,
    sampled: &sampling::Sampled,
    buffer_layers: usize,
    mass: &[f64],
    ps: &mut ParticleSet<V>,
) -> Result<Vec<open::OpeningInfo>, Diagnostic> {
    let (dim, dx, lat) = (scene.dim(), scene.particles.spacing, &sampled.lattice);
    let reach = buffer_layers as i64 + 2;
    let mut out = Vec::new();
    for (b, o) in scene.openings.iter().enumerate() {
        let points: Vec<usize> = sampled.buffer.iter().filter(|(_, k)| *k as usize == b).map(|(l, _)| *l).collect();
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for &l in &points {
            let p = lat.position(lat.split(l));
            lo = lo.min(p - DVec3::splat(0.5 * dx));
            hi = hi.max(p + DVec3::splat(0.5 * dx));
        }
        if points.is_empty() {
            return Err(Diagnostic::error(
                Code::OpenBoundary,
                o.origin,
                format!("`{}` opens no part of its face: walls cover all of it", o.name),
                "nothing open",
            )
            .with_help("leave a gap in the walls across this face for the channel"));
        }
        for a in (0..dim).filter(|&a| a != o.axis) {
            if scene.space.periodic[a] {
                lo[a] = scene.space.min[a];
                hi[a] = scene.space.max[a];
            }
        }
        // The phase beyond an outlet is the fluid's nearest to it (within the buffer's depth and
        // two spacings).
        let phase = match o.phase {
            Some(p) => p,
            None => points.iter().find_map(|&l| nearest_phase(sampled, lat.split(l), reach)).unwrap_or(0),
        };
        let depth = buffer_layers as f64 * dx;
        let info = open::OpeningInfo::new(o, depth, phase, (lo, hi), points.len(), dim, scene.particles.thickness);
        for &l in &points {
            let at = lat.position(lat.split(l));
            // Prescribed, or the fluid's start: the fill covering the point, else rest.
            let v = info.velocity_at(at, 0.0, dim).unwrap_or_else(|| {
                scene
                    .fills
                    .iter()
                    .rev()
                    .find(|f| f.phase == phase && f.shape.contains(at, dim))
                    .map_or(DVec3::ZERO, |f| f.velocity.at(at, 0.0))
            });
            if !v.is_finite() {
                return Err(not_finite(o.origin, "the velocity", at, dim));
            }
            ps.push(Kind::Open, b as u16, phase as u16, V::from_dvec3(at), V::from_dvec3(v), mass[phase]);
        }
        out.push(info);
    }
    Ok(out)
}

fn nearest_phase(s: &sampling::Sampled, ix: [usize; 3], reach: i64) -> Option<usize> {
    let lat = &s.lattice;
    let mut best: Option<(i64, usize)> = None;
    for (j, d2) in cube(lat, ix, reach) {
        let c = s.class[lat.join(j)];
        if c != EMPTY && c & WALL_BIT == 0 && best.is_none_or(|(bd, _)| d2 < bd) {
            best = Some((d2, (c - 1) as usize));
        }
    }
    best.map(|b| b.1)
}

/// Surface tension between phases whose particles never come within a kernel support of each other
/// has no effect, which is almost always a mistake in the geometry.
fn phases_meet(scene: &Scene, s: &sampling::Sampled, diags: &mut Vec<Diagnostic>) {
    let lat = &s.lattice;
    let reach = (scene.particles.support() / scene.particles.spacing).ceil() as i64;
    for st in &scene.surface_tension {
        // A free surface meets empty space wherever it is.
        let Some(sb) = st.b else { continue };
        if st.alpha == 0.0 {
            continue;
        }
        let (a, b) = (st.a as u16 + 1, sb as u16 + 1);
        let met = s
            .class
            .iter()
            .enumerate()
            .filter(|(_, &c)| c == a)
            .any(|(l, _)| cube(lat, lat.split(l), reach).any(|(j, _)| s.class[lat.join(j)] == b));
        if !met {
            let (na, nb) = (&scene.phases[st.a].name, &scene.phases[sb].name);
            diags.push(
                Diagnostic::error(
                    Code::PhasesApart,
                    st.origin,
                    format!("phases `{na}` and `{nb}` never come within a kernel support of each other"),
                    "this surface tension has no interface to act on",
                )
                .with_help(
                    "the fills keep these phases apart (or walls separate them): fix the geometry, or remove this line",
                ),
            );
        }
    }
}

/// A field that has no value at a particle's place (`ln(x / L)` at `x = 0`).
fn not_finite(origin: crate::lang::source::Span, what: &str, at: DVec3, dim: usize) -> Diagnostic {
    let at = if dim == 2 {
        format!("({:e}, {:e}) m", at.x, at.y)
    } else {
        format!("({:e}, {:e}, {:e}) m", at.x, at.y, at.z)
    };
    Diagnostic::error(
        Code::BadArithmetic,
        origin,
        format!("{what} is not a finite number at {at}"),
        "this statement's field",
    )
    .with_help("the expression divides by zero or leaves its domain (ln, sqrt) there: shift or bound it")
}
