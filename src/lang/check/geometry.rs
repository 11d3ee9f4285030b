//! The `space` block, walls and their regions, shapes: dimensions, extents, periodic axes, and
//! fills and walls that fit the space.

use super::*;

impl Cx {
    pub(super) fn space(&mut self, st: &Statement) -> Option<Space> {
        let StatementKind::Space { dim, shapes, periodic } = &st.kind else {
            return None;
        };
        self.dim = dim.0;
        let mut extent = None;
        for s in shapes {
            match &s.kind {
                ShapeKind::Box { .. } if extent.is_none() => extent = Some(s),
                _ => self.err(
                    Diagnostic::error(Code::BadShape, s.span, "the space's extent must be one `box`", "not the extent")
                        .with_help(
                            "write the space as `box (x0, y0) to (x1, y1)`; put other shapes in fills and walls",
                        ),
                ),
            }
        }
        let mut flags = [false; 3];
        for a in periodic {
            if self.axis_ok(a) {
                flags[a.index] = true;
            }
        }
        let Some(ext) = extent else {
            self.err(
                Diagnostic::error(Code::MissingSetting, st.span, "`space` needs an extent", "no `box` here")
                    .with_help("add `box (0, 0) to (1 mm, 1 mm)`"),
            );
            return None;
        };
        let Some(Shape::Box { min, max }) = self.shape(ext) else {
            return None;
        };
        Some(Space { dim: dim.0, min, max, periodic: flags, origin: st.span })
    }

    /// The one shape and the settings of a `fill` or `wall` block.
    pub(super) fn region<'a>(
        &mut self,
        what: &str,
        items: &'a [WallItem],
        span: Span,
        keys: &[&'static str],
    ) -> Option<(Shape, Span, Block<'a>)> {
        let shapes: Vec<&crate::lang::ast::Shape> = items
            .iter()
            .filter_map(|i| match i {
                WallItem::Shape(s) => Some(s),
                _ => None,
            })
            .collect();
        let settings = items.iter().filter_map(|i| match i {
            WallItem::Setting(s) => Some(s),
            _ => None,
        });
        let b = self.block(what, settings, keys);
        if shapes.len() > 1 {
            self.err(
                Diagnostic::error(
                    Code::BadShape,
                    shapes[1].span,
                    format!("`{what}` has more than one shape"),
                    "second shape",
                )
                .with_help("combine them with `union { ... }`"),
            );
        }
        let Some(ast_shape) = shapes.first() else {
            self.err(
                Diagnostic::error(Code::MissingSetting, span, format!("`{what}` needs a shape"), "no shape here")
                    .with_help("add one, e.g. `box (0, 0) to (1 mm, 1 mm)`, `below y = 0` or `everywhere`"),
            );
            return None;
        };
        let shape = self.shape(ast_shape)?;
        Some((shape, ast_shape.span, b))
    }

    pub(super) fn wall(&mut self, name: &Ident, items: &[WallItem], span: Span, space: Option<&Space>) -> Option<Wall> {
        let what = format!("wall {}", name.name);
        let (shape, shape_span, b) = self.region(
            &what,
            items,
            span,
            &["velocity", "surface_velocity", "rotation", "about", "layers", "placement"],
        )?;
        let velocity = match b.get("velocity") {
            Some(s) => self.vector_field("velocity", &s.value, Dim::VELOCITY, &[Var::T]),
            None => Some(VectorField::default()),
        };
        let surface_velocity = match b.get("surface_velocity") {
            Some(s) => {
                self.vector_field("surface_velocity", &s.value, Dim::VELOCITY, &[Var::X, Var::Y, Var::Z, Var::T])
            }
            None => Some(VectorField::default()),
        };
        // `rotation W   about (xc, yc)`: the surface turning at W about the point (in 3D about the
        // z axis through it), `(-W (y - yc), W (x - xc))`, added to any `surface_velocity`.
        let rotation = match (b.get("rotation"), b.get("about")) {
            (Some(r), Some(a)) => {
                let w = self.scalar("rotation", &r.value, Dim::FREQUENCY);
                let c = self.vector("about", &a.value, Dim::LENGTH);
                match (w, c) {
                    (Some(w), Some(c)) => Some(Some(rotation_field(w, c))),
                    _ => None,
                }
            }
            (Some(_), None) => {
                self.missing(span, &what, "about", Some(Dim::LENGTH));
                None
            }
            (None, Some(a)) => {
                self.err(
                    Diagnostic::error(Code::MissingSetting, a.key.span, format!("`about` names the centre of a rotation, and `{what}` has no `rotation`"), "about what?")
                        .with_help("add `rotation 10 rad/s` (the surface's angular speed, counter-clockwise positive), or remove `about`"),
                );
                None
            }
            (None, None) => Some(None),
        };
        let surface_velocity = match (surface_velocity, rotation) {
            (Some(s), Some(Some(r))) => Some(s.plus(&r)),
            (s, Some(None)) => s,
            _ => None,
        };
        let (layers, layers_span) = match b.get("layers") {
            Some(s) => {
                match &s.value.kind {
                    ExprKind::Name(id) if id.name == "auto" => (Some(Layers::Auto), s.value.span),
                    _ => {
                        let n = self.count("layers", &s.value, 1).and_then(|n| {
                        if n <= MAX_LAYERS {
                            Some(Layers::Fixed(n as u32))
                        } else {
                            self.err(
                                Diagnostic::error(Code::OutOfRange, s.value.span, format!("{n} wall layers is more than the {MAX_LAYERS} sdpd supports"), "too many")
                                    .with_help("the kernel support needs at most 12 layers; `layers auto` picks the right number"),
                            );
                            None
                        }
                    });
                        (n, s.value.span)
                    }
                }
            }
            None => (Some(Layers::Auto), span),
        };
        let body_fitted = match b.get("placement") {
            Some(s) => self.word("placement", &s.value, &["lattice", "body_fitted"], Code::UnknownChoice).and_then(|i| {
                if i == 1 && shape.round(self.dim).is_none() {
                    self.err(
                        Diagnostic::error(
                            Code::BadShape,
                            shape_span,
                            "`placement body_fitted` lays the particles on rings along a circle, and this shape's surface is not one",
                            "not a circle",
                        )
                        .with_label(s.value.span, "body-fitted")
                        .with_help("in 2D write `circle (x, y) radius R` (an obstacle) or `difference { everywhere  circle (x, y) radius R }` (a bore); elsewhere `placement lattice`"),
                    );
                    return None;
                }
                Some(i == 1)
            }),
            None => Some(false),
        };
        if let Some(sp) = space {
            self.periodic_wall(&shape, sp, shape_span, &what);
        }
        Some(Wall {
            name: name.name.clone(),
            shape,
            velocity: velocity?,
            surface_velocity: surface_velocity?,
            layers: layers?,
            layers_span,
            body_fitted: body_fitted?,
            contact_angles: Vec::new(),
            origin: span,
        })
    }

    /// A half-space wall across a periodic axis makes the axis both open and closed.
    pub(super) fn periodic_wall(&mut self, shape: &Shape, sp: &Space, span: Span, what: &str) {
        let axes: Vec<usize> = match shape {
            Shape::HalfSpace { axis, .. } => vec![*axis],
            Shape::Union(parts) => parts
                .iter()
                .filter_map(|p| match p {
                    Shape::HalfSpace { axis, .. } => Some(*axis),
                    _ => None,
                })
                .collect(),
            _ => vec![],
        };
        for a in axes {
            if sp.periodic[a] {
                self.err(
                    Diagnostic::error(
                        Code::PeriodicWall,
                        span,
                        format!("`{what}` closes the {} axis, which the space makes periodic", AXES[a]),
                        format!("a wall across {}", AXES[a]),
                    )
                    .with_label(sp.origin, format!("{} is periodic here", AXES[a]))
                    .with_help(format!("remove `{}` from `periodic`, or remove the wall", AXES[a])),
                );
            }
        }
    }

    pub(super) fn inside_space(&mut self, shape: &Shape, sp: &Space, span: Span, what: &str) {
        let space_box = Aabb { min: sp.min, max: sp.max };
        if shape.bounds().intersect(space_box).is_empty(sp.dim) {
            self.err(
                Diagnostic::error(
                    Code::FillOutsideSpace,
                    span,
                    format!("this {what} lies wholly outside the space"),
                    "outside the space",
                )
                .with_label(sp.origin, "the space")
                .with_help("move the shape inside the space's box, or enlarge the space"),
            );
        }
    }

    pub(super) fn shape(&mut self, s: &crate::lang::ast::Shape) -> Option<Shape> {
        match &s.kind {
            ShapeKind::Box { min, max } => {
                let lo = self.vector("box corner", min, Dim::LENGTH);
                let hi = self.vector("box corner", max, Dim::LENGTH);
                let (lo, hi) = (lo?, hi?);
                if (0..self.dim).any(|i| lo[i] >= hi[i]) {
                    self.err(
                        Diagnostic::error(
                            Code::BadShape,
                            s.span,
                            "this box is empty: its first corner is not below its second on every axis",
                            "empty box",
                        )
                        .with_help("write `box (lowest corner) to (highest corner)`"),
                    );
                    return None;
                }
                Some(Shape::Box { min: lo, max: hi })
            }
            ShapeKind::Circle { center, radius } | ShapeKind::Sphere { center, radius } => {
                let is_sphere = matches!(s.kind, ShapeKind::Sphere { .. });
                if is_sphere != (self.dim == 3) {
                    let (bad, good) = if is_sphere { ("sphere", "circle") } else { ("circle", "sphere") };
                    self.err(
                        Diagnostic::error(
                            Code::BadShape,
                            s.span,
                            format!("a {bad} in a {}d space", self.dim),
                            bad.to_string(),
                        )
                        .with_help(format!("use `{good}` in a {}d space", self.dim)),
                    );
                    return None;
                }
                let c = self.vector("centre", center, Dim::LENGTH);
                let r = self.positive("radius", radius, Dim::LENGTH);
                Some(Shape::Ball { center: c?, radius: r? })
            }
            ShapeKind::Polygon(points) => {
                if self.dim != 2 {
                    self.err(
                        Diagnostic::error(Code::BadShape, s.span, "a polygon in a 3d space", "polygon").with_help(
                            "polygons are 2d; in 3d use boxes, spheres, half-spaces and their unions and differences",
                        ),
                    );
                    return None;
                }
                let mut v = Vec::new();
                for p in points {
                    v.push(self.vector("polygon vertex", p, Dim::LENGTH).map(|p| DVec2::new(p.x, p.y)));
                }
                let v: Option<Vec<DVec2>> = v.into_iter().collect();
                let v = v?;
                let area: f64 = (0..v.len()).map(|i| v[i].perp_dot(v[(i + 1) % v.len()])).sum::<f64>() / 2.0;
                if area == 0.0 {
                    self.err(
                        Diagnostic::error(Code::BadShape, s.span, "this polygon has no area", "degenerate polygon")
                            .with_help("give at least three vertices that are not on one line"),
                    );
                    return None;
                }
                Some(Shape::Polygon(v))
            }
            ShapeKind::HalfSpace { axis, below, at } => {
                let ok = self.axis_ok(axis);
                let at = self.scalar("plane", at, Dim::LENGTH);
                if !ok {
                    return None;
                }
                Some(Shape::HalfSpace { axis: axis.index, below: *below, at: at? })
            }
            ShapeKind::Everywhere => Some(Shape::Everywhere),
            ShapeKind::File { format, path, path_span, options } => {
                self.file_shape(s, *format, path, *path_span, options)
            }
            ShapeKind::Union(parts) | ShapeKind::Difference(parts) => {
                let parts: Vec<Option<Shape>> = parts.iter().map(|p| self.shape(p)).collect();
                let parts: Vec<Shape> = parts.into_iter().collect::<Option<_>>()?;
                Some(if matches!(s.kind, ShapeKind::Union(_)) { Shape::Union(parts) } else { Shape::Difference(parts) })
            }
        }
    }
}

/// The surface velocity of a rotation at `w` (rad/s, counter-clockwise) about the z axis through
/// `c`: `(-w (y - c_y), w (x - c_x), 0)`.
fn rotation_field(w: f64, c: glam::DVec3) -> VectorField {
    use crate::field::{Node, Op};
    let arm = |v: Var, at: f64| Node::bin(Op::Sub, Node::Var(v), Node::Const(at));
    VectorField::new(vec![
        Node::bin(Op::Mul, Node::Const(-w), arm(Var::Y, c.y)),
        Node::bin(Op::Mul, Node::Const(w), arm(Var::X, c.x)),
        Node::Const(0.0),
    ])
}
