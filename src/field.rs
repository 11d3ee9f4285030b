//! Fields: values that vary with position and time, written in the language as expressions of
//! `x`, `y`, `z` and `t` (`U * sin(2 * pi * x / L)`). The checker builds them with units resolved
//! to SI and constant parts folded; the lowering evaluates them at each particle and the solver at
//! each step. A field with no variable left is a constant and costs nothing at run time.

use glam::DVec3;
use std::fmt;

/// A variable of a field.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Var {
    /// Position x, m.
    X,
    /// Position y, m.
    Y,
    /// Position z, m.
    Z,
    /// Time, s.
    T,
}

impl Var {
    /// Every variable, in the order of [`Var::NAMES`].
    pub const ALL: [Var; 4] = [Var::X, Var::Y, Var::Z, Var::T];
    /// The language names.
    pub const NAMES: [&'static str; 4] = ["x", "y", "z", "t"];

    /// The variable a name stands for.
    pub fn from_name(name: &str) -> Option<Var> {
        Self::NAMES.iter().position(|n| *n == name).map(|i| Self::ALL[i])
    }

    /// The language name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    fn bit(self) -> u8 {
        1 << self as u8
    }
}

/// The set of variables a field depends on.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Uses(u8);

impl Uses {
    /// No variable: a constant.
    pub const NONE: Uses = Uses(0);

    /// Just `v`.
    pub fn of(v: Var) -> Uses {
        Uses(v.bit())
    }

    /// True if `v` is among them.
    pub fn has(self, v: Var) -> bool {
        self.0 & v.bit() != 0
    }

    /// True if any of `x`, `y`, `z`.
    pub fn space(self) -> bool {
        self.has(Var::X) || self.has(Var::Y) || self.has(Var::Z)
    }

    /// True if `t`.
    pub fn time(self) -> bool {
        self.has(Var::T)
    }

    /// True if none.
    pub fn is_constant(self) -> bool {
        self.0 == 0
    }

    /// Both sets.
    pub fn union(self, o: Uses) -> Uses {
        Uses(self.0 | o.0)
    }

    /// The variables, in `x y z t` order.
    pub fn vars(self) -> impl Iterator<Item = Var> {
        Var::ALL.into_iter().filter(move |v| self.has(*v))
    }
}

/// The functions an expression may call.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Func {
    /// sine
    Sin,
    /// cosine
    Cos,
    /// tangent
    Tan,
    /// exponential
    Exp,
    /// natural logarithm
    Ln,
    /// square root
    Sqrt,
    /// hyperbolic tangent
    Tanh,
    /// absolute value
    Abs,
    /// smallest argument
    Min,
    /// largest argument
    Max,
}

impl Func {
    /// Every function, in the order of [`Func::NAMES`].
    pub const ALL: [Func; 10] =
        [Func::Sin, Func::Cos, Func::Tan, Func::Exp, Func::Ln, Func::Sqrt, Func::Tanh, Func::Abs, Func::Min, Func::Max];
    /// The language names.
    pub const NAMES: [&'static str; 10] = ["sin", "cos", "tan", "exp", "ln", "sqrt", "tanh", "abs", "min", "max"];

    /// The function a name stands for.
    pub fn from_name(name: &str) -> Option<Func> {
        Self::NAMES.iter().position(|n| *n == name).map(|i| Self::ALL[i])
    }

    /// The language name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// True for `min` and `max`, which take two or more arguments.
    pub fn variadic(self) -> bool {
        matches!(self, Func::Min | Func::Max)
    }

    /// The value at `args` (one argument, or two or more for `min` and `max`).
    pub fn apply(self, args: &[f64]) -> f64 {
        let x = args[0];
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Sqrt => x.sqrt(),
            Func::Tanh => x.tanh(),
            Func::Abs => x.abs(),
            Func::Min => args[1..].iter().fold(x, |m, v| m.min(*v)),
            Func::Max => args[1..].iter().fold(x, |m, v| m.max(*v)),
        }
    }
}

/// An arithmetic operator.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Op {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
}

impl Op {
    fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Op::Add => a + b,
            Op::Sub => a - b,
            Op::Mul => a * b,
            Op::Div => a / b,
        }
    }

    fn symbol(self) -> &'static str {
        match self {
            Op::Add => "+",
            Op::Sub => "-",
            Op::Mul => "*",
            Op::Div => "/",
        }
    }
}

/// A scalar expression in SI units. Built through [`Node::negate`], [`Node::bin`], [`Node::pow`] and
/// [`Node::call`], which fold constant operands, so that an expression without variables is one
/// [`Node::Const`] holding the same `f64` that plain arithmetic gives.
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    /// A number.
    Const(f64),
    /// A variable.
    Var(Var),
    /// `-a`
    Neg(Box<Node>),
    /// `a op b`
    Bin(Op, Box<Node>, Box<Node>),
    /// `a ^ p`, a constant power.
    Pow(Box<Node>, f64),
    /// `f(a, ...)`
    Call(Func, Vec<Node>),
}

impl Node {
    /// The value where it has no variable.
    pub fn constant(&self) -> Option<f64> {
        match self {
            Node::Const(v) => Some(*v),
            _ => None,
        }
    }

    /// `-a`, folded.
    pub fn negate(a: Node) -> Node {
        match a {
            Node::Const(v) => Node::Const(-v),
            a => Node::Neg(Box::new(a)),
        }
    }

    /// `a op b`, folded.
    pub fn bin(op: Op, a: Node, b: Node) -> Node {
        match (a, b) {
            (Node::Const(x), Node::Const(y)) => Node::Const(op.apply(x, y)),
            (a, b) => Node::Bin(op, Box::new(a), Box::new(b)),
        }
    }

    /// `a ^ p`, folded.
    pub fn pow(a: Node, p: f64) -> Node {
        match a {
            Node::Const(x) => Node::Const(x.powf(p)),
            a => Node::Pow(Box::new(a), p),
        }
    }

    /// `f(args)`, folded.
    pub fn call(f: Func, args: Vec<Node>) -> Node {
        match args.iter().map(Node::constant).collect::<Option<Vec<f64>>>() {
            Some(values) => Node::Const(f.apply(&values)),
            None => Node::Call(f, args),
        }
    }

    /// The variables it depends on.
    pub fn uses(&self) -> Uses {
        match self {
            Node::Const(_) => Uses::NONE,
            Node::Var(v) => Uses::of(*v),
            Node::Neg(a) | Node::Pow(a, _) => a.uses(),
            Node::Bin(_, a, b) => a.uses().union(b.uses()),
            Node::Call(_, args) => args.iter().fold(Uses::NONE, |u, a| u.union(a.uses())),
        }
    }

    /// The value at `vars` = `[x, y, z, t]` (SI).
    pub fn eval(&self, vars: &[f64; 4]) -> f64 {
        match self {
            Node::Const(v) => *v,
            Node::Var(v) => vars[*v as usize],
            Node::Neg(a) => -a.eval(vars),
            Node::Bin(op, a, b) => op.apply(a.eval(vars), b.eval(vars)),
            Node::Pow(a, p) => a.eval(vars).powf(*p),
            Node::Call(f, args) => {
                let mut values = [0.0; 8];
                if args.len() <= values.len() {
                    for (v, a) in values.iter_mut().zip(args) {
                        *v = a.eval(vars);
                    }
                    f.apply(&values[..args.len()])
                } else {
                    f.apply(&args.iter().map(|a| a.eval(vars)).collect::<Vec<_>>())
                }
            }
        }
    }
}

impl Node {
    fn precedence(&self) -> u8 {
        match self {
            Node::Bin(Op::Add | Op::Sub, ..) => 1,
            Node::Bin(Op::Mul | Op::Div, ..) => 2,
            Node::Neg(_) => 3,
            Node::Pow(..) => 4,
            Node::Const(v) if *v < 0.0 => 3,
            _ => 5,
        }
    }

    /// Writes `self` as an operand of an operator of precedence `outer`; `right` for the right
    /// operand of a left-associative one (`a - (b - c)`).
    fn operand(&self, f: &mut fmt::Formatter<'_>, outer: u8, right: bool) -> fmt::Result {
        let p = self.precedence();
        if p < outer || (right && p == outer && p < 4) {
            write!(f, "({self})")
        } else {
            write!(f, "{self}")
        }
    }
}

impl fmt::Display for Node {
    /// In SI, with the parentheses precedence needs: what the lowering prints.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Node::Const(v) => write!(f, "{v:e}"),
            Node::Var(v) => write!(f, "{}", v.name()),
            Node::Neg(a) => {
                write!(f, "-")?;
                a.operand(f, 4, false)
            }
            Node::Bin(op, a, b) => {
                let p = self.precedence();
                a.operand(f, p, false)?;
                write!(f, " {} ", op.symbol())?;
                b.operand(f, p, true)
            }
            Node::Pow(a, p) => {
                a.operand(f, 5, false)?;
                write!(f, "^{p}")
            }
            Node::Call(func, args) => {
                write!(f, "{}(", func.name())?;
                for (k, a) in args.iter().enumerate() {
                    if k > 0 {
                        write!(f, ", ")?;
                    }
                    write!(f, "{a}")?;
                }
                write!(f, ")")
            }
        }
    }
}

/// A vector field in SI: three components (z zero in 2D).
#[derive(Clone, Debug, PartialEq)]
pub struct VectorField {
    comps: [Node; 3],
    uses: Uses,
}

impl Default for VectorField {
    fn default() -> Self {
        VectorField::constant(DVec3::ZERO)
    }
}

impl From<DVec3> for VectorField {
    fn from(v: DVec3) -> Self {
        VectorField::constant(v)
    }
}

impl VectorField {
    /// The same vector everywhere, always.
    pub fn constant(v: DVec3) -> Self {
        VectorField { comps: [Node::Const(v.x), Node::Const(v.y), Node::Const(v.z)], uses: Uses::NONE }
    }

    /// From components (a missing z is zero).
    pub fn new(comps: Vec<Node>) -> Self {
        let mut it = comps.into_iter();
        let mut next = || it.next().unwrap_or(Node::Const(0.0));
        let comps = [next(), next(), next()];
        let uses = comps.iter().fold(Uses::NONE, |u, c| u.union(c.uses()));
        VectorField { comps, uses }
    }

    /// The variables it depends on.
    pub fn uses(&self) -> Uses {
        self.uses
    }

    /// The vector, where it has no variable.
    pub fn as_constant(&self) -> Option<DVec3> {
        Some(DVec3::new(self.comps[0].constant()?, self.comps[1].constant()?, self.comps[2].constant()?))
    }

    /// True where it is zero everywhere, always.
    pub fn is_zero(&self) -> bool {
        self.as_constant() == Some(DVec3::ZERO)
    }

    /// The value at `p` (m) and `t` (s).
    pub fn at(&self, p: DVec3, t: f64) -> DVec3 {
        let vars = [p.x, p.y, p.z, t];
        DVec3::new(self.comps[0].eval(&vars), self.comps[1].eval(&vars), self.comps[2].eval(&vars))
    }

    /// Points of the box `lo..hi` spread `per_axis + 1` to an axis the field depends on (the middle
    /// of the others); an unbounded side is taken at 0.
    fn lattice(&self, lo: DVec3, hi: DVec3, per_axis: usize) -> Vec<DVec3> {
        let n = |a: usize| if self.uses.has(Var::ALL[a]) { per_axis } else { 0 };
        let frac = |k: usize, n: usize| if n == 0 { 0.5 } else { k as f64 / n as f64 };
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let mut out = Vec::new();
        for i in 0..=n(0) {
            for j in 0..=n(1) {
                for k in 0..=n(2) {
                    let p = lo + (hi - lo) * DVec3::new(frac(i, n(0)), frac(j, n(1)), frac(k, n(2)));
                    out.push(DVec3::new(finite(p.x), finite(p.y), finite(p.z)));
                }
            }
        }
        out
    }

    /// The largest magnitude over a lattice of the box `lo..hi` (17 points an axis, 2D boxes flat
    /// in z) and 65 times in `0..=until`: a characteristic size for the step-size rules.
    pub fn peak(&self, lo: DVec3, hi: DVec3, until: f64) -> f64 {
        if let Some(v) = self.as_constant() {
            return v.length();
        }
        let times = if self.uses.time() { 64 } else { 0 };
        let points = self.lattice(lo, hi, 16);
        let mut peak: f64 = 0.0;
        for it in 0..=times {
            let t = if times == 0 { 0.0 } else { until * it as f64 / times as f64 };
            for p in &points {
                let v = self.at(*p, t).length();
                if v.is_finite() {
                    peak = peak.max(v);
                }
            }
        }
        peak
    }

    /// The shortest time over which the field changes by its own size, `max|f| / max|∂f/∂t|`, over
    /// a lattice of the box (9 points an axis) and 257 times in `0..=until` (central differences);
    /// `None` for a field constant in time.
    pub fn time_scale(&self, lo: DVec3, hi: DVec3, until: f64) -> Option<f64> {
        if !self.uses.time() || until <= 0.0 {
            return None;
        }
        let peak = self.peak(lo, hi, until);
        let points = self.lattice(lo, hi, 8);
        let eps = until * 1e-6;
        let mut rate: f64 = 0.0;
        for it in 0..=256 {
            let t = until * it as f64 / 256.0;
            let (t0, t1) = ((t - eps).max(0.0), t + eps);
            for p in &points {
                let d = (self.at(*p, t1) - self.at(*p, t0)).length() / (t1 - t0);
                if d.is_finite() {
                    rate = rate.max(d);
                }
            }
        }
        (rate > 0.0 && peak > 0.0).then(|| peak / rate)
    }

    /// `∫_0^t` of a field of time alone (a wall's displacement), by Simpson's rule on 256
    /// intervals; exact `v t` for a constant.
    pub fn integral(&self, t: f64) -> DVec3 {
        if let Some(v) = self.as_constant() {
            return v * t;
        }
        const N: usize = 256;
        let h = t / N as f64;
        let mut s = self.at(DVec3::ZERO, 0.0) + self.at(DVec3::ZERO, t);
        for k in 1..N {
            s += self.at(DVec3::ZERO, k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * (h / 3.0)
    }

    /// The sum of two fields (folded where both are constant: the plain vector sum).
    pub fn plus(&self, o: &VectorField) -> VectorField {
        let [a, b, c] = self.comps.clone();
        let [p, q, r] = o.comps.clone();
        VectorField::new(vec![Node::bin(Op::Add, a, p), Node::bin(Op::Add, b, q), Node::bin(Op::Add, c, r)])
    }

    /// The components in SI, for the lowering's summary: `(a, b)` or `(a, b, c)`.
    pub fn describe(&self, dim: usize) -> String {
        let parts: Vec<String> = self.comps[..dim].iter().map(|c| c.to_string()).collect();
        format!("({})", parts.join(", "))
    }
}

/// A scalar field in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct ScalarField {
    node: Node,
    uses: Uses,
}

impl ScalarField {
    /// From its expression.
    pub fn new(node: Node) -> Self {
        let uses = node.uses();
        ScalarField { node, uses }
    }

    /// The variables it depends on.
    pub fn uses(&self) -> Uses {
        self.uses
    }

    /// The value at `p` (m) and `t` (s).
    pub fn at(&self, p: DVec3, t: f64) -> f64 {
        self.node.eval(&[p.x, p.y, p.z, t])
    }

    /// The expression in SI, for the lowering's summary.
    pub fn describe(&self) -> String {
        self.node.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x() -> Node {
        Node::Var(Var::X)
    }

    #[test]
    fn constant_operands_fold_to_the_plain_arithmetic() {
        let e = Node::bin(Op::Mul, Node::Const(2.0), Node::call(Func::Sin, vec![Node::Const(0.3)]));
        assert_eq!(e, Node::Const(2.0 * 0.3f64.sin()));
        assert!(e.uses().is_constant());
        let f = Node::bin(Op::Add, x(), Node::pow(Node::Const(3.0), 2.0));
        assert_eq!(f.uses(), Uses(Var::X.bit()));
        assert_eq!(f.eval(&[1.5, 0.0, 0.0, 0.0]), 10.5);
    }

    #[test]
    fn a_field_evaluates_peaks_and_integrates() {
        let t = Node::Var(Var::T);
        let w = Node::bin(Op::Mul, Node::Const(2.0), t);
        let f = VectorField::new(vec![Node::call(Func::Cos, vec![w]), Node::Const(0.0)]);
        assert!(f.uses().time() && !f.uses().space());
        assert!((f.at(DVec3::ZERO, 0.5).x - 1f64.cos()).abs() < 1e-15);
        // ∫ cos 2t = sin(2t)/2.
        assert!((f.integral(1.0).x - 2f64.sin() / 2.0).abs() < 1e-9);
        assert!((f.peak(DVec3::ZERO, DVec3::ONE, 10.0) - 1.0).abs() < 1e-2);
        let c = VectorField::constant(DVec3::new(1.0, 2.0, 0.0));
        assert_eq!(c.integral(2.0), DVec3::new(2.0, 4.0, 0.0));
        assert_eq!(c.as_constant(), Some(DVec3::new(1.0, 2.0, 0.0)));
        let s = VectorField::new(vec![Node::bin(Op::Mul, x(), Node::Const(3.0)), Node::Const(0.0)]);
        assert_eq!(s.describe(2), "(x * 3e0, 0e0)");
        let nested = Node::bin(
            Op::Sub,
            Node::Const(1.0),
            Node::bin(Op::Sub, x(), Node::negate(Node::call(Func::Exp, vec![Node::Var(Var::T)]))),
        );
        assert_eq!(nested.to_string(), "1e0 - (x - -exp(t))");
        let prod = Node::bin(Op::Div, Node::Const(2.0), Node::bin(Op::Mul, x(), x()));
        assert_eq!(prod.to_string(), "2e0 / (x * x)");
        assert_eq!(Node::pow(Node::bin(Op::Add, x(), Node::Const(1.0)), 2.0).to_string(), "(x + 1e0)^2");
        assert!((s.peak(DVec3::ZERO, DVec3::new(2.0, 1.0, 0.0), 1.0) - 6.0).abs() < 1e-12);
    }
}
