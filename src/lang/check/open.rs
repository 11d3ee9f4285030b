//! `inlet` and `outlet` blocks: open boundaries on faces of the space's box.

use super::*;

/// The words `velocity` takes besides a field.
const PROFILES: &[&str] = &["parabolic", "uniform"];

impl Cx {
    /// One `inlet NAME { ... }` or `outlet NAME { ... }`.
    pub(super) fn opening(
        &mut self,
        outlet: bool,
        name: &Ident,
        items: &[WallItem],
        span: Span,
        space: Option<&Space>,
        phase_names: &[&str],
    ) -> Option<Opening> {
        let word = if outlet { "outlet" } else { "inlet" };
        let what = format!("{word} {}", name.name);
        let keys: &[&'static str] = if outlet {
            &["pressure", "non_reflecting"]
        } else {
            &["phase", "velocity", "mean_speed", "flow_rate", "pressure", "ramp"]
        };
        // Openings share a wall's entries in the grammar; an angle belongs to the wall it meets.
        for item in items {
            if let WallItem::ContactAngle { span, .. } = item {
                self.err(
                    Diagnostic::error(Code::ContactAngle, *span, format!("`{what}` has a contact angle"), "not a wall")
                        .with_help("a contact angle belongs to the wall the interface meets: `wall chip { ...   contact_angle water oil 60 deg }`"),
                );
            }
        }
        let (shape, shape_span, b) = self.region(&what, items, span, keys)?;
        let sp = space?;
        // The face: a half-space beyond a face of the box, on an axis that is not periodic.
        let face = match shape {
            Shape::HalfSpace { axis, below, at } if axis < sp.dim && !sp.periodic[axis] => {
                let (lo, hi) = (sp.min[axis], sp.max[axis]);
                let tol = 1e-9 * (hi - lo);
                if below && (at - lo).abs() <= tol {
                    Some((axis, 1.0, lo))
                } else if !below && (at - hi).abs() <= tol {
                    Some((axis, -1.0, hi))
                } else {
                    None
                }
            }
            _ => None,
        };
        let Some((axis, inward, plane)) = face else {
            let periodic = matches!(shape, Shape::HalfSpace { axis, .. } if axis < sp.dim && sp.periodic[axis]);
            self.err(
                Diagnostic::error(
                    Code::OpenBoundary,
                    shape_span,
                    if periodic {
                        format!("`{what}` opens an axis that the space makes periodic")
                    } else {
                        format!("`{what}` must be the half-space beyond a face of the space's box")
                    },
                    "not beyond a face",
                )
                .with_label(sp.origin, "the space")
                .with_help({
                    let a = axis_of(&shape).unwrap_or(0);
                    format!(
                        "its particles fill a buffer outside the box: write `below {x} = {lo}` or `above {x} = {hi}` on an axis that is not periodic, and close the rest of that face with walls",
                        x = AXES[a],
                        lo = fmt_si(sp.min[a], Dim::LENGTH),
                        hi = fmt_si(sp.max[a], Dim::LENGTH),
                    )
                }),
            );
            return None;
        };
        let vars = [Var::X, Var::Y, Var::Z, Var::T];
        let pressure = match b.get("pressure") {
            Some(s) => Some(self.scalar_field("pressure", &s.value, Dim::PRESSURE, &vars)?),
            None => None,
        };
        let non_reflecting = match b.get("non_reflecting") {
            Some(s) => {
                let on = self.word("non_reflecting", &s.value, &["off", "on"], Code::UnknownChoice)? == 1;
                if on && pressure.is_none() {
                    self.err(
                        Diagnostic::error(
                            Code::MissingSetting,
                            s.key.span,
                            format!("`non_reflecting` adjusts a prescribed pressure, and `{what}` prescribes none"),
                            "no pressure to adjust",
                        )
                        .with_help("add `pressure 0 Pa` (above the background pressure)"),
                    );
                    return None;
                }
                on
            }
            None => false,
        };
        let mut phase = None;
        let mut velocity = None;
        let ramp = match b.get("ramp") {
            Some(s) => self.positive("ramp", &s.value, Dim::TIME)?,
            None => 0.0,
        };
        if !outlet {
            match b.get("phase") {
                Some(s) => match &s.value.kind {
                    ExprKind::Name(id) => phase = Some(self.phase_id(id, phase_names)?),
                    _ => {
                        self.err(
                            Diagnostic::error(Code::WrongKind, s.value.span, "`phase` names a phase", "not a name")
                                .with_help("write e.g. `phase water`"),
                        );
                        return None;
                    }
                },
                None => {
                    self.missing(span, &what, "phase", None);
                    return None;
                }
            }
            velocity = self.inlet_velocity(&what, &b)?;
            match (&velocity, &pressure, b.get("pressure")) {
                (Some(_), Some(_), Some(p)) => {
                    self.err(
                        Diagnostic::error(
                            Code::IncompatibleSettings,
                            p.key.span,
                            format!("`{what}` prescribes both its velocity and its pressure"),
                            "and the pressure",
                        )
                        .with_label(b.get("velocity").map_or(span, |v| v.key.span), "the velocity")
                        .with_help("an inlet prescribes one: its velocity (the pressure follows the fluid's) or its pressure (the velocity follows the fluid's)"),
                    );
                    return None;
                }
                (None, None, _) => {
                    self.err(
                        Diagnostic::error(
                            Code::MissingSetting,
                            span,
                            format!("`{what}` needs a `velocity` or a `pressure`"),
                            "neither here",
                        )
                        .with_help("add e.g. `velocity parabolic   mean_speed 1 mm/s` or `pressure 10 Pa`"),
                    );
                    return None;
                }
                _ => {}
            }
        }
        if let (Some(s), None) = (b.get("ramp"), &velocity) {
            self.err(
                Diagnostic::error(
                    Code::IncompatibleSettings,
                    s.key.span,
                    format!("`ramp` raises a prescribed velocity, and `{what}` prescribes none"),
                    "nothing to ramp",
                )
                .with_help("remove `ramp`, or prescribe the inlet's `velocity`"),
            );
            return None;
        }
        Some(Opening {
            name: name.name.clone(),
            outlet,
            axis,
            inward,
            plane,
            phase,
            velocity,
            ramp,
            non_reflecting,
            pressure,
            origin: span,
        })
    }

    /// An inlet's `velocity`: a field, or a profile word with `mean_speed` or `flow_rate`.
    fn inlet_velocity(&mut self, what: &str, b: &Block<'_>) -> Option<Option<InletVelocity>> {
        let rate_keys = [b.get("mean_speed"), b.get("flow_rate")];
        let Some(v) = b.get("velocity") else {
            if let Some(s) = rate_keys.iter().flatten().next() {
                self.err(
                    Diagnostic::error(
                        Code::MissingSetting,
                        s.key.span,
                        format!("`{}` sizes a profile, and `{what}` has no `velocity` word", s.key.name),
                        "no profile to size",
                    )
                    .with_help("add `velocity parabolic` or `velocity uniform`"),
                );
                return None;
            }
            return Some(None);
        };
        let word = match &v.value.kind {
            ExprKind::Name(id) if PROFILES.contains(&id.name.as_str()) => Some(id.name == "parabolic"),
            _ => None,
        };
        let Some(parabolic) = word else {
            if let Some(s) = rate_keys.iter().flatten().next() {
                self.err(
                    Diagnostic::error(
                        Code::IncompatibleSettings,
                        s.key.span,
                        format!("`{}` sizes a profile word, and this velocity is a field", s.key.name),
                        "nothing to size",
                    )
                    .with_label(v.value.span, "a field")
                    .with_help("give the field its own size, or write `velocity parabolic` with this rate"),
                );
                return None;
            }
            let f = self.vector_field("velocity", &v.value, Dim::VELOCITY, &[Var::X, Var::Y, Var::Z, Var::T])?;
            return Some(Some(InletVelocity::Field(f)));
        };
        let rate = match rate_keys {
            [Some(m), None] => Rate::MeanSpeed(self.positive("mean_speed", &m.value, Dim::VELOCITY)?),
            [None, Some(q)] => {
                let volume_rate = Dim::VELOCITY * Dim::LENGTH * Dim::LENGTH;
                let depth_rate = Dim::VELOCITY * Dim::LENGTH;
                match self.eval(&q.value)? {
                    Value::Scalar(x, d) if d == volume_rate && x > 0.0 => Rate::FlowRate(x),
                    Value::Scalar(x, d) if d == depth_rate && x > 0.0 && self.dim == 2 => Rate::FlowRatePerDepth(x),
                    _ => {
                        self.positive("flow_rate", &q.value, volume_rate)?;
                        return None;
                    }
                }
            }
            [Some(_), Some(q)] => {
                self.err(
                    Diagnostic::error(
                        Code::IncompatibleSettings,
                        q.key.span,
                        format!("`{what}` gives both `mean_speed` and `flow_rate`"),
                        "one too many",
                    )
                    .with_help("keep one of them"),
                );
                return None;
            }
            [None, None] => {
                self.err(
                    Diagnostic::error(
                        Code::MissingSetting,
                        v.value.span,
                        format!("`velocity {}` needs its size", if parabolic { "parabolic" } else { "uniform" }),
                        "of what size?",
                    )
                    .with_help("add `mean_speed 1 mm/s` or `flow_rate 1 uL/min`-style `flow_rate 1e-11 m^3/s`"),
                );
                return None;
            }
        };
        Some(Some(InletVelocity::Profile { parabolic, rate }))
    }
}

impl Cx {
    /// What open boundaries do not go with: thermal noise (the buffers have no fluctuations to
    /// balance) and the implicit dissipative step (it holds the buffer's velocities as walls').
    pub(super) fn rule_open_boundaries(&mut self, scene: &Scene) {
        let Some(first) = scene.openings.first() else { return };
        if let Some(t) = &scene.thermal {
            self.err(
                Diagnostic::error(
                    Code::IncompatibleSettings,
                    first.origin,
                    "open boundaries with thermal noise: the buffers' particles carry no fluctuations",
                    "an open boundary",
                )
                .with_label(t.origin, "thermal noise")
                .with_help("close the scene (walls, periodic axes), or remove the `thermal` block"),
            );
        }
        // An inlet that starts at full speed into fluid at rest sends a pressure jump ρ c Δu down
        // the channel (the water hammer): the fluid compresses by Δu / c at once.
        for o in scene.openings.iter().filter(|o| o.ramp == 0.0 && o.velocity.is_some()) {
            let u = scene.inlet_speed_of(o);
            let Some(p) = o.phase.map(|p| &scene.phases[p]) else { continue };
            let c = p.eos.sound_speed;
            if u > 0.01 * c * (1.0 + 1e-9) {
                self.err(
                    Diagnostic::warning(
                        Code::LowSoundSpeed,
                        o.origin,
                        format!(
                            "`{}` starts at {} into the fluid: the pressure jump ρ0 c u compresses it by u / c = {:.1}% at once",
                            o.name,
                            fmt_si(u, Dim::VELOCITY),
                            100.0 * u / c
                        ),
                        "an impulsive start",
                    )
                    .with_label(p.eos_origin, "the sound speed")
                    .with_help(format!(
                        "add `ramp T` to the inlet (its velocity rises smoothly from zero over T, a few times the acoustic time w / c = {}), or raise `sound_speed` to at least {}",
                        fmt_si(
                            (0..scene.dim()).filter(|&a| a != o.axis).map(|a| scene.space.max[a] - scene.space.min[a]).fold(f64::INFINITY, f64::min) / c,
                            Dim::TIME
                        ),
                        fmt_si(100.0 * u, Dim::VELOCITY)
                    )),
                );
            }
        }
        if scene.run.integrator == Integrator::Splitting {
            self.err(
                Diagnostic::error(
                    Code::IncompatibleSettings,
                    first.origin,
                    "open boundaries with `integrator splitting`: its implicit viscous step does not take the buffers in yet",
                    "an open boundary",
                )
                .with_label(scene.run.origin, "the run")
                .with_help("use `integrator verlet` (the default)"),
            );
        }
    }
}

/// The axis of a half-space.
fn axis_of(s: &Shape) -> Option<usize> {
    match s {
        Shape::HalfSpace { axis, .. } => Some(*axis),
        _ => None,
    }
}
