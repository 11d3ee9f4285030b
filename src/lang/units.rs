//! Physical dimensions and units.
//!
//! A [`Dim`] is a vector of exponents of the SI base units the language needs (m, kg, s, K). Unit
//! symbols with SI prefixes resolve to a factor and a dimension; after checking, every value is an SI
//! `f64` and the dimension has been proven to match what its field expects.

use std::fmt;

/// Exponents of m, kg, s and K.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dim {
    /// Length exponent.
    pub m: i8,
    /// Mass exponent.
    pub kg: i8,
    /// Time exponent.
    pub s: i8,
    /// Temperature exponent.
    pub k: i8,
}

const fn dim(m: i8, kg: i8, s: i8, k: i8) -> Dim {
    Dim { m, kg, s, k }
}

impl Dim {
    /// A pure number.
    pub const NONE: Dim = dim(0, 0, 0, 0);
    /// m
    pub const LENGTH: Dim = dim(1, 0, 0, 0);
    /// kg
    pub const MASS: Dim = dim(0, 1, 0, 0);
    /// s
    pub const TIME: Dim = dim(0, 0, 1, 0);
    /// K
    pub const TEMPERATURE: Dim = dim(0, 0, 0, 1);
    /// m/s
    pub const VELOCITY: Dim = dim(1, 0, -1, 0);
    /// m/s^2
    pub const ACCELERATION: Dim = dim(1, 0, -2, 0);
    /// kg/m^3
    pub const DENSITY: Dim = dim(-3, 1, 0, 0);
    /// Pa
    pub const PRESSURE: Dim = dim(-1, 1, -2, 0);
    /// Pa*s
    pub const VISCOSITY: Dim = dim(-1, 1, -1, 0);
    /// m^2/s
    pub const KINEMATIC_VISCOSITY: Dim = dim(2, 0, -1, 0);
    /// N/m
    pub const SURFACE_TENSION: Dim = dim(0, 1, -2, 0);
    /// N
    pub const FORCE: Dim = dim(1, 1, -2, 0);
    /// J
    pub const ENERGY: Dim = dim(2, 1, -2, 0);
    /// W
    pub const POWER: Dim = dim(2, 1, -3, 0);
    /// 1/s
    pub const FREQUENCY: Dim = dim(0, 0, -1, 0);

    /// Integer power (saturating: absurd exponents stay finite and still mismatch).
    pub fn powi(self, p: i32) -> Dim {
        let f = |e: i8| (e as i32 * p).clamp(i8::MIN as i32, i8::MAX as i32) as i8;
        dim(f(self.m), f(self.kg), f(self.s), f(self.k))
    }

    /// True for a pure number.
    pub fn is_none(self) -> bool {
        self == Dim::NONE
    }

    /// The customary unit name of this dimension, if it has one.
    pub fn name(self) -> Option<&'static str> {
        NAMED.iter().find(|(d, _)| *d == self).map(|(_, n)| *n)
    }

    /// Exponents in base units: `kg m⁻¹ s⁻¹`.
    pub fn base_units(self) -> String {
        let mut parts = Vec::new();
        for (e, sym) in [(self.kg, "kg"), (self.m, "m"), (self.s, "s"), (self.k, "K")] {
            if e == 1 {
                parts.push(sym.to_string());
            } else if e != 0 {
                parts.push(format!("{sym}{}", superscript(e)));
            }
        }
        if parts.is_empty() {
            "1".to_string()
        } else {
            parts.join(" ")
        }
    }
}

const NAMED: &[(Dim, &str)] = &[
    (Dim::NONE, "a plain number"),
    (Dim::LENGTH, "m"),
    (Dim::MASS, "kg"),
    (Dim::TIME, "s"),
    (Dim::TEMPERATURE, "K"),
    (Dim::VELOCITY, "m/s"),
    (Dim::ACCELERATION, "m/s²"),
    (Dim::DENSITY, "kg/m³"),
    (Dim::PRESSURE, "Pa"),
    (Dim::VISCOSITY, "Pa·s"),
    (Dim::KINEMATIC_VISCOSITY, "m²/s"),
    (Dim::SURFACE_TENSION, "N/m"),
    (Dim::FORCE, "N"),
    (Dim::ENERGY, "J"),
    (Dim::POWER, "W"),
    (Dim::FREQUENCY, "1/s"),
    (dim(2, 0, 0, 0), "m²"),
    (dim(3, 0, 0, 0), "m³"),
];

fn superscript(e: i8) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if e < 0 {
        s.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

impl std::ops::Mul for Dim {
    type Output = Dim;
    /// Dimension of a product (exponents add, saturating).
    fn mul(self, o: Dim) -> Dim {
        dim(
            self.m.saturating_add(o.m),
            self.kg.saturating_add(o.kg),
            self.s.saturating_add(o.s),
            self.k.saturating_add(o.k),
        )
    }
}

impl std::ops::Div for Dim {
    type Output = Dim;
    /// Dimension of a quotient.
    fn div(self, o: Dim) -> Dim {
        self * o.powi(-1)
    }
}

impl fmt::Display for Dim {
    /// `Pa·s (kg m⁻¹ s⁻¹)`, or just the base units when the dimension has no customary name.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.name() {
            Some(n) if self.is_none() => f.write_str(n),
            Some(n) if n == self.base_units() => f.write_str(n),
            Some(n) => write!(f, "{n} ({})", self.base_units()),
            None => f.write_str(&self.base_units()),
        }
    }
}

/// SI prefixes the language accepts.
const PREFIXES: &[(&str, f64)] = &[
    ("p", 1e-12),
    ("n", 1e-9),
    ("u", 1e-6),
    ("µ", 1e-6),
    ("μ", 1e-6),
    ("m", 1e-3),
    ("c", 1e-2),
    ("k", 1e3),
    ("M", 1e6),
    ("G", 1e9),
];

/// Unit symbols (without prefix), their SI factor and dimension. `g` is 1e-3 so that `kg` is 1.
const UNITS: &[(&str, f64, Dim)] = &[
    ("m", 1.0, Dim::LENGTH),
    ("g", 1e-3, Dim::MASS),
    ("s", 1.0, Dim::TIME),
    ("K", 1.0, Dim::TEMPERATURE),
    ("Pa", 1.0, Dim::PRESSURE),
    ("N", 1.0, Dim::FORCE),
    ("J", 1.0, Dim::ENERGY),
    ("W", 1.0, Dim::POWER),
    ("Hz", 1.0, Dim::FREQUENCY),
    // Angles are plain numbers: `2 rad/s` is 2 /s, `60 deg` is π/3; a turn a minute is 2π/60 /s.
    ("rad", 1.0, Dim::NONE),
    ("deg", std::f64::consts::PI / 180.0, Dim::NONE),
    ("rpm", std::f64::consts::PI / 30.0, Dim::FREQUENCY),
];

/// Resolves a unit symbol such as `um`, `mPa` or `%` to its SI factor and dimension.
pub fn lookup(symbol: &str) -> Option<(f64, Dim)> {
    if symbol == "%" {
        return Some((0.01, Dim::NONE));
    }
    if let Some(&(_, f, d)) = UNITS.iter().find(|(s, _, _)| *s == symbol) {
        return Some((f, d));
    }
    for (p, pf) in PREFIXES {
        if let Some(rest) = symbol.strip_prefix(p) {
            if let Some(&(_, f, d)) = UNITS.iter().find(|(s, _, _)| *s == rest) {
                return Some((pf * f, d));
            }
        }
    }
    None
}

/// A few common unit spellings, for "did you mean" on an unknown unit.
pub const COMMON_SYMBOLS: &[&str] = &[
    "m", "mm", "um", "nm", "km", "cm", "s", "ms", "us", "ns", "kg", "g", "K", "Pa", "mPa", "kPa", "N", "mN", "J", "W",
    "Hz", "rad", "deg", "rpm", "%",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixed_units_resolve() {
        assert_eq!(lookup("mm"), Some((1e-3, Dim::LENGTH)));
        assert_eq!(lookup("um"), lookup("µm"));
        let (f, d) = lookup("kg").unwrap();
        assert!((f - 1.0).abs() < 1e-15);
        assert_eq!(d, Dim::MASS);
        assert_eq!(lookup("mPa").map(|x| x.1), Some(Dim::PRESSURE));
        assert_eq!(lookup("Pas"), None);
    }

    #[test]
    fn angles_are_plain_numbers() {
        assert_eq!(lookup("rad"), Some((1.0, Dim::NONE)));
        let (f, d) = lookup("deg").unwrap();
        assert!((f * 180.0 - std::f64::consts::PI).abs() < 1e-15 && d.is_none());
        let (f, d) = lookup("rpm").unwrap();
        assert!((f * 60.0 - 2.0 * std::f64::consts::PI).abs() < 1e-14 && d == Dim::FREQUENCY);
    }

    #[test]
    fn algebra_and_display() {
        let visc = Dim::PRESSURE * Dim::TIME;
        assert_eq!(visc, Dim::VISCOSITY);
        assert_eq!(visc.to_string(), "Pa·s (kg m⁻¹ s⁻¹)");
        assert_eq!((Dim::LENGTH / Dim::TIME).to_string(), "m/s (m s⁻¹)");
        assert_eq!(Dim::LENGTH.to_string(), "m");
        assert_eq!((Dim::LENGTH.powi(3) / Dim::MASS).to_string(), "kg⁻¹ m³");
    }
}
