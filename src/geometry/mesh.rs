//! Closed triangle meshes (3D walls and fills from STL): an inside test exact for any point off
//! the surface, and the signed distance with its normal, through a grid of columns and a tree of
//! boxes, so that a mesh of 10^5 triangles answers in microseconds.

use super::bvh::Bvh;
use super::grid::Grid;
use super::Aabb;
use glam::{DVec2, DVec3};
use std::fmt;

/// A closed, consistently oriented triangle mesh in SI units, its normals pointing out.
#[derive(Clone, PartialEq)]
pub struct Mesh {
    tris: Vec<[DVec3; 3]>,
    bounds: Aabb,
    /// Triangles by the cells their x-y extents cover: the candidates a ray along +z meets.
    columns: Grid<2>,
    /// Triangles in a tree of boxes: the nearest-point search.
    tree: Bvh,
}

impl fmt::Debug for Mesh {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Mesh")
            .field("triangles", &self.tris.len())
            .field("min", &self.bounds.min)
            .field("max", &self.bounds.max)
            .finish()
    }
}

/// The sign of `p` against the directed edge `a → b` in the x-y plane, never zero for a proper
/// edge: a point on the edge's line counts as displaced by `(ε, ε²)` (simulation of
/// simplicity), and the edge is evaluated in one canonical direction, so the two triangles that
/// share an edge always see the same side. A ray through an edge or a vertex of a closed mesh
/// then crosses exactly one of the triangles there.
fn side(a: DVec2, b: DVec2, p: DVec2) -> i8 {
    if (b.x, b.y) < (a.x, a.y) {
        return -side(b, a, p);
    }
    let e = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    if e > 0.0 {
        1
    } else if e < 0.0 {
        -1
    } else if b.y != a.y {
        if b.y > a.y {
            -1
        } else {
            1
        }
    } else if b.x != a.x {
        if b.x > a.x {
            1
        } else {
            -1
        }
    } else {
        0
    }
}

impl Mesh {
    /// A mesh from its triangles, which must close and point out (see [`topology`]).
    pub fn new(tris: Vec<[DVec3; 3]>) -> Mesh {
        let bounds = tris.iter().fold(Aabb::EMPTY, |b, t| Aabb {
            min: b.min.min(t[0]).min(t[1]).min(t[2]),
            max: b.max.max(t[0]).max(t[1]).max(t[2]),
        });
        let boxes: Vec<(DVec3, DVec3)> =
            tris.iter().map(|t| (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]))).collect();
        let columns = Grid::new(&boxes, bounds);
        let tree = Bvh::new(&boxes);
        Mesh { tris, bounds, columns, tree }
    }

    /// The number of triangles.
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    /// True for a mesh without triangles.
    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    /// The bounding box.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Whether `p` is inside: the parity of the crossings of a ray from `p` along +z. Exact for
    /// every point off the surface of a closed mesh (rays through edges and vertices included).
    pub fn contains(&self, p: DVec3) -> bool {
        let b = &self.bounds;
        if !(p.x >= b.min.x && p.x <= b.max.x && p.y >= b.min.y && p.y <= b.max.y && p.z <= b.max.z) {
            return false;
        }
        let q = DVec2::new(p.x, p.y);
        let mut inside = false;
        for &t in self.columns.at(p) {
            let [a, b, c] = self.tris[t as usize];
            let (a2, b2, c2) = (a.truncate(), b.truncate(), c.truncate());
            let s = side(a2, b2, q);
            if s == 0 || side(b2, c2, q) != s || side(c2, a2, q) != s {
                continue;
            }
            let n = (b - a).cross(c - a);
            if n.z == 0.0 {
                continue;
            }
            let z = a.z - (n.x * (p.x - a.x) + n.y * (p.y - a.y)) / n.z;
            if z > p.z {
                inside = !inside;
            }
        }
        inside
    }

    /// The signed distance to the surface (negative inside) and its gradient, the unit normal
    /// pointing out.
    pub fn signed_distance(&self, p: DVec3) -> (f64, DVec3) {
        let Some((best, which)) =
            self.tree.nearest(p, |t| (p - closest_on_triangle(p, self.tris[t as usize])).length_squared())
        else {
            return (f64::INFINITY, DVec3::Z);
        };
        let which = which as usize;
        let nearest = closest_on_triangle(p, self.tris[which]);
        let d = best.sqrt();
        let inside = self.contains(p);
        let n = if d > 0.0 {
            if inside {
                (nearest - p) / d
            } else {
                (p - nearest) / d
            }
        } else {
            let [a, b, c] = self.tris[which];
            (b - a).cross(c - a).normalize_or_zero()
        };
        (if inside { -d } else { d }, n)
    }
}

/// The point of triangle `t` nearest to `p` (by the regions of its vertices, edges and face).
fn closest_on_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom == 0.0 {
        // A degenerate (zero-area) triangle: its nearest edge point.
        return [(a, b), (b, c), (c, a)]
            .into_iter()
            .map(|(u, v)| {
                let uv = v - u;
                let t = if uv.length_squared() > 0.0 {
                    ((p - u).dot(uv) / uv.length_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                u + uv * t
            })
            .min_by(|x, y| (p - *x).length_squared().total_cmp(&(p - *y).length_squared()))
            .unwrap_or(a);
    }
    a + ab * (vb / denom) + ac * (vc / denom)
}

/// What keeps a triangle soup from bounding a solid.
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    /// Edges used by one triangle only: the surface has holes. One such edge's end points.
    Open {
        /// How many such edges.
        edges: usize,
        /// One of them.
        at: [DVec3; 2],
    },
    /// Edges shared by more than two triangles.
    NonManifold {
        /// How many such edges.
        edges: usize,
        /// One of them.
        at: [DVec3; 2],
    },
    /// Neighbours that run a shared edge the same way: their normals disagree.
    Inconsistent {
        /// How many such edges.
        edges: usize,
        /// One of them.
        at: [DVec3; 2],
    },
    /// The enclosed volume is negative: the normals point in.
    Inverted {
        /// The (negative) signed volume.
        volume: f64,
    },
    /// No volume at all.
    Flat,
}

/// Checks that triangles close a solid with outward normals: each edge (vertices matched by
/// exact coordinates) shared by two triangles that run it in opposite directions, and a
/// positive enclosed volume.
pub fn topology(tris: &[[DVec3; 3]]) -> Result<(), Fault> {
    use std::collections::HashMap;
    let key = |v: DVec3| [v.x, v.y, v.z].map(|x| if x == 0.0 { 0u64 } else { x.to_bits() });
    let mut ids: HashMap<[u64; 3], u32> = HashMap::new();
    let mut points: Vec<DVec3> = Vec::new();
    let mut id = |v: DVec3| {
        *ids.entry(key(v)).or_insert_with(|| {
            points.push(v);
            points.len() as u32 - 1
        })
    };
    // Per undirected edge: uses a → b (low id first) and b → a.
    let mut edges: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
    for t in tris {
        let v = [id(t[0]), id(t[1]), id(t[2])];
        for k in 0..3 {
            let (a, b) = (v[k], v[(k + 1) % 3]);
            if a == b {
                continue;
            }
            let e = edges.entry((a.min(b), a.max(b))).or_default();
            if a < b {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
        }
    }
    // Per edge (its ends' ids): its uses low → high and high → low.
    type Uses<'a> = (&'a (u32, u32), &'a (u32, u32));
    let mut sorted: Vec<Uses> = edges.iter().collect();
    sorted.sort_unstable();
    let ends = |e: &(u32, u32)| [points[e.0 as usize], points[e.1 as usize]];
    let pick = |f: &dyn Fn(u32, u32) -> bool| {
        let bad: Vec<_> = sorted.iter().filter(|(_, &(f1, b1))| f(f1, b1)).collect();
        bad.first().map(|(e, _)| (bad.len(), ends(e)))
    };
    if let Some((edges, at)) = pick(&|f, b| f + b == 1) {
        return Err(Fault::Open { edges, at });
    }
    if let Some((edges, at)) = pick(&|f, b| f + b > 2) {
        return Err(Fault::NonManifold { edges, at });
    }
    if let Some((edges, at)) = pick(&|f, b| f != 1 || b != 1) {
        return Err(Fault::Inconsistent { edges, at });
    }
    let volume = signed_volume(tris);
    let scale = tris.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs().max_element()));
    if volume.abs() <= 1e-12 * scale.powi(3) {
        return Err(Fault::Flat);
    }
    if volume < 0.0 {
        return Err(Fault::Inverted { volume });
    }
    Ok(())
}

/// The volume a closed surface encloses, positive for outward normals (divergence theorem).
pub fn signed_volume(tris: &[[DVec3; 3]]) -> f64 {
    tris.iter().map(|t| t[0].dot(t[1].cross(t[2]))).sum::<f64>() / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 12 triangles of the unit cube's surface, normals out.
    fn cube() -> Vec<[DVec3; 3]> {
        let v = |i: usize| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64);
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        quads.iter().flat_map(|q| [[v(q[0]), v(q[1]), v(q[2])], [v(q[0]), v(q[2]), v(q[3])]]).collect()
    }

    #[test]
    fn the_cube_is_closed_and_its_volume_is_one() {
        let c = cube();
        assert_eq!(topology(&c), Ok(()));
        assert!((signed_volume(&c) - 1.0).abs() < 1e-15);
        let flipped: Vec<_> = c.iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert!(matches!(topology(&flipped), Err(Fault::Inverted { .. })));
        assert!(matches!(topology(&c[1..]), Err(Fault::Open { edges: 3, .. })));
        let mut one_flipped = c.clone();
        one_flipped[0] = [c[0][0], c[0][2], c[0][1]];
        assert!(matches!(topology(&one_flipped), Err(Fault::Inconsistent { .. })));
    }

    #[test]
    fn rays_through_edges_and_vertices_count_once() {
        let m = Mesh::new(cube());
        // Every point of a lattice that puts rays through the faces' diagonals, edges and
        // vertices: inside exactly when strictly inside the cube.
        for i in -2..=10 {
            for j in -2..=10 {
                for k in -2..=10 {
                    let p = DVec3::new(i as f64, j as f64, k as f64 + 0.5) / 8.0;
                    let strictly = (0..3).all(|a| p[a] > 0.0 && p[a] < 1.0);
                    let outside = (0..3).any(|a| p[a] < 0.0 || p[a] > 1.0);
                    if strictly || outside {
                        assert_eq!(m.contains(p), strictly, "{p}");
                    }
                }
            }
        }
    }

    #[test]
    fn signed_distance_to_the_cube() {
        let m = Mesh::new(cube());
        let (d, n) = m.signed_distance(DVec3::new(0.5, 0.5, 0.9));
        assert!((d + 0.1).abs() < 1e-12 && (n - DVec3::Z).length() < 1e-12, "{d} {n}");
        let (d, n) = m.signed_distance(DVec3::new(1.3, 0.5, 1.4));
        assert!((d - 0.5).abs() < 1e-12 && (n - DVec3::new(0.6, 0.0, 0.8)).length() < 1e-12, "{d} {n}");
        let (d, _) = m.signed_distance(DVec3::new(-3.0, 0.5, 0.5));
        assert!((d - 3.0).abs() < 1e-12);
    }

    /// A sphere of `2 n²` triangles from latitude-longitude quads.
    pub(crate) fn sphere(n: usize, r: f64) -> Vec<[DVec3; 3]> {
        use std::f64::consts::PI;
        let at = |i: usize, j: usize| {
            let (th, ph) = (PI * i as f64 / n as f64, 2.0 * PI * (j % n) as f64 / n as f64);
            if i == 0 {
                return DVec3::new(0.0, 0.0, r);
            }
            if i == n {
                return DVec3::new(0.0, 0.0, -r);
            }
            DVec3::new(r * th.sin() * ph.cos(), r * th.sin() * ph.sin(), r * th.cos())
        };
        let mut t = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                if i != 0 {
                    t.push([a, b, d]);
                }
                if i != n - 1 {
                    t.push([b, c, d]);
                }
            }
        }
        t
    }

    #[test]
    fn a_fine_sphere_holds_what_the_ball_holds() {
        let tris = sphere(200, 1.0);
        assert!(tris.len() > 70_000);
        assert_eq!(topology(&tris), Ok(()));
        let m = Mesh::new(tris);
        // Away from the chord error (under 1.3e-4 of the radius at 200 segments) the mesh and
        // the ball agree point for point.
        let mut checked = 0;
        for i in 0..40 {
            for j in 0..40 {
                for k in 0..40 {
                    let p = DVec3::new(i as f64, j as f64, k as f64) / 17.3 - DVec3::splat(1.13);
                    let r = p.length();
                    if (r - 1.0).abs() > 1e-3 {
                        assert_eq!(m.contains(p), r < 1.0, "{p}");
                        let (d, n) = m.signed_distance(p);
                        assert!((d - (r - 1.0)).abs() < 1e-3, "{p}: {d}");
                        assert!(r < 1e-9 || n.dot(p / r) > 0.99, "{p}: {n}");
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 60_000);
    }
}
