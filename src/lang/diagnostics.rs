//! The diagnostic catalogue: every error and warning sdpd can report about a scenario.
//!
//! Each kind has a stable code `sdpd::<stage>::<name>` (tests assert it; users can search for it), and
//! every report carries a labelled span, a message in the user's terms and a `help:` with the fix.
//! Stages collect all independent diagnostics before failing, so one run shows every mistake of a file.

use super::source::{Sources, Span};
use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource, SourceSpan};
use std::fmt;
use std::sync::Arc;

macro_rules! catalogue {
    ($( $variant:ident => $code:literal, $what:literal; )*) => {
        /// The kinds of diagnostic, one per distinct mistake.
        #[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
        pub enum Code { $( #[doc = $what] $variant, )* }

        impl Code {
            /// Every kind, in catalogue order.
            pub const ALL: &'static [Code] = &[ $( Code::$variant, )* ];

            /// The stable code, e.g. `sdpd::check::unknown_phase`.
            pub fn as_str(self) -> &'static str {
                match self { $( Code::$variant => $code, )* }
            }

            /// One line saying what the code means (for documentation).
            pub fn describe(self) -> &'static str {
                match self { $( Code::$variant => $what, )* }
            }
        }
    };
}

catalogue! {
    Syntax => "sdpd::parse::syntax", "The text does not follow the grammar of the language.";
    UnknownUnit => "sdpd::parse::unknown_unit", "A word after a number is not a unit sdpd knows.";
    NotUtf8 => "sdpd::parse::not_utf8", "The file is not UTF-8 text.";
    TooLarge => "sdpd::parse::too_large", "The file is larger than a scenario can reasonably be.";
    TooDeep => "sdpd::parse::too_deep", "Brackets or blocks are nested deeper than the limit.";
    IncludeNotFound => "sdpd::parse::include_not_found", "An included file cannot be read.";
    IncludeCycle => "sdpd::parse::include_cycle", "A file includes itself, directly or through others.";
    UnknownName => "sdpd::check::unknown_name", "An expression refers to a name that no `let` defines.";
    DuplicateName => "sdpd::check::duplicate_name", "Two bindings, phases or walls share a name.";
    UnknownSetting => "sdpd::check::unknown_setting", "A block has a setting it does not take.";
    DuplicateSetting => "sdpd::check::duplicate_setting", "A block sets the same thing twice.";
    MissingSetting => "sdpd::check::missing_setting", "A block lacks a setting it needs.";
    MissingBlock => "sdpd::check::missing_block", "The scenario lacks a block it needs.";
    DuplicateBlock => "sdpd::check::duplicate_block", "A block that may appear once appears twice.";
    UnknownPhase => "sdpd::check::unknown_phase", "A fill or surface tension names a phase that is not defined.";
    UnknownKernel => "sdpd::check::unknown_kernel", "The kernel is not one of quintic, wendland_c2, cubic_spline.";
    UnknownChoice => "sdpd::check::unknown_choice", "A setting's word is not one of the choices it takes.";
    UnknownQuantity => "sdpd::check::unknown_quantity", "An output names a quantity sdpd does not measure.";
    DimensionMismatch => "sdpd::check::dimension_mismatch", "A value has the wrong physical dimension.";
    WrongKind => "sdpd::check::wrong_kind", "A vector where a scalar is needed, or the other way round.";
    VectorSize => "sdpd::check::vector_size", "A vector has a number of components other than the space's dimension.";
    NotPositive => "sdpd::check::not_positive", "A value that must be positive is zero or negative.";
    OutOfRange => "sdpd::check::out_of_range", "A value outside the range the method supports (smoothing ratio, wall layers).";
    NotInteger => "sdpd::check::not_integer", "A count or seed is not a whole number.";
    FieldNotAllowed => "sdpd::check::field_not_allowed", "A value that must be one number names `x`, `y`, `z` or `t`, or a field names a variable its place does not allow.";
    BadArithmetic => "sdpd::check::bad_arithmetic", "Arithmetic that has no meaning: division by zero, a non-finite result, a dimensional exponent.";
    BadShape => "sdpd::check::bad_shape", "A shape that is empty or does not fit the space's dimension.";
    GeometryFile => "sdpd::check::geometry_file", "A geometry file (`stl`, `svg`) that cannot be read or is not of its format.";
    OpenGeometry => "sdpd::check::open_geometry", "A mesh or drawing that bounds no region: an STL mesh with holes or edges shared by more than two triangles, an SVG path left open.";
    InvertedGeometry => "sdpd::check::inverted_geometry", "An STL mesh whose normals point in, or whose triangles disagree on which side is out.";
    GeometryBelowSpacing => "sdpd::check::geometry_below_spacing", "A geometry file whose `scale` makes it thinner than one particle spacing.";
    AxisNotInSpace => "sdpd::check::axis_not_in_space", "An axis (z) that a 2D space does not have.";
    FillOutsideSpace => "sdpd::check::fill_outside_space", "A fill lies wholly outside the space.";
    PeriodicWall => "sdpd::check::periodic_wall", "A wall closes an axis that is also periodic.";
    SurfaceTensionSamePhase => "sdpd::check::surface_tension_same_phase", "Surface tension between a phase and itself.";
    SurfaceTensionNeverMeets => "sdpd::check::surface_tension_never_meets", "Surface tension for a phase pair that never meets.";
    OpenBoundary => "sdpd::check::open_boundary", "An inlet or outlet that is not the half-space beyond a face of the space's box on an axis that is not periodic, a second one on the same face, or one whose face walls close entirely.";
    ContactAngle => "sdpd::check::contact_angle", "A contact angle outside (0, 180) degrees, for phases without a surface tension between them, against empty space, outside a wall, or contradicting the wall's other angles by Young's law.";
    IncompatibleSettings => "sdpd::check::incompatible_settings", "Two settings that cannot go together (`pressure edac` with `density continuity` or a `thermal` block, a fill's `pressure` or a body-fitted wall without `pressure edac`, an inlet's velocity with its pressure, open boundaries with thermal noise or `integrator splitting`).";
    UnknownSet => "sdpd::check::unknown_set", "`--set NAME=VALUE` names no `let` binding of the scenario.";
    LowSoundSpeed => "sdpd::check::low_sound_speed", "Warning: the sound speed is too low for weak compressibility.";
    WallUncovers => "sdpd::check::wall_uncovers", "A bounding wall translates along an axis that is not periodic (or away from the fluid) and will uncover fluid.";
    SupersonicWall => "sdpd::check::supersonic_wall", "A wall moves faster than a phase's sound speed.";
    PlotMismatch => "sdpd::check::plot_mismatch", "Warning: a plot the scene cannot draw as asked.";
    ThermalDensityFluctuations => "sdpd::check::thermal_density_fluctuations", "Warning: thermal density fluctuations reach the density tolerance.";
    LowBackgroundPressure => "sdpd::check::low_background_pressure", "Warning: the background pressure is below the interface stress of a surface tension.";
    HighBackgroundPressure => "sdpd::check::high_background_pressure", "Warning: the background pressure is far above a drop's Laplace pressure, which its error then swamps.";
    NarrowFreeSurfaceKernel => "sdpd::check::narrow_free_surface_kernel", "Warning: surface tension on a free surface with a kernel too narrow to keep a finely resolved drop stable.";
    ReferenceMismatch => "sdpd::check::reference_mismatch", "Warning: a reference's parameter differs from the scene's own.";
    UnknownCode => "sdpd::check::unknown_code", "`stops_with` names a code no diagnostic has.";
    ExpectUnavailable => "sdpd::check::expect_unavailable", "An `expect` bound on a measure the scene does not take (no reference, no thermal block, no surface tension).";
    BadWindow => "sdpd::check::bad_window", "An `expect` window that holds no output, or on a measure taken only at the end.";
    BadMatches => "sdpd::check::bad_matches", "`matches` names a file that is not a snapshot file or report, or snapshots the run does not write.";
    OptionAgainstRule => "sdpd::lower::option_against_rule", "Warning: a long-run option is turned off where the lowering's rule would turn it on.";
    SplittingWouldSave => "sdpd::lower::splitting_would_save", "Warning: the explicit viscous limit binds far below the others; the splitting integrator would save most of the steps.";
    NoFluid => "sdpd::lower::no_fluid", "No fluid particle is left: walls cover all fluid, or nothing is filled.";
    EmptyFill => "sdpd::lower::empty_fill", "Warning: a fill places no particle (overridden, carved out or too small).";
    PeriodicMismatch => "sdpd::lower::periodic_mismatch", "A periodic length is not a whole number of spacings.";
    PeriodicTooShort => "sdpd::lower::periodic_too_short", "A periodic length is shorter than two kernel supports.";
    PhasesApart => "sdpd::lower::phases_apart", "Two phases with surface tension never come within a kernel support.";
    OverlappingWalls => "sdpd::lower::overlapping_walls", "Two walls with different velocities overlap.";
    TooFewLayers => "sdpd::lower::too_few_layers", "A wall has fewer particle layers than the kernel support needs.";
    TooManyParticles => "sdpd::lower::too_many_particles", "The scene needs more particles than the cap allows.";
    OutOfMemory => "sdpd::lower::out_of_memory", "The scene's memory estimate exceeds the cap.";
    UnstableTimeStep => "sdpd::lower::unstable_time_step", "A fixed time step is above a stability limit.";
    NonFinite => "sdpd::run::non_finite", "A position, velocity or density became NaN or infinite.";
    DensityOutOfRange => "sdpd::run::density_out_of_range", "A density left the scene's tolerance around ρ0.";
    WallPenetration => "sdpd::run::wall_penetration", "A fluid particle entered a wall.";
    MomentumDrift => "sdpd::run::momentum_drift", "Total momentum drifted in a closed periodic scene.";
    ImplicitUnconverged => "sdpd::run::implicit_unconverged", "The implicit viscous step's iteration stopped short of its tolerance.";
    OutputFailed => "sdpd::run::output_failed", "An output file could not be written.";
    ExpectationFailed => "sdpd::run::expectation_failed", "The run does not show what its `expect` block states.";
}

/// Error or warning.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Severity {
    /// Stops the pipeline.
    Error,
    /// Reported, but the scene is still usable.
    Warning,
}

/// A labelled span.
#[derive(Clone, Debug)]
pub struct Label {
    /// Where.
    pub span: Span,
    /// What to say under the caret.
    pub text: String,
}

/// One diagnostic: a code, a message, labels and help.
#[derive(Clone, Debug)]
pub struct Diagnostic {
    /// Catalogue entry.
    pub code: Code,
    /// Error or warning.
    pub severity: Severity,
    /// The headline, in the user's terms.
    pub message: String,
    /// The first label is the primary one; it decides which file is shown.
    pub labels: Vec<Label>,
    /// How to fix it.
    pub help: Option<String>,
}

impl Diagnostic {
    /// An error with a primary label.
    pub fn error(code: Code, span: Span, message: impl Into<String>, label: impl Into<String>) -> Self {
        Diagnostic {
            code,
            severity: Severity::Error,
            message: message.into(),
            labels: vec![Label { span, text: label.into() }],
            help: None,
        }
    }

    /// A warning with a primary label.
    pub fn warning(code: Code, span: Span, message: impl Into<String>, label: impl Into<String>) -> Self {
        Diagnostic { severity: Severity::Warning, ..Self::error(code, span, message, label) }
    }

    /// Adds a secondary label.
    pub fn with_label(mut self, span: Span, text: impl Into<String>) -> Self {
        self.labels.push(Label { span, text: text.into() });
        self
    }

    /// Sets the help text.
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// The primary span.
    pub fn span(&self) -> Span {
        self.labels.first().map(|l| l.span).unwrap_or_default()
    }

    /// True for errors.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// All diagnostics of one pipeline run, with the texts they point into.
#[derive(Clone, Debug)]
pub struct Diagnostics {
    /// In the order they were found (stable for a given input).
    pub items: Vec<Diagnostic>,
    /// The texts the spans refer to.
    pub sources: Arc<Sources>,
}

impl Diagnostics {
    /// Wraps a list.
    pub fn new(items: Vec<Diagnostic>, sources: Arc<Sources>) -> Self {
        Diagnostics { items, sources }
    }

    /// True if any item is an error.
    pub fn has_errors(&self) -> bool {
        self.items.iter().any(Diagnostic::is_error)
    }

    /// The codes, in order (what tests assert).
    pub fn codes(&self) -> Vec<&'static str> {
        self.items.iter().map(|d| d.code.as_str()).collect()
    }

    /// Renders every item as miette's graphical report, without colour, at a fixed width: the form the
    /// snapshot tests pin and `--color never` prints.
    pub fn render_plain(&self) -> String {
        self.render_with(GraphicalTheme::unicode_nocolor())
    }

    /// Renders every item with the given theme.
    pub fn render_with(&self, theme: GraphicalTheme) -> String {
        let handler = GraphicalReportHandler::new_themed(theme).with_width(100);
        let mut out = String::new();
        for d in &self.items {
            let report = Report::new(d, &self.sources);
            if handler.render_report(&mut out, &report).is_err() {
                out.push_str(&format!("{}: {}\n", d.code.as_str(), d.message));
            }
            out.push('\n');
        }
        out
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render_plain())
    }
}

impl std::error::Error for Diagnostics {}

/// A diagnostic joined with its source text, in the shape miette renders.
struct Report {
    code: &'static str,
    severity: Severity,
    message: String,
    help: Option<String>,
    source: Option<NamedSource<String>>,
    labels: Vec<LabeledSpan>,
}

impl Report {
    fn new(d: &Diagnostic, sources: &Sources) -> Self {
        let primary = d.labels.first().map(|l| l.span.file);
        let file = primary.and_then(|id| sources.get(id));
        let mut labels = Vec::new();
        let mut elsewhere = Vec::new();
        for l in &d.labels {
            if Some(l.span.file) == primary {
                labels.push(LabeledSpan::new_with_span(
                    Some(l.text.clone()),
                    SourceSpan::from((l.span.start as usize, l.span.len())),
                ));
            } else {
                elsewhere.push(format!("{}: {}", sources.location(l.span), l.text));
            }
        }
        let mut help = d.help.clone();
        if !elsewhere.is_empty() {
            let extra = format!("see also {}", elsewhere.join("; "));
            help = Some(match help {
                Some(h) => format!("{h}\n{extra}"),
                None => extra,
            });
        }
        Report {
            code: d.code.as_str(),
            severity: d.severity,
            message: d.message.clone(),
            help,
            source: file.map(|f| NamedSource::new(f.name.clone(), f.text.to_string())),
            labels,
        }
    }
}

impl fmt::Debug for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.code, self.message)
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Report {}

impl miette::Diagnostic for Report {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help.as_ref().map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.source.as_ref().map(|s| s as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        if self.source.is_none() || self.labels.is_empty() {
            return None;
        }
        Some(Box::new(self.labels.iter().cloned()))
    }
}

/// "did you mean" support: the closest candidate within a small edit distance.
pub fn closest<'a, I>(word: &str, candidates: I) -> Option<&'a str>
where
    I: IntoIterator<Item = &'a str>,
{
    let limit = (word.chars().count() / 3).clamp(1, 3);
    candidates
        .into_iter()
        .map(|c| (edit_distance(&word.to_lowercase(), &c.to_lowercase()), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// A `help:` line offering the closest candidate, or listing them all when none is close.
pub fn suggest<'a, I>(word: &str, candidates: I) -> String
where
    I: IntoIterator<Item = &'a str>,
{
    let list: Vec<&str> = candidates.into_iter().collect();
    match closest(word, list.iter().copied()) {
        Some(c) => format!("did you mean `{c}`?"),
        None if list.is_empty() => "nothing of that kind is defined yet".to_string(),
        None => format!("expected one of {}", list.iter().map(|c| format!("`{c}`")).collect::<Vec<_>>().join(", ")),
    }
}

/// Levenshtein distance, with a length cap so that pathological input stays cheap.
fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().take(64).collect();
    let b: Vec<char> = b.chars().take(64).collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_unique_and_staged() {
        let mut seen = std::collections::HashSet::new();
        for c in Code::ALL {
            assert!(seen.insert(c.as_str()), "duplicate code {}", c.as_str());
            let parts: Vec<_> = c.as_str().split("::").collect();
            assert_eq!(parts.len(), 3);
            assert_eq!(parts[0], "sdpd");
            assert!(["parse", "check", "lower", "run"].contains(&parts[1]));
        }
    }

    #[test]
    fn closest_finds_near_misses_only() {
        assert_eq!(closest("wter", ["water", "oil"]), Some("water"));
        assert_eq!(closest("quintc", ["quintic", "cubic_spline"]), Some("quintic"));
        assert_eq!(closest("xyz", ["water", "oil"]), None);
    }
}
