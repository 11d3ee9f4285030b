//! The `output` block (cadence, snapshots, profiles, probes, plots), its quantities, and
//! `reference` blocks with the exact solutions they name.

use super::*;

impl Cx {
    pub(super) fn quantity(&mut self, q: &QuantityPath) -> Option<Quantity> {
        let found = Quantity::from_name(&q.text);
        let axis_ok = !(self.dim == 2 && found == Some(Quantity::Uz));
        if let (Some(found), true) = (found, axis_ok) {
            return Some(found);
        }
        let help =
            if !axis_ok { "a 2d space has no z velocity".to_string() } else { choice_help(&q.text, Quantity::NAMES) };
        self.err(
            Diagnostic::error(
                Code::UnknownQuantity,
                q.span,
                format!("sdpd does not measure `{}`", q.text),
                "unknown quantity",
            )
            .with_help(help),
        );
        None
    }

    pub(super) fn output(&mut self, st: &Statement, until: f64) -> Option<Output> {
        let StatementKind::Output(items) = &st.kind else {
            return None;
        };
        let settings = items.iter().filter_map(|i| match i {
            OutputItem::Setting(s) => Some(s),
            _ => None,
        });
        let b = self.block("output", settings, &["every", "snapshot"]);
        let every = match b.get("every") {
            Some(s) => self.positive("every", &s.value, Dim::TIME),
            None => Some(until / 20.0),
        };
        let snapshot = match b.get("snapshot") {
            Some(s) => self.word("snapshot", &s.value, &["hdf5", "none"], Code::UnknownChoice).map(|i| i == 0),
            None => Some(false),
        };
        let mut out =
            Output { every: every.unwrap_or(until), snapshot: snapshot.unwrap_or(false), ..Output::default() };
        for it in items {
            match it {
                OutputItem::Report(_) => out.report = true,
                OutputItem::Plot(what, by) => {
                    let e = Expr { kind: ExprKind::Name(what.clone()), span: what.span };
                    let by = by.as_ref().map(|q| (q.span, self.quantity(q)));
                    if let Some(i) = self.word("plot", &e, Plot::NAMES, Code::UnknownChoice) {
                        let plot = match (i, by) {
                            (0, None) => Some(Plot::Profile),
                            (1, None) => Some(Plot::Error),
                            (2, None) => Some(Plot::Particles(None)),
                            (3, None) => Some(Plot::Energy),
                            (4, None) => Some(Plot::Temperature),
                            (_, None) => Some(Plot::Velocities),
                            (2, Some((_, q))) => q.map(|q| Plot::Particles(Some(q))),
                            (_, Some((span, _))) => {
                                self.err(
                                    Diagnostic::error(
                                        Code::UnknownSetting,
                                        span,
                                        format!("`plot {}` takes no `by`", Plot::NAMES[i]),
                                        "only `plot particles` is coloured by a quantity",
                                    )
                                    .with_help("write `plot particles by p`, or drop `by ...`"),
                                );
                                None
                            }
                        };
                        if let Some(plot) = plot {
                            if !out.plots.contains(&plot) {
                                out.plots.push(plot);
                                out.plot_origins.push(what.span);
                            }
                        }
                    }
                }
                OutputItem::Profile { quantity, along, at, bins, span } => {
                    let q = self.quantity(quantity);
                    let a = self.axis_ok(along);
                    let at = at.as_ref().map(|e| self.scalar("at", e, Dim::LENGTH));
                    let bins = bins.as_ref().map(|e| self.count("bins", e, 1).map(|n| n.min(1_000_000) as u32));
                    if let (Some(q), true, Some(at), Some(bins)) =
                        (q, a, at.map_or(Some(None), |v| v.map(Some)), bins.map_or(Some(None), |v| v.map(Some)))
                    {
                        out.profiles.push(Profile { quantity: q, along: along.index, at, bins, origin: *span });
                    }
                }
                OutputItem::Probe { quantity, at, span } => {
                    let q = self.quantity(quantity);
                    let p = self.vector("probe", at, Dim::LENGTH);
                    if let (Some(q), Some(p)) = (q, p) {
                        out.probes.push(Probe { quantity: q, at: p, origin: *span });
                    }
                }
                OutputItem::Setting(_) => {}
            }
        }
        if every.is_none() || snapshot.is_none() {
            return None;
        }
        Some(out)
    }

    pub(super) fn reference(&mut self, kind: &Ident, settings: &[Setting], span: Span) -> Option<Reference> {
        let k = self.word(
            "reference",
            &Expr { kind: ExprKind::Name(kind.clone()), span: kind.span },
            ReferenceKind::NAMES,
            Code::UnknownChoice,
        )?;
        let name = ReferenceKind::NAMES[k];
        if name == "exact" {
            return self.exact_reference(settings, span);
        }
        if name == "ghia" {
            return self.ghia_reference(settings, span);
        }
        let keys: &[(&'static str, Dim)] = match name {
            "poiseuille" => {
                &[("width", Dim::LENGTH), ("force", Dim::ACCELERATION), ("viscosity", Dim::KINEMATIC_VISCOSITY)]
            }
            "couette" => {
                &[("width", Dim::LENGTH), ("wall_velocity", Dim::VELOCITY), ("viscosity", Dim::KINEMATIC_VISCOSITY)]
            }
            "two_layer_couette" => &[
                ("width", Dim::LENGTH),
                ("interface", Dim::LENGTH),
                ("wall_velocity", Dim::VELOCITY),
                ("viscosity_lower", Dim::VISCOSITY),
                ("viscosity_upper", Dim::VISCOSITY),
            ],
            "two_layer_poiseuille" => &[
                ("width", Dim::LENGTH),
                ("interface", Dim::LENGTH),
                ("force", Dim::ACCELERATION),
                ("density", Dim::DENSITY),
                ("viscosity_lower", Dim::VISCOSITY),
                ("viscosity_upper", Dim::VISCOSITY),
            ],
            "laplace" => &[("radius", Dim::LENGTH), ("surface_tension", Dim::SURFACE_TENSION)],
            _ => &[("temperature", Dim::TEMPERATURE)],
        };
        let names: Vec<&'static str> = keys.iter().map(|k| k.0).collect();
        let what = format!("reference {name}");
        let b = self.block(&what, settings, &names);
        let mut vals = Vec::new();
        for (key, dim) in keys {
            vals.push(match b.get(key) {
                // A channel speed may point either way; every other parameter is a magnitude.
                Some(s) if *key == "wall_velocity" || *key == "force" => self.scalar(key, &s.value, *dim),
                Some(s) => self.positive(key, &s.value, *dim),
                None => {
                    self.missing(span, &what, key, Some(*dim));
                    None
                }
            });
        }
        let v: Vec<f64> = vals.into_iter().collect::<Option<_>>()?;
        let kind = match name {
            "poiseuille" => ReferenceKind::Poiseuille { width: v[0], force: v[1], viscosity: v[2] },
            "couette" => ReferenceKind::Couette { width: v[0], wall_velocity: v[1], viscosity: v[2] },
            "two_layer_couette" => ReferenceKind::TwoLayerCouette {
                width: v[0],
                interface: v[1],
                wall_velocity: v[2],
                viscosity_lower: v[3],
                viscosity_upper: v[4],
            },
            "two_layer_poiseuille" => ReferenceKind::TwoLayerPoiseuille {
                width: v[0],
                interface: v[1],
                force: v[2],
                density: v[3],
                viscosity_lower: v[4],
                viscosity_upper: v[5],
            },
            "laplace" => ReferenceKind::Laplace { radius: v[0], surface_tension: v[1] },
            _ => ReferenceKind::Equipartition { temperature: v[0] },
        };
        Some(Reference { kind, origin: span })
    }

    /// `reference ghia { reynolds RE  lid_speed U  size L }`: Ghia et al.'s cavity tables.
    fn ghia_reference(&mut self, settings: &[Setting], span: Span) -> Option<Reference> {
        let what = "reference ghia";
        let b = self.block(what, settings, &["reynolds", "lid_speed", "size"]);
        let get = |cx: &mut Self, key: &str, dim: Dim| match b.get(key) {
            Some(s) => cx.positive(key, &s.value, dim).map(|v| (v, s.value.span)),
            None => {
                cx.missing(span, what, key, Some(dim));
                None
            }
        };
        let re = get(self, "reynolds", Dim::NONE);
        let lid_speed = get(self, "lid_speed", Dim::VELOCITY);
        let size = get(self, "size", Dim::LENGTH);
        let (re, re_span) = re?;
        if !crate::physics::reference::GHIA_REYNOLDS.contains(&re) {
            self.err(
                Diagnostic::error(
                    Code::UnknownChoice,
                    re_span,
                    format!("sdpd carries Ghia et al.'s tables for Re 100, 400 and 1000, not {re}"),
                    "no table",
                )
                .with_help("write `reynolds 100`, `400` or `1000`, with the lid speed and size that make it so"),
            );
            return None;
        }
        let kind = ReferenceKind::Ghia { reynolds: re, lid_speed: lid_speed?.0, size: size?.0 };
        Some(Reference { kind, origin: span })
    }

    /// `reference exact { velocity FIELD  [scale SPEED] }`: a velocity field of `x y z t`.
    fn exact_reference(&mut self, settings: &[Setting], span: Span) -> Option<Reference> {
        let what = "reference exact";
        let b = self.block(what, settings, &["velocity", "scale"]);
        let all = [Var::X, Var::Y, Var::Z, Var::T];
        let velocity = match b.get("velocity") {
            Some(s) => self.vector_field("velocity", &s.value, Dim::VELOCITY, &all),
            None => {
                self.missing(span, what, "velocity", Some(Dim::VELOCITY));
                None
            }
        };
        let scale = match b.get("scale") {
            Some(s) => Some(self.positive("scale", &s.value, Dim::VELOCITY)?),
            None => None,
        };
        // Without a scale the checker sets the peak once it knows the space and the run.
        let kind =
            ReferenceKind::Exact { velocity: velocity?, peak: scale.unwrap_or(f64::NAN), scaled: scale.is_some() };
        Some(Reference { kind, origin: span })
    }
}
