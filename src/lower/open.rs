//! Open boundaries as lowered: each inlet's and outlet's face, buffer and prescription.
//!
//! A buffer is `layers` lattice rows beyond a face of the box (as deep as the kernel's support,
//! so the fluid next to the face sees a full one). Its particles move with their prescribed or
//! extrapolated velocity; one that crosses the face into the box becomes fluid and a copy of it
//! starts one buffer depth further out; fluid that crosses out becomes buffer, and buffer beyond
//! the depth is removed (the solver's `open` pass). The same transfers serve both directions, so
//! an outlet takes back fluid that returns and an inlet gives up fluid that backs out.

use crate::field::{ScalarField, VectorField};
use crate::lang::scene::{InletVelocity, Opening};
use crate::lang::source::Span;
use glam::DVec3;

/// How a buffer's particles get their velocity.
#[derive(Clone, Debug, PartialEq)]
pub enum BufferVelocity {
    /// A field of position and time.
    Field(VectorField),
    /// `mean` times the profile's shape across the section, along the inward normal.
    Profile {
        /// Parabolic (else uniform).
        parabolic: bool,
        /// Mean speed, m/s.
        mean: f64,
    },
    /// The fluid's, extrapolated (Shepard average of the neighbours in the box).
    Extrapolated,
}

/// One open boundary as the solver needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct OpeningInfo {
    /// Name.
    pub name: String,
    /// An outlet (else an inlet).
    pub outlet: bool,
    /// The axis its face is normal to.
    pub axis: usize,
    /// The inward normal's sign on `axis`.
    pub inward: f64,
    /// The face's coordinate, m.
    pub plane: f64,
    /// The buffer's depth, m (its rows times the spacing).
    pub depth: f64,
    /// The phase its particles carry: the inlet's, or the outlet's nearest fluid's.
    pub phase: usize,
    /// Velocity.
    pub velocity: BufferVelocity,
    /// The time over which a prescribed velocity rises from zero, s (0: none).
    pub ramp: f64,
    /// The prescribed pressure follows the outgoing plane wave (`non_reflecting on`).
    pub non_reflecting: bool,
    /// Prescribed pressure above the background, Pa (else the fluid's, extrapolated).
    pub pressure: Option<ScalarField>,
    /// The section's lower corner on the face (the buffer's extent across, half a spacing out).
    pub section_min: DVec3,
    /// The section's upper corner.
    pub section_max: DVec3,
    /// Particles placed in its buffer.
    pub count: usize,
    /// The statement.
    pub origin: Span,
}

impl OpeningInfo {
    /// From the checked opening, its buffer's depth, phase, section and count; a flow rate
    /// becomes a mean speed over the section (times the thickness in 2D for a volume rate).
    pub fn new(
        o: &Opening,
        depth: f64,
        phase: usize,
        section: (DVec3, DVec3),
        count: usize,
        dim: usize,
        thickness: f64,
    ) -> Self {
        let (lo, hi) = section;
        let across: f64 = (0..dim).filter(|&a| a != o.axis).map(|a| hi[a] - lo[a]).product();
        let velocity = match &o.velocity {
            None => BufferVelocity::Extrapolated,
            Some(InletVelocity::Field(f)) => BufferVelocity::Field(f.clone()),
            Some(InletVelocity::Profile { parabolic, rate }) => BufferVelocity::Profile {
                parabolic: *parabolic,
                mean: rate.mean_speed(across, if dim == 2 { thickness } else { 1.0 }),
            },
        };
        OpeningInfo {
            name: o.name.clone(),
            outlet: o.outlet,
            axis: o.axis,
            inward: o.inward,
            plane: o.plane,
            depth,
            phase,
            velocity,
            ramp: o.ramp,
            non_reflecting: o.non_reflecting,
            pressure: o.pressure.clone(),
            section_min: lo,
            section_max: hi,
            count,
            origin: o.origin,
        }
    }

    /// How long the non-reflecting outlet's mean outflow takes to follow the flow: twenty acoustic
    /// times across the opening (`w / c`), long beside a pressure pulse, short beside the flow's
    /// own changes.
    pub fn relaxation(&self, sound_speed: f64, dim: usize) -> f64 {
        let w = (0..dim)
            .filter(|&a| a != self.axis)
            .map(|a| self.section_max[a] - self.section_min[a])
            .fold(f64::INFINITY, f64::min);
        20.0 * w / sound_speed
    }

    /// How far `p` lies inside the box from the face (negative in the buffer), m.
    pub fn inside(&self, p: DVec3) -> f64 {
        (p[self.axis] - self.plane) * self.inward
    }

    /// The prescribed velocity at `p` and `t`, where there is one.
    pub fn velocity_at(&self, p: DVec3, t: f64, dim: usize) -> Option<DVec3> {
        // The ramp: `(1 - cos(π t / T)) / 2` up to `T`, smooth at both ends.
        let ramp = if t < self.ramp { 0.5 * (1.0 - (std::f64::consts::PI * t / self.ramp).cos()) } else { 1.0 };
        self.velocity_unramped(p, t, dim).map(|v| v * ramp)
    }

    fn velocity_unramped(&self, p: DVec3, t: f64, dim: usize) -> Option<DVec3> {
        match &self.velocity {
            BufferVelocity::Extrapolated => None,
            BufferVelocity::Field(f) => Some(f.at(p, t)),
            BufferVelocity::Profile { parabolic, mean } => {
                let mut shape = 1.0;
                if *parabolic {
                    // 6 s (w - s) / w² has mean 1 across each axis of the section.
                    for a in (0..dim).filter(|&a| a != self.axis) {
                        let w = self.section_max[a] - self.section_min[a];
                        let s = (p[a] - self.section_min[a]).clamp(0.0, w);
                        shape *= 6.0 * s * (w - s) / (w * w);
                    }
                }
                let mut v = DVec3::ZERO;
                v[self.axis] = self.inward * mean * shape;
                Some(v)
            }
        }
    }
}
