//! AST → checked [`Scene`]: names, units and dimensions, defaults, and the cross-field rules a user
//! would otherwise discover only as a blown-up run. Every independent mistake is collected; the
//! check fails once, with all of them.

mod eval;
mod expect;

use crate::geometry::{Aabb, Shape};
use crate::lang::ast::*;
use crate::lang::diagnostics::{closest, suggest, Code, Diagnostic, Severity};
use crate::lang::scene::*;
use crate::lang::source::{Sources, Span};
use crate::lang::units::Dim;
use eval::{Binding, Env, Value};
use glam::{DVec2, DVec3};
use std::collections::BTreeMap;
use std::sync::Arc;

/// A `--set NAME=VALUE` override, already parsed.
#[derive(Clone, Debug)]
pub struct Override {
    /// The binding it replaces.
    pub name: String,
    /// The new value.
    pub value: Expr,
}

/// Checks an AST. On success returns the scene and any warnings; on failure every diagnostic found
/// (warnings included).
pub fn check(
    ast: &Ast,
    sources: Arc<Sources>,
    overrides: &[Override],
) -> Result<(Scene, Vec<Diagnostic>), Vec<Diagnostic>> {
    let mut cx = Cx { env: Env::default(), diags: Vec::new(), dim: 2, integrator: None };
    let scene = cx.scenario(ast, sources, overrides);
    let has_errors = cx.diags.iter().any(|d| d.severity == Severity::Error);
    match scene {
        Some(s) if !has_errors => Ok((s, cx.diags)),
        _ => Err(cx.diags),
    }
}

struct Cx {
    env: Env,
    diags: Vec<Diagnostic>,
    dim: usize,
    /// `--set integrator=...` in a scenario without `let integrator`: the run's integrator, so
    /// that a sweep can compare integrators on any file.
    integrator: Option<Expr>,
}

/// A block's settings by key, after unknown and duplicate keys were reported.
struct Block<'a> {
    map: BTreeMap<&'static str, &'a Setting>,
}

impl<'a> Block<'a> {
    fn get(&self, key: &str) -> Option<&'a Setting> {
        self.map.get(key).copied()
    }
}

fn example(d: Dim) -> Option<&'static str> {
    Some(match d {
        Dim::LENGTH => "25 um",
        Dim::VELOCITY => "2.5e-5 m/s",
        Dim::ACCELERATION => "2e-4 m/s^2",
        Dim::DENSITY => "1000 kg/m^3",
        Dim::PRESSURE => "100 Pa",
        Dim::VISCOSITY => "1e-3 Pa*s",
        Dim::KINEMATIC_VISCOSITY => "1e-6 m^2/s",
        Dim::SURFACE_TENSION => "1e-9 N/m",
        Dim::TIME => "0.5 s",
        Dim::TEMPERATURE => "300 K",
        Dim::NONE => "1.0",
        _ => return None,
    })
}

const AXES: [&str; 3] = ["x", "y", "z"];
/// Most wall layers accepted: the support of the widest kernel at the largest smoothing is 12 spacings.
const MAX_LAYERS: u64 = 16;

/// The name that stands for empty space in `surface_tension PHASE empty α`.
pub const EMPTY_SPACE: &str = "empty";

impl Cx {
    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn eval(&mut self, e: &Expr) -> Option<Value> {
        match self.env.eval(e) {
            Ok(v) => Some(v),
            Err(d) => {
                self.err(d);
                None
            }
        }
    }

    /// Reads a block's settings: unknown keys get a "did you mean", repeated keys both spans.
    fn block<'a>(
        &mut self,
        what: &str,
        settings: impl IntoIterator<Item = &'a Setting>,
        keys: &[&'static str],
    ) -> Block<'a> {
        let mut map: BTreeMap<&'static str, &'a Setting> = BTreeMap::new();
        for s in settings {
            let Some(&k) = keys.iter().find(|k| **k == s.key.name) else {
                self.err(
                    Diagnostic::error(
                        Code::UnknownSetting,
                        s.key.span,
                        format!("`{what}` has no setting `{}`", s.key.name),
                        "unknown setting",
                    )
                    .with_help(suggest(&s.key.name, keys.iter().copied())),
                );
                continue;
            };
            if let Some(prev) = map.get(k) {
                let prev_span = prev.key.span;
                self.err(
                    Diagnostic::error(
                        Code::DuplicateSetting,
                        s.key.span,
                        format!("`{k}` is set twice in `{what}`"),
                        "set again here",
                    )
                    .with_label(prev_span, "first set here")
                    .with_help("keep one of them"),
                );
                continue;
            }
            map.insert(k, s);
        }
        Block { map }
    }

    fn missing(&mut self, at: Span, what: &str, key: &str, want: Option<Dim>) {
        let hint =
            want.and_then(example).map(|e| format!("add `{key} {e}`")).unwrap_or_else(|| format!("add `{key} ...`"));
        self.err(
            Diagnostic::error(Code::MissingSetting, at, format!("`{what}` needs `{key}`"), format!("no `{key}` here"))
                .with_help(hint),
        );
    }

    fn dim_mismatch(&mut self, key: &str, span: Span, want: Dim, found: Dim) {
        let found_text = if found.is_none() { "a plain number".to_string() } else { found.to_string() };
        let help = match example(want) {
            Some(e) if found.is_none() => format!("add a unit, e.g. `{key} {e}`"),
            Some(e) => format!("write it in {}, e.g. `{key} {e}`", want.name().unwrap_or("SI units")),
            None => format!("write it in {want}"),
        };
        self.err(
            Diagnostic::error(
                Code::DimensionMismatch,
                span,
                format!("`{key}` expects {want}, found {found_text}"),
                format!("this is {found_text}"),
            )
            .with_help(help),
        );
    }

    /// A scalar of the wanted dimension.
    fn scalar(&mut self, key: &str, e: &Expr, want: Dim) -> Option<f64> {
        match self.eval(e)? {
            Value::Scalar(v, d) if d == want => Some(v),
            // A bare 0 is zero in any unit.
            Value::Scalar(v, d) if v == 0.0 && d.is_none() => Some(0.0),
            Value::Scalar(_, d) => {
                self.dim_mismatch(key, e.span, want, d);
                None
            }
            Value::Vector(c, _) => {
                self.err(
                    Diagnostic::error(
                        Code::WrongKind,
                        e.span,
                        format!("`{key}` expects a scalar, found a {}-component vector", c.len()),
                        "a vector",
                    )
                    .with_help(format!(
                        "give one value{}",
                        example(want).map(|x| format!(", e.g. `{key} {x}`")).unwrap_or_default()
                    )),
                );
                None
            }
        }
    }

    fn positive(&mut self, key: &str, e: &Expr, want: Dim) -> Option<f64> {
        let v = self.scalar(key, e, want)?;
        if v <= 0.0 {
            self.err(
                Diagnostic::error(
                    Code::NotPositive,
                    e.span,
                    format!("`{key}` must be positive, found {}", fmt_si(v, want)),
                    if v == 0.0 { "zero" } else { "negative" },
                )
                .with_help(format!(
                    "give a value above zero{}",
                    example(want).map(|x| format!(", e.g. `{key} {x}`")).unwrap_or_default()
                )),
            );
            return None;
        }
        Some(v)
    }

    fn non_negative(&mut self, key: &str, e: &Expr, want: Dim) -> Option<f64> {
        let v = self.scalar(key, e, want)?;
        if v < 0.0 {
            self.err(
                Diagnostic::error(Code::NotPositive, e.span, format!("`{key}` must not be negative"), "negative")
                    .with_help("give zero or a positive value"),
            );
            return None;
        }
        Some(v)
    }

    /// A vector with as many components as the space has axes.
    fn vector(&mut self, key: &str, e: &Expr, want: Dim) -> Option<DVec3> {
        let v = self.eval(e)?;
        let Value::Vector(c, d) = v else {
            self.err(
                Diagnostic::error(
                    Code::WrongKind,
                    e.span,
                    format!("`{key}` expects a vector, found a scalar"),
                    "a scalar",
                )
                .with_help(if self.dim == 2 { "write `(x, y)`" } else { "write `(x, y, z)`" }),
            );
            return None;
        };
        if c.len() != self.dim {
            let help = if self.dim == 3 {
                "this is a 3d space: write `(x, y, z)`"
            } else {
                "this is a 2d space: write `(x, y)`"
            };
            self.err(
                Diagnostic::error(
                    Code::VectorSize,
                    e.span,
                    format!("`{key}` needs {} components in a {}d space, found {}", self.dim, self.dim, c.len()),
                    format!("a {}-component vector", c.len()),
                )
                .with_help(help),
            );
            return None;
        }
        // An all-zero vector of plain numbers is zero in any unit.
        if d != want && !(d.is_none() && c.iter().all(|x| *x == 0.0)) {
            self.dim_mismatch(key, e.span, want, d);
            return None;
        }
        Some(DVec3::new(c[0], c[1], c.get(2).copied().unwrap_or(0.0)))
    }

    /// An option set to one of two words, or left to the lowering's rule (`Some(None)`).
    fn explicit(&mut self, b: &Block<'_>, key: &str, choices: [&str; 2]) -> Option<Option<Explicit>> {
        match b.get(key) {
            Some(s) => self
                .word(key, &s.value, &choices, Code::UnknownChoice)
                .map(|i| Some(Explicit { on: i == 1, origin: s.value.span })),
            None => Some(None),
        }
    }

    /// A word chosen from a list (`quintic`, `auto`, `hdf5`).
    fn word(&mut self, key: &str, e: &Expr, choices: &[&str], code: Code) -> Option<usize> {
        let ExprKind::Name(id) = &e.kind else {
            self.err(
                Diagnostic::error(code, e.span, format!("`{key}` expects one of {}", list(choices)), "not a word")
                    .with_help(format!("write one of {}", list(choices))),
            );
            return None;
        };
        if let Some(i) = choices.iter().position(|c| *c == id.name) {
            return Some(i);
        }
        self.err(
            Diagnostic::error(
                code,
                id.span,
                format!("unknown {key} `{}`", id.name),
                format!("not {} {key}", article(key)),
            )
            .with_help(choice_help(&id.name, choices)),
        );
        None
    }

    fn count(&mut self, key: &str, e: &Expr, min: u64) -> Option<u64> {
        let v = self.scalar(key, e, Dim::NONE)?;
        if v.fract() != 0.0 || v < min as f64 || v > 1e15 {
            self.err(
                Diagnostic::error(
                    Code::NotInteger,
                    e.span,
                    format!("`{key}` must be a whole number of at least {min}"),
                    "not a valid count",
                )
                .with_help(format!("write a whole number, e.g. `{key} {}`", min.max(1))),
            );
            return None;
        }
        Some(v as u64)
    }

    fn axis_ok(&mut self, a: &AxisName) -> bool {
        if a.index < self.dim {
            return true;
        }
        self.err(
            Diagnostic::error(Code::AxisNotInSpace, a.span, "a 2d space has no z axis", "z axis")
                .with_help("use x or y, or make the space `3d`"),
        );
        false
    }

    // ------------------------------------------------------------------ statements

    fn scenario(&mut self, ast: &Ast, sources: Arc<Sources>, overrides: &[Override]) -> Option<Scene> {
        let sts = &ast.statements;
        self.bindings(sts, overrides);

        // Blocks that must appear exactly once.
        let once = |kind: fn(&StatementKind) -> bool| sts.iter().filter(move |s| kind(&s.kind)).collect::<Vec<_>>();
        let spaces = once(|k| matches!(k, StatementKind::Space { .. }));
        let particle_blocks = once(|k| matches!(k, StatementKind::Particles(_)));
        let runs = once(|k| matches!(k, StatementKind::Run(_)));
        let outputs = once(|k| matches!(k, StatementKind::Output(_)));
        let thermals = once(|k| matches!(k, StatementKind::Thermal(_)));
        let forces = once(|k| matches!(k, StatementKind::BodyForce(_)));
        for (what, found, required) in [
            ("space", &spaces, true),
            ("particles", &particle_blocks, true),
            ("run", &runs, true),
            ("output", &outputs, false),
            ("thermal", &thermals, false),
            ("body_force", &forces, false),
        ] {
            if found.is_empty() && required {
                let example = match what {
                    "space" => "space 2d { box (0, 0) to (1 mm, 1 mm) }",
                    "particles" => "particles { spacing 25 um }",
                    _ => "run { until 1 s }",
                };
                self.err(
                    Diagnostic::error(
                        Code::MissingBlock,
                        ast.name_span,
                        format!("the scenario has no `{what}` block"),
                        "in this scenario",
                    )
                    .with_help(format!("add one, e.g. `{example}`")),
                );
            }
            for extra in found.iter().skip(1) {
                self.err(
                    Diagnostic::error(
                        Code::DuplicateBlock,
                        extra.span,
                        format!("a second `{what}` block"),
                        "again here",
                    )
                    .with_label(found[0].span, "first here")
                    .with_help(format!("merge them: a scenario has one `{what}`")),
                );
            }
        }

        let space = spaces.first().and_then(|s| self.space(s));
        if let Some(sp) = &space {
            self.dim = sp.dim;
        }
        let particles = particle_blocks.first().and_then(|s| self.particles(s));

        // Phases keep their index even when their body has errors, so that fills naming them do not
        // report a second, false "unknown phase".
        let (phase_names, phases) = self.phases(sts);
        if phase_names.is_empty() {
            self.err(
                Diagnostic::error(Code::MissingBlock, ast.name_span, "the scenario defines no phase", "in this scenario")
                    .with_help("add one, e.g. `phase water { density 1000 kg/m^3  viscosity 1e-3 Pa*s  eos linear { sound_speed 1 m/s } }`"),
            );
        }
        let phase_names: Vec<&str> = phase_names.iter().map(String::as_str).collect();

        let mut fills = Vec::new();
        let mut walls: Vec<Wall> = Vec::new();
        let mut references = Vec::new();
        let mut surface_tension: Vec<SurfaceTension> = Vec::new();
        for st in sts {
            match &st.kind {
                StatementKind::Fill { phase, items } => {
                    let id = self.phase_id(phase, &phase_names);
                    let what = format!("fill {}", phase.name);
                    let region = self.region(&what, items, st.span, &["velocity"]);
                    let Some((shape, _, b)) = region else { continue };
                    let velocity = match b.get("velocity") {
                        Some(s) => self.vector("velocity", &s.value, Dim::VELOCITY),
                        None => Some(DVec3::ZERO),
                    };
                    if let (Some(phase), Some(velocity)) = (id, velocity) {
                        if let Some(sp) = &space {
                            self.inside_space(&shape, sp, st.span, "fill");
                        }
                        fills.push(Fill { phase, shape, velocity, origin: st.span });
                    }
                }
                StatementKind::Wall { name, items } => {
                    if let Some(prev) = walls.iter().find(|w| w.name == name.name) {
                        let prev = prev.origin;
                        self.err(
                            Diagnostic::error(
                                Code::DuplicateName,
                                name.span,
                                format!("a second wall called `{}`", name.name),
                                "again here",
                            )
                            .with_label(prev, "first here")
                            .with_help("give each wall its own name"),
                        );
                        continue;
                    }
                    if let Some(w) = self.wall(name, items, st.span, space.as_ref()) {
                        walls.push(w);
                    }
                }
                StatementKind::Reference { kind, settings } => {
                    if let Some(r) = self.reference(kind, settings, st.span) {
                        references.push(r);
                    }
                }
                _ => {}
            }
        }
        if !sts.iter().any(|s| matches!(s.kind, StatementKind::Fill { .. })) {
            self.err(
                Diagnostic::error(Code::MissingBlock, ast.name_span, "the scenario fills no fluid", "in this scenario")
                    .with_help("add a fill, e.g. `fill water { everywhere }`"),
            );
        }

        // Surface tension after fills, so that a pair that never meets can be named.
        for st in sts {
            if let StatementKind::SurfaceTension { a, b, value } = &st.kind {
                let ia = self.phase_id(a, &phase_names);
                // `empty` names empty space: the surface tension of a free surface.
                let ib = if b.name == EMPTY_SPACE && !phase_names.contains(&EMPTY_SPACE) {
                    Some(None)
                } else {
                    self.phase_id(b, &phase_names).map(Some)
                };
                let alpha = self.non_negative("surface_tension", value, Dim::SURFACE_TENSION);
                let (Some(ia), Some(ib), Some(alpha)) = (ia, ib, alpha) else {
                    continue;
                };
                if Some(ia) == ib {
                    self.err(
                        Diagnostic::error(
                            Code::SurfaceTensionSamePhase,
                            b.span,
                            format!("surface tension between `{}` and itself", a.name),
                            "the same phase twice",
                        )
                        .with_help(
                            "surface tension acts between two different phases: `surface_tension oil water 1e-9 N/m`",
                        ),
                    );
                    continue;
                }
                if let Some(prev) =
                    surface_tension.iter().find(|s| (s.a, s.b) == (ia, ib) || (Some(s.a) == ib && s.b == Some(ia)))
                {
                    let prev = prev.origin;
                    self.err(
                        Diagnostic::error(
                            Code::DuplicateSetting,
                            st.span,
                            format!("surface tension for `{}`/`{}` is given twice", a.name, b.name),
                            "again here",
                        )
                        .with_label(prev, "first here")
                        .with_help("keep one coefficient per pair of phases"),
                    );
                    continue;
                }
                for (id, ident) in [(Some(ia), a), (ib, b)] {
                    let Some(id) = id else { continue };
                    if !fills.iter().any(|f: &Fill| f.phase == id) {
                        let other = if id == ia { &b.name } else { &a.name };
                        self.err(
                            Diagnostic::error(
                                Code::SurfaceTensionNeverMeets,
                                ident.span,
                                format!("phase `{}` is never filled, so it never meets `{other}`", ident.name),
                                "no fill places this phase",
                            )
                            .with_help(format!("add `fill {} {{ ... }}`, or remove this surface tension", ident.name)),
                        );
                    }
                }
                surface_tension.push(SurfaceTension { a: ia, b: ib, alpha, origin: st.span });
            }
        }

        let body_force = forces
            .first()
            .and_then(|s| match &s.kind {
                StatementKind::BodyForce(e) => self.vector("body_force", e, Dim::ACCELERATION),
                _ => None,
            })
            .unwrap_or(DVec3::ZERO);
        let thermal = thermals.first().and_then(|s| self.thermal(s));
        let run = runs.first().and_then(|s| self.run(s));
        let output = match (outputs.first(), &run) {
            (Some(s), Some(r)) => self.output(s, r.until),
            (None, Some(r)) => Some(Output { every: r.until / 20.0, ..Output::default() }),
            _ => None,
        };

        let (space, particles, run, output) = (space?, particles?, run?, output?);
        let mut phases: Vec<Phase> = phases.into_iter().collect::<Option<_>>()?;
        common_background_pressure(&mut phases);
        let scene = Scene {
            name: ast.name.clone(),
            space,
            particles,
            phases,
            fills,
            walls,
            body_force,
            surface_tension,
            thermal,
            run,
            output,
            references,
            expect: None,
            sources,
        };
        let sources = scene.sources.clone();
        let expect = self.expect(sts, &scene, &sources);
        let mut scene = scene;
        scene.expect = expect;
        self.physics_rules(&scene);
        Some(scene)
    }

    fn bindings(&mut self, sts: &[Statement], overrides: &[Override]) {
        let mut used = vec![false; overrides.len()];
        for st in sts {
            let StatementKind::Let { name, value } = &st.kind else {
                continue;
            };
            if let Some(prev) = self.env.bindings.get(&name.name) {
                let prev = prev.span;
                self.err(
                    Diagnostic::error(
                        Code::DuplicateName,
                        name.span,
                        format!("`{}` is bound twice", name.name),
                        "bound again here",
                    )
                    .with_label(prev, "first bound here")
                    .with_help("use a new name, or use `--set` to change a value from the command line"),
                );
                continue;
            }
            let mut v = self.eval(value);
            if let Some(i) = overrides.iter().position(|o| o.name == name.name) {
                used[i] = true;
                let o = &overrides[i];
                let nv = self.eval(&o.value);
                let mut agrees = true;
                if let (Some(old), Some(new)) = (&v, &nv) {
                    if old.dim() != new.dim() || std::mem::discriminant(old) != std::mem::discriminant(new) {
                        agrees = false;
                        let code = if old.dim() == new.dim() { Code::WrongKind } else { Code::DimensionMismatch };
                        self.err(
                            Diagnostic::error(
                                code,
                                o.value.span,
                                format!(
                                    "`--set {}` gives {}, but the scenario binds {}",
                                    name.name,
                                    describe(new),
                                    describe(old)
                                ),
                                "the new value",
                            )
                            .with_label(value.span, "the scenario's value")
                            .with_help("give the new value in the same form and unit dimension as the scenario's"),
                        );
                    }
                }
                // A rejected override leaves the scenario's value, so that its uses do not repeat
                // the same error.
                if agrees {
                    v = nv;
                }
            }
            if let Some(v) = v {
                self.env.bindings.insert(name.name.clone(), Binding { value: v, span: name.span });
            }
        }
        let names: Vec<String> = sts
            .iter()
            .filter_map(|s| match &s.kind {
                StatementKind::Let { name, .. } => Some(name.name.clone()),
                _ => None,
            })
            .collect();
        for (o, used) in overrides.iter().zip(used) {
            if !used && o.name == "integrator" {
                self.integrator = Some(o.value.clone());
            } else if !used {
                let span = o.value.span;
                let help = match closest(&o.name, names.iter().map(String::as_str)) {
                    Some(c) => format!("did you mean `--set {c}=...`?"),
                    None if names.is_empty() => "this scenario has no `let` bindings to override".to_string(),
                    None => {
                        format!("the scenario binds {}", list(&names.iter().map(String::as_str).collect::<Vec<_>>()))
                    }
                };
                self.err(
                    Diagnostic::error(
                        Code::UnknownSet,
                        span,
                        format!("`--set {}`: the scenario has no `let {}`", o.name, o.name),
                        "this value",
                    )
                    .with_help(help),
                );
            }
        }
    }

    fn space(&mut self, st: &Statement) -> Option<Space> {
        let StatementKind::Space { dim, shapes, periodic } = &st.kind else {
            return None;
        };
        self.dim = dim.0;
        let mut extent = None;
        for s in shapes {
            match &s.kind {
                ShapeKind::Box { .. } if extent.is_none() => extent = Some(s),
                _ => self.err(
                    Diagnostic::error(Code::BadShape, s.span, "the space's extent must be one `box`", "not the extent")
                        .with_help(
                            "write the space as `box (x0, y0) to (x1, y1)`; put other shapes in fills and walls",
                        ),
                ),
            }
        }
        let mut flags = [false; 3];
        for a in periodic {
            if self.axis_ok(a) {
                flags[a.index] = true;
            }
        }
        let Some(ext) = extent else {
            self.err(
                Diagnostic::error(Code::MissingSetting, st.span, "`space` needs an extent", "no `box` here")
                    .with_help("add `box (0, 0) to (1 mm, 1 mm)`"),
            );
            return None;
        };
        let Some(Shape::Box { min, max }) = self.shape(ext) else {
            return None;
        };
        Some(Space { dim: dim.0, min, max, periodic: flags, origin: st.span })
    }

    fn particles(&mut self, st: &Statement) -> Option<ParticleParams> {
        let StatementKind::Particles(settings) = &st.kind else {
            return None;
        };
        let b = self.block("particles", settings, &["spacing", "kernel", "smoothing", "thickness"]);
        let spacing = match b.get("spacing") {
            Some(s) => self.positive("spacing", &s.value, Dim::LENGTH),
            None => {
                self.missing(st.span, "particles", "spacing", Some(Dim::LENGTH));
                None
            }
        };
        let kernel = match b.get("kernel") {
            Some(s) => self.word("kernel", &s.value, KernelKind::NAMES, Code::UnknownKernel).map(|i| match i {
                0 => KernelKind::Quintic,
                1 => KernelKind::WendlandC2,
                _ => KernelKind::CubicSpline,
            }),
            None => Some(KernelKind::Quintic),
        };
        let smoothing = match b.get("smoothing") {
            Some(s) => self.positive("smoothing", &s.value, Dim::NONE).and_then(|v| {
                if (0.5..=4.0).contains(&v) {
                    Some(v)
                } else {
                    self.err(
                        Diagnostic::error(
                            Code::OutOfRange,
                            s.value.span,
                            format!("`smoothing` is h / spacing = {v}, outside 0.5 to 4"),
                            "out of range",
                        )
                        .with_help(
                            "SPH needs h between about 1 and 2 spacings; the seed uses 1.0 with the quintic kernel",
                        ),
                    );
                    None
                }
            }),
            None => Some(1.0),
        };
        let thickness = match b.get("thickness") {
            Some(s) if self.dim == 3 => {
                self.err(
                    Diagnostic::error(
                        Code::UnknownSetting,
                        s.key.span,
                        "`thickness` applies to 2d spaces only",
                        "in a 3d space",
                    )
                    .with_help("remove it: a 3d space has real depth"),
                );
                None
            }
            Some(s) => self.positive("thickness", &s.value, Dim::LENGTH).map(Some),
            None => Some(None),
        };
        let spacing = spacing?;
        Some(ParticleParams {
            spacing,
            kernel: kernel?,
            smoothing: smoothing?,
            thickness: thickness?.unwrap_or(spacing),
            origin: st.span,
        })
    }

    /// Every phase name (first definition wins), and each phase's checked body where it is valid.
    fn phases(&mut self, sts: &[Statement]) -> (Vec<String>, Vec<Option<Phase>>) {
        let mut names = Vec::new();
        let mut out: Vec<Option<Phase>> = Vec::new();
        let mut seen: BTreeMap<String, Span> = BTreeMap::new();
        for st in sts {
            let StatementKind::Phase { name, items } = &st.kind else {
                continue;
            };
            if let Some(prev) = seen.get(&name.name) {
                let prev = *prev;
                self.err(
                    Diagnostic::error(
                        Code::DuplicateName,
                        name.span,
                        format!("a second phase called `{}`", name.name),
                        "again here",
                    )
                    .with_label(prev, "first here")
                    .with_help("give each phase its own name"),
                );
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
                Some(s) => self.vector("body_force", &s.value, Dim::ACCELERATION),
                None => Some(DVec3::ZERO),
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

    fn eos(&mut self, kind: &Ident, settings: &[Setting], span: Span, _density: Option<f64>) -> Option<Eos> {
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

    fn phase_id(&mut self, id: &Ident, names: &[&str]) -> Option<PhaseId> {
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

    /// The one shape and the settings of a `fill` or `wall` block.
    fn region<'a>(
        &mut self,
        what: &str,
        items: &'a [WallItem],
        span: Span,
        keys: &[&'static str],
    ) -> Option<(Shape, Span, Block<'a>)> {
        let shapes: Vec<&crate::lang::ast::Shape> = items
            .iter()
            .filter_map(|i| match i {
                WallItem::Shape(s) => Some(s),
                _ => None,
            })
            .collect();
        let settings = items.iter().filter_map(|i| match i {
            WallItem::Setting(s) => Some(s),
            _ => None,
        });
        let b = self.block(what, settings, keys);
        if shapes.len() > 1 {
            self.err(
                Diagnostic::error(
                    Code::BadShape,
                    shapes[1].span,
                    format!("`{what}` has more than one shape"),
                    "second shape",
                )
                .with_help("combine them with `union { ... }`"),
            );
        }
        let Some(ast_shape) = shapes.first() else {
            self.err(
                Diagnostic::error(Code::MissingSetting, span, format!("`{what}` needs a shape"), "no shape here")
                    .with_help("add one, e.g. `box (0, 0) to (1 mm, 1 mm)`, `below y = 0` or `everywhere`"),
            );
            return None;
        };
        let shape = self.shape(ast_shape)?;
        Some((shape, ast_shape.span, b))
    }

    fn wall(&mut self, name: &Ident, items: &[WallItem], span: Span, space: Option<&Space>) -> Option<Wall> {
        let what = format!("wall {}", name.name);
        let (shape, shape_span, b) = self.region(&what, items, span, &["velocity", "layers"])?;
        let velocity = match b.get("velocity") {
            Some(s) => self.vector("velocity", &s.value, Dim::VELOCITY),
            None => Some(DVec3::ZERO),
        };
        let (layers, layers_span) = match b.get("layers") {
            Some(s) => {
                match &s.value.kind {
                    ExprKind::Name(id) if id.name == "auto" => (Some(Layers::Auto), s.value.span),
                    _ => {
                        let n = self.count("layers", &s.value, 1).and_then(|n| {
                        if n <= MAX_LAYERS {
                            Some(Layers::Fixed(n as u32))
                        } else {
                            self.err(
                                Diagnostic::error(Code::OutOfRange, s.value.span, format!("{n} wall layers is more than the {MAX_LAYERS} sdpd supports"), "too many")
                                    .with_help("the kernel support needs at most 12 layers; `layers auto` picks the right number"),
                            );
                            None
                        }
                    });
                        (n, s.value.span)
                    }
                }
            }
            None => (Some(Layers::Auto), span),
        };
        if let Some(sp) = space {
            self.periodic_wall(&shape, sp, shape_span, &what);
        }
        Some(Wall { name: name.name.clone(), shape, velocity: velocity?, layers: layers?, layers_span, origin: span })
    }

    /// A half-space wall across a periodic axis makes the axis both open and closed.
    fn periodic_wall(&mut self, shape: &Shape, sp: &Space, span: Span, what: &str) {
        let axes: Vec<usize> = match shape {
            Shape::HalfSpace { axis, .. } => vec![*axis],
            Shape::Union(parts) => parts
                .iter()
                .filter_map(|p| match p {
                    Shape::HalfSpace { axis, .. } => Some(*axis),
                    _ => None,
                })
                .collect(),
            _ => vec![],
        };
        for a in axes {
            if sp.periodic[a] {
                self.err(
                    Diagnostic::error(
                        Code::PeriodicWall,
                        span,
                        format!("`{what}` closes the {} axis, which the space makes periodic", AXES[a]),
                        format!("a wall across {}", AXES[a]),
                    )
                    .with_label(sp.origin, format!("{} is periodic here", AXES[a]))
                    .with_help(format!("remove `{}` from `periodic`, or remove the wall", AXES[a])),
                );
            }
        }
    }

    fn inside_space(&mut self, shape: &Shape, sp: &Space, span: Span, what: &str) {
        let space_box = Aabb { min: sp.min, max: sp.max };
        if shape.bounds().intersect(space_box).is_empty(sp.dim) {
            self.err(
                Diagnostic::error(
                    Code::FillOutsideSpace,
                    span,
                    format!("this {what} lies wholly outside the space"),
                    "outside the space",
                )
                .with_label(sp.origin, "the space")
                .with_help("move the shape inside the space's box, or enlarge the space"),
            );
        }
    }

    fn shape(&mut self, s: &crate::lang::ast::Shape) -> Option<Shape> {
        match &s.kind {
            ShapeKind::Box { min, max } => {
                let lo = self.vector("box corner", min, Dim::LENGTH);
                let hi = self.vector("box corner", max, Dim::LENGTH);
                let (lo, hi) = (lo?, hi?);
                if (0..self.dim).any(|i| lo[i] >= hi[i]) {
                    self.err(
                        Diagnostic::error(
                            Code::BadShape,
                            s.span,
                            "this box is empty: its first corner is not below its second on every axis",
                            "empty box",
                        )
                        .with_help("write `box (lowest corner) to (highest corner)`"),
                    );
                    return None;
                }
                Some(Shape::Box { min: lo, max: hi })
            }
            ShapeKind::Circle { center, radius } | ShapeKind::Sphere { center, radius } => {
                let is_sphere = matches!(s.kind, ShapeKind::Sphere { .. });
                if is_sphere != (self.dim == 3) {
                    let (bad, good) = if is_sphere { ("sphere", "circle") } else { ("circle", "sphere") };
                    self.err(
                        Diagnostic::error(
                            Code::BadShape,
                            s.span,
                            format!("a {bad} in a {}d space", self.dim),
                            bad.to_string(),
                        )
                        .with_help(format!("use `{good}` in a {}d space", self.dim)),
                    );
                    return None;
                }
                let c = self.vector("centre", center, Dim::LENGTH);
                let r = self.positive("radius", radius, Dim::LENGTH);
                Some(Shape::Ball { center: c?, radius: r? })
            }
            ShapeKind::Polygon(points) => {
                if self.dim != 2 {
                    self.err(
                        Diagnostic::error(Code::BadShape, s.span, "a polygon in a 3d space", "polygon").with_help(
                            "polygons are 2d; in 3d use boxes, spheres, half-spaces and their unions and differences",
                        ),
                    );
                    return None;
                }
                let mut v = Vec::new();
                for p in points {
                    v.push(self.vector("polygon vertex", p, Dim::LENGTH).map(|p| DVec2::new(p.x, p.y)));
                }
                let v: Option<Vec<DVec2>> = v.into_iter().collect();
                let v = v?;
                let area: f64 = (0..v.len()).map(|i| v[i].perp_dot(v[(i + 1) % v.len()])).sum::<f64>() / 2.0;
                if area == 0.0 {
                    self.err(
                        Diagnostic::error(Code::BadShape, s.span, "this polygon has no area", "degenerate polygon")
                            .with_help("give at least three vertices that are not on one line"),
                    );
                    return None;
                }
                Some(Shape::Polygon(v))
            }
            ShapeKind::HalfSpace { axis, below, at } => {
                let ok = self.axis_ok(axis);
                let at = self.scalar("plane", at, Dim::LENGTH);
                if !ok {
                    return None;
                }
                Some(Shape::HalfSpace { axis: axis.index, below: *below, at: at? })
            }
            ShapeKind::Everywhere => Some(Shape::Everywhere),
            ShapeKind::Union(parts) | ShapeKind::Difference(parts) => {
                let parts: Vec<Option<Shape>> = parts.iter().map(|p| self.shape(p)).collect();
                let parts: Vec<Shape> = parts.into_iter().collect::<Option<_>>()?;
                Some(if matches!(s.kind, ShapeKind::Union(_)) { Shape::Union(parts) } else { Shape::Difference(parts) })
            }
        }
    }

    fn thermal(&mut self, st: &Statement) -> Option<Thermal> {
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

    fn run(&mut self, st: &Statement) -> Option<Run> {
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
            density_tolerance: tol?,
            transport_velocity: transport_velocity?,
            renormalised_viscosity: renormalised_viscosity?,
            linear_no_slip: linear_no_slip?,
            stop_if,
            origin: st.span,
        })
    }

    fn quantity(&mut self, q: &QuantityPath) -> Option<Quantity> {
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

    fn output(&mut self, st: &Statement, until: f64) -> Option<Output> {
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

    fn reference(&mut self, kind: &Ident, settings: &[Setting], span: Span) -> Option<Reference> {
        let k = self.word(
            "reference",
            &Expr { kind: ExprKind::Name(kind.clone()), span: kind.span },
            ReferenceKind::NAMES,
            Code::UnknownChoice,
        )?;
        let name = ReferenceKind::NAMES[k];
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

    /// Plots the scene cannot draw as asked: the thermal plots need `thermal`, and the energy budget
    /// of a thermal run does not close (the noise feeds the heat the friction takes).
    fn plot_rules(&mut self, scene: &Scene) {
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
    fn free_surface_kernel_rule(&mut self, scene: &Scene) {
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
    fn thermal_density_rule(&mut self, scene: &Scene, t: &crate::lang::scene::Thermal) {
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

    /// Warnings that need the whole scene: weak compressibility, and references that disagree with
    /// the scene they are meant to measure.
    fn physics_rules(&mut self, scene: &Scene) {
        let mut v_ref: f64 = scene.walls.iter().map(|w| w.velocity.length()).fold(0.0, f64::max);
        for r in &scene.references {
            v_ref = v_ref.max(r.kind.peak_speed().unwrap_or(0.0));
        }
        // A wall faster than sound drives a shock through a model that is only weakly
        // compressible: no answer it gives means anything.
        for w in &scene.walls {
            let speed = w.velocity.length();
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
        // Between two phases the interface stress has an isotropic part that the pressure balances
        // inside the interface layer: about (1 - 1/d) α |∇C| with |∇C| up to 1/(2h). Below that
        // background pressure the layer is in tension and breaks up (the tensile instability).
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
        // The interface stress α/h against the bulk modulus ρ0 c²: beyond it the interface
        // compresses the fluid out of the weakly compressible range (the strong-surface-tension
        // scene at 250% stops within ten steps; the seed's oil drops at 67% stay within 0.2%).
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
        self.free_surface_kernel_rule(scene);
        if let Some(t) = &scene.thermal {
            self.thermal_density_rule(scene, t);
        }
        self.plot_rules(scene);
        let height = scene.space.max.y - scene.space.min.y;
        let single = scene.phases.len() == 1;
        for r in &scene.references {
            let mut checks: Vec<(&str, f64, f64, Dim)> = Vec::new();
            match r.kind {
                ReferenceKind::Poiseuille { width, force, viscosity } => {
                    checks.push(("width", width, height, Dim::LENGTH));
                    checks.push(("force", force, scene.body_force.x, Dim::ACCELERATION));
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
                        .map(|w| w.velocity.x)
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

fn describe(v: &Value) -> String {
    match v {
        Value::Scalar(_, d) => format!("a scalar in {d}"),
        Value::Vector(c, d) => format!("a {}-vector in {d}", c.len()),
    }
}

/// "did you mean" with the full list of choices, or just the list when nothing is close.
fn choice_help(word: &str, choices: &[&str]) -> String {
    match closest(word, choices.iter().copied()) {
        Some(c) => format!("did you mean `{c}`? The choices are {}", list(choices)),
        None => format!("expected one of {}", list(choices)),
    }
}

/// `a` or `an` before `word`.
fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

fn list(items: &[&str]) -> String {
    items.iter().map(|c| format!("`{c}`")).collect::<Vec<_>>().join(", ")
}

/// The default background pressure of the linear EOS: the largest `c² ρ0` among the scene's linear
/// phases, the same for all of them. It keeps every pressure positive (seed Eq. 2, `p = c² ρ`), and
/// being one constant it leaves phases of different rest densities at rest at their own `ρ0`: with
/// `c² ρ0` per phase, oil (950 kg/m³) next to water (1000) would be compressed by 5% to match the
/// water's background pressure.
fn common_background_pressure(phases: &mut [Phase]) {
    let common = phases
        .iter()
        .filter(|p| p.eos.kind == EosKind::Linear)
        .map(|p| p.eos.sound_speed * p.eos.sound_speed * p.density)
        .fold(0.0, f64::max);
    for p in phases.iter_mut() {
        if p.eos.background_pressure.is_nan() {
            p.eos.background_pressure = common;
        }
    }
}

/// `2.500e-5 m/s`: a value in SI with the dimension's unit.
pub fn fmt_si(v: f64, d: Dim) -> String {
    let unit = if d.is_none() { String::new() } else { format!(" {}", d.name().unwrap_or("SI")) };
    format!("{v:.4e}{unit}")
}
