//! Everything that knows about text: source files and spans, the grammar, the AST, units, the
//! diagnostic catalogue and the checker that turns an AST into a [`scene::Scene`].

pub mod ast;
mod build;
pub mod check;
pub mod diagnostics;
pub mod expect;
pub mod grammar;
pub mod parse;
pub mod scene;
pub mod source;
pub mod units;
