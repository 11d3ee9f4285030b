//! Shapes in SI units: point membership and bounding boxes. Shared by the checker (bounds checks)
//! and the lowering (lattice sampling). 2D shapes ignore `z`.

use glam::{DVec2, DVec3};

/// A region of space.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Axis-aligned box, corners inclusive at `min`, exclusive at `max`.
    Box {
        /// Lower corner.
        min: DVec3,
        /// Upper corner.
        max: DVec3,
    },
    /// Disc (2D) or ball (3D).
    Ball {
        /// Centre.
        center: DVec3,
        /// Radius.
        radius: f64,
    },
    /// A simple polygon in the x-y plane (even-odd rule).
    Polygon(Vec<DVec2>),
    /// `below axis = at` (`below` true) or `above axis = at`.
    HalfSpace {
        /// 0, 1 or 2.
        axis: usize,
        /// Which side.
        below: bool,
        /// The plane.
        at: f64,
    },
    /// All of space.
    Everywhere,
    /// Any of.
    Union(Vec<Shape>),
    /// The first minus all the others.
    Difference(Vec<Shape>),
}

/// An axis-aligned bounding box (possibly unbounded).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: DVec3,
    /// Upper corner.
    pub max: DVec3,
}

impl Aabb {
    /// All of space.
    pub const ALL: Aabb = Aabb { min: DVec3::splat(f64::NEG_INFINITY), max: DVec3::splat(f64::INFINITY) };

    /// Nothing.
    pub const EMPTY: Aabb = Aabb { min: DVec3::splat(f64::INFINITY), max: DVec3::splat(f64::NEG_INFINITY) };

    /// Intersection.
    pub fn intersect(self, o: Aabb) -> Aabb {
        Aabb { min: self.min.max(o.min), max: self.max.min(o.max) }
    }

    /// Union.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    /// True if no point lies inside, looking at the first `dim` axes.
    pub fn is_empty(self, dim: usize) -> bool {
        (0..dim).any(|i| self.min[i] >= self.max[i])
    }
}

impl Shape {
    /// True if `p` lies inside. Points on a boundary belong to the lower side of a box, so that
    /// adjacent boxes tile space without overlap.
    pub fn contains(&self, p: DVec3, dim: usize) -> bool {
        match self {
            Shape::Box { min, max } => (0..dim).all(|i| p[i] >= min[i] && p[i] < max[i]),
            Shape::Ball { center, radius } => {
                let d = p - *center;
                let r2 = if dim == 2 { d.truncate().length_squared() } else { d.length_squared() };
                r2 <= radius * radius
            }
            Shape::Polygon(v) => polygon_contains(v, DVec2::new(p.x, p.y)),
            Shape::HalfSpace { axis, below, at } => {
                if *below {
                    p[*axis] < *at
                } else {
                    p[*axis] > *at
                }
            }
            Shape::Everywhere => true,
            Shape::Union(s) => s.iter().any(|s| s.contains(p, dim)),
            Shape::Difference(s) => match s.split_first() {
                Some((first, rest)) => first.contains(p, dim) && !rest.iter().any(|s| s.contains(p, dim)),
                None => false,
            },
        }
    }

    /// A box that holds the shape (unbounded where the shape is).
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Box { min, max } => Aabb { min: *min, max: *max },
            Shape::Ball { center, radius } => {
                Aabb { min: *center - DVec3::splat(*radius), max: *center + DVec3::splat(*radius) }
            }
            Shape::Polygon(v) => {
                let mut b = Aabb {
                    min: DVec3::new(f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY),
                    max: DVec3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::INFINITY),
                };
                for p in v {
                    b.min.x = b.min.x.min(p.x);
                    b.min.y = b.min.y.min(p.y);
                    b.max.x = b.max.x.max(p.x);
                    b.max.y = b.max.y.max(p.y);
                }
                b
            }
            Shape::HalfSpace { axis, below, at } => {
                let mut b = Aabb::ALL;
                if *below {
                    b.max[*axis] = *at;
                } else {
                    b.min[*axis] = *at;
                }
                b
            }
            Shape::Everywhere => Aabb::ALL,
            Shape::Union(s) => s.iter().fold(Aabb::EMPTY, |acc, s| acc.union(s.bounds())),
            Shape::Difference(s) => s.first().map(Shape::bounds).unwrap_or(Aabb::EMPTY),
        }
    }
}

/// Even-odd point-in-polygon test.
fn polygon_contains(v: &[DVec2], p: DVec2) -> bool {
    let mut inside = false;
    let n = v.len();
    for i in 0..n {
        let a = v[i];
        let b = v[(i + n - 1) % n];
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn membership() {
        let b = Shape::Box { min: DVec3::ZERO, max: DVec3::new(1.0, 1.0, 0.0) };
        assert!(b.contains(DVec3::new(0.5, 0.5, 0.0), 2));
        assert!(!b.contains(DVec3::new(1.0, 0.5, 0.0), 2));
        let tri = Shape::Polygon(vec![DVec2::ZERO, DVec2::new(1.0, 0.0), DVec2::new(0.0, 1.0)]);
        assert!(tri.contains(DVec3::new(0.2, 0.2, 0.0), 2));
        assert!(!tri.contains(DVec3::new(0.8, 0.8, 0.0), 2));
        let d = Shape::Difference(vec![b.clone(), Shape::Ball { center: DVec3::new(0.5, 0.5, 0.0), radius: 0.1 }]);
        assert!(!d.contains(DVec3::new(0.5, 0.5, 0.0), 2));
        assert!(d.contains(DVec3::new(0.1, 0.1, 0.0), 2));
        let h = Shape::HalfSpace { axis: 1, below: true, at: 0.0 };
        assert!(h.contains(DVec3::new(3.0, -0.1, 0.0), 2));
        assert!(!h.contains(DVec3::new(3.0, 0.1, 0.0), 2));
    }
}
