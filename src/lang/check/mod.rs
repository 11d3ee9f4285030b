//! AST → checked [`Scene`]: names, units and dimensions, defaults, and the cross-field rules a user
//! would otherwise discover only as a blown-up run. Every independent mistake is collected; the
//! check fails once, with all of them.

mod eval;
mod expect;
mod files;
mod geometry;
mod open;
mod output;
mod phases;
mod rules;
mod run;
mod wetting;

use crate::field::{ScalarField, Uses, Var, VectorField};
use crate::geometry::{Aabb, Shape};
use crate::lang::ast::*;
use crate::lang::diagnostics::{closest, suggest, Code, Diagnostic, Severity};
use crate::lang::scene::*;
use crate::lang::source::{Sources, Span};
use crate::lang::units::Dim;
use eval::{Binding, Env, Sym, Value};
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
    let mut cx = Cx {
        env: Env::default(),
        diags: Vec::new(),
        dim: 2,
        integrator: None,
        sources: sources.clone(),
        spacing: None,
    };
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
    /// The texts checked: where each file named in them is found.
    sources: Arc<Sources>,
    /// The particle spacing, once known: geometry files smaller than it are a wrong `scale`.
    spacing: Option<f64>,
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

/// A path as written in the file `span` points into: relative paths are taken from that file's
/// directory (`matches` goldens, geometry files), as includes are.
fn beside(sources: &Sources, span: Span, path: &str) -> std::path::PathBuf {
    use std::path::Path;
    match sources.get(span.file).and_then(|f| Path::new(&f.name).parent()) {
        Some(d) if Path::new(path).is_relative() => d.join(path),
        _ => Path::new(path).to_path_buf(),
    }
}

/// The name that stands for empty space in `surface_tension PHASE empty α`.
pub const EMPTY_SPACE: &str = "empty";

impl Cx {
    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// The value, or the diagnostic recorded.
    fn kept<T>(&mut self, r: Result<T, Diagnostic>) -> Option<T> {
        r.map_err(|d| self.err(d)).ok()
    }

    fn eval(&mut self, e: &Expr) -> Option<Value> {
        let r = self.env.eval(e);
        self.kept(r)
    }

    /// Evaluates an expression that may be a field of `x y z t`.
    fn field(&mut self, e: &Expr) -> Option<Sym> {
        let r = self.env.field(e);
        self.kept(r)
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

    /// A second `what` (a phase, a wall, an inlet or outlet) called like the one at `first`.
    fn second_name(&mut self, what: &str, name: &Ident, first: Span) {
        self.err(
            Diagnostic::error(
                Code::DuplicateName,
                name.span,
                format!("a second {what} called `{}`", name.name),
                "again here",
            )
            .with_label(first, "first here")
            .with_help(format!("give each {} its own name", what.replace(" or ", " and "))),
        );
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
        self.vector_field(key, e, want, &[])?.as_constant()
    }

    /// A vector field with as many components as the space has axes, of the variables `allowed`
    /// only (a 2D space has no `z`).
    fn vector_field(&mut self, key: &str, e: &Expr, want: Dim, allowed: &[Var]) -> Option<VectorField> {
        let v = self.field(e)?;
        let Sym::Vector(c, d) = v else {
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
        if d != want && !(d.is_none() && c.iter().all(|x| x.constant() == Some(0.0))) {
            self.dim_mismatch(key, e.span, want, d);
            return None;
        }
        let field = VectorField::new(c);
        self.variables_allowed(key, e, field.uses(), allowed).then_some(field)
    }

    /// A scalar field of dimension `want` that may vary with the variables `allowed` only.
    fn scalar_field(&mut self, key: &str, e: &Expr, want: Dim, allowed: &[Var]) -> Option<ScalarField> {
        let v = self.field(e)?;
        let Sym::Scalar(node, d) = v else {
            self.err(
                Diagnostic::error(
                    Code::WrongKind,
                    e.span,
                    format!("`{key}` expects a scalar, found a vector"),
                    "a vector",
                )
                .with_help("give one value"),
            );
            return None;
        };
        if d != want && !(d.is_none() && node.constant() == Some(0.0)) {
            self.dim_mismatch(key, e.span, want, d);
            return None;
        }
        let field = ScalarField::new(node);
        self.variables_allowed(key, e, field.uses(), allowed).then_some(field)
    }

    /// True where a field uses only the variables its place allows (and no `z` in 2D); otherwise
    /// reports the first other variable.
    fn variables_allowed(&mut self, key: &str, e: &Expr, uses: Uses, allowed: &[Var]) -> bool {
        if let Some(v) = uses.vars().find(|v| !allowed.contains(v) || (*v == Var::Z && self.dim == 2)) {
            let span = self.env.first_variable_named(e, v).unwrap_or(e.span);
            let d = if v == Var::Z && self.dim == 2 && allowed.contains(&v) {
                Diagnostic::error(Code::AxisNotInSpace, span, "a 2d space has no `z`", "not an axis here")
                    .with_help("write the field in `x`, `y` and `t`")
            } else {
                let may = if allowed.is_empty() {
                    format!("`{key}` here is one value; position and time may appear only in {}", eval::FIELD_PLACES)
                } else {
                    let names: Vec<&str> =
                        allowed.iter().filter(|a| self.dim == 3 || **a != Var::Z).map(|a| a.name()).collect();
                    format!("`{key}` here may vary with {} only", list(&names))
                };
                Diagnostic::error(
                    Code::FieldNotAllowed,
                    span,
                    format!("`{key}` cannot depend on `{}` here", v.name()),
                    format!("`{}` varies", v.name()),
                )
                .with_help(may)
            };
            self.err(d);
            return false;
        }
        true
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
        self.spacing = particles.as_ref().map(|p| p.spacing);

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
        let mut openings: Vec<Opening> = Vec::new();
        let mut references = Vec::new();
        let mut surface_tension: Vec<SurfaceTension> = Vec::new();
        for st in sts {
            match &st.kind {
                StatementKind::Fill { phase, items } => {
                    let id = self.phase_id(phase, &phase_names);
                    let what = format!("fill {}", phase.name);
                    let region = self.region(&what, items, st.span, &["velocity", "pressure"]);
                    let Some((shape, _, b)) = region else { continue };
                    let velocity = match b.get("velocity") {
                        Some(s) => self.vector_field("velocity", &s.value, Dim::VELOCITY, &[Var::X, Var::Y, Var::Z]),
                        None => Some(VectorField::default()),
                    };
                    let pressure = match b.get("pressure") {
                        Some(s) => self
                            .scalar_field("pressure", &s.value, Dim::PRESSURE, &[Var::X, Var::Y, Var::Z])
                            .map(|f| Some((f, s.value.span))),
                        None => Some(None),
                    };
                    if let (Some(phase), Some(velocity), Some(pressure)) = (id, velocity, pressure) {
                        if let Some(sp) = &space {
                            self.inside_space(&shape, sp, st.span, "fill");
                        }
                        fills.push(Fill { phase, shape, velocity, pressure, origin: st.span });
                    }
                }
                StatementKind::Wall { name, items } => {
                    if let Some(prev) = walls.iter().find(|w| w.name == name.name) {
                        let prev = prev.origin;
                        self.second_name("wall", name, prev);
                        continue;
                    }
                    if let Some(w) = self.wall(name, items, st.span, space.as_ref()) {
                        walls.push(w);
                    }
                }
                StatementKind::Opening { outlet, name, items } => {
                    if let Some(prev) = openings.iter().find(|o| o.name == name.name) {
                        let prev = prev.origin;
                        self.second_name("inlet or outlet", name, prev);
                        continue;
                    }
                    if let Some(o) = self.opening(*outlet, name, items, st.span, space.as_ref(), &phase_names) {
                        if let Some(prev) = openings.iter().find(|p| (p.axis, p.inward) == (o.axis, o.inward)) {
                            let prev = prev.origin;
                            self.err(
                                Diagnostic::error(
                                    Code::OpenBoundary,
                                    st.span,
                                    "a second inlet or outlet on the same face of the box",
                                    "the same face",
                                )
                                .with_label(prev, "first here")
                                .with_help("one face holds one open boundary: make the channel ends separate faces of the space"),
                            );
                            continue;
                        }
                        openings.push(o);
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
                if let Some(prev) = surface_tension.iter().find(|s| s.joins(ia, ib)) {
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

        self.contact_angles(sts, &phase_names, &surface_tension, &mut walls);

        let body_force = forces
            .first()
            .and_then(|s| match &s.kind {
                StatementKind::BodyForce(e) => {
                    self.vector_field("body_force", e, Dim::ACCELERATION, &[Var::X, Var::Y, Var::Z, Var::T])
                }
                _ => None,
            })
            .unwrap_or_default();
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
            openings,
            body_force,
            surface_tension,
            thermal,
            run,
            output,
            references,
            expect: None,
            sources,
        };
        let mut scene = scene;
        // An exact field's speed scale, where the scene gives none: its peak over space and run.
        let peaks: Vec<Option<f64>> = scene
            .references
            .iter()
            .map(|r| match &r.kind {
                ReferenceKind::Exact { velocity, scaled: false, .. } => Some(scene.peak(velocity)),
                _ => None,
            })
            .collect();
        for (r, p) in scene.references.iter_mut().zip(peaks) {
            if let (ReferenceKind::Exact { peak, .. }, Some(p)) = (&mut r.kind, p) {
                *peak = p;
            }
        }
        let sources = scene.sources.clone();
        let expect = self.expect(sts, &scene, &sources);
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
            let mut v = self.field(value);
            if let Some(i) = overrides.iter().position(|o| o.name == name.name) {
                used[i] = true;
                let o = &overrides[i];
                let nv = self.field(&o.value);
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

    fn particles(&mut self, st: &Statement) -> Option<ParticleParams> {
        let StatementKind::Particles(settings) = &st.kind else {
            return None;
        };
        let b = self.block("particles", settings, &["spacing", "kernel", "smoothing", "thickness", "relaxation"]);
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
        let relaxation = self.explicit(&b, "relaxation", ["off", "on"]);
        let spacing = spacing?;
        Some(ParticleParams {
            spacing,
            kernel: kernel?,
            smoothing: smoothing?,
            thickness: thickness?.unwrap_or(spacing),
            relaxation: relaxation?.is_some_and(|e| e.on),
            origin: st.span,
        })
    }
}

fn describe(v: &Sym) -> String {
    match v {
        Sym::Scalar(_, d) => format!("a scalar in {d}"),
        Sym::Vector(c, d) => format!("a {}-vector in {d}", c.len()),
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
