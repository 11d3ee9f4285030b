//! Walls' contact angles: phases that meet there, the range of the angle, and Young's law across a
//! wall's angles.

use super::*;

impl Cx {
    /// Reads each wall's `contact_angle` entries into its [`Wall::contact_angles`] (after the
    /// surface tensions, which the angles balance).
    pub(super) fn contact_angles(
        &mut self,
        sts: &[Statement],
        phase_names: &[&str],
        tensions: &[SurfaceTension],
        walls: &mut [Wall],
    ) {
        for st in sts {
            let StatementKind::Wall { name, items } = &st.kind else { continue };
            // A second wall of the same name was refused; its angles with it.
            let Some(wall) = walls.iter_mut().find(|w| w.name == name.name && w.origin == st.span) else { continue };
            for item in items {
                let WallItem::ContactAngle { a, b, value, span } = item else { continue };
                if let Some(c) = self.contact_angle(a, b, value, *span, phase_names, tensions, wall) {
                    wall.contact_angles.push(c);
                }
            }
            match wall.adhesion(phase_names.len(), tensions) {
                Ok(_) => {}
                Err(k) => {
                    let bad = &wall.contact_angles[k];
                    let first = wall.contact_angles.iter().find(|c| c.origin != bad.origin).map(|c| c.origin);
                    let mut d = Diagnostic::error(
                        Code::ContactAngle,
                        bad.origin,
                        format!("the contact angles of wall `{}` contradict each other", wall.name),
                        "this angle",
                    )
                    .with_help(
                        "by Young's law the wall's tensions with the phases differ by `α cos θ` along each pair; around three phases these differences must add up to zero",
                    );
                    if let Some(f) = first {
                        d = d.with_label(f, "and the others");
                    }
                    self.err(d);
                }
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn contact_angle(
        &mut self,
        a: &Ident,
        b: &Ident,
        value: &Expr,
        span: Span,
        phase_names: &[&str],
        tensions: &[SurfaceTension],
        wall: &Wall,
    ) -> Option<ContactAngle> {
        let empty = |id: &Ident| id.name == EMPTY_SPACE && !phase_names.contains(&EMPTY_SPACE);
        if empty(a) || empty(b) {
            self.err(
                Diagnostic::error(
                    Code::ContactAngle,
                    span,
                    "a contact angle against empty space",
                    "a free surface meeting a wall",
                )
                .with_help("contact angles act between two phases that both fill the scene, e.g. `contact_angle water oil 60 deg`; sdpd has no wetting model for a free surface, whose walls take no part"),
            );
            return None;
        }
        let (ia, ib) = (self.phase_id(a, phase_names), self.phase_id(b, phase_names));
        let theta = self.scalar("contact_angle", value, Dim::NONE);
        let (ia, ib, theta) = (ia?, ib?, theta?);
        if ia == ib {
            self.err(
                Diagnostic::error(Code::ContactAngle, b.span, format!("a contact angle between `{}` and itself", a.name), "the same phase twice")
                    .with_help("the angle is where the interface between two phases meets the wall: `contact_angle water oil 60 deg`"),
            );
            return None;
        }
        if !(theta > 0.0 && theta < std::f64::consts::PI) {
            self.err(
                Diagnostic::error(
                    Code::ContactAngle,
                    value.span,
                    format!("a contact angle of {:.1} degrees", theta.to_degrees()),
                    "outside 0 to 180 degrees",
                )
                .with_help(if matches!(&value.kind, ExprKind::Number { unit, .. } if unit.is_empty()) {
                    "a plain number is in radians: write the unit, `60 deg`".to_string()
                } else {
                    "write an angle between 0 and 180 degrees, exclusive, measured through the first phase, e.g. `60 deg` or `1.2 rad`".to_string()
                }),
            );
            return None;
        }
        if !tensions.iter().any(|s| s.joins(ia, Some(ib)) && s.alpha > 0.0) {
            self.err(
                Diagnostic::error(
                    Code::ContactAngle,
                    span,
                    format!("`{}` and `{}` have no surface tension for their contact angle to balance", a.name, b.name),
                    "no interface tension",
                )
                .with_help(format!(
                    "add `surface_tension {} {} 0.01 N/m` (the coefficient the angle is of), or remove the angle",
                    a.name, b.name
                )),
            );
            return None;
        }
        if let Some(prev) = wall.contact_angles.iter().find(|c| (c.a, c.b) == (ia, ib) || (c.a, c.b) == (ib, ia)) {
            self.err(
                Diagnostic::error(
                    Code::DuplicateSetting,
                    span,
                    format!("wall `{}` has a second contact angle for `{}`/`{}`", wall.name, a.name, b.name),
                    "again here",
                )
                .with_label(prev.origin, "first here")
                .with_help("keep one angle per pair of phases and wall"),
            );
            return None;
        }
        Some(ContactAngle { a: ia, b: ib, theta, origin: span })
    }
}
