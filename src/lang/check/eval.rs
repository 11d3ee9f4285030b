//! Expressions → values with dimensions: `let` bindings, arithmetic on quantities, unit resolution.

use crate::field::{Func, Node, Op, Uses, Var};
use crate::lang::ast::{BinOp, Expr, ExprKind};
use crate::lang::diagnostics::{suggest, Code, Diagnostic};
use crate::lang::source::Span;
use crate::lang::units::{self, Dim};
use std::collections::BTreeMap;

/// The functions an expression may call, with their argument count (0: two or more).
pub const FUNCTIONS: &[(&str, usize)] = &[
    ("sin", 1),
    ("cos", 1),
    ("tan", 1),
    ("exp", 1),
    ("ln", 1),
    ("sqrt", 1),
    ("tanh", 1),
    ("abs", 1),
    ("min", 0),
    ("max", 0),
];

/// A constant value: a scalar or a vector, with one dimension.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A scalar quantity in SI.
    Scalar(f64, Dim),
    /// A vector quantity in SI (2 or 3 components, all of one dimension).
    Vector(Vec<f64>, Dim),
}

/// A value that may depend on position and time (`x y z t`): a scalar or a vector field, with
/// one dimension. Without a variable its nodes are constants.
#[derive(Clone, Debug, PartialEq)]
pub enum Sym {
    /// A scalar field in SI.
    Scalar(Node, Dim),
    /// A vector field in SI (2 or 3 components, all of one dimension).
    Vector(Vec<Node>, Dim),
}

impl Sym {
    /// The dimension.
    pub fn dim(&self) -> Dim {
        match self {
            Sym::Scalar(_, d) | Sym::Vector(_, d) => *d,
        }
    }

    /// The variables it depends on.
    pub fn uses(&self) -> Uses {
        match self {
            Sym::Scalar(n, _) => n.uses(),
            Sym::Vector(c, _) => c.iter().fold(Uses::NONE, |u, n| u.union(n.uses())),
        }
    }

    /// The constant it is, where it has no variable.
    pub fn constant(&self) -> Option<Value> {
        Some(match self {
            Sym::Scalar(n, d) => Value::Scalar(n.constant()?, *d),
            Sym::Vector(c, d) => Value::Vector(c.iter().map(Node::constant).collect::<Option<_>>()?, *d),
        })
    }

    /// A description for messages: `a scalar in m/s`.
    pub fn describe(&self) -> String {
        match self {
            Sym::Scalar(_, d) => format!("a scalar in {d}"),
            Sym::Vector(c, d) => format!("a {}-component vector in {d}", c.len()),
        }
    }
}

/// A plain zero: zero in any unit.
fn bare_zero(n: &Node, d: Dim) -> bool {
    n.constant() == Some(0.0) && d.is_none()
}

/// A bound name.
#[derive(Clone, Debug)]
pub struct Binding {
    /// Its value (a field where it names `x y z t`).
    pub value: Sym,
    /// Where it is bound.
    pub span: Span,
}

/// The bindings visible to an expression.
#[derive(Default)]
pub struct Env {
    /// Name → binding, ordered so that suggestions are deterministic.
    pub bindings: BTreeMap<String, Binding>,
}

/// Where a field may stand, for the refusal elsewhere.
pub const FIELD_PLACES: &str =
    "a fill's `velocity` and `pressure`, a wall's `velocity` (of `t`) and `surface_velocity`, a `body_force` and a `reference exact` velocity";

impl Env {
    /// Evaluates an expression that must be a constant: one that names `x`, `y`, `z` or `t` is
    /// refused (`field_not_allowed`), pointing at the variable.
    pub fn eval(&self, e: &Expr) -> Result<Value, Diagnostic> {
        let v = self.field(e)?;
        match v.constant() {
            Some(c) => Ok(c),
            None => {
                let (name, span) = self.first_variable(e).unwrap_or(("x", e.span));
                Err(Diagnostic::error(
                    Code::FieldNotAllowed,
                    span,
                    format!("this value is one number, but `{name}` varies"),
                    format!("`{name}` makes it a field"),
                )
                .with_help(format!("position and time may appear only in {FIELD_PLACES}")))
            }
        }
    }

    /// Evaluates an expression that may depend on position and time.
    pub fn field(&self, e: &Expr) -> Result<Sym, Diagnostic> {
        let v = self.eval_inner(e)?;
        let finite = match &v {
            Sym::Scalar(x, _) => x.constant().is_none_or(f64::is_finite),
            Sym::Vector(c, _) => c.iter().all(|x| x.constant().is_none_or(f64::is_finite)),
        };
        if !finite {
            return Err(Diagnostic::error(
                Code::BadArithmetic,
                e.span,
                "this value is not a finite number",
                "overflows or divides by zero",
            )
            .with_help("values must be finite: check the exponent and any division"));
        }
        Ok(v)
    }

    /// The first name in `e` that stands for a variable, directly or through a binding.
    pub fn first_variable<'e>(&'e self, e: &'e Expr) -> Option<(&'e str, Span)> {
        self.first_use(e, None)
    }

    /// Where `e` first names the variable `v`, directly or through a binding.
    pub fn first_variable_named(&self, e: &Expr, v: Var) -> Option<Span> {
        self.first_use(e, Some(v)).map(|(_, span)| span)
    }

    /// The first name in `e` that stands for `wanted` (any variable for `None`).
    fn first_use<'e>(&'e self, e: &'e Expr, wanted: Option<Var>) -> Option<(&'e str, Span)> {
        match &e.kind {
            ExprKind::Number { .. } => None,
            ExprKind::Name(id) => {
                let uses = match self.bindings.get(&id.name) {
                    Some(b) => b.value.uses(),
                    None => Var::from_name(&id.name).map_or(Uses::NONE, Uses::of),
                };
                let found = wanted.map_or(!uses.is_constant(), |v| uses.has(v));
                found.then_some((id.name.as_str(), id.span))
            }
            ExprKind::Neg(x) => self.first_use(x, wanted),
            ExprKind::Binary(_, a, b) => self.first_use(a, wanted).or_else(|| self.first_use(b, wanted)),
            ExprKind::Tuple(items) | ExprKind::Call(_, items) => items.iter().find_map(|i| self.first_use(i, wanted)),
        }
    }

    fn eval_inner(&self, e: &Expr) -> Result<Sym, Diagnostic> {
        match &e.kind {
            ExprKind::Number { value, unit } => {
                let mut factor = 1.0;
                let mut dim = Dim::NONE;
                for f in unit {
                    let Some((uf, ud)) = units::lookup(&f.symbol) else {
                        return Err(Diagnostic::error(
                            Code::UnknownUnit,
                            f.span,
                            format!("`{}` is not a unit", f.symbol),
                            "unknown unit",
                        )
                        .with_help(suggest(&f.symbol, units::COMMON_SYMBOLS.iter().copied())));
                    };
                    factor *= uf.powi(f.power);
                    dim = dim * ud.powi(f.power);
                }
                Ok(Sym::Scalar(Node::Const(value * factor), dim))
            }
            ExprKind::Name(id) => match self.bindings.get(&id.name) {
                Some(b) => Ok(b.value.clone()),
                // `pi`, `x y z t` unless a `let` binds the name.
                None if id.name == "pi" => Ok(Sym::Scalar(Node::Const(std::f64::consts::PI), Dim::NONE)),
                None if Var::from_name(&id.name).is_some() => {
                    let v = Var::from_name(&id.name).unwrap_or(Var::X);
                    Ok(Sym::Scalar(Node::Var(v), if v == Var::T { Dim::TIME } else { Dim::LENGTH }))
                }
                None => Err(Diagnostic::error(
                    Code::UnknownName,
                    id.span,
                    format!("`{}` is not defined", id.name),
                    "no `let` binds this name before here",
                )
                .with_help(
                    match super::super::diagnostics::closest(&id.name, self.bindings.keys().map(String::as_str)) {
                        Some(c) => format!("did you mean `{c}`?"),
                        None => format!("define it first: `let {} = ...`", id.name),
                    },
                )),
            },
            ExprKind::Neg(x) => Ok(match self.eval_inner(x)? {
                Sym::Scalar(v, d) => Sym::Scalar(Node::negate(v), d),
                Sym::Vector(c, d) => Sym::Vector(c.into_iter().map(Node::negate).collect(), d),
            }),
            ExprKind::Tuple(items) => {
                let mut comps = Vec::new();
                let mut dim: Option<(Dim, Span)> = None;
                for it in items {
                    match self.eval_inner(it)? {
                        Sym::Scalar(v, d) => {
                            // A bare 0 is zero in any unit: `(2e-4 m/s^2, 0)`.
                            match dim {
                                _ if bare_zero(&v, d) => {}
                                Some((d0, s0)) if d0 != d => {
                                    return Err(Diagnostic::error(
                                        Code::DimensionMismatch,
                                        it.span,
                                        format!("vector components differ in dimension: {d0} and {d}"),
                                        format!("this component is in {d}"),
                                    )
                                    .with_label(s0, format!("this one is in {d0}"))
                                    .with_help("all components of a vector share one unit dimension"));
                                }
                                Some(_) => {}
                                None => dim = Some((d, it.span)),
                            }
                            comps.push(v);
                        }
                        Sym::Vector(..) => {
                            return Err(Diagnostic::error(
                                Code::WrongKind,
                                it.span,
                                "a vector cannot be a component of a vector",
                                "this is a vector",
                            )
                            .with_help("write each component as a scalar: `(x, y)` or `(x, y, z)`"))
                        }
                    }
                }
                if !(2..=3).contains(&comps.len()) {
                    return Err(Diagnostic::error(
                        Code::VectorSize,
                        e.span,
                        format!("a vector has 2 or 3 components, this one has {}", comps.len()),
                        "vector",
                    )
                    .with_help("write `(x, y)` in a 2d space and `(x, y, z)` in a 3d space"));
                }
                Ok(Sym::Vector(comps, dim.map(|d| d.0).unwrap_or(Dim::NONE)))
            }
            ExprKind::Call(f, args) => self.call(f, args, e),
            ExprKind::Binary(op, a, b) => {
                let va = self.eval_inner(a)?;
                if *op == BinOp::Pow {
                    return self.power(va, a, b);
                }
                let vb = self.eval_inner(b)?;
                self.binary(*op, va, vb, e, a, b)
            }
        }
    }

    /// A function of the closed set [`FUNCTIONS`]: the transcendental ones take and give a plain
    /// number, `sqrt` halves its argument's dimension, `abs`, `min` and `max` keep it. Domains are
    /// checked where the argument is a constant; a field's are checked where it is evaluated.
    fn call(&self, f: &crate::lang::ast::Ident, args: &[Expr], e: &Expr) -> Result<Sym, Diagnostic> {
        let Some(&(name, arity)) = FUNCTIONS.iter().find(|(n, _)| *n == f.name) else {
            let names: Vec<&str> = FUNCTIONS.iter().map(|(n, _)| *n).collect();
            return Err(Diagnostic::error(
                Code::UnknownName,
                f.span,
                format!("`{}` is not a function sdpd knows", f.name),
                "unknown function",
            )
            .with_help(match super::super::diagnostics::closest(&f.name, names.iter().copied()) {
                Some(c) => format!("did you mean `{c}`? The functions are {}", names.join(", ")),
                None => format!("the functions are {}", names.join(", ")),
            }));
        };
        let func = Func::from_name(name).unwrap_or(Func::Abs);
        let many = arity == 0;
        if (many && args.len() < 2) || (!many && args.len() != arity) {
            let want = if many { "two or more arguments".to_string() } else { "one argument".to_string() };
            return Err(Diagnostic::error(
                Code::WrongKind,
                e.span,
                format!("`{name}` takes {want}, found {}", args.len()),
                "this call",
            )
            .with_help(format!("write `{name}({})`", if many { "a, b" } else { "x" })));
        }
        let mut values = Vec::new();
        for a in args {
            match self.eval_inner(a)? {
                Sym::Scalar(v, d) => values.push((v, d, a.span)),
                Sym::Vector(..) => {
                    return Err(Diagnostic::error(
                        Code::WrongKind,
                        a.span,
                        format!("`{name}` takes a scalar, found a vector"),
                        "a vector",
                    )
                    .with_help("apply it to each component"))
                }
            }
        }
        let (d, span) = (values[0].1, values[0].2);
        let x = values[0].0.constant();
        let plain = |d: Dim| -> Result<(), Diagnostic> {
            if d.is_none() {
                return Ok(());
            }
            Err(Diagnostic::error(
                Code::DimensionMismatch,
                span,
                format!("`{name}` takes a plain number, found {d}"),
                format!("this is in {d}"),
            )
            .with_help(format!("divide by a quantity of the same dimension, e.g. `{name}(2 * pi * x / L)`")))
        };
        let domain = |ok: fn(f64) -> bool, what: &str| -> Result<(), Diagnostic> {
            match x {
                Some(x) if !ok(x) => Err(Diagnostic::error(
                    Code::BadArithmetic,
                    span,
                    format!("`{name}` of {x:e} is not defined"),
                    what.to_string(),
                )
                .with_help(format!("`{name}` needs {what}"))),
                _ => Ok(()),
            }
        };
        let out_dim = match name {
            "sin" | "cos" | "tan" | "exp" | "tanh" => {
                plain(d)?;
                Dim::NONE
            }
            "ln" => {
                plain(d)?;
                domain(|x| x > 0.0, "a positive argument")?;
                Dim::NONE
            }
            "sqrt" => {
                domain(|x| x >= 0.0, "a non-negative argument")?;
                let halves = [d.m, d.kg, d.s, d.k].iter().all(|e| e % 2 == 0);
                if !halves {
                    return Err(Diagnostic::error(
                        Code::BadArithmetic,
                        span,
                        format!("the square root of {d} has no unit sdpd can express"),
                        format!("this is in {d}"),
                    )
                    .with_help("take the root of a quantity whose unit has even powers (m², m²/s², ...)"));
                }
                Dim { m: d.m / 2, kg: d.kg / 2, s: d.s / 2, k: d.k / 2 }
            }
            "abs" => d,
            _ => {
                // A bare 0 is zero in any unit, as in a vector: `max(0, u)`.
                let (d, span) = values.iter().find(|v| !bare_zero(&v.0, v.1)).map_or((d, span), |v| (v.1, v.2));
                for (vk, dk, sk) in &values {
                    if *dk != d && !bare_zero(vk, *dk) {
                        return Err(Diagnostic::error(
                            Code::DimensionMismatch,
                            *sk,
                            format!("`{name}` compares quantities of one dimension: {d} and {dk}"),
                            format!("this is in {dk}"),
                        )
                        .with_label(span, format!("this is in {d}"))
                        .with_help("give every argument the same unit dimension"));
                    }
                }
                d
            }
        };
        Ok(Sym::Scalar(Node::call(func, values.into_iter().map(|v| v.0).collect()), out_dim))
    }

    fn power(&self, base: Sym, a: &Expr, b: &Expr) -> Result<Sym, Diagnostic> {
        let exp = self.eval_inner(b)?;
        let Sym::Scalar(p, pd) = exp else {
            return Err(Diagnostic::error(Code::WrongKind, b.span, "an exponent must be a number", "vector exponent")
                .with_help("write a plain number after `^`"));
        };
        if !pd.is_none() {
            return Err(Diagnostic::error(
                Code::DimensionMismatch,
                b.span,
                format!("an exponent must be a plain number, found {pd}"),
                "has a unit",
            )
            .with_help("write a plain number after `^`"));
        }
        let Some(p) = p.constant() else {
            return Err(Diagnostic::error(
                Code::FieldNotAllowed,
                b.span,
                "an exponent must be one number, not a field",
                "varies with position or time",
            )
            .with_help("write the varying part as `exp(ln(a) * b)` or move it out of the exponent"));
        };
        let Sym::Scalar(x, d) = base else {
            return Err(Diagnostic::error(Code::WrongKind, a.span, "a vector cannot be raised to a power", "vector")
                .with_help("raise the components, or use a scalar"));
        };
        if !d.is_none() && (p.fract() != 0.0 || p.abs() > 16.0) {
            return Err(Diagnostic::error(
                Code::BadArithmetic,
                b.span,
                "a quantity with a unit can only be raised to a whole power",
                "not a whole number",
            )
            .with_help(format!("{d} to a fractional power has no unit sdpd can express")));
        }
        Ok(Sym::Scalar(Node::pow(x, p), d.powi(p as i32)))
    }

    fn binary(&self, op: BinOp, va: Sym, vb: Sym, e: &Expr, a: &Expr, b: &Expr) -> Result<Sym, Diagnostic> {
        use Sym::*;
        let mismatch = |da: Dim, db: Dim| {
            Diagnostic::error(
                Code::DimensionMismatch,
                e.span,
                format!("cannot {} {da} and {db}", if op == BinOp::Add { "add" } else { "subtract" }),
                "dimensions differ",
            )
            .with_label(a.span, format!("{da}"))
            .with_label(b.span, format!("{db}"))
            .with_help("both sides of + and - must have the same dimension")
        };
        let div_zero = |y: &Node| -> Result<(), Diagnostic> {
            if y.constant() != Some(0.0) {
                return Ok(());
            }
            Err(Diagnostic::error(Code::BadArithmetic, b.span, "division by zero", "this is zero")
                .with_help("divide by a non-zero value"))
        };
        let add = if op == BinOp::Add { Op::Add } else { Op::Sub };
        match (op, va, vb) {
            (BinOp::Add | BinOp::Sub, Scalar(x, dx), Scalar(y, dy)) => {
                // A bare 0 adopts the other side's dimension.
                let d = if bare_zero(&x, dx) {
                    dy
                } else if bare_zero(&y, dy) {
                    dx
                } else if dx != dy {
                    return Err(mismatch(dx, dy));
                } else {
                    dx
                };
                Ok(Scalar(Node::bin(add, x, y), d))
            }
            (BinOp::Add | BinOp::Sub, Vector(x, dx), Vector(y, dy)) => {
                if x.len() != y.len() {
                    return Err(Diagnostic::error(
                        Code::VectorSize,
                        e.span,
                        format!("cannot combine a {}-vector with a {}-vector", x.len(), y.len()),
                        "sizes differ",
                    )
                    .with_help("both vectors need the same number of components"));
                }
                if dx != dy && !dx.is_none() && !dy.is_none() {
                    return Err(mismatch(dx, dy));
                }
                let d = if dx.is_none() { dy } else { dx };
                Ok(Vector(x.into_iter().zip(y).map(|(p, q)| Node::bin(add, p, q)).collect(), d))
            }
            (BinOp::Add | BinOp::Sub, l, r) => Err(Diagnostic::error(
                Code::WrongKind,
                e.span,
                format!("cannot add or subtract {} and {}", l.describe(), r.describe()),
                "scalar and vector",
            )
            .with_help("add scalars to scalars and vectors to vectors")),
            (BinOp::Mul, Scalar(x, dx), Scalar(y, dy)) => Ok(Scalar(Node::bin(Op::Mul, x, y), dx * dy)),
            (BinOp::Mul, Scalar(s, ds), Vector(c, dc)) | (BinOp::Mul, Vector(c, dc), Scalar(s, ds)) => {
                Ok(Vector(c.into_iter().map(|v| Node::bin(Op::Mul, v, s.clone())).collect(), dc * ds))
            }
            (BinOp::Div, Scalar(x, dx), Scalar(y, dy)) => {
                div_zero(&y)?;
                Ok(Scalar(Node::bin(Op::Div, x, y), dx / dy))
            }
            (BinOp::Div, Vector(c, dc), Scalar(s, ds)) => {
                div_zero(&s)?;
                Ok(Vector(c.into_iter().map(|v| Node::bin(Op::Div, v, s.clone())).collect(), dc / ds))
            }
            (_, l, r) => Err(Diagnostic::error(
                Code::WrongKind,
                e.span,
                format!("cannot multiply or divide {} by {}", l.describe(), r.describe()),
                "vector arithmetic",
            )
            .with_help("vectors can be scaled by scalars, added and subtracted")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::source::Sources;

    fn eval(text: &str) -> Result<Value, Diagnostic> {
        let mut sources = Sources::new();
        let e = crate::lang::parse::parse_set_value(&mut sources, "x", text).expect("parses");
        let mut env = Env::default();
        let span = e.span;
        env.bindings.insert("L".into(), Binding { value: Sym::Scalar(Node::Const(2e-3), Dim::LENGTH), span });
        env.eval(&e)
    }

    fn scalar(text: &str) -> (f64, Dim) {
        match eval(text).unwrap_or_else(|d| panic!("{text}: {}", d.message)) {
            Value::Scalar(v, d) => (v, d),
            v => panic!("{text}: {v:?}"),
        }
    }

    #[test]
    fn functions_take_and_give_the_dimensions_they_should() {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        let (v, d) = scalar("sin(pi / 2)");
        assert!(close(v, 1.0) && d.is_none());
        let (v, d) = scalar("cos(2 * pi * 0.5 mm / L)");
        assert!(close(v, (std::f64::consts::PI * 0.5).cos()) && d.is_none());
        let (v, d) = scalar("exp(ln(3))");
        assert!(close(v, 3.0) && d.is_none());
        let (v, d) = scalar("sqrt(4 m^2/s^2)");
        assert!(close(v, 2.0) && d == Dim::VELOCITY);
        let (v, d) = scalar("max(0, -2 m/s, 1 mm/s)");
        assert!(close(v, 1e-3) && d == Dim::VELOCITY);
        let (v, d) = scalar("min(L, 1 mm) + abs(-1 mm)");
        assert!(close(v, 2e-3) && d == Dim::LENGTH);
        let (v, _) = scalar("tanh(0) + tan(0)");
        assert!(close(v, 0.0));
    }

    #[test]
    fn a_function_with_the_wrong_argument_says_why() {
        let code = |t: &str| eval(t).err().map(|d| (d.code, d.message)).unwrap_or_else(|| panic!("{t} evaluated"));
        let (c, m) = code("sin(L)");
        assert_eq!(c, Code::DimensionMismatch);
        assert!(m.contains("plain number") && m.contains('m'), "{m}");
        assert_eq!(code("sqrt(2 m)").0, Code::BadArithmetic);
        assert_eq!(code("sqrt(-1)").0, Code::BadArithmetic);
        assert_eq!(code("ln(0)").0, Code::BadArithmetic);
        assert_eq!(code("min(1 m, 1 s)").0, Code::DimensionMismatch);
        assert_eq!(code("min(1 m)").0, Code::WrongKind);
        assert_eq!(code("sin((1, 2))").0, Code::WrongKind);
        let (c, m) = code("sine(1)");
        assert_eq!(c, Code::UnknownName);
        assert!(m.contains("sine"), "{m}");
        assert!(eval("sine(1)").unwrap_err().help.unwrap_or_default().contains("did you mean `sin`"));
    }
}
