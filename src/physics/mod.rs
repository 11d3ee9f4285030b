//! Physics leaf code: formulas with their references; no I/O, no scheduling, no text.

pub mod kernels;
