//! `phase` blocks and their equations of state, and the phase names fills and surface tensions use.

use super::*;

impl Cx {
    /// Every phase name (first definition wins), and each phase's checked body where it is valid.
    pub(super) fn phases(&mut self, sts: &[Statement]) -> (Vec<String>, Vec<Option<Phase>>) {
        let mut names = Vec::new();
        let mut out: Vec<Option<Phase>> = Vec::new();
        let mut seen: BTreeMap<String, Span> = BTreeMap::new();
        for st in sts {
            let StatementKind::Phase { name, items } = &st.kind else {
                continue;
            };
            if let Some(prev) = seen.get(&name.name) {
                let prev = *prev;
                self.second_name("phase", name, prev);
                continue;
            }
            seen.insert(name.name.clone(), name.span);
            names.push(name.name.clone());
            let settings: Vec<&Setting> = items
                .iter()
                .filter_map(|i| match i {
                    PhaseItem::Setting(s) => Some(s),
                    _ => None,
                })
                .collect();
            let eos_items: Vec<_> = items
                .iter()
                .filter_map(|i| match i {
                    PhaseItem::Eos { kind, settings, span } => Some((kind, settings, *span)),
                    _ => None,
                })
                .collect();
            let what = format!("phase {}", name.name);
            let b = self.block(&what, settings, &["density", "viscosity", "body_force"]);
            let density = match b.get("density") {
                Some(s) => self.positive("density", &s.value, Dim::DENSITY),
                None => {
                    self.missing(st.span, &what, "density", Some(Dim::DENSITY));
                    None
                }
            };
            let viscosity = match b.get("viscosity") {
                Some(s) => self.positive("viscosity", &s.value, Dim::VISCOSITY),
                None => {
                    self.missing(st.span, &what, "viscosity", Some(Dim::VISCOSITY));
                    None
                }
            };
            let body_force = match b.get("body_force") {
                Some(s) => {
                    self.vector_field("body_force", &s.value, Dim::ACCELERATION, &[Var::X, Var::Y, Var::Z, Var::T])
                }
                None => Some(VectorField::default()),
            };
            for extra in eos_items.iter().skip(1) {
                self.err(
                    Diagnostic::error(
                        Code::DuplicateSetting,
                        extra.2,
                        format!("`{what}` has two equations of state"),
                        "second `eos`",
                    )
                    .with_label(eos_items[0].2, "first `eos`")
                    .with_help("keep one"),
                );
            }
            let eos_origin = eos_items.first().map(|e| e.2).unwrap_or(st.span);
            let eos = match eos_items.first() {
                Some((kind, settings, span)) => self.eos(kind, settings, *span, density),
                None => {
                    self.err(
                        Diagnostic::error(
                            Code::MissingSetting,
                            st.span,
                            format!("`{what}` needs an equation of state"),
                            "no `eos` here",
                        )
                        .with_help(
                            "add `eos linear { sound_speed 2.5e-4 m/s }` (about ten times the fastest flow speed)",
                        ),
                    );
                    None
                }
            };
            out.push(match (density, viscosity, body_force, eos) {
                (Some(density), Some(viscosity), Some(body_force), Some(eos)) => Some(Phase {
                    name: name.name.clone(),
                    density,
                    viscosity,
                    eos,
                    eos_origin,
                    body_force,
                    origin: st.span,
                }),
                _ => None,
            });
        }
        (names, out)
    }

    pub(super) fn eos(&mut self, kind: &Ident, settings: &[Setting], span: Span, _density: Option<f64>) -> Option<Eos> {
        let k = self.word(
            "eos",
            &Expr { kind: ExprKind::Name(kind.clone()), span: kind.span },
            &["linear", "tait"],
            Code::UnknownChoice,
        )?;
        let keys: &[&'static str] = if k == 0 {
            &["sound_speed", "background_pressure"]
        } else {
            &["sound_speed", "background_pressure", "gamma"]
        };
        let what = if k == 0 { "eos linear" } else { "eos tait" };
        let b = self.block(what, settings, keys);
        let c = match b.get("sound_speed") {
            Some(s) => self.positive("sound_speed", &s.value, Dim::VELOCITY),
            None => {
                self.missing(span, what, "sound_speed", Some(Dim::VELOCITY));
                None
            }
        };
        let gamma = match b.get("gamma") {
            Some(s) => self.positive("gamma", &s.value, Dim::NONE),
            None => Some(7.0),
        };
        let pb = match b.get("background_pressure") {
            Some(s) => self.scalar("background_pressure", &s.value, Dim::PRESSURE).map(Some),
            None => Some(None),
        };
        let (c, gamma, pb) = (c?, gamma?, pb?);
        Some(if k == 0 {
            Eos {
                kind: EosKind::Linear,
                sound_speed: c,
                // The default, one background pressure for the whole scene, is set once every phase
                // is known (`common_background_pressure`); NaN marks it until then.
                background_pressure: pb.unwrap_or(f64::NAN),
            }
        } else {
            Eos { kind: EosKind::Tait { gamma }, sound_speed: c, background_pressure: pb.unwrap_or(0.0) }
        })
    }

    pub(super) fn phase_id(&mut self, id: &Ident, names: &[&str]) -> Option<PhaseId> {
        if let Some(i) = names.iter().position(|n| *n == id.name) {
            return Some(i);
        }
        self.err(
            Diagnostic::error(
                Code::UnknownPhase,
                id.span,
                format!("unknown phase `{}`", id.name),
                "not a phase of this scenario",
            )
            .with_help(suggest(&id.name, names.iter().copied())),
        );
        None
    }
}
