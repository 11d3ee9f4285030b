//! The stable, human-readable text form of a lowered scene (`sdpd lower`, and the snapshot tests).
//! Numbers are printed at fixed significant digits so the text only changes when the scene does.

use super::particles::Kind;
use super::schedule::{Bath, ForceTerm, Stage, ViscousOperator};
use super::timestep::Limit;
use super::Lowered;
use crate::field::VectorField;
use crate::lang::scene::{EosKind, ReferenceKind};
use crate::math::Vector;
use glam::DVec3;
use std::fmt::Write;

fn e(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else {
        format!("{v:.4e}")
    }
}

/// A force term as the summary lists it (the noise with its bath's temperature and seed).
fn term_name(t: ForceTerm, bath: Option<&Bath>) -> String {
    match (t, bath) {
        (ForceTerm::ThermalNoise, Some(th)) => format!("thermal_noise (T {} K, seed {})", e(th.temperature), th.seed),
        (ForceTerm::Viscous(ViscousOperator::Renormalised), _) => "viscous (renormalised)".to_string(),
        _ => t.name().to_string(),
    }
}

fn vec3(v: DVec3, dim: usize) -> String {
    let parts: Vec<String> = (0..dim).map(|i| e(v[i])).collect();
    format!("({})", parts.join(", "))
}

/// A constant as a vector, a field as its SI expression.
fn field3(f: &VectorField, dim: usize) -> String {
    match f.as_constant() {
        Some(v) => vec3(v, dim),
        None => f.describe(dim),
    }
}

/// FNV-1a over the particle data printed at 9 significant digits: portable across platforms, and it
/// changes whenever a particle moves, changes kind, group or mass.
pub(crate) fn checksum<V: Vector>(l: &Lowered<V>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut feed = |s: &str| {
        for b in s.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    let p = &l.particles;
    for i in 0..p.len() {
        let mut s = format!("{} {} {} {:.9e}", p.id[i], p.kind[i] as u8, p.group[i], p.mass[i]);
        for a in 0..V::DIM {
            let _ = write!(s, " {:.9e} {:.9e}", p.pos[i].get(a), p.vel[i].get(a));
        }
        feed(&s);
    }
    h
}

/// FNV-1a over the particle data's bits (ids, kinds, groups, masses, positions, velocities): what a
/// checkpoint is matched against, a thousand times cheaper than [`checksum`]'s formatting (a
/// second at 10^6 particles), and exact, where the printed checksum is portable.
pub(crate) fn fingerprint<V: Vector>(l: &Lowered<V>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut feed = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    let p = &l.particles;
    for i in 0..p.len() {
        feed(u64::from(p.id[i]) | (p.kind[i] as u64) << 32 | u64::from(p.group[i]) << 40);
        feed(p.mass[i].to_bits());
        for a in 0..V::DIM {
            feed(p.pos[i].get(a).to_bits());
            feed(p.vel[i].get(a).to_bits());
        }
    }
    h
}

/// The summary text.
pub fn summary<V: Vector>(l: &Lowered<V>) -> String {
    let dim = V::DIM;
    let mut o = String::new();
    let p = &l.particles;
    let mass_unit = if dim == 2 { "kg/m" } else { "kg" };
    let _ = writeln!(
        o,
        "scenario \"{}\"  {}d  spacing {} m  kernel {}  h {} m  support {} m",
        l.name,
        dim,
        e(l.spacing),
        l.kernel.kind.name(),
        e(l.kernel.h),
        e(l.kernel.support())
    );
    let periodic: Vec<&str> = (0..dim).filter(|&a| l.periodic[a]).map(|a| ["x", "y", "z"][a]).collect();
    let _ = writeln!(
        o,
        "space {} to {} m  periodic {}{}",
        vec3(l.domain_min.to_dvec3(), dim),
        vec3(l.domain_max.to_dvec3(), dim),
        if periodic.is_empty() { "none".to_string() } else { periodic.join(" ") },
        if dim == 2 { format!("  thickness {} m", e(l.thickness)) } else { String::new() }
    );
    let nf = p.kind.iter().filter(|k| **k == Kind::Fluid).count();
    let nb = p.kind.iter().filter(|k| **k == Kind::Open).count();
    if nb == 0 {
        let _ = writeln!(o, "particles {}: {} fluid + {} wall", p.len(), nf, p.len() - nf);
    } else {
        let _ = writeln!(o, "particles {}: {} fluid + {} wall + {} buffer", p.len(), nf, p.len() - nf - nb, nb);
    }
    let bbox = |kind: Kind, group: u16| {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for i in 0..p.len() {
            if p.kind[i] == kind && p.group[i] == group {
                lo = lo.min(p.pos[i].to_dvec3());
                hi = hi.max(p.pos[i].to_dvec3());
            }
        }
        if lo.x.is_finite() {
            format!("{} .. {}", vec3(lo, dim), vec3(hi, dim))
        } else {
            "empty".to_string()
        }
    };
    for (i, ph) in l.phases.iter().enumerate() {
        let eos = match ph.eos.kind {
            EosKind::Linear => format!("linear c {} m/s", e(ph.eos.sound_speed)),
            EosKind::Tait { gamma } => format!("tait c {} m/s gamma {}", e(ph.eos.sound_speed), e(gamma)),
        };
        let _ = writeln!(
            o,
            "  phase {}: {} particles  mass {} {}  rho0 {} kg/m³  eta {} Pa·s  eos {} p_b {} Pa",
            ph.name,
            ph.count,
            e(ph.mass),
            mass_unit,
            e(ph.density),
            e(ph.viscosity),
            eos,
            e(ph.eos.background_pressure)
        );
        if ph.count > 0 {
            let _ = writeln!(o, "    bbox {} m", bbox(Kind::Fluid, i as u16));
        }
        if !ph.body_force.is_zero() {
            let _ = writeln!(o, "    body force {} m/s²", field3(&ph.body_force, dim));
        }
    }
    for (i, w) in l.walls.iter().enumerate() {
        let _ = writeln!(
            o,
            "  wall {}: {} particles  layers {}{}  velocity {} m/s",
            w.name,
            w.count,
            w.layers,
            if w.body_fitted { " (body-fitted rings)" } else { "" },
            field3(&w.velocity, dim)
        );
        if !w.surface_velocity.is_zero() {
            let _ = writeln!(o, "    surface velocity {} m/s (particles stay put)", field3(&w.surface_velocity, dim));
        }
        if w.count > 0 {
            let _ = writeln!(o, "    bbox {} m", bbox(Kind::Wall, i as u16));
        }
    }
    for (i, b) in l.openings.iter().enumerate() {
        let face = format!(
            "{} {} = {} m",
            if b.inward > 0.0 { "below" } else { "above" },
            ["x", "y", "z"][b.axis],
            e(b.plane)
        );
        let velocity = match &b.velocity {
            crate::lower::open::BufferVelocity::Extrapolated => "the fluid's (extrapolated)".to_string(),
            crate::lower::open::BufferVelocity::Field(f) => format!("{} m/s", field3(f, dim)),
            crate::lower::open::BufferVelocity::Profile { parabolic, mean } => {
                format!("{} along the normal, mean {} m/s", if *parabolic { "parabolic" } else { "uniform" }, e(*mean))
            }
        };
        let pressure = match &b.pressure {
            Some(f) => format!("{} Pa above p_b", f.describe()),
            None => "the fluid's (extrapolated)".to_string(),
        };
        let _ = writeln!(
            o,
            "  {} {}: {face}, {} buffer particles of {}, {} m deep",
            if b.outlet { "outlet" } else { "inlet" },
            b.name,
            b.count,
            l.phases[b.phase].name,
            e(b.depth)
        );
        let _ = writeln!(o, "    section {} .. {} m", vec3(b.section_min, dim), vec3(b.section_max, dim));
        let ramp = if b.ramp > 0.0 { format!(", rising over {} s", e(b.ramp)) } else { String::new() };
        let _ = writeln!(o, "    velocity {velocity}{ramp}; pressure {pressure}");
        if b.count > 0 {
            let _ = writeln!(o, "    bbox {} m", bbox(Kind::Open, i as u16));
        }
    }
    let fluid_mass: f64 = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).map(|i| p.mass[i]).sum();
    let _ = writeln!(o, "  fluid mass {} {}", e(fluid_mass), mass_unit);
    if !l.initial_pressure.is_empty() {
        let lo = l.initial_pressure.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = l.initial_pressure.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let _ = writeln!(o, "  initial pressure above p_b {} .. {} Pa (the fills' fields)", e(lo), e(hi));
    }
    if let Some(r) = &l.relaxation {
        let _ = writeln!(
            o,
            "  relaxation {} particles next to curved surfaces, {} iterations: residual |g| dx {} -> {}, shift up to {} m (mean {} m)  (Zhu et al. 2021)",
            r.moved,
            r.iterations,
            e(r.residual.0),
            e(r.residual.1),
            e(r.shift.0),
            e(r.shift.1)
        );
    }
    let _ = writeln!(o, "  checksum {:016x}", checksum(l));

    let _ = writeln!(o, "schedule");
    let phase_names: Vec<&str> = l.phases.iter().filter(|p| p.count > 0).map(|p| p.name.as_str()).collect();
    let sources = if l.walls.is_empty() { "fluid" } else { "fluid, walls" };
    for (n, st) in l.schedule.stages.iter().enumerate() {
        let detail = match st {
            Stage::OpenBoundaries => {
                "buffer -> fluid across the faces (a copy starts one depth out), fluid -> buffer, buffer beyond its depth removed".to_string()
            }
            Stage::BufferValues => {
                "buffers <- fluid: prescribed velocity or pressure, the other extrapolated (Shepard average, zero gradient)".to_string()
            }
            Stage::NeighbourSearch => format!(
                "cell list, cells {} m{}",
                e(l.kernel.support()),
                if periodic.is_empty() { String::new() } else { format!(", periodic {}", periodic.join(" ")) }
            ),
            Stage::DensitySummation => format!("fluid <- {sources}  (number density, Hu & Adams 2006)"),
            Stage::Continuity => format!("fluid <- {sources}  (continuity equation)"),
            Stage::EquationOfState => format!("fluid: {}", phase_names.join(", ")),
            Stage::PressureEvolution => format!(
                "fluid <- {sources}  (dp/dt = -rho c^2 div v + nu_e lap p, nu_e = {} h c, Ramachandran & Puri 2019)",
                crate::physics::terms::edac::ALPHA / 8.0
            ),
            Stage::WallExtrapolation(crate::lower::schedule::NoSlip::Adami) => {
                "walls <- fluid  (pressure and no-slip velocity, Adami et al. 2012)".to_string()
            }
            Stage::WallExtrapolation(crate::lower::schedule::NoSlip::Linear) => {
                "walls <- fluid  (pressure, Adami et al. 2012; no-slip velocity extrapolated linearly to each wall particle's depth)".to_string()
            }
            Stage::ColourGradient { wetting } => {
                let pairs: Vec<String> = l
                    .surface_tension
                    .iter()
                    .map(|(a, b, al)| {
                        let b = b.map_or("empty", |b| l.phases[b].name.as_str());
                        format!("{}/{} alpha {} N/m", l.phases[*a].name, b, e(*al))
                    })
                    .collect();
                // Buffers take part as fluid of their phase, so that an interface crosses a face.
                let who = if l.openings.is_empty() { "fluid" } else { "fluid, buffers" };
                let mut line = format!("{who} <- other phases: {}", pairs.join(", "));
                if *wetting {
                    // Each wall's tensions with the phases it has angles for (Young's law).
                    let walls: Vec<String> = l
                        .walls
                        .iter()
                        .filter(|w| !w.adhesion.is_empty())
                        .map(|w| {
                            let g: Vec<String> =
                                w.adhesion.iter().zip(&l.phases).map(|(g, p)| format!("{} {}", p.name, e(*g))).collect();
                            format!("{} ({} N/m)", w.name, g.join(", "))
                        })
                        .collect();
                    line.push_str(&format!(
                        "; wetting: {who} <- walls (tensions along them, Young), walls <- {who} ({} stress mirrored) {}",
                        if l.openings.is_empty() { "its" } else { "their" },
                        walls.join(", ")
                    ));
                }
                line
            }
            Stage::Curvature => {
                "fluid <- fluid, walls  (free surface: n̂, κ = ∇·n̂, force -α κ n / ρ; Morris 2000)".to_string()
            }
            Stage::Forces(terms) => {
                let t: Vec<String> = terms.iter().map(|t| term_name(*t, None)).collect();
                format!("fluid <- {sources}: {}", t.join(", "))
            }
            Stage::KickDrift(i) => {
                let moving: Vec<&str> =
                    l.walls.iter().filter(|w| !w.velocity.is_zero()).map(|w| w.name.as_str()).collect();
                let walls = if moving.is_empty() {
                    String::new()
                } else {
                    format!("; walls {} move with their velocity", moving.join(", "))
                };
                format!("{}: fluid v += a dt/2, x += v dt{walls}", i.name())
            }
            Stage::Kick(i) => format!("{}: fluid v += a dt/2", i.name()),
            Stage::TransportVelocity => format!(
                "fluid <- {sources}: background pressure moves the particles, x += (v + a_b dt/2) dt; the pressure term reads p - p_b  (Adami, Hu & Adams 2013)"
            ),
            Stage::ViscousRenormalisation => format!(
                "fluid <- {sources}: A_i with Σ_j w (W'/r) (e·A_i·e) r⊗r = -I, the viscous pair weights scaled by e·(A_i + A_j)·e/2 (faded out beyond |A - I| = {})",
                crate::physics::terms::viscous::RENORMALISATION_FULL
            ),
            Stage::Dissipation(d) => {
                let t: Vec<String> = d.terms.iter().map(|t| term_name(*t, d.bath.as_ref())).collect();
                format!("fluid <- {sources}: {}  ({})", t.join(", "), d.method.describe())
            }
        };
        let _ = writeln!(o, "  {} {:<20} {}", n + 1, st.name(), detail);
    }
    for c in &l.schedule.choices {
        let how = if c.explicit.is_some() { "set in the file" } else { "chosen" };
        let _ = writeln!(o, "option {} {}  ({how}: {})", c.option, c.value(), c.why);
    }
    let fields: Vec<&str> = l.schedule.fields().iter().map(|f| f.name()).collect();
    let _ = writeln!(o, "fields {}", fields.join(", "));

    let ts = &l.time_step;
    let _ = writeln!(
        o,
        "time step {} {} s  (stable {} s, bound by {}; v_max estimate {} m/s)",
        if ts.fixed { "fixed" } else { "auto" },
        e(ts.dt),
        e(ts.stable),
        ts.binding.name(),
        e(ts.v_max)
    );
    for (lim, v) in &ts.limits {
        let mark = if *lim == ts.binding {
            "  <- binds"
        } else if *lim == Limit::Viscous && *v < ts.stable {
            match l.run.integrator {
                crate::lang::scene::Integrator::Splitting => "  (does not apply: splitting integrator)",
                crate::lang::scene::Integrator::Verlet => "  (does not apply: implicit dissipation)",
            }
        } else {
            ""
        };
        let _ = writeln!(o, "  {:<11} {} s{}", lim.name(), e(*v), mark);
    }
    let steps = (l.run.until / ts.dt).ceil();
    let _ = writeln!(
        o,
        "run until {} s  integrator {}  about {} steps  density tolerance {}",
        e(l.run.until),
        l.run.integrator.name(),
        steps,
        e(l.run.density_tolerance)
    );
    for s in &l.run.stop_if {
        let _ = writeln!(o, "  stop if {} {} {}", s.quantity, if s.above { ">" } else { "<" }, e(s.value));
    }
    let _ = writeln!(
        o,
        "memory {} particles x {} B = {:.3} MiB  (cap {:.0} MiB)",
        p.len(),
        l.memory.bytes_per_particle,
        l.memory.total as f64 / (1u64 << 20) as f64,
        l.memory.cap as f64 / (1u64 << 20) as f64
    );
    let out = &l.output;
    let mut items = Vec::new();
    if out.snapshot {
        items.push("snapshot hdf5".to_string());
    }
    for pr in &out.profiles {
        let mut s = format!("profile {} along {}", pr.quantity, ["x", "y", "z"][pr.along]);
        if let Some(at) = pr.at {
            let _ = write!(s, " at {} m", e(at));
        }
        if let Some(b) = pr.bins {
            let _ = write!(s, " bins {b}");
        }
        items.push(s);
    }
    for pr in &out.probes {
        items.push(format!("probe {} at {} m", pr.quantity, vec3(pr.at, dim)));
    }
    if out.report {
        items.push("report".to_string());
    }
    for pl in &out.plots {
        items.push(format!("plot {pl}"));
    }
    let _ = writeln!(
        o,
        "output every {} s: {}",
        e(out.every),
        if items.is_empty() { "nothing".to_string() } else { items.join(", ") }
    );
    for r in &l.references {
        let text = match r.kind.clone() {
            ReferenceKind::Poiseuille { width, force, viscosity } => {
                format!("width {} m, force {} m/s², viscosity {} m²/s", e(width), e(force), e(viscosity))
            }
            ReferenceKind::Couette { width, wall_velocity, viscosity } => {
                format!("width {} m, wall velocity {} m/s, viscosity {} m²/s", e(width), e(wall_velocity), e(viscosity))
            }
            ReferenceKind::TwoLayerCouette { width, interface, wall_velocity, viscosity_lower, viscosity_upper } => {
                format!(
                    "width {} m, interface {} m, wall velocity {} m/s, viscosities {} / {} Pa·s",
                    e(width),
                    e(interface),
                    e(wall_velocity),
                    e(viscosity_lower),
                    e(viscosity_upper)
                )
            }
            ReferenceKind::TwoLayerPoiseuille {
                width,
                interface,
                force,
                density,
                viscosity_lower,
                viscosity_upper,
            } => format!(
                "width {} m, interface {} m, force {} m/s², density {} kg/m³, viscosities {} / {} Pa·s",
                e(width),
                e(interface),
                e(force),
                e(density),
                e(viscosity_lower),
                e(viscosity_upper)
            ),
            ReferenceKind::Laplace { radius, surface_tension } => {
                format!("radius {} m, surface tension {} N/m", e(radius), e(surface_tension))
            }
            ReferenceKind::Equipartition { temperature } => format!("temperature {} K", e(temperature)),
            ReferenceKind::Ghia { reynolds, lid_speed, size } => format!(
                "Re {reynolds}, lid speed {} m/s, size {} m: u along x = L/2, v along y = L/2 at the tables' {} points",
                e(lid_speed),
                e(size),
                crate::physics::reference::ghia_points(reynolds).len()
            ),
            ReferenceKind::Exact { velocity, peak, scaled } => format!(
                "velocity {} m/s, errors relative to {} m/s ({})",
                field3(&velocity, dim),
                e(peak),
                if scaled { "its scale" } else { "its largest speed" }
            ),
        };
        let _ = writeln!(o, "reference {}: {}", r.kind.name(), text);
    }
    o
}
