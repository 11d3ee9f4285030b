//! # sdpd
//!
//! Smoothed Dissipative Particle Dynamics for microfluidic flows, driven by the `.sdpd` scenario
//! language. Data flows one way, one stage to a type:
//!
//! | stage | function | output type | module |
//! |---|---|---|---|
//! | parse | [`Scenario::parse`] / [`Scenario::load`] | [`lang::ast::Ast`] (every node spanned) | [`lang`] |
//! | check | [`Scenario::check`] | [`lang::scene::Scene`] (SI `f64`, names resolved, defaults applied) | [`lang::check`] |
//! | lower | [`Checked::lower`] | [`lower::AnyLowered`] (particles + force schedule) | [`lower`] |
//!
//! ```
//! let src = r#"
//! scenario "box" {
//!   space 2d { box (0, 0) to (1 mm, 1 mm)  periodic x y }
//!   particles { spacing 0.1 mm }
//!   phase water { density 1000 kg/m^3  viscosity 1e-3 Pa*s  eos linear { sound_speed 1 m/s } }
//!   fill water { everywhere }
//!   run { until 1 s }
//! }"#;
//! let lowered = sdpd::Scenario::parse("box.sdpd", src)?.check()?.lower()?;
//! assert_eq!(lowered.len(), 100);
//! # Ok::<(), sdpd::Diagnostics>(())
//! ```
//!
//! Errors and warnings are [`Diagnostics`]: miette reports with stable codes from the catalogue in
//! [`lang::diagnostics`].

pub mod cli;
pub mod expect;
pub mod field;
pub mod geometry;
pub mod io;
pub mod lang;
pub mod lower;
pub mod math;
pub mod physics;
pub mod run;
pub mod solver;

pub use lang::diagnostics::{Code, Diagnostic, Diagnostics, Severity};
pub use lower::{AnyLowered, LowerOptions};

use lang::ast::Ast;
use lang::check::Override;
use lang::scene::Scene;
use lang::source::Sources;
use std::path::Path;
use std::sync::Arc;

/// A parsed scenario, ready to be checked.
#[derive(Clone, Debug)]
pub struct Scenario {
    ast: Ast,
    sources: Sources,
    overrides: Vec<Override>,
}

/// A checked scene with its warnings.
#[derive(Clone, Debug)]
pub struct Checked {
    /// The scene.
    pub scene: Scene,
    /// Warnings found while checking.
    pub warnings: Vec<Diagnostic>,
}

impl Scenario {
    /// Parses scenario text. Includes are resolved against the current directory.
    pub fn parse(name: &str, text: &str) -> Result<Scenario, Diagnostics> {
        let mut sources = Sources::new();
        match lang::parse::parse_text(&mut sources, name, text, None) {
            Ok(ast) => Ok(Scenario { ast, sources, overrides: Vec::new() }),
            Err(d) => Err(Diagnostics::new(d, Arc::new(sources))),
        }
    }

    /// Parses scenario text that came from `origin`, resolving includes against its directory.
    pub fn parse_at(origin: &Path, text: &str) -> Result<Scenario, Diagnostics> {
        let mut sources = Sources::new();
        let name = origin.display().to_string();
        match lang::parse::parse_text(&mut sources, &name, text, Some(origin)) {
            Ok(ast) => Ok(Scenario { ast, sources, overrides: Vec::new() }),
            Err(d) => Err(Diagnostics::new(d, Arc::new(sources))),
        }
    }

    /// Reads and parses a scenario file; includes are resolved against its directory.
    pub fn load(path: &Path) -> Result<Scenario, Diagnostics> {
        let name = path.display().to_string();
        let text = match lang::parse::read_source(path) {
            Ok(t) => t,
            Err((code, msg)) => {
                let mut sources = Sources::new();
                let id = sources.add(name, "");
                let d = Diagnostic::error(code, lang::source::Span::new(id, 0, 0), msg, "here")
                    .with_help("pass the path of a `.sdpd` text file");
                return Err(Diagnostics::new(vec![d], Arc::new(sources)));
            }
        };
        Self::parse_at(path, &text)
    }

    /// The syntax tree.
    pub fn ast(&self) -> &Ast {
        &self.ast
    }

    /// Overrides a `let` binding with a value written in the language (`"12.5 um"`), as the
    /// command line's `--set NAME=VALUE` does. The value is checked like the file.
    pub fn set(mut self, name: &str, value: &str) -> Result<Scenario, Diagnostics> {
        match lang::parse::parse_set_value(&mut self.sources, name, value) {
            Ok(expr) => {
                self.overrides.push(Override { name: name.to_string(), value: expr });
                Ok(self)
            }
            Err(d) => Err(Diagnostics::new(vec![d], Arc::new(self.sources))),
        }
    }

    /// Checks the scenario: units, names, defaults and the cross-field rules.
    pub fn check(self) -> Result<Checked, Diagnostics> {
        let sources = Arc::new(self.sources);
        match lang::check::check(&self.ast, sources.clone(), &self.overrides) {
            Ok((scene, warnings)) => Ok(Checked { scene, warnings }),
            Err(d) => Err(Diagnostics::new(d, sources)),
        }
    }
}

impl Checked {
    /// Lowers with the default caps.
    pub fn lower(self) -> Result<AnyLowered, Diagnostics> {
        self.lower_with(&LowerOptions::default()).map(|(l, _)| l)
    }

    /// Lowers with explicit caps; returns the lowered scene and all warnings so far.
    pub fn lower_with(self, opts: &LowerOptions) -> Result<(AnyLowered, Vec<Diagnostic>), Diagnostics> {
        let mut warnings = self.warnings;
        match lower::lower(&self.scene, opts) {
            Ok((l, w)) => {
                warnings.extend(w);
                Ok((l, warnings))
            }
            Err(d) => {
                warnings.extend(d);
                Err(Diagnostics::new(warnings, self.scene.sources.clone()))
            }
        }
    }
}

/// The moment this process first asked (the command line's start): a run's reported wall time
/// counts from it.
pub fn started() -> std::time::Instant {
    static STARTED: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    *STARTED.get_or_init(std::time::Instant::now)
}
