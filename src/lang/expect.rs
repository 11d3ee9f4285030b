//! The checked `expect` block: what a run must show, in SI, with the text of each entry for the
//! lines that report it. The run evaluates it against its report (`crate::expect`).

use super::source::Span;
use super::units::Dim;
use std::path::PathBuf;

/// What a bound measures: the same figures as `report.json`.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Measure {
    /// The reference error (relative L2 of a flow; `|Δp/(α/R) - 1|` with a `laplace` reference;
    /// `|T_kin/T - 1|` with an `equipartition` one).
    Error,
    /// The largest pointwise error relative to the reference's peak speed (the interface radius
    /// spread with a `laplace` reference).
    MaxError,
    /// `|Δm/m|` of the fluid.
    MassChange,
    /// `|P|`, the total fluid momentum (per unit depth in 2D).
    Momentum,
    /// Largest `|ρ/ρ0 - 1|` at the end.
    MaxDensityError,
    /// Fluid kinetic energy at the end (per unit depth in 2D).
    KineticEnergy,
    /// Largest change of the energy budget's total over the mechanical energy released.
    EnergyDrift,
    /// Time-averaged `T_kin / T`.
    TKinRatio,
    /// Largest `|excess kurtosis|` of a velocity component.
    ExcessKurtosis,
    /// `var(ρ/ρ0) ρ0 c² V / (k_B T)`.
    DensityVarianceRatio,
    /// `Δp / (α/R)` (2D), `Δp / (2α/R)` (3D).
    LaplaceRatio,
    /// `(a - b)/(a + b)` of the drop.
    Deformation,
    /// The interface radius spread over its mean.
    RadiusSpread,
    /// Peak speed × viscosity / α.
    SpuriousSpeed,
    /// Connected regions of the drop phase.
    Drops,
    /// A sessile drop's `|θ - θ_wall|`, radians (written in degrees: `< 3 deg`).
    ContactAngleError,
    /// A sessile drop's `|h/h_cap - 1|`: its height against the cap of its volume at the wall's
    /// angle.
    CapHeightError,
    /// The same of its base radius.
    CapBaseError,
    /// Droplets of the dispersed phase that reached an outlet (a droplet generator).
    DropletsLeft,
    /// The largest `|V/V_pinch-off - 1|` of those droplets, from pinch-off to their last whole
    /// output before the outlet.
    DropletVolumeChange,
    /// The largest relative difference between the profiles' integrals (section fluxes) at an
    /// output time.
    FluxMismatch,
    /// The flux mismatch of the section fluxes averaged over the bound's window (the acoustic
    /// oscillations of a weakly compressible run averaged out): needs a window.
    MeanFluxMismatch,
    /// With a `ghia` reference, the largest deviation from the tables of the flow averaged over the
    /// bound's window (the acoustic swings averaged out), over the lid speed: needs a window.
    MeanMaxError,
    /// With a `reference exact`, the fluid's kinetic energy over the exact field's at the particles.
    KineticEnergyRatio,
    /// Steps taken.
    Steps,
    /// Simulated time reached.
    SimulatedTime,
}

impl Measure {
    /// Every measure with its name as written.
    const TABLE: [(Measure, &'static str); 26] = [
        (Measure::Error, "error"),
        (Measure::MaxError, "max_error"),
        (Measure::MassChange, "mass_change"),
        (Measure::Momentum, "momentum"),
        (Measure::MaxDensityError, "max_density_error"),
        (Measure::KineticEnergy, "kinetic_energy"),
        (Measure::EnergyDrift, "energy_drift"),
        (Measure::TKinRatio, "t_kin_ratio"),
        (Measure::ExcessKurtosis, "excess_kurtosis"),
        (Measure::DensityVarianceRatio, "density_variance_ratio"),
        (Measure::LaplaceRatio, "laplace_ratio"),
        (Measure::Deformation, "deformation"),
        (Measure::RadiusSpread, "radius_spread"),
        (Measure::SpuriousSpeed, "spurious_speed"),
        (Measure::Drops, "drops"),
        (Measure::ContactAngleError, "contact_angle_error"),
        (Measure::CapHeightError, "cap_height_error"),
        (Measure::CapBaseError, "cap_base_error"),
        (Measure::DropletsLeft, "droplets_left"),
        (Measure::DropletVolumeChange, "droplet_volume_change"),
        (Measure::FluxMismatch, "flux_mismatch"),
        (Measure::MeanFluxMismatch, "mean_flux_mismatch"),
        (Measure::MeanMaxError, "mean_max_error"),
        (Measure::KineticEnergyRatio, "kinetic_energy_ratio"),
        (Measure::Steps, "steps"),
        (Measure::SimulatedTime, "simulated_time"),
    ];

    /// Every measure's name, in the table's order.
    pub fn names() -> Vec<&'static str> {
        Self::TABLE.iter().map(|(_, n)| *n).collect()
    }

    /// The measure called `name`.
    pub fn from_name(name: &str) -> Option<Measure> {
        Self::TABLE.iter().find(|(_, n)| *n == name).map(|(m, _)| *m)
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        Self::TABLE.iter().find(|(m, _)| *m == self).map_or("", |(_, n)| n)
    }

    /// Its dimension in a space of `dim` dimensions (2D extensive figures are per unit depth).
    pub fn dim(self, dim: usize) -> Dim {
        let per_depth = |d: Dim| if dim == 2 { d / Dim::LENGTH } else { d };
        match self {
            Measure::Momentum => per_depth(Dim::MASS * Dim::VELOCITY),
            Measure::KineticEnergy => per_depth(Dim::ENERGY),
            Measure::SimulatedTime => Dim::TIME,
            _ => Dim::NONE,
        }
    }

    /// Measured at every output (so a bound may hold over a window), not only at the end.
    pub fn has_series(self) -> bool {
        matches!(
            self,
            Measure::Error
                | Measure::MaxError
                | Measure::LaplaceRatio
                | Measure::Deformation
                | Measure::RadiusSpread
                | Measure::SpuriousSpeed
                | Measure::Drops
                | Measure::ContactAngleError
                | Measure::CapHeightError
                | Measure::CapBaseError
                | Measure::FluxMismatch
                | Measure::MeanFluxMismatch
                | Measure::MeanMaxError
                | Measure::KineticEnergyRatio
        )
    }

    /// Defined only over a window (an average over its outputs).
    pub fn needs_window(self) -> bool {
        matches!(self, Measure::MeanFluxMismatch | Measure::MeanMaxError)
    }

    /// Counted, not measured: the bound is a whole number.
    pub fn is_count(self) -> bool {
        matches!(self, Measure::Drops | Measure::DropletsLeft | Measure::Steps)
    }
}

/// When a bound must hold.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum When {
    /// At the end of the run.
    End,
    /// At every output with `from <= t <= to` (s; `to` infinite: to the end).
    Window {
        /// Start, s.
        from: f64,
        /// End, s.
        to: f64,
    },
}

impl When {
    /// Whether an output at `t` (s) falls inside the window, to round-off; never for `End`, whose
    /// bound reads the report's last value.
    pub fn covers(&self, t: f64) -> bool {
        match *self {
            When::End => false,
            When::Window { from, to } => {
                let eps = 1e-9 * t.abs();
                t >= from - eps && t <= to + eps
            }
        }
    }
}

/// A checked bound.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// What is measured.
    pub measure: Measure,
    /// `>`/`>=` (a lower bound) rather than `<`/`<=`.
    pub above: bool,
    /// `<=`/`>=`.
    pub inclusive: bool,
    /// The bound, SI.
    pub value: f64,
    /// When it must hold.
    pub when: When,
    /// The entry as written.
    pub text: String,
    /// The unit the bound is written in, for the measured value: SI per unit, and its symbol
    /// (`(0.01, "%")` for `0.5 %`; `(1, "")` for a plain number).
    pub shown: (f64, String),
    /// The entry.
    pub origin: Span,
}

impl Bound {
    /// Whether `v` satisfies the bound (NaN never does).
    pub fn holds(&self, v: f64) -> bool {
        match (self.above, self.inclusive) {
            (false, false) => v < self.value,
            (false, true) => v <= self.value,
            (true, false) => v > self.value,
            (true, true) => v >= self.value,
        }
    }
}

/// `matches "FILE"`: an output that must equal a stored one.
#[derive(Clone, Debug, PartialEq)]
pub struct Matches {
    /// The stored file (relative paths resolved against the scenario's folder).
    pub path: PathBuf,
    /// The file name as written.
    pub written: String,
    /// Relative tolerance (0: bit-identical).
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// The entry.
    pub origin: Span,
}

impl Matches {
    /// The run's output it compares: `snapshots.h5` or `report.json`.
    pub fn output(&self) -> &'static str {
        if self.written.ends_with(".h5") {
            "snapshots.h5"
        } else {
            "report.json"
        }
    }
}

/// `quick { ... }`: the coarse run of `sdpd test --quick`.
#[derive(Clone, Debug, PartialEq)]
pub struct Quick {
    /// `let` overrides, as `(name, value as written)`, applied like `--set`.
    pub overrides: Vec<(String, String)>,
    /// Its own end time, s.
    pub until: Option<f64>,
    /// Bounds that replace the full run's on the same measure.
    pub bounds: Vec<Bound>,
    /// Stored outputs of the quick run.
    pub matches: Vec<Matches>,
    /// The block.
    pub origin: Span,
}

/// A checked `expect` block.
#[derive(Clone, Debug, PartialEq)]
pub struct Expect {
    /// Bounds of the full run.
    pub bounds: Vec<Bound>,
    /// The code the run must stop with (`None`: it must complete).
    pub stops_with: Option<(String, Span)>,
    /// Stored outputs of the full run.
    pub matches: Vec<Matches>,
    /// The coarse run.
    pub quick: Option<Quick>,
    /// The block.
    pub origin: Span,
}

impl Expect {
    /// The bounds a run checks: the full run's, or, quick, those with the quick block's
    /// replacing the full run's on the same measure.
    pub fn bounds(&self, quick: bool) -> Vec<&Bound> {
        match (&self.quick, quick) {
            (Some(q), true) => {
                let replaced = |m: Measure| q.bounds.iter().any(|b| b.measure == m);
                self.bounds.iter().filter(|b| !replaced(b.measure)).chain(q.bounds.iter()).collect()
            }
            _ => self.bounds.iter().collect(),
        }
    }

    /// The stored outputs a run compares against.
    pub fn matches(&self, quick: bool) -> &[Matches] {
        match (&self.quick, quick) {
            (Some(q), true) => &q.matches,
            (None, true) => &[],
            _ => &self.matches,
        }
    }
}
