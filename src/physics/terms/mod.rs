//! The pair terms of the momentum and density equations, one file per term, each a pure function
//! of one pair's quantities. The solver fuses the scheduled ones into one pair loop.

pub mod body_force;
pub mod density_summation;
pub mod pressure_gradient;
pub mod viscous;
pub mod wall_adami2012;
