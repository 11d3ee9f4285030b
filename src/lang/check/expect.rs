//! The `expect` block: measures the scene reports, bounds in their units, windows inside the run,
//! codes that exist, stored outputs the run writes, and `quick` overrides of real bindings.

use super::beside;
use super::{choice_help, Cx};
use crate::lang::ast::{self, Cmp, ExpectItem, Expr, ExprKind, QuickItem, Statement, StatementKind};
use crate::lang::diagnostics::{Code, Diagnostic};
use crate::lang::expect::{Bound, Expect, Matches, Measure, Quick, When};
use crate::lang::scene::{Plot, Quantity, ReferenceKind, Scene};
use crate::lang::source::{Sources, Span};
use crate::lang::units::Dim;

impl Cx {
    /// The scenario's `expect` block (at most one), checked against the scene it belongs to.
    pub(super) fn expect(&mut self, sts: &[Statement], scene: &Scene, sources: &Sources) -> Option<Expect> {
        let blocks: Vec<(&Vec<ExpectItem>, Span)> = sts
            .iter()
            .filter_map(|s| match &s.kind {
                StatementKind::Expect(items) => Some((items, s.span)),
                _ => None,
            })
            .collect();
        let (items, origin) = *blocks.first()?;
        for (_, extra) in blocks.iter().skip(1) {
            self.err(
                Diagnostic::error(Code::DuplicateBlock, *extra, "a second `expect` block", "again here")
                    .with_label(origin, "first here")
                    .with_help("merge them: a scenario has one `expect`"),
            );
        }
        let mut e = Expect { bounds: Vec::new(), stops_with: None, matches: Vec::new(), quick: None, origin };
        let mut completes: Option<Span> = None;
        for item in items {
            match item {
                ExpectItem::Bound(b) => e.bounds.extend(self.bound(b, scene, scene.run.until, sources)),
                ExpectItem::Completes(span) => completes = Some(*span),
                ExpectItem::StopsWith { code, span } => {
                    if let Some((_, prev)) = &e.stops_with {
                        let prev = *prev;
                        self.duplicate(*span, prev, "`stops_with` is given twice", "keep one code");
                    } else if let Some(c) = self.code(code) {
                        e.stops_with = Some((c, *span));
                    }
                }
                ExpectItem::Matches(m) => e.matches.extend(self.matches(m, scene, sources)),
                ExpectItem::Quick { items, span } => {
                    if let Some(prev) = e.quick.as_ref().map(|q| q.origin) {
                        self.duplicate(*span, prev, "a second `quick` block", "merge them");
                    } else {
                        e.quick = self.quick(items, *span, scene, sources);
                    }
                }
            }
        }
        if let (Some(c), Some((_, s))) = (completes, &e.stops_with) {
            let s = *s;
            self.err(
                Diagnostic::error(
                    Code::DuplicateSetting,
                    c,
                    "the run cannot both complete and stop with a diagnostic",
                    "completes",
                )
                .with_label(s, "stops with a code")
                .with_help("keep `completes` or `stops_with`, not both"),
            );
        }
        Some(e)
    }

    fn duplicate(&mut self, at: Span, prev: Span, what: &str, help: &str) {
        self.err(
            Diagnostic::error(Code::DuplicateSetting, at, what.to_string(), "again here")
                .with_label(prev, "first here")
                .with_help(help.to_string()),
        );
    }

    fn code(&mut self, code: &ast::Ident) -> Option<String> {
        if Code::ALL.iter().any(|c| c.as_str() == code.name) {
            return Some(code.name.clone());
        }
        let names: Vec<&str> = Code::ALL.iter().map(|c| c.as_str()).filter(|c| c.starts_with("sdpd::run::")).collect();
        self.err(
            Diagnostic::error(
                Code::UnknownCode,
                code.span,
                format!("no diagnostic has the code `{}`", code.name),
                "unknown code",
            )
            .with_help(choice_help(&code.name, &names)),
        );
        None
    }

    /// A bound, in a run that ends at `until`.
    fn bound(&mut self, b: &ast::Bound, scene: &Scene, until: f64, sources: &Sources) -> Option<Bound> {
        let Some(measure) = Measure::from_name(&b.measure.name) else {
            self.err(
                Diagnostic::error(
                    Code::UnknownQuantity,
                    b.measure.span,
                    format!("`expect` cannot measure `{}`", b.measure.name),
                    "unknown measure",
                )
                .with_help(choice_help(&b.measure.name, &Measure::names())),
            );
            return None;
        };
        if let Some(missing) = unavailable(measure, scene) {
            self.err(
                Diagnostic::error(
                    Code::ExpectUnavailable,
                    b.measure.span,
                    format!("this scene does not measure `{}`", measure.name()),
                    "not measured here",
                )
                .with_help(missing),
            );
            return None;
        }
        let want = measure.dim(scene.dim());
        let value = self.scalar(measure.name(), &b.value, want)?;
        if measure.is_count() && value.fract() != 0.0 {
            self.err(
                Diagnostic::error(
                    Code::NotInteger,
                    b.value.span,
                    format!("`{}` is a count, bounded by a whole number", measure.name()),
                    "not a whole number",
                )
                .with_help(format!(
                    "e.g. `{} == 1` is written `{} < 2`",
                    measure.name(),
                    measure.name()
                )),
            );
            return None;
        }
        let when = match &b.window {
            None if measure.needs_window() => {
                self.err(
                    Diagnostic::error(
                        Code::BadWindow,
                        b.span,
                        format!("`{}` is an average over a window", measure.name()),
                        "no window",
                    )
                    .with_help(format!("give one: `{} < 1 % from T`", measure.name())),
                );
                return None;
            }
            None => When::End,
            Some(w) if !measure.has_series() => {
                let span = match w {
                    ast::Window::Always(s) | ast::Window::From { span: s, .. } => *s,
                };
                let series: Vec<&str> = Measure::names()
                    .into_iter()
                    .filter(|n| Measure::from_name(n).is_some_and(|m| m.has_series()))
                    .collect();
                self.err(
                    Diagnostic::error(
                        Code::BadWindow,
                        span,
                        format!("`{}` is measured only at the end of the run", measure.name()),
                        "a window needs a measure taken at every output",
                    )
                    .with_help(format!(
                        "drop the window; the measures taken at every output are {}",
                        super::list(&series)
                    )),
                );
                return None;
            }
            Some(ast::Window::Always(_)) => When::Window { from: 0.0, to: f64::INFINITY },
            Some(ast::Window::From { from, to, span }) => {
                let f = self.non_negative("from", from, Dim::TIME)?;
                let t = match to {
                    Some(t) => self.non_negative("to", t, Dim::TIME)?,
                    None => f64::INFINITY,
                };
                if t < f || f > until * (1.0 + 1e-12) {
                    let why = if t < f {
                        "the window ends before it starts".to_string()
                    } else {
                        format!("the run ends at {until:e} s, before the window starts")
                    };
                    self.err(
                        Diagnostic::error(Code::BadWindow, *span, "this window holds no output".to_string(), why)
                            .with_help("start the window inside the run: `from T1 to T2` with T1 <= T2 <= until"),
                    );
                    return None;
                }
                When::Window { from: f, to: t }
            }
        };
        Some(Bound {
            measure,
            above: matches!(b.cmp, Cmp::Gt | Cmp::Ge),
            inclusive: matches!(b.cmp, Cmp::Le | Cmp::Ge),
            value,
            when,
            text: sources.slice(b.span).split_whitespace().collect::<Vec<_>>().join(" "),
            shown: shown(&b.value, value, want, sources),
            origin: b.span,
        })
    }

    fn matches(&mut self, m: &ast::Matches, scene: &Scene, sources: &Sources) -> Option<Matches> {
        let ast::Matches { file, file_span, rtol, atol, span } = m;
        let (file_span, span) = (*file_span, *span);
        let h5 = file.ends_with(".h5");
        if !h5 && !file.ends_with(".json") {
            self.err(
                Diagnostic::error(
                    Code::BadMatches,
                    file_span,
                    format!("`matches` compares a `.h5` snapshot file or a `.json` report, not `{file}`"),
                    "not .h5 or .json",
                )
                .with_help("give the stored `snapshots.h5` or `report.json` of a run"),
            );
            return None;
        }
        if h5 && !scene.output.snapshot {
            self.err(
                Diagnostic::error(
                    Code::BadMatches,
                    file_span,
                    "`matches` a snapshot file, but the run writes no snapshots",
                    "no `snapshot hdf5` in `output`",
                )
                .with_help("add `snapshot hdf5` to the `output` block, or compare the report (`.json`)"),
            );
            return None;
        }
        let mut tolerance = |key: &str, e: &Option<Expr>| match e {
            Some(e) => self.non_negative(key, e, Dim::NONE),
            None => Some(0.0),
        };
        let (rtol, atol) = (tolerance("rtol", rtol)?, tolerance("atol", atol)?);
        let path = beside(sources, span, file);
        Some(Matches { path, written: file.to_string(), rtol, atol, origin: span })
    }

    fn quick(&mut self, items: &[QuickItem], origin: Span, scene: &Scene, sources: &Sources) -> Option<Quick> {
        let mut q = Quick { overrides: Vec::new(), until: None, bounds: Vec::new(), matches: Vec::new(), origin };
        // The quick run's end first: its bounds' windows must fall inside it.
        for it in items {
            if let QuickItem::Setting(s) = it {
                if s.key.name != "until" {
                    self.err(
                        Diagnostic::error(
                            Code::UnknownSetting,
                            s.key.span,
                            format!("`quick` has no setting `{}`", s.key.name),
                            "unknown setting",
                        )
                        .with_help(
                            "a `quick` block takes `until TIME`, `NAME = VALUE` overrides of `let` bindings and bounds",
                        ),
                    );
                } else if q.until.is_some() {
                    self.duplicate(s.key.span, origin, "`until` is set twice in `quick`", "keep one");
                } else {
                    q.until = self.positive("until", &s.value, Dim::TIME);
                }
            }
        }
        let until = q.until.unwrap_or(scene.run.until);
        for it in items {
            match it {
                QuickItem::Let { name, value } => {
                    let Some(old) = self.env.bindings.get(&name.name).map(|b| b.value.clone()) else {
                        self.err(
                            Diagnostic::error(
                                Code::UnknownSet,
                                name.span,
                                format!("`quick` overrides `{}`, which no `let` binds", name.name),
                                "not a binding",
                            )
                            .with_help("a quick override replaces a `let` binding of the scenario, like `--set`"),
                        );
                        continue;
                    };
                    if let Some(new) = self.field(value) {
                        if new.dim() != old.dim() || std::mem::discriminant(&new) != std::mem::discriminant(&old) {
                            self.err(
                                Diagnostic::error(
                                    Code::DimensionMismatch,
                                    value.span,
                                    format!(
                                        "the quick `{}` is {}, but the scenario binds {}",
                                        name.name,
                                        super::describe(&new),
                                        super::describe(&old)
                                    ),
                                    "the quick value",
                                )
                                .with_help(
                                    "give the quick value in the same form and unit dimension as the scenario's",
                                ),
                            );
                            continue;
                        }
                        q.overrides.push((name.name.clone(), sources.slice(value.span).trim().to_string()));
                    }
                }
                QuickItem::Bound(b) => q.bounds.extend(self.bound(b, scene, until, sources)),
                QuickItem::Matches(m) => q.matches.extend(self.matches(m, scene, sources)),
                QuickItem::Setting(_) => {}
            }
        }
        Some(q)
    }
}

/// Why a scene cannot give `m`, if it cannot.
fn unavailable(m: Measure, scene: &Scene) -> Option<String> {
    let reference = |f: fn(&ReferenceKind) -> bool| scene.references.iter().any(|r| f(&r.kind));
    match m {
        Measure::Error | Measure::MaxError if scene.references.is_empty() => {
            Some("the error is measured against a `reference` block: add one (e.g. `reference poiseuille { ... }`)".into())
        }
        Measure::Error | Measure::MaxError
            if reference(|k| matches!(k, ReferenceKind::Equipartition { .. })) && scene.thermal.is_none() =>
        {
            Some("an `equipartition` reference needs a `thermal` block".into())
        }
        Measure::EnergyDrift if !scene.output.plots.contains(&Plot::Energy) => {
            Some("the energy budget is tracked with `plot energy` in the `output` block".into())
        }
        Measure::TKinRatio | Measure::ExcessKurtosis | Measure::DensityVarianceRatio if scene.thermal.is_none() => {
            Some("the temperature is measured in scenes with a `thermal` block".into())
        }
        Measure::LaplaceRatio
        | Measure::Deformation
        | Measure::RadiusSpread
        | Measure::SpuriousSpeed
        | Measure::Drops
            if scene.surface_tension.is_empty() =>
        {
            Some("the drop is measured in scenes with a `surface_tension`".into())
        }
        Measure::ContactAngleError | Measure::CapHeightError | Measure::CapBaseError
            if !scene.walls.iter().any(|w| !w.contact_angles.is_empty()) =>
        {
            Some("a sessile drop is measured on a wall with a `contact_angle`".into())
        }
        Measure::DropletsLeft | Measure::DropletVolumeChange
            if !scene.openings.iter().any(|o| o.outlet) || !scene.surface_tension.iter().any(|s| s.b.is_some()) =>
        {
            Some("droplets are counted in scenes with an `outlet` and a `surface_tension` between two phases".into())
        }
        Measure::KineticEnergyRatio if !reference(|k| matches!(k, ReferenceKind::Exact { .. })) => {
            Some("the kinetic energy is compared with a `reference exact` velocity field".into())
        }
        Measure::MeanMaxError if !reference(|k| matches!(k, ReferenceKind::Ghia { .. })) => {
            Some("the averaged deviation is measured against a `reference ghia`".into())
        }
        Measure::FluxMismatch | Measure::MeanFluxMismatch
            if scene
                .output
                .profiles
                .iter()
                .filter(|p| matches!(p.quantity, Quantity::Ux | Quantity::Uy | Quantity::Uz))
                .count()
                < 2 =>
        {
            Some(
            "the flux mismatch compares the integrals of two or more velocity profiles: add `profile u.x along y at X` for each section"
                .into(),
            )
        }
        _ => None,
    }
}

/// The unit a bound is written in: `(SI per unit, symbol)`; SI for an expression.
fn shown(e: &Expr, si: f64, dim: Dim, sources: &Sources) -> (f64, String) {
    if let ExprKind::Number { value, unit } = &e.kind {
        if let (Some(first), Some(last), true) = (unit.first(), unit.last(), *value != 0.0) {
            let text = sources.slice(Span::new(first.span.file, first.span.start as usize, last.span.end as usize));
            return (si / value, text.trim().to_string());
        }
    }
    (1.0, if dim.is_none() { String::new() } else { dim.base_units() })
}
