//! Physics leaf code: formulas with their references; no I/O, no scheduling, no text.

pub mod eos;
pub mod kernels;
pub mod reference;
pub mod rng;
pub mod terms;
