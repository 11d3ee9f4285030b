//! The checker's cross-field rules: warnings (and the supersonic wall's error) that need the whole
//! scene, one function each with its threshold and where it was measured. `physics_rules` runs
//! them after the blocks are checked.

use super::{fmt_si, Cx};
use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lang::scene::*;
use crate::lang::units::Dim;

/// `p_b / (α/R)` above which a capillary scene is warned (`rule_capillary_background_pressure`):
/// between the 8 that holds the square drop within 0.3% and the 50 that leaves it 2-5% off.
pub const CAPILLARY_PRESSURE_RATIO: f64 = 30.0;

impl Cx {
    /// Every rule, in the order their diagnostics are listed.
    pub(super) fn physics_rules(&mut self, scene: &Scene) {
        self.rule_supersonic_wall(scene);
        self.rule_wall_uncovers(scene);
        self.rule_low_sound_speed(scene);
        self.rule_low_background_pressure(scene);
        self.rule_interface_compression(scene);
        self.rule_capillary_background_pressure(scene);
        self.rule_free_surface_kernel(scene);
        if let Some(t) = &scene.thermal {
            self.rule_thermal_density(scene, t);
            self.rule_thermal_edac(scene, t);
        }
        self.rule_initial_pressure(scene);
        self.rule_body_fitted_pressure(scene);
        self.rule_plots(scene);
        self.rule_reference_mismatch(scene);
        self.rule_open_boundaries(scene);
    }

    /// A bounding wall (a half-space) that translates along one of its own axes that is not
    /// periodic slides its particles away from the corner they close, and one that moves away from
    /// the fluid opens a gap of empty space: either way fluid is uncovered mid-run (the lid-driven
    /// cavity written with `velocity (U, 0)` stopped at step 131 with `density_out_of_range` at the
    /// corner). Warned where the displacement over the run exceeds half a spacing.
    fn rule_wall_uncovers(&mut self, scene: &Scene) {
        use crate::geometry::Uncovering;
        let half = 0.5 * scene.particles.spacing;
        for w in &scene.walls {
            if w.velocity.is_zero() {
                continue;
            }
            // The largest displacements over the run.
            let Some(offsets) = (0..=64)
                .map(|k| w.shape.wall_offsets(w.velocity.integral(scene.run.until * k as f64 / 64.0)))
                .reduce(|a, b| Some(a?.max(b?)))
                .flatten()
            else {
                continue;
            };
            let message = match offsets.uncovering(scene.space.periodic, scene.dim(), half) {
                Some(Uncovering::Slid { axis, by }) => format!(
                    "wall `{}` slides {} along {}, which is not periodic: its particles leave the corner they close and uncover the fluid there",
                    w.name,
                    fmt_si(by, Dim::LENGTH),
                    ["x", "y", "z"][axis]
                ),
                Some(Uncovering::Away(by)) => format!(
                    "wall `{}` moves {} away from the fluid: the gap it opens is empty space, with no particles to fill it",
                    w.name,
                    fmt_si(by, Dim::LENGTH)
                ),
                None => continue,
            };
            self.err(
                Diagnostic::warning(Code::WallUncovers, w.origin, message, "this wall")
                    .with_help("for a surface that moves along itself while the wall stays in place (a sliding lid), write `surface_velocity (U, 0)` instead of `velocity`; a wall that translates needs its axis periodic"),
            );
        }
    }

    /// A wall faster than sound drives a shock through a model that is only weakly compressible:
    /// an error, not a warning.
    fn rule_supersonic_wall(&mut self, scene: &Scene) {
        for w in &scene.walls {
            let speed = scene.wall_speed(w);
            if let Some(p) = scene.phases.iter().find(|p| speed > p.eos.sound_speed * (1.0 + 1e-9)) {
                self.err(
                    Diagnostic::error(
                        Code::SupersonicWall,
                        w.origin,
                        format!(
                            "wall `{}` moves at {}, faster than phase `{}`'s sound speed {} (Mach {:.2})",
                            w.name,
                            fmt_si(speed, Dim::VELOCITY),
                            p.name,
                            fmt_si(p.eos.sound_speed, Dim::VELOCITY),
                            speed / p.eos.sound_speed
                        ),
                        "this wall",
                    )
                    .with_label(p.eos_origin, "this equation of state")
                    .with_help(format!(
                        "weakly compressible flow needs the sound speed at ten times the fastest speed: raise `sound_speed` to at least {}",
                        fmt_si(10.0 * speed, Dim::VELOCITY)
                    )),
                );
            }
        }
    }

    /// The random pair forces balance the viscous friction (fluctuation-dissipation), but nothing
    /// balances the evolved pressure's damping, which would take the density modes' fluctuations
    /// out of equilibrium: `pressure edac` is refused with noise.
    fn rule_thermal_edac(&mut self, scene: &Scene, t: &crate::lang::scene::Thermal) {
        if let (PressureMethod::Edac, Some(at)) = (scene.run.pressure, scene.run.pressure_origin) {
            self.err(
                Diagnostic::error(
                    Code::IncompatibleSettings,
                    at,
                    "`pressure edac` damps the pressure with no fluctuation to balance it, so thermal noise would not reach equilibrium",
                    "evolved, damped pressure",
                )
                .with_label(t.origin, "thermal noise")
                .with_help("with a `thermal` block keep `pressure equation_of_state` (the default)"),
            );
        }
    }

    /// A fill's initial pressure needs the evolved pressure: the equation of state reads pressure
    /// off the summation density, which the lattice fixes at ρ0, so the field would be dropped.
    fn rule_initial_pressure(&mut self, scene: &Scene) {
        if scene.evolved_pressure() {
            return;
        }
        for f in &scene.fills {
            if let Some((_, at)) = &f.pressure {
                self.err(
                    Diagnostic::error(
                        Code::IncompatibleSettings,
                        *at,
                        "an initial pressure needs `pressure edac`: the equation of state finds pressure from the density",
                        "initial pressure",
                    )
                    .with_help("add `pressure edac` to `run`, or remove the fill's `pressure`"),
                );
            }
        }
    }

    /// Body-fitted walls need the evolved pressure: the lattice fluid beside the rings sits at
    /// distances from them the lattice decides, and its summation density is off by up to 13%
    /// there (the cylinder array stopped at its first output, the circular Couette cell at its
    /// first step), which the equation of state would read as pressure.
    fn rule_body_fitted_pressure(&mut self, scene: &Scene) {
        if scene.evolved_pressure() {
            return;
        }
        for w in scene.walls.iter().filter(|w| w.body_fitted) {
            self.err(
                Diagnostic::error(
                    Code::IncompatibleSettings,
                    w.origin,
                    format!(
                        "wall `{}` is body-fitted, and the lattice fluid beside its rings has a summation density off by up to 13%, which the equation of state reads as pressure",
                        w.name
                    ),
                    "body-fitted wall",
                )
                .with_help("add `pressure edac` to `run` (the density then gives only volumes), or `placement lattice`"),
            );
        }
    }

    /// Weak compressibility: the sound speed at ten times the fastest speed the scene names (walls,
    /// references' peak speeds), so that the density varies by less than 1%.
    fn rule_low_sound_speed(&mut self, scene: &Scene) {
        let mut v_ref: f64 =
            scene.walls.iter().map(|w| scene.wall_speed(w)).fold(0.0, f64::max).max(scene.inlet_speed());
        for r in &scene.references {
            v_ref = v_ref.max(r.kind.peak_speed().unwrap_or(0.0));
        }
        // An open boundary's pressure drop compresses the fluid by Δp / (ρ0 c²): held under 1%.
        let drop = scene.open_pressure_drop();
        for p in &scene.phases {
            let bulk = p.density * p.eos.sound_speed * p.eos.sound_speed;
            if drop > 0.01 * bulk * (1.0 + 1e-9) {
                let c = (100.0 * drop / p.density).sqrt();
                self.err(
                    Diagnostic::warning(
                        Code::LowSoundSpeed,
                        p.eos_origin,
                        format!(
                            "phase `{}`: the open boundaries' pressure drop {} is {:.1}% of ρ0 c² = {}",
                            p.name,
                            fmt_si(drop, Dim::PRESSURE),
                            100.0 * drop / bulk,
                            fmt_si(bulk, Dim::PRESSURE)
                        ),
                        "this equation of state",
                    )
                    .with_help(format!(
                        "the pressure along the channel would compress the fluid by that much; raise `sound_speed` to at least {} (ρ0 c² >= 100 Δp)",
                        fmt_si(c, Dim::VELOCITY)
                    )),
                );
            }
        }
        for p in &scene.phases {
            if v_ref > 0.0 && p.eos.sound_speed < 10.0 * v_ref * (1.0 - 1e-9) {
                self.err(
                    Diagnostic::warning(
                        Code::LowSoundSpeed,
                        p.eos_origin,
                        format!(
                            "phase `{}`: sound speed {} is below ten times the flow speed {} (Mach {:.2})",
                            p.name,
                            fmt_si(p.eos.sound_speed, Dim::VELOCITY),
                            fmt_si(v_ref, Dim::VELOCITY),
                            v_ref / p.eos.sound_speed
                        ),
                        "this equation of state",
                    )
                    .with_help(format!(
                        "density will vary by more than 1%; raise `sound_speed` to at least {} for weak compressibility",
                        fmt_si(10.0 * v_ref, Dim::VELOCITY)
                    )),
                );
            }
        }
    }

    /// Between two phases the interface stress has an isotropic part that the pressure balances
    /// inside the interface layer: about (1 - 1/d) α |∇C| with |∇C| up to 1/(2h). Below that
    /// background pressure the layer is in tension and breaks up (the tensile instability; the
    /// square drop at 200 Pa decays to 0.59 of its jump at W/128, docs/validation.md §4).
    fn rule_low_background_pressure(&mut self, scene: &Scene) {
        let h = scene.particles.h();
        let d = scene.dim() as f64;
        for st in &scene.surface_tension {
            let Some(b) = st.b else { continue };
            let need = (1.0 - 1.0 / d) * st.alpha / (2.0 * h);
            for &k in &[st.a, b] {
                let p = &scene.phases[k];
                if st.alpha > 0.0 && p.eos.background_pressure < need * (1.0 - 1e-9) {
                    self.err(
                        Diagnostic::warning(
                            Code::LowBackgroundPressure,
                            p.eos_origin,
                            format!(
                                "phase `{}`: background pressure {} is below the interface stress {} of its surface tension",
                                p.name,
                                fmt_si(p.eos.background_pressure, Dim::PRESSURE),
                                fmt_si(need, Dim::PRESSURE)
                            ),
                            "this equation of state",
                        )
                        .with_help(format!(
                            "the interface layer would need a negative pressure and break up; set `background_pressure` to at least {} (a few times that, not far more: the pressure term's error grows with it)",
                            fmt_si(need, Dim::PRESSURE)
                        )),
                    );
                }
            }
        }
    }

    /// The interface stress α/h against the bulk modulus ρ0 c²: beyond it the interface compresses
    /// the fluid out of the weakly compressible range (the strong-surface-tension scene at 250%
    /// stops within ten steps; the seed's oil drops at 67% stay within 0.2%).
    fn rule_interface_compression(&mut self, scene: &Scene) {
        let h = scene.particles.h();
        for st in &scene.surface_tension {
            for k in std::iter::once(st.a).chain(st.b) {
                let p = &scene.phases[k];
                let bulk = p.density * p.eos.sound_speed * p.eos.sound_speed;
                let stress = st.alpha / h;
                if stress > bulk {
                    let c = (10.0 * st.alpha / (p.density * h)).sqrt();
                    self.err(
                        Diagnostic::warning(
                            Code::LowSoundSpeed,
                            p.eos_origin,
                            format!(
                                "phase `{}`: the interface stress α/h = {} of its surface tension is {:.0}% of ρ0 c² = {}",
                                p.name,
                                fmt_si(stress, Dim::PRESSURE),
                                100.0 * stress / bulk,
                                fmt_si(bulk, Dim::PRESSURE)
                            ),
                            "this equation of state",
                        )
                        .with_help(format!(
                            "the interface will compress the fluid beyond weak compressibility; raise `sound_speed` to at least {} (c² >= 10 α / (ρ0 h)), or lower the surface tension",
                            fmt_si(c, Dim::VELOCITY)
                        )),
                    );
                }
            }
        }
    }

    /// A background pressure far above a drop's Laplace pressure: the pressure term's zeroth-order
    /// error grows with it, whatever the options. The square oil drop at W/32 (docs/validation.md
    /// §4), `Δp/(α/R)` at 3 ms against `p_b / (α/R)`: 0.29% at 8, 2.3% at 50 (5.2% at worst over
    /// the second half), 8.1% at 200, 13.8% at 400, 25% at 1600 (the linear default `c²ρ0`).
    /// Warned above [`CAPILLARY_PRESSURE_RATIO`] where the interface matters to the flow (its
    /// Laplace pressure at least a tenth of the driving stress; a drop carried at a capillary
    /// number of a thousand does not care).
    fn rule_capillary_background_pressure(&mut self, scene: &Scene) {
        let sp = &scene.space;
        let d = scene.dim();
        let driving = crate::lower::schedule::driving_stress(scene);
        for st in scene.surface_tension.iter().filter(|st| st.alpha > 0.0) {
            let Some(b) = st.b else { continue };
            // The drop: the smallest bounded fill of either phase that lies inside the space.
            let radius = scene
                .fills
                .iter()
                .filter(|f| f.phase == st.a || f.phase == b)
                .filter_map(|f| {
                    let bb = f.shape.bounds();
                    let sides: Vec<f64> = (0..d).map(|a| bb.max[a] - bb.min[a]).collect();
                    let inside = (0..d).all(|a| sides[a].is_finite() && sides[a] < sp.max[a] - sp.min[a]);
                    inside.then(|| 0.5 * sides.iter().copied().fold(f64::INFINITY, f64::min))
                })
                .fold(f64::INFINITY, f64::min);
            if !radius.is_finite() || radius <= 0.0 {
                continue;
            }
            let laplace = (d - 1) as f64 * st.alpha / radius;
            let (pa, pb) = (&scene.phases[st.a], &scene.phases[b]);
            let p = if pa.eos.background_pressure >= pb.eos.background_pressure { pa } else { pb };
            let ratio = p.eos.background_pressure / laplace;
            if ratio <= CAPILLARY_PRESSURE_RATIO || laplace < 0.1 * driving {
                continue;
            }
            let suggested = st.alpha / scene.particles.spacing;
            self.err(
                Diagnostic::warning(
                    Code::HighBackgroundPressure,
                    p.eos_origin,
                    format!(
                        "phase `{}`: background pressure {} is {:.0} times the Laplace pressure {} of the `{}`/`{}` drop (radius about {})",
                        p.name,
                        fmt_si(p.eos.background_pressure, Dim::PRESSURE),
                        ratio,
                        fmt_si(laplace, Dim::PRESSURE),
                        scene.phases[st.a].name,
                        scene.phases[b].name,
                        fmt_si(radius, Dim::LENGTH)
                    ),
                    "this equation of state",
                )
                .with_help(format!(
                    "the pressure term's error grows with the background pressure: a square drop measured 0.3% off its Laplace jump at 8 times, 2-5% at 50, 8% at 200 and 25% at 1600 (the linear default c²ρ0); set `background_pressure` to about α / spacing = {} (above the interface stress α/(4h), well below {} times α/R)",
                    fmt_si(suggested, Dim::PRESSURE),
                    CAPILLARY_PRESSURE_RATIO
                )),
            );
        }
    }

    /// Plots the scene cannot draw as asked: the thermal plots need `thermal`, and the energy budget
    /// of a thermal run does not close (the noise feeds the heat the friction takes).
    fn rule_plots(&mut self, scene: &Scene) {
        for (plot, &span) in scene.output.plots.iter().zip(&scene.output.plot_origins) {
            let (message, help) = match (plot, scene.thermal.is_some()) {
                (Plot::Temperature | Plot::Velocities, false) => (
                    format!("`plot {plot}` needs thermal fluctuations: this scene has no `thermal` block"),
                    "add `thermal { temperature 300 K   seed 1 }`, or drop the plot".to_string(),
                ),
                (Plot::Energy, true) => (
                    "`plot energy` in a thermal scene: the budget does not close".to_string(),
                    "the noise feeds the energy the friction dissipates: the dissipation column is the implicit step's net loss, noise included; `plot temperature` shows the thermal balance".to_string(),
                ),
                _ => continue,
            };
            self.err(Diagnostic::warning(Code::PlotMismatch, span, message, "this plot").with_help(help));
        }
    }

    /// Surface tension on a free surface needs a kernel wide enough for the curvature of the
    /// outermost particles (`KernelKind::min_free_surface_smoothing`).
    fn rule_free_surface_kernel(&mut self, scene: &Scene) {
        let pp = &scene.particles;
        let least = pp.kernel.min_free_surface_smoothing();
        if least.is_some_and(|least| pp.smoothing >= least * (1.0 - 1e-9)) {
            return;
        }
        let help = match least {
            Some(least) => format!(
                "set `smoothing {least:.1}` or more in `particles` (1.5 for a drop cut round from the lattice, which deforms up to 1.4)"
            ),
            None => format!(
                "no smoothing of this kernel was measured to hold such a drop: use `kernel quintic   smoothing {:.1}` in `particles`",
                KernelKind::Quintic.min_free_surface_smoothing().unwrap_or(1.2)
            ),
        };
        for st in scene.surface_tension.iter().filter(|st| st.b.is_none() && st.alpha > 0.0) {
            self.err(
                Diagnostic::warning(
                    Code::NarrowFreeSurfaceKernel,
                    st.origin,
                    format!(
                        "surface tension on the free surface of `{}` with this kernel at smoothing {:.1} (h / spacing): a drop of tens of spacings in radius misreads its curvature and breaks up",
                        scene.phases[st.a].name,
                        pp.smoothing
                    ),
                    "this surface tension",
                )
                .with_label(pp.origin, "this kernel")
                .with_help(help.clone()),
            );
        }
    }

    /// Thermal density fluctuations per particle (`Kernel::thermal_density_deviation`): a run of
    /// many steps samples excursions of several standard deviations, so the tolerance must leave
    /// room for `THERMAL_DENSITY_DEVIATIONS` of them.
    fn rule_thermal_density(&mut self, scene: &Scene, t: &crate::lang::scene::Thermal) {
        use crate::physics::kernels::{Kernel, THERMAL_DENSITY_DEVIATIONS as N};
        let dim = scene.dim();
        let kernel = Kernel::new(scene.particles.kernel, scene.particles.h(), dim);
        let depth = if dim == 2 { scene.particles.thickness } else { 1.0 };
        let kt = crate::lower::timestep::K_B * t.temperature / depth;
        for p in &scene.phases {
            let bulk = p.density * p.eos.sound_speed * p.eos.sound_speed;
            let sigma = kernel.thermal_density_deviation(scene.particles.spacing, kt, bulk);
            let tolerance = scene.run.density_tolerance;
            if N * sigma > tolerance {
                let c = p.eos.sound_speed * N * sigma / tolerance;
                self.err(
                    Diagnostic::warning(
                        Code::ThermalDensityFluctuations,
                        p.eos_origin,
                        format!(
                            "phase `{}`: thermal density fluctuations of {:.2}% per particle reach the density tolerance {}% within seven standard deviations",
                            p.name,
                            100.0 * sigma,
                            100.0 * tolerance
                        ),
                        "this equation of state",
                    )
                    .with_help(format!(
                        "a long run will stop on a healthy fluctuation; raise `sound_speed` to at least {} (the fluctuations fall as 1/c), or set `density_tolerance` to at least {:.1} % in `run`",
                        fmt_si(c, Dim::VELOCITY),
                        100.0 * N * sigma
                    )),
                );
            }
        }
    }

    /// A reference whose parameters disagree with the scene's (width, force, wall speed,
    /// viscosity) measures another flow than the one simulated.
    fn rule_reference_mismatch(&mut self, scene: &Scene) {
        let height = scene.space.max.y - scene.space.min.y;
        let single = scene.phases.len() == 1;
        for r in &scene.references {
            let mut checks: Vec<(&str, f64, f64, Dim)> = Vec::new();
            match r.kind {
                ReferenceKind::Poiseuille { width, force, viscosity } => {
                    checks.push(("width", width, height, Dim::LENGTH));
                    // With open boundaries the flow is driven by their pressure drop, which the
                    // checker cannot state as a force in general: the force is left unchecked.
                    if let Some(g) = scene.body_force.as_constant().filter(|_| scene.openings.is_empty()) {
                        checks.push(("force", force, g.x, Dim::ACCELERATION));
                    }
                    if single {
                        let p = &scene.phases[0];
                        checks.push(("viscosity", viscosity, p.viscosity / p.density, Dim::KINEMATIC_VISCOSITY));
                    }
                }
                ReferenceKind::Couette { width, wall_velocity, viscosity } => {
                    checks.push(("width", width, height, Dim::LENGTH));
                    let top = scene
                        .walls
                        .iter()
                        .filter_map(|w| Some(w.velocity.plus(&w.surface_velocity).as_constant()?.x))
                        .fold(0.0, |a: f64, b| if b.abs() > a.abs() { b } else { a });
                    checks.push(("wall_velocity", wall_velocity, top, Dim::VELOCITY));
                    if single {
                        let p = &scene.phases[0];
                        checks.push(("viscosity", viscosity, p.viscosity / p.density, Dim::KINEMATIC_VISCOSITY));
                    }
                }
                _ => {}
            }
            for (key, given, scene_value, dim) in checks {
                if (given - scene_value).abs() > 1e-9 * given.abs().max(scene_value.abs()) {
                    self.err(
                        Diagnostic::warning(
                            Code::ReferenceMismatch,
                            r.origin,
                            format!(
                                "the reference's `{key}` is {}, but the scene's is {}",
                                fmt_si(given, dim),
                                fmt_si(scene_value, dim)
                            ),
                            "this reference",
                        )
                        .with_help("the reported error would measure a different flow: make them agree (a `let` shared by both helps)"),
                    );
                }
            }
        }
    }
}
