//! The invariant guard: after every step, NaN or infinite values, density outside the scene's
//! tolerance, fluid inside a wall, and momentum drift in a closed periodic scene each stop the run
//! with a diagnostic naming the step, time, particle, quantity, the likely cause and the scenario
//! text to change.

use super::Simulation;
use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lower::particles::Kind;
use crate::math::Vector;
use rayon::prelude::*;

/// What went wrong at one particle.
enum Fault {
    NonFinite(&'static str),
    Density(f64),
    InWall(usize),
}

/// Checks the invariants of the current state.
pub fn check<V: Vector>(sim: &Simulation<V>) -> Result<(), Diagnostic> {
    let s = &sim.state;
    let tol = sim.density_tolerance;
    let half_spacing = 0.5 * sim.spacing;
    let dim = V::DIM;
    // The lowest slot with a fault: a deterministic choice whatever the thread count.
    let fault = sim.owned().into_par_iter().filter_map(|i| {
        if s.particles.kind[i] != Kind::Fluid {
            return None;
        }
        let finite = |v: V| (0..dim).all(|a| v.get(a).is_finite());
        if !finite(s.particles.pos[i]) {
            return Some((i, Fault::NonFinite("position")));
        }
        if !finite(s.particles.vel[i]) {
            return Some((i, Fault::NonFinite("velocity")));
        }
        if !s.rho[i].is_finite() {
            return Some((i, Fault::NonFinite("density")));
        }
        if !s.p[i].is_finite() {
            return Some((i, Fault::NonFinite("pressure")));
        }
        let rho0 = sim.phases[s.particles.group[i] as usize].rho0;
        let err = sim.compression_density(i) / rho0 - 1.0;
        if err.abs() > tol {
            return Some((i, Fault::Density(err)));
        }
        for (w, wall) in sim.walls.iter().enumerate() {
            // The wall has moved by ∫ v dt: test the particle in the wall's own frame.
            let mut p = s.particles.pos[i].to_dvec3() - wall.motion.integral(sim.time);
            for a in 0..dim {
                if sim.periodic[a] {
                    let lo = sim.domain_min.get(a);
                    let len = sim.domain_max.get(a) - lo;
                    p[a] = lo + (p[a] - lo).rem_euclid(len);
                }
            }
            // Inside the wall by more than half a spacing, i.e. past where the wall's first
            // particle layer sits: a particle exactly on the surface (a contact line sliding
            // along the wall) has broken nothing.
            if wall.shape.contains(p, dim) {
                let deep = (0..dim).all(|a| {
                    [-1.0, 1.0].iter().all(|sgn| {
                        let mut q = p;
                        q[a] += sgn * half_spacing;
                        wall.shape.contains(q, dim)
                    })
                });
                if deep {
                    return Some((i, Fault::InWall(w)));
                }
            }
        }
        None
    });
    if let Some((i, f)) = fault.min_by_key(|(i, _)| *i) {
        return Err(describe(sim, i, f));
    }
    if let Some(ratio) = sim.dissipation.last_unconverged {
        return Err(Diagnostic::error(
            Code::ImplicitUnconverged,
            sim.run_origin,
            format!(
                "step {}, t = {:.6e} s: the implicit viscous step stopped after {} iterations with its residual at {:.3e} of its start (tolerance 1e-8)",
                sim.steps, sim.time, sim.dissipation.max_iterations, ratio
            ),
            "in this run",
        )
        .with_help(
            "the system's condition number grows with the step over the viscous limit; set a smaller `time_step fixed`",
        ));
    }
    // Taking the local mean pressure out of the pressure term (with the evolved pressure) makes
    // the pair forces not quite antisymmetric: momentum then drifts at the discretisation's
    // accuracy, which is no fault.
    let antisymmetric = !sim.schedule.has_term(crate::lower::schedule::ForceTerm::MeanPressure);
    if antisymmetric
        && sim.walls.is_empty()
        && sim.phases.iter().all(|p| p.g == V::ZERO)
        && sim.periodic[..dim].iter().all(|p| *p)
    {
        let m = sim.momentum();
        let fluid = |i: usize| s.particles.kind[i] == Kind::Fluid;
        let scale: f64 = sim.sum(|i| if fluid(i) { s.particles.mass[i] * s.particles.vel[i].length() } else { 0.0 });
        // Round-off in the pair sums scales with the gross pair impulses, not the net momentum: a
        // scene near rest under a large pressure has Σ m|v| ≈ 0 but impulses of order p V / h · t.
        let h = sim.kernel.h;
        let gross: f64 = sim.sum(|i| if fluid(i) { s.p[i].abs() * s.v2[i].sqrt() / h } else { 0.0 }) * sim.time;
        let scale = scale + gross;
        let drift = (m - sim.momentum0).length();
        if drift > 1e-9 * scale.max(f64::MIN_POSITIVE) && drift > 0.0 {
            return Err(Diagnostic::error(
                Code::MomentumDrift,
                sim.run_origin,
                format!(
                    "step {}, t = {:.6e} s: total momentum drifted by {:.3e} (relative {:.3e}) in a closed periodic scene",
                    sim.steps,
                    sim.time,
                    drift,
                    drift / scale
                ),
                "in this run",
            )
            .with_help("pair forces conserve momentum exactly; a drift means non-finite or absurd values: lower the time step"));
        }
    }
    Ok(())
}

/// What to change when a density left its tolerance: the surface tension where its interface
/// stress α/h is a sizeable share of the bulk modulus ρ0 c², else the sound speed.
fn density_help<V: Vector>(sim: &Simulation<V>, phase: usize) -> String {
    let ph = &sim.phases[phase];
    let bulk = ph.rho0 * ph.eos.sound_speed * ph.eos.sound_speed;
    let alpha = sim.partners.get(phase).map(|p| p.iter().map(|x| x.1).fold(0.0, f64::max)).unwrap_or(0.0);
    let stress = alpha / sim.kernel.h;
    if let Some(noise) = sim.dissipation.noise {
        let sigma = sim.kernel.thermal_density_deviation(sim.spacing, noise.kt, bulk);
        return format!(
            "thermal density fluctuations are {:.2}% per particle (about 0.2 k_B T / (ρ0 c² V) in variance): \
             raise `sound_speed` (they fall as 1/c) or set `density_tolerance` in `run` to at least {:.1} %",
            100.0 * sigma,
            100.0 * crate::physics::kernels::THERMAL_DENSITY_DEVIATIONS * sigma
        );
    }
    if let Some(w) = moved_away(sim) {
        return w;
    }
    if stress > bulk {
        let c = (10.0 * alpha / (ph.rho0 * sim.kernel.h)).sqrt();
        format!(
            "the surface tension's interface stress α/h = {stress:.3e} Pa is {:.0}% of ρ0 c² = {bulk:.3e} Pa, so the \
             interface compresses the fluid beyond the tolerance: raise `sound_speed` to at least {c:.3e} m/s \
             (c² >= 10 α / (ρ0 h)), or lower the surface tension",
            100.0 * stress / bulk
        )
    } else if arrangement_not_flow(sim, ph.eos.sound_speed) {
        // With surface tension edac is no remedy: it stopped the T-junction.
        let what = if alpha > 0.0 {
            "(rows squeezed together at a stagnation point, a corner or an open face); `pressure edac` is not a \
             remedy with surface tension (it stopped the T-junction within 0.3 ms): look at what crowds the \
             particles where the fault is; a finer spacing resolves a corner"
        } else {
            "(rows the flow squeezes together at a stagnation point raise the summation density without \
             compressing anything); `pressure edac` in `run` evolves the pressure from the velocity's divergence \
             instead (see scenarios/taylor_green.sdpd)"
        };
        let fastest = sim.vmax.max(sim.vwall);
        format!(
            "the sound speed {:.3e} m/s is {:.1} × the fastest speed {fastest:.3e} m/s, so the flow does not compress \
             the fluid this far: the particle arrangement does {what}",
            ph.eos.sound_speed,
            ph.eos.sound_speed / fastest,
        )
    } else {
        format!(
            "the sound speed {:.3e} m/s is too low for the flow (weak compressibility needs c >= 10 × the fastest \
             speed), or the time step too large; raise `sound_speed`, or widen `density_tolerance` in `run`",
            ph.eos.sound_speed
        )
    }
}

/// True where the pressure is read off the summation density while the sound speed is at least
/// ten times the fastest speed (within 1%): then the flow's dynamic pressure compresses the fluid
/// by about Mach² < 1%, and a density beyond the tolerance is the particles' arrangement (the
/// Taylor-Green vortex at `c = 10 U` stopped so at 0.14 L/U, at every resolution and step).
fn arrangement_not_flow<V: Vector>(sim: &Simulation<V>, sound_speed: f64) -> bool {
    let summation = sim.schedule.has("density_summation") && !sim.schedule.has("pressure_evolution");
    let fastest = sim.vmax.max(sim.vwall);
    summation && fastest > 0.0 && sound_speed >= 9.9 * fastest
}

/// A bounding wall that has slid along a non-periodic axis of its own (or away from the fluid) by
/// more than half a spacing: the likelier cause of a density fault than the sound speed.
fn moved_away<V: Vector>(sim: &Simulation<V>) -> Option<String> {
    use crate::geometry::Uncovering;
    sim.walls.iter().find_map(|w| {
        let offsets = w.shape.wall_offsets(w.motion.integral(sim.time))?;
        let what = match offsets.uncovering(sim.periodic, V::DIM, 0.5 * sim.spacing)? {
            Uncovering::Slid { axis, by } => {
                format!("slid {by:.3e} m along {}, which is not periodic", ["x", "y", "z"][axis])
            }
            Uncovering::Away(by) => format!("moved {by:.3e} m away from the fluid"),
        };
        Some(format!(
            "wall `{}` has {what}, uncovering the fluid it bounded: for a surface that moves along itself while the wall stays in place, write `surface_velocity` instead of `velocity`",
            w.name
        ))
    })
}

fn describe<V: Vector>(sim: &Simulation<V>, i: usize, f: Fault) -> Diagnostic {
    let s = &sim.state;
    let ph = &sim.phases[s.particles.group[i] as usize];
    let at = format!(
        "step {}, t = {:.6e} s, particle {} (phase {}) at ({}) m",
        sim.steps,
        sim.time,
        s.particles.id[i],
        ph.name,
        (0..V::DIM).map(|a| format!("{:.4e}", s.particles.pos[i].get(a))).collect::<Vec<_>>().join(", ")
    );
    match f {
        Fault::NonFinite(q) => Diagnostic::error(
            Code::NonFinite,
            sim.run_origin,
            format!("{at}: the {q} is not finite"),
            if sim.fixed_dt.is_some() { "this time step" } else { "this run" },
        )
        .with_help(format!(
            "the integration became unstable; the last step was {:.3e} s, bound by the {} limit: use a smaller \
             fixed time step or `time_step auto`",
            sim.dt,
            sim.binding.name()
        )),
        Fault::Density(err) => Diagnostic::error(
            Code::DensityOutOfRange,
            ph.eos_origin,
            format!(
                "{at}: density {:.6e} kg/m³{} is {:+.2}% from ρ0 = {:.4e}, beyond the {:.1}% tolerance",
                sim.compression_density(i),
                if s.dp.is_empty() { "" } else { " (of its evolved pressure)" },
                100.0 * err,
                ph.rho0,
                100.0 * sim.density_tolerance
            ),
            "this phase's equation of state",
        )
        .with_help(density_help(sim, s.particles.group[i] as usize)),
        Fault::InWall(w) => {
            let wall = &sim.walls[w];
            Diagnostic::error(
                Code::WallPenetration,
                wall.origin,
                format!("{at}: the particle is inside wall `{}`", wall.name),
                "this wall",
            )
            .with_help(
                "the wall's pressure did not hold the fluid back: the time step is too large or the sound speed too \
                 low for the impact speed; check also that the wall has `layers auto`",
            )
        }
    }
}

/// The verdict of every rank: the first rank's fault (the lowest slot of the single-process
/// order), on all of them, so that a fault anywhere stops every rank with the diagnostic of the
/// rank that saw it.
pub fn agree<V: Vector>(sim: &Simulation<V>, verdict: Result<(), Diagnostic>) -> Result<(), Diagnostic> {
    let c = sim.comm();
    if c.size() == 1 {
        return verdict;
    }
    let mine = match &verdict {
        Ok(()) => Vec::new(),
        Err(d) => encode(d),
    };
    let all = c.all_gather(&mine);
    match all.iter().position(|m| !m.is_empty()) {
        None => Ok(()),
        Some(r) if r == c.rank() => verdict,
        Some(r) => Err(decode(&all[r]).unwrap_or_else(|| {
            Diagnostic::error(Code::NonFinite, sim.run_origin, format!("rank {r} stopped the run"), "this run")
        })),
    }
}

/// A diagnostic as another rank receives it (the same scene's spans mean the same text there).
#[derive(serde::Serialize, serde::Deserialize)]
struct Sent {
    code: usize,
    warning: bool,
    message: String,
    labels: Vec<(u32, u32, u32, String)>,
    help: Option<String>,
}

fn encode(d: &Diagnostic) -> Vec<u8> {
    let sent = Sent {
        code: Code::ALL.iter().position(|c| *c == d.code).unwrap_or(0),
        warning: matches!(d.severity, crate::lang::diagnostics::Severity::Warning),
        message: d.message.clone(),
        labels: d.labels.iter().map(|l| (l.span.file, l.span.start, l.span.end, l.text.clone())).collect(),
        help: d.help.clone(),
    };
    bincode::serialize(&sent).expect("a diagnostic serialises")
}

fn decode(b: &[u8]) -> Option<Diagnostic> {
    use crate::lang::diagnostics::{Label, Severity};
    use crate::lang::source::Span;
    let s: Sent = bincode::deserialize(b).ok()?;
    Some(Diagnostic {
        code: *Code::ALL.get(s.code)?,
        severity: if s.warning { Severity::Warning } else { Severity::Error },
        message: s.message,
        labels: s
            .labels
            .into_iter()
            .map(|(file, start, end, text)| Label { span: Span { file, start, end }, text })
            .collect(),
        help: s.help,
    })
}
