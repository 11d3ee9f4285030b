//! The time-step limits of physics.md, evaluated on the scene as lowered.

use crate::lang::scene::{Integrator, Scene, TimeStep};
use crate::lang::source::Span;
use crate::lower::schedule::{Schedule, Stage};
use std::f64::consts::PI;

/// Boltzmann's constant, J/K.
pub const K_B: f64 = 1.380649e-23;

/// One stability limit.
#[derive(Copy, Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Limit {
    /// `0.25 h / (c + v_max)`
    Acoustic,
    /// `0.125 h² ρ / η`
    Viscous,
    /// `0.25 sqrt(h / |g|)`
    BodyForce,
    /// `0.25 sqrt(ρ_min h³ / (2π α_max))`
    Capillary,
    /// `τ / 16`, `τ = max|f| / max|∂f/∂t|` the shortest time scale of the wall velocities and body
    /// forces that vary in time (a hundred steps a period of an oscillation).
    Field,
}

impl Limit {
    /// Name in the summary and messages.
    pub fn name(self) -> &'static str {
        match self {
            Limit::Acoustic => "acoustic",
            Limit::Viscous => "viscous",
            Limit::BodyForce => "body_force",
            Limit::Capillary => "capillary",
            Limit::Field => "field",
        }
    }
}

/// The limits and the step chosen from them.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeStepPlan {
    /// Each limit that applies, with its value in s.
    pub limits: Vec<(Limit, f64)>,
    /// The smallest limit that the integrator must respect.
    pub binding: Limit,
    /// Its value, s.
    pub stable: f64,
    /// The step the run starts with: the stable one, or the fixed one.
    pub dt: f64,
    /// True when the scene fixes the step.
    pub fixed: bool,
    /// Where the step was chosen: the fixed value's span, or the `run` block's (for diagnostics).
    pub origin: Span,
    /// The speed used in the acoustic limit, m/s.
    pub v_max: f64,
    /// False where the viscous limit does not apply (see [`viscous_limit_binds`]).
    pub viscous_binds: bool,
}

/// Whether the explicit viscous limit applies. The splitting integrator treats the dissipative pair
/// terms exactly, and the implicit dissipative step of thermal scenes is unconditionally stable
/// between fluid particles; walls still bind it there, because their no-slip velocity (Adami 2012)
/// is extrapolated from the fluid explicitly.
pub fn viscous_limit_binds(scene: &Scene) -> bool {
    let implicit = crate::lower::schedule::rule_implicit_dissipation(scene) && scene.walls.is_empty();
    !(scene.run.integrator == Integrator::Splitting || implicit)
}

/// Evaluates the limits. `min_mass` is the smallest real particle mass (kg, depth included in 2D),
/// used for the thermal speed.
pub fn plan(scene: &Scene, schedule: &Schedule, min_mass: f64) -> TimeStepPlan {
    let surface_tension = schedule.has_surface_tension();
    let h = scene.particles.h();
    let mut v_max: f64 = scene.walls.iter().map(|w| scene.wall_speed(w)).fold(0.0, f64::max).max(scene.inlet_speed());
    for r in &scene.references {
        v_max = v_max.max(r.kind.peak_speed().unwrap_or(0.0));
    }
    if let Some(t) = &scene.thermal {
        if min_mass > 0.0 {
            v_max = v_max.max((K_B * t.temperature / min_mass).sqrt());
        }
    }
    let c_max = scene.phases.iter().map(|p| p.eos.sound_speed).fold(0.0, f64::max);
    let mut limits = vec![(Limit::Acoustic, 0.25 * h / (c_max + v_max))];
    let nu_ratio = scene.phases.iter().map(|p| p.density / p.viscosity).fold(f64::INFINITY, f64::min);
    if nu_ratio.is_finite() {
        // The renormalised operator scales pair weights by up to its largest factor.
        let stiffer = if schedule.has(Stage::ViscousRenormalisation.name()) {
            crate::physics::terms::viscous::RENORMALISATION_MAX_FACTOR
        } else {
            1.0
        };
        limits.push((Limit::Viscous, 0.125 * h * h * nu_ratio / stiffer));
    }
    let g = (0..scene.phases.len()).map(|p| scene.peak(&scene.body_force_on(p))).fold(0.0, f64::max);
    if g > 0.0 {
        limits.push((Limit::BodyForce, 0.25 * (h / g).sqrt()));
    }
    let (lo, hi, until) = (scene.space.min, scene.space.max, scene.run.until);
    let tau = scene
        .walls
        .iter()
        .flat_map(|w| [&w.velocity, &w.surface_velocity])
        .chain(scene.phases.iter().map(|p| &p.body_force))
        .chain(std::iter::once(&scene.body_force))
        .filter_map(|f| f.time_scale(lo, hi, until))
        .fold(f64::INFINITY, f64::min);
    if tau.is_finite() {
        limits.push((Limit::Field, tau / FIELD_STEPS));
    }
    if surface_tension {
        let alpha = scene.surface_tension.iter().map(|s| s.alpha).fold(0.0, f64::max);
        let rho_min = scene.phases.iter().map(|p| p.density).fold(f64::INFINITY, f64::min);
        if alpha > 0.0 {
            limits.push((Limit::Capillary, 0.25 * (rho_min * h * h * h / (2.0 * PI * alpha)).sqrt()));
        }
    }
    let viscous_binds = viscous_limit_binds(scene);
    let (binding, stable) = limits
        .iter()
        .filter(|(l, _)| viscous_binds || *l != Limit::Viscous)
        .fold((Limit::Acoustic, f64::INFINITY), |acc, &(l, v)| if v < acc.1 { (l, v) } else { acc });
    let (dt, fixed, origin) = match scene.run.time_step {
        TimeStep::Auto => (stable, false, scene.run.origin),
        TimeStep::Fixed(v, span) => (v, true, span),
    };
    TimeStepPlan { limits, binding, stable, dt, fixed, origin, v_max, viscous_binds }
}

/// Steps per time scale of a field of time: `dt <= τ/16`, a hundred steps a period of `cos(ω t)`.
pub const FIELD_STEPS: f64 = 16.0;

/// Where Verlet's viscous limit binds this far below the next limit, the splitting integrator
/// (docs/validation.md §9c) saves most of the steps.
pub const SPLITTING_RATIO: f64 = 20.0;
/// ... and only runs this long are worth a warning.
pub const SPLITTING_STEPS: f64 = 1e6;

/// A warning when the explicit viscous limit makes a Verlet run take more than
/// [`SPLITTING_STEPS`] steps at [`SPLITTING_RATIO`] or more times below the next limit: it names
/// the splitting integrator and the steps it would take (a very viscous drop: millions of steps
/// without a word otherwise).
pub fn rule_splitting_would_save(scene: &Scene, plan: &TimeStepPlan) -> Option<crate::lang::diagnostics::Diagnostic> {
    use crate::lang::diagnostics::{Code, Diagnostic};
    if plan.fixed || !plan.viscous_binds || plan.binding != Limit::Viscous {
        return None;
    }
    let (next, other) = plan
        .limits
        .iter()
        .filter(|(l, _)| *l != Limit::Viscous)
        .fold((Limit::Acoustic, f64::INFINITY), |acc, &(l, v)| if v < acc.1 { (l, v) } else { acc });
    let steps = scene.run.until / plan.stable;
    if other / plan.stable < SPLITTING_RATIO || steps < SPLITTING_STEPS {
        return None;
    }
    let saved = scene.run.until / other;
    Some(
        Diagnostic::warning(
            Code::SplittingWouldSave,
            scene.run.origin,
            format!(
                "the explicit viscous limit {:.3e} s binds, {:.0}× below the {} limit: about {:.2e} Verlet steps",
                plan.stable,
                other / plan.stable,
                next.name(),
                steps
            ),
            "this run",
        )
        .with_help(format!(
            "add `integrator splitting` to `run`: it takes the viscous friction implicitly and steps at the {} limit, about {:.2e} steps to the same steady state (transients keep Verlet's accuracy up to about 20× the viscous limit)",
            next.name(),
            saved
        )),
    )
}
