//! The `thermal` and `run` blocks: temperature and seed, end time, step, integrator, density
//! method and the long-run options (unset: the lowering's rules decide), `stop_if`.

use super::*;

impl Cx {
    pub(super) fn thermal(&mut self, st: &Statement) -> Option<Thermal> {
        let StatementKind::Thermal(settings) = &st.kind else {
            return None;
        };
        let b = self.block("thermal", settings, &["temperature", "seed"]);
        let t = match b.get("temperature") {
            Some(s) => self.positive("temperature", &s.value, Dim::TEMPERATURE),
            None => {
                self.missing(st.span, "thermal", "temperature", Some(Dim::TEMPERATURE));
                None
            }
        };
        let seed = match b.get("seed") {
            Some(s) => self.count("seed", &s.value, 0),
            None => Some(0),
        };
        Some(Thermal { temperature: t?, seed: seed?, origin: st.span })
    }

    pub(super) fn run(&mut self, st: &Statement) -> Option<Run> {
        let StatementKind::Run(items) = &st.kind else {
            return None;
        };
        let settings = items.iter().filter_map(|i| match i {
            RunItem::Setting(s) => Some(s),
            _ => None,
        });
        let b = self.block(
            "run",
            settings,
            &[
                "until",
                "time_step",
                "integrator",
                "density",
                "density_tolerance",
                "pressure",
                "transport_velocity",
                "viscous_operator",
                "no_slip",
            ],
        );
        let until = match b.get("until") {
            Some(s) => self.positive("until", &s.value, Dim::TIME),
            None => {
                self.missing(st.span, "run", "until", Some(Dim::TIME));
                None
            }
        };
        let mut time_step = match b.get("time_step") {
            Some(s) => match &s.value.kind {
                ExprKind::Name(id) if id.name == "auto" => Some(TimeStep::Auto),
                ExprKind::Name(id) if !self.env.bindings.contains_key(&id.name) => {
                    self.err(
                        Diagnostic::error(
                            Code::UnknownChoice,
                            id.span,
                            format!("unknown time_step `{}`", id.name),
                            "not `auto` or a time",
                        )
                        .with_help("write `time_step auto` or `time_step fixed 1e-5 s`"),
                    );
                    None
                }
                _ => self.positive("time_step", &s.value, Dim::TIME).map(|v| TimeStep::Fixed(v, s.value.span)),
            },
            None => Some(TimeStep::Auto),
        };
        let mut stop_if = Vec::new();
        for it in items {
            match it {
                RunItem::FixedStep { value, span } => {
                    if b.get("time_step").is_some() {
                        self.err(
                            Diagnostic::error(
                                Code::DuplicateSetting,
                                *span,
                                "`time_step` is set twice in `run`",
                                "set again here",
                            )
                            .with_help("keep one of them"),
                        );
                    }
                    time_step = self.positive("time_step", value, Dim::TIME).map(|v| TimeStep::Fixed(v, value.span));
                }
                RunItem::StopIf { quantity, cmp, value, span } => {
                    let Some(q) = STOP_QUANTITIES.iter().find(|q| **q == quantity.name) else {
                        self.err(
                            Diagnostic::error(
                                Code::UnknownQuantity,
                                quantity.span,
                                format!("`stop_if` cannot watch `{}`", quantity.name),
                                "unknown quantity",
                            )
                            .with_help(choice_help(&quantity.name, STOP_QUANTITIES)),
                        );
                        continue;
                    };
                    let want = match *q {
                        "kinetic_energy" => Dim::ENERGY,
                        "max_speed" => Dim::VELOCITY,
                        _ => Dim::NONE,
                    };
                    if let Some(v) = self.scalar(q, value, want) {
                        stop_if.push(StopIf {
                            quantity: q.to_string(),
                            above: matches!(cmp, Cmp::Gt | Cmp::Ge),
                            value: v,
                            origin: *span,
                        });
                    }
                }
                RunItem::Setting(_) => {}
            }
        }
        let set = self.integrator.take();
        let integrator = match set.as_ref().or(b.get("integrator").map(|s| &s.value)) {
            Some(value) => self.word("integrator", value, Integrator::NAMES, Code::UnknownChoice).map(|i| {
                if i == 0 {
                    Integrator::Verlet
                } else {
                    Integrator::Splitting
                }
            }),
            None => Some(Integrator::Verlet),
        };
        let density = match b.get("density") {
            Some(s) => self.word("density", &s.value, &["summation", "continuity"], Code::UnknownChoice).map(|i| {
                if i == 0 {
                    DensityMethod::Summation
                } else {
                    DensityMethod::Continuity
                }
            }),
            None => Some(DensityMethod::Summation),
        };
        let pressure = match b.get("pressure") {
            Some(s) => self.word("pressure", &s.value, PressureMethod::NAMES, Code::UnknownChoice).map(|i| {
                if i == 0 {
                    PressureMethod::Eos
                } else {
                    PressureMethod::Edac
                }
            }),
            None => Some(PressureMethod::Eos),
        };
        if let (Some(PressureMethod::Edac), Some(DensityMethod::Continuity), Some(p), Some(d)) =
            (pressure, density, b.get("pressure"), b.get("density"))
        {
            self.err(
                Diagnostic::error(
                    Code::IncompatibleSettings,
                    p.value.span,
                    "`pressure edac` evolves the pressure itself; the density only gives volumes, by summation",
                    "evolved pressure",
                )
                .with_label(d.value.span, "a second evolved density")
                .with_help("remove `density continuity`"),
            );
        }
        let tol = match b.get("density_tolerance") {
            Some(s) => self.positive("density_tolerance", &s.value, Dim::NONE),
            None => Some(0.05),
        };
        let transport_velocity = self.explicit(&b, "transport_velocity", ["off", "on"]);
        let renormalised_viscosity = self.explicit(&b, "viscous_operator", ["standard", "renormalised"]);
        let linear_no_slip = self.explicit(&b, "no_slip", ["adami", "linear"]);
        Some(Run {
            until: until?,
            time_step: time_step?,
            integrator: integrator?,
            density: density?,
            pressure: pressure?,
            pressure_origin: b.get("pressure").map(|s| s.value.span),
            density_tolerance: tol?,
            transport_velocity: transport_velocity?,
            renormalised_viscosity: renormalised_viscosity?,
            linear_no_slip: linear_no_slip?,
            stop_if,
            origin: st.span,
        })
    }
}
