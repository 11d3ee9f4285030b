//! The pest parser generated from `grammar/sdpd.pest`.
#![allow(missing_docs)]

use pest_derive::Parser;

/// The generated parser; its rules are documented in the grammar file.
#[derive(Parser)]
#[grammar = "grammar/sdpd.pest"]
pub struct SdpdParser;
