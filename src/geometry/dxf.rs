//! DXF drawings (ASCII): the closed outlines of the `ENTITIES` section, from `LWPOLYLINE` and
//! `POLYLINE` (with their bulges), `CIRCLE`, `ELLIPSE`, closed `SPLINE`s, and `LINE`s, `ARC`s and
//! open polylines, splines and elliptical arcs chained end to end into rings. Coordinates are the
//! drawing's own (DXF's y is up already); text, dimensions, hatches and points are annotations
//! and are skipped.

use super::outline::{push_ring, Drawing};
use glam::{DVec2, DVec3};
use std::f64::consts::TAU;

/// Largest angle an arc's chord spans: its sagitta `r (1 - cos(Δ/2))` stays under `1e-4 r`.
const ARC_STEP: f64 = 0.028_28;
/// Segments per knot span of a spline.
const SPLINE_STEPS: usize = 64;

/// The outlines of a DXF document; with `layer`, only those of entities on that layer.
pub fn read(bytes: &[u8], layer: Option<&str>) -> Result<Drawing, String> {
    if bytes.starts_with(b"AutoCAD Binary DXF") {
        return Err("a binary DXF: save the drawing as ASCII DXF".to_string());
    }
    let text = String::from_utf8_lossy(bytes);
    let pairs = pairs(&text)?;
    let entities = section(&pairs, "ENTITIES").ok_or("no ENTITIES section: not a DXF drawing")?;
    let mut pieces: Vec<Vec<DVec2>> = Vec::new();
    let mut out = Drawing { rings: Vec::new(), open: Vec::new() };
    let mut layers: Vec<&str> = Vec::new();
    let all = split(entities);
    let mut next = 0;
    while next < all.len() {
        let e = &all[next];
        next += 1;
        // A POLYLINE's vertices follow it as entities of their own, up to SEQEND.
        let mut vertices: &[Entity] = &[];
        if e.kind == "POLYLINE" {
            let count = all[next..].iter().take_while(|v| v.kind == "VERTEX").count();
            vertices = &all[next..next + count];
            next += count;
            if all.get(next).is_some_and(|v| v.kind == "SEQEND") {
                next += 1;
            }
        }
        let on = e.text(8).unwrap_or("0");
        if !layers.contains(&on) {
            layers.push(on);
        }
        if layer.is_some_and(|l| l != on) {
            continue;
        }
        match e.kind {
            "LWPOLYLINE" => {
                let pts: Vec<(DVec2, f64)> = lw_vertices(e)?;
                polyline(e, &pts, e.flags() & 1 != 0, &mut out, &mut pieces)?;
            }
            "POLYLINE" => {
                let flags = e.flags();
                if flags & (16 | 64) != 0 {
                    return Err(format!("a POLYLINE mesh on layer `{on}`: a 2D drawing takes outlines"));
                }
                let mut pts = Vec::new();
                for v in vertices {
                    // Spline frame control points are not on the curve; its fitted vertices are.
                    if v.flags() & 16 != 0 {
                        continue;
                    }
                    pts.push((DVec2::new(v.num(10)?, v.num(20)?), v.num_or(42, 0.0)?));
                }
                polyline(e, &pts, flags & 1 != 0, &mut out, &mut pieces)?;
            }
            "LINE" => {
                let (a, b) = (DVec2::new(e.num(10)?, e.num(20)?), DVec2::new(e.num(11)?, e.num(21)?));
                planar(e)?;
                pieces.push(vec![a, b]);
            }
            "CIRCLE" | "ARC" => {
                let flip = extrusion(e)? < 0.0;
                let (c, r) = (DVec2::new(e.num(10)?, e.num(20)?), e.num(40)?);
                if r <= 0.0 {
                    continue;
                }
                let whole = e.kind == "CIRCLE";
                let (a0, a1) = if whole {
                    (0.0, TAU)
                } else {
                    let a0 = e.num(50)?.to_radians();
                    let mut a1 = e.num(51)?.to_radians();
                    while a1 <= a0 {
                        a1 += TAU;
                    }
                    (a0, a1)
                };
                let pts = sweep(a0, a1 - a0, whole, |a| {
                    let p = c + r * DVec2::new(a.cos(), a.sin());
                    if flip { DVec2::new(-p.x, p.y) } else { p }
                });
                keep(pts, whole, &mut out, &mut pieces);
            }
            "ELLIPSE" => {
                let normal = extrusion(e)?;
                let c = DVec2::new(e.num(10)?, e.num(20)?);
                let major = DVec2::new(e.num(11)?, e.num(21)?);
                let minor = e.num(40)? * if normal > 0.0 { major.perp() } else { -major.perp() };
                let (t0, mut t1) = (e.num_or(41, 0.0)?, e.num_or(42, TAU)?);
                while t1 <= t0 {
                    t1 += TAU;
                }
                let whole = (t1 - t0 - TAU).abs() < 1e-9;
                let pts = sweep(t0, t1 - t0, whole, |t| c + major * t.cos() + minor * t.sin());
                keep(pts, whole, &mut out, &mut pieces);
            }
            "SPLINE" => keep(spline(e)?, e.flags() & 1 != 0, &mut out, &mut pieces),
            "INSERT" => {
                return Err(format!(
                    "a block reference (INSERT of `{}`) on layer `{on}`: block contents are not read; explode the blocks in the CAD program",
                    e.text(2).unwrap_or("?")
                ))
            }
            _ => {}
        }
    }
    chain(pieces, &mut out);
    if out.rings.is_empty() && out.open.is_empty() {
        return Err(match layer {
            Some(l) if !layers.contains(&l) => {
                format!("no entity is on layer `{l}` (the drawing's layers: {})", list(&layers))
            }
            Some(l) => format!("layer `{l}` holds no outline (lines, arcs, polylines, circles, ellipses or splines)"),
            None => "the drawing holds no outline (lines, arcs, polylines, circles, ellipses or splines)".to_string(),
        });
    }
    Ok(out)
}

/// The entities of a section: each `0 TYPE` pair and the codes up to the next.
fn split<'a>(pairs: &'a [(i32, &'a str)]) -> Vec<Entity<'a>> {
    let mut out = Vec::new();
    let mut start = 0;
    while start < pairs.len() {
        let len = pairs[start + 1..].iter().position(|p| p.0 == 0).unwrap_or(pairs.len() - start - 1);
        out.push(Entity { kind: pairs[start].1, codes: &pairs[start + 1..start + 1 + len] });
        start += 1 + len;
    }
    out
}

/// Points along a curve `at(t)` from `t0` through an angle `span`, chords of at most
/// [`ARC_STEP`]; a whole turn leaves out its last point, the first again.
fn sweep(t0: f64, span: f64, whole: bool, at: impl Fn(f64) -> DVec2) -> Vec<DVec2> {
    let n = (span.abs() / ARC_STEP).ceil().max(1.0) as usize;
    (0..=if whole { n - 1 } else { n }).map(|k| at(t0 + span * k as f64 / n as f64)).collect()
}

/// A closed curve's points as a ring, an open one's as a piece to chain.
fn keep(pts: Vec<DVec2>, closed: bool, out: &mut Drawing, pieces: &mut Vec<Vec<DVec2>>) {
    if closed {
        push_ring(pts, out);
    } else {
        pieces.push(pts);
    }
}

fn list(layers: &[&str]) -> String {
    layers.iter().map(|l| format!("`{l}`")).collect::<Vec<_>>().join(", ")
}

/// The (group code, value) pairs of an ASCII DXF.
fn pairs(text: &str) -> Result<Vec<(i32, &str)>, String> {
    let mut lines = text.lines().enumerate();
    let mut out = Vec::new();
    while let Some((n, code)) = lines.next() {
        let code = code.trim();
        if code.is_empty() && out.is_empty() {
            continue;
        }
        let Ok(c) = code.parse::<i32>() else {
            return Err(format!("line {}: `{code}` is not a group code: not an ASCII DXF", n + 1));
        };
        let Some((_, value)) = lines.next() else {
            return Err(format!("line {}: group code {c} has no value: the file ends early", n + 1));
        };
        let value = value.trim();
        out.push((c, value));
        if c == 0 && value == "EOF" {
            break;
        }
    }
    Ok(out)
}

/// The pairs between `0 SECTION / 2 NAME` and `0 ENDSEC`.
fn section<'a>(pairs: &'a [(i32, &'a str)], name: &str) -> Option<&'a [(i32, &'a str)]> {
    let start = pairs.windows(2).position(|w| w[0] == (0, "SECTION") && w[1] == (2, name))? + 2;
    let len = pairs[start..].iter().position(|p| *p == (0, "ENDSEC")).unwrap_or(pairs.len() - start);
    Some(&pairs[start..start + len])
}

/// One entity: its type and its group codes.
struct Entity<'a> {
    kind: &'a str,
    codes: &'a [(i32, &'a str)],
}

impl<'a> Entity<'a> {
    fn text(&self, code: i32) -> Option<&'a str> {
        self.codes.iter().find(|p| p.0 == code).map(|p| p.1)
    }
    fn parse(&self, code: i32, v: &str) -> Result<f64, String> {
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("a {} whose group code {code} is not a number: `{v}`", self.kind))
    }
    fn num(&self, code: i32) -> Result<f64, String> {
        match self.text(code) {
            Some(v) => self.parse(code, v),
            None => Err(format!("a {} without group code {code}", self.kind)),
        }
    }
    fn num_or(&self, code: i32, default: f64) -> Result<f64, String> {
        self.text(code).map_or(Ok(default), |v| self.parse(code, v))
    }
    fn flags(&self) -> i64 {
        self.text(70).and_then(|v| v.parse().ok()).unwrap_or(0)
    }
    fn all(&self, code: i32) -> Result<Vec<f64>, String> {
        self.codes.iter().filter(|p| p.0 == code).map(|p| self.parse(code, p.1)).collect()
    }
}

/// The z of an entity's extrusion direction (its plane's normal), which must be ±z. Where it is
/// -z the entity's own coordinates (DXF's object coordinate system) are mirrored in x.
fn extrusion(e: &Entity) -> Result<f64, String> {
    let n = DVec3::new(e.num_or(210, 0.0)?, e.num_or(220, 0.0)?, e.num_or(230, 1.0)?);
    if n.x.abs() > 1e-9 * n.length() || n.y.abs() > 1e-9 * n.length() || n.z == 0.0 {
        return Err(format!("a {} not in the x-y plane (extrusion direction {}, {}, {})", e.kind, n.x, n.y, n.z));
    }
    Ok(n.z)
}

/// A LINE's ends must lie in one x-y plane.
fn planar(e: &Entity) -> Result<(), String> {
    let (z0, z1) = (e.num_or(30, 0.0)?, e.num_or(31, 0.0)?);
    if (z0 - z1).abs() > 1e-9 * (1.0 + z0.abs().max(z1.abs())) {
        return Err(format!("a LINE that leaves the x-y plane (z from {z0} to {z1})"));
    }
    Ok(())
}

/// An LWPOLYLINE's vertices with the bulge of the segment each starts.
fn lw_vertices(e: &Entity) -> Result<Vec<(DVec2, f64)>, String> {
    let mut pts: Vec<(DVec2, f64)> = Vec::new();
    let mut x = None;
    for &(code, v) in e.codes {
        match code {
            10 => x = Some(e.parse(10, v)?),
            20 => {
                let Some(x) = x.take() else { return Err("an LWPOLYLINE vertex without its x".to_string()) };
                pts.push((DVec2::new(x, e.parse(20, v)?), 0.0));
            }
            42 => {
                if let Some(last) = pts.last_mut() {
                    last.1 = e.parse(42, v)?;
                }
            }
            _ => {}
        }
    }
    Ok(pts)
}

/// A polyline's points with each bulged segment flattened: a ring when closed (flagged, or
/// ending where it starts), else a piece to chain.
fn polyline(
    e: &Entity,
    pts: &[(DVec2, f64)],
    closed: bool,
    out: &mut Drawing,
    pieces: &mut Vec<Vec<DVec2>>,
) -> Result<(), String> {
    let flip = extrusion(e)? < 0.0;
    if pts.len() < 2 {
        return Ok(());
    }
    let segs = if closed { pts.len() } else { pts.len() - 1 };
    let mut line = vec![pts[0].0];
    for k in 0..segs {
        let ((a, bulge), (b, _)) = (pts[k], pts[(k + 1) % pts.len()]);
        line.extend(bulged(a, b, bulge).into_iter().skip(1));
    }
    if flip {
        line.iter_mut().for_each(|p| p.x = -p.x);
    }
    let ends_at_start = line.len() > 2 && (line[0] - line[line.len() - 1]).length() <= 1e-9 * (1.0 + line[0].length());
    keep(line, closed || ends_at_start, out, pieces);
    Ok(())
}

/// The points from `a` to `b` (both included) along the arc of the given bulge, the tangent of a
/// quarter of its included angle, counter-clockwise when positive; a straight segment at 0.
fn bulged(a: DVec2, b: DVec2, bulge: f64) -> Vec<DVec2> {
    let chord = b - a;
    if bulge.abs() < 1e-12 || chord.length() == 0.0 {
        return vec![a, b];
    }
    let theta = 4.0 * bulge.atan();
    // The centre sits off the chord's midpoint by (1 - bulge²) / (4 bulge) chords, to the left of
    // a→b for a counter-clockwise arc.
    let center = (a + b) / 2.0 + chord.perp() * ((1.0 - bulge * bulge) / (4.0 * bulge));
    let r = (a - center).length();
    let a0 = (a - center).to_angle();
    let mut pts = sweep(a0, theta, false, |t| center + r * DVec2::new(t.cos(), t.sin()));
    // The chord's end exactly, so that the next segment starts where this one ends.
    if let Some(last) = pts.last_mut() {
        *last = b;
    }
    pts
}

/// A SPLINE's points from its control points, knots and (when rational) weights by de Boor's
/// algorithm, over the curve's whole parameter range.
fn spline(e: &Entity) -> Result<Vec<DVec2>, String> {
    // A spline's points are in world coordinates whichever way its plane faces.
    extrusion(e)?;
    let degree = e.text(71).and_then(|v| v.parse::<usize>().ok()).unwrap_or(3);
    let knots = e.all(40)?;
    let (xs, ys) = (e.all(10)?, e.all(20)?);
    if xs.is_empty() {
        return Err("a SPLINE given by fit points only: save it with its control points (or as a polyline)".to_string());
    }
    if xs.len() != ys.len() || degree == 0 || knots.len() != xs.len() + degree + 1 {
        return Err(format!(
            "a SPLINE of degree {degree} with {} control points and {} knots (it takes control points + degree + 1)",
            xs.len(),
            knots.len()
        ));
    }
    let weights = {
        let w = e.all(41)?;
        if w.len() == xs.len() {
            w
        } else {
            vec![1.0; xs.len()]
        }
    };
    // Homogeneous control points: (w x, w y, w).
    let ctrl: Vec<DVec3> =
        (0..xs.len()).map(|k| DVec3::new(xs[k] * weights[k], ys[k] * weights[k], weights[k])).collect();
    let n = ctrl.len();
    let mut pts = Vec::new();
    for span in degree..n {
        let (u0, u1) = (knots[span], knots[span + 1]);
        if u1 <= u0 {
            continue;
        }
        let first = if pts.is_empty() { 0 } else { 1 };
        for k in first..=SPLINE_STEPS {
            let u = u0 + (u1 - u0) * k as f64 / SPLINE_STEPS as f64;
            let mut d: Vec<DVec3> = (0..=degree).map(|j| ctrl[j + span - degree]).collect();
            for r in 1..=degree {
                for j in (r..=degree).rev() {
                    let i = j + span - degree;
                    let den = knots[i + degree + 1 - r] - knots[i];
                    let alpha = if den > 0.0 { (u - knots[i]) / den } else { 0.0 };
                    d[j] = d[j - 1] * (1.0 - alpha) + d[j] * alpha;
                }
            }
            let h = d[degree];
            if h.z == 0.0 {
                return Err("a SPLINE with a zero weight".to_string());
            }
            pts.push(DVec2::new(h.x / h.z, h.y / h.z));
        }
    }
    if pts.len() < 2 {
        return Err("a SPLINE whose knots span no range".to_string());
    }
    Ok(pts)
}

/// Open pieces joined where their ends meet (within 1e-6 of the drawing's size) into rings; a
/// chain that does not close is reported open at one of its ends.
fn chain(mut pieces: Vec<Vec<DVec2>>, out: &mut Drawing) {
    pieces.retain(|p| p.len() >= 2);
    if pieces.is_empty() {
        return;
    }
    let (lo, hi) =
        pieces.iter().flatten().fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let tol = 1e-6 * (hi - lo).length().max(f64::MIN_POSITIVE);
    // The pieces' ends in a grid of cells one tolerance wide, so that the ends near a point are in
    // its cell and the eight around it: linear in the pieces, where a scan of every unused end
    // for each join was quadratic (a drawing of 10^4 lines took seconds).
    let cell = |p: DVec2| (((p.x - lo.x) / tol).floor() as i64, ((p.y - lo.y) / tol).floor() as i64);
    let mut ends: std::collections::HashMap<(i64, i64), Vec<(usize, bool)>> = std::collections::HashMap::new();
    for (k, piece) in pieces.iter().enumerate() {
        ends.entry(cell(piece[0])).or_default().push((k, false));
        ends.entry(cell(piece[piece.len() - 1])).or_default().push((k, true));
    }
    let mut used = vec![false; pieces.len()];
    for first in 0..pieces.len() {
        if used[first] {
            continue;
        }
        used[first] = true;
        let mut ring = pieces[first].clone();
        // Extended from its end; when that meets nothing, from its start (turned around).
        let mut turned = false;
        loop {
            let (start, end) = (ring[0], ring[ring.len() - 1]);
            if ring.len() > 2 && (end - start).length() <= tol {
                ring.pop();
                push_ring(ring, out);
                break;
            }
            // The nearest unused end within the tolerance, in either direction (ties to the
            // first piece, its start before its end).
            let (cx, cy) = cell(end);
            let next = [-1i64, 0, 1]
                .iter()
                .flat_map(|dy| [-1i64, 0, 1].map(|dx| (cx + dx, cy + dy)))
                .filter_map(|key| ends.get(&key))
                .flatten()
                .filter(|&&(k, _)| !used[k])
                .map(|&(k, rev)| {
                    let p = if rev { pieces[k][pieces[k].len() - 1] } else { pieces[k][0] };
                    (k, rev, (p - end).length())
                })
                .filter(|c| c.2 <= tol)
                .min_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)).then(a.1.cmp(&b.1)));
            match next {
                Some((k, rev, _)) => {
                    used[k] = true;
                    let mut p = pieces[k].clone();
                    if rev {
                        p.reverse();
                    }
                    ring.extend(p.into_iter().skip(1));
                }
                None if !turned => {
                    turned = true;
                    ring.reverse();
                }
                None => {
                    out.open.push(end);
                    break;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Outline;

    /// A DXF from its entities, each a type and its (code, value) pairs.
    fn dxf(entities: &[(&str, Vec<(i32, String)>)]) -> String {
        let mut s = String::from("0\nSECTION\n2\nHEADER\n9\n$INSUNITS\n70\n13\n0\nENDSEC\n0\nSECTION\n2\nENTITIES\n");
        for (kind, codes) in entities {
            s += &format!("0\n{kind}\n");
            for (c, v) in codes {
                s += &format!("{c:>3}\n{v}\n");
            }
        }
        s + "0\nENDSEC\n0\nEOF\n"
    }
    fn c(code: i32, v: f64) -> (i32, String) {
        (code, v.to_string())
    }
    fn on(layer: &str) -> (i32, String) {
        (8, layer.to_string())
    }

    #[test]
    fn lines_and_arcs_chain_into_a_rounded_rectangle() {
        // A 4 x 2 rectangle with its right end a half-circle of radius 1, drawn as lines (one
        // backwards) and an arc, in no particular order, beside a frame on another layer.
        let text = dxf(&[
            ("LINE", vec![on("chan"), c(10, 0.0), c(20, 0.0), c(11, 4.0), c(21, 0.0)]),
            ("LINE", vec![on("chan"), c(10, 0.0), c(20, 0.0), c(11, 0.0), c(21, 2.0)]),
            ("ARC", vec![on("chan"), c(10, 4.0), c(20, 1.0), c(40, 1.0), c(50, 270.0), c(51, 90.0)]),
            ("LINE", vec![on("chan"), c(10, 4.0), c(20, 2.0), c(11, 0.0), c(21, 2.0)]),
            ("TEXT", vec![on("frame"), c(10, 0.0), c(20, 5.0), (1, "channel".into())]),
            (
                "LWPOLYLINE",
                vec![
                    on("frame"),
                    (90, "4".into()),
                    (70, "1".into()),
                    c(10, -1.0),
                    c(20, -1.0),
                    c(10, 6.0),
                    c(20, -1.0),
                    c(10, 6.0),
                    c(20, 3.0),
                    c(10, -1.0),
                    c(20, 3.0),
                ],
            ),
        ]);
        let d = read(text.as_bytes(), Some("chan")).unwrap();
        assert_eq!((d.rings.len(), d.open.len()), (1, 0));
        let exact = 8.0 + std::f64::consts::PI / 2.0;
        let area = Outline::new(&d.rings).area();
        assert!((area / exact - 1.0).abs() < 2e-4, "{area} against {exact}");
        let all = read(text.as_bytes(), None).unwrap();
        assert_eq!(all.rings.len(), 2, "the frame too");
        let err = read(text.as_bytes(), Some("walls")).unwrap_err();
        assert!(err.contains("no entity is on layer `walls`") && err.contains("`chan`, `frame`"), "{err}");
    }

    /// A polygon of 4000 lines, in a scrambled order with every third drawn backwards, and a
    /// second one beside it: two rings, each with every vertex, the area of the polygons.
    #[test]
    fn thousands_of_scrambled_lines_chain_into_their_rings() {
        use std::f64::consts::PI;
        let n = 4000;
        let at = |k: usize, x0: f64| {
            let a = 2.0 * PI * (k % n) as f64 / n as f64;
            (x0 + a.cos(), a.sin())
        };
        let mut entities = Vec::new();
        for m in 0..2 * n {
            // 2n is coprime to 7919: every line once, far from its neighbours in the file.
            let k = (m * 7919) % (2 * n);
            let x0 = if k < n { 0.0 } else { 3.0 };
            let (mut a, mut b) = (at(k, x0), at(k + 1, x0));
            if k % 3 == 0 {
                std::mem::swap(&mut a, &mut b);
            }
            entities.push(("LINE", vec![c(10, a.0), c(20, a.1), c(11, b.0), c(21, b.1)]));
        }
        let d = read(dxf(&entities).as_bytes(), None).unwrap();
        assert_eq!((d.rings.len(), d.open.len()), (2, 0));
        for ring in &d.rings {
            assert_eq!(ring.len(), n);
            let exact = 0.5 * n as f64 * (2.0 * PI / n as f64).sin();
            let area = Outline::new(std::slice::from_ref(ring)).area();
            assert!((area / exact - 1.0).abs() < 1e-9, "{area} against {exact}");
        }
    }

    #[test]
    fn bulges_circles_ellipses_and_splines_bound_their_exact_areas() {
        use std::f64::consts::PI;
        // A slot: two bulges of 1 (half circles) at the ends of a 2 x 1 rectangle.
        let slot = dxf(&[(
            "LWPOLYLINE",
            vec![
                (70, "1".into()),
                c(10, 0.0),
                c(20, 0.0),
                c(10, 2.0),
                c(20, 0.0),
                c(42, 1.0),
                c(10, 2.0),
                c(20, 1.0),
                c(10, 0.0),
                c(20, 1.0),
                c(42, 1.0),
            ],
        )]);
        let area = |t: &str| Outline::new(&read(t.as_bytes(), None).unwrap().rings).area();
        let exact = 2.0 + PI / 4.0;
        assert!((area(&slot) / exact - 1.0).abs() < 2e-4, "{} against {exact}", area(&slot));
        // A circle, an ellipse (semi-axes 3 and 1.5, tilted), and the same circle mirrored (its
        // plane facing -z): at x = -10 in the drawing.
        let shapes = dxf(&[
            ("CIRCLE", vec![c(10, 10.0), c(20, 0.0), c(40, 2.0)]),
            ("ELLIPSE", vec![c(10, 0.0), c(20, 20.0), c(11, 3.0 * 0.6), c(21, 3.0 * 0.8), c(40, 0.5)]),
            ("CIRCLE", vec![c(10, 10.0), c(20, 0.0), c(40, 1.0), c(230, -1.0)]),
        ]);
        let d = read(shapes.as_bytes(), None).unwrap();
        assert_eq!(d.rings.len(), 3);
        let areas: Vec<f64> = d.rings.iter().map(|r| Outline::new(std::slice::from_ref(r)).area()).collect();
        for (a, exact) in areas.iter().zip([4.0 * PI, 4.5 * PI, PI]) {
            assert!((a / exact - 1.0).abs() < 2e-4, "{a} against {exact}");
        }
        let mirrored = d.rings[2].iter().fold(DVec2::ZERO, |s, p| s + *p) / d.rings[2].len() as f64;
        assert!((mirrored - DVec2::new(-10.0, 0.0)).length() < 1e-3, "{mirrored}");
        // A closed quadratic rational B-spline: the unit circle from nine control points.
        let w = std::f64::consts::FRAC_1_SQRT_2;
        let ctrl = [
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (-1.0, 1.0),
            (-1.0, 0.0),
            (-1.0, -1.0),
            (0.0, -1.0),
            (1.0, -1.0),
            (1.0, 0.0),
        ];
        let mut codes = vec![(70, "13".into()), (71, "2".into())];
        for k in [0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 4.0, 4.0] {
            codes.push(c(40, k));
        }
        for (k, (x, y)) in ctrl.iter().enumerate() {
            codes.extend([c(10, *x), c(20, *y), c(41, if k % 2 == 1 { w } else { 1.0 })]);
        }
        let circle = read(dxf(&[("SPLINE", codes)]).as_bytes(), None).unwrap();
        assert_eq!(circle.rings.len(), 1);
        let worst = circle.rings[0].iter().map(|p| (p.length() - 1.0).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-12, "a rational spline is exact on its points: {worst}");
    }

    #[test]
    fn an_unclosed_chain_is_open_and_bad_files_are_named() {
        let open = dxf(&[
            ("LINE", vec![c(10, 0.0), c(20, 0.0), c(11, 1.0), c(21, 0.0)]),
            ("LINE", vec![c(10, 1.0), c(20, 0.0), c(11, 1.0), c(21, 1.0)]),
        ]);
        let d = read(open.as_bytes(), None).unwrap();
        assert!(d.rings.is_empty());
        assert_eq!(d.open, vec![DVec2::ZERO], "one chain, open at an end");
        assert!(read(b"AutoCAD Binary DXF\r\n\x1a\0...", None).unwrap_err().contains("binary DXF"));
        assert!(read(b"<svg/>", None).unwrap_err().contains("not a group code"));
        assert!(read(b"0\nSECTION\n2\nHEADER\n0\nENDSEC\n0\nEOF\n", None).unwrap_err().contains("no ENTITIES"));
        let block = dxf(&[("INSERT", vec![(2, "PUMP".into()), c(10, 0.0), c(20, 0.0)])]);
        assert!(read(block.as_bytes(), None).unwrap_err().contains("explode"));
        let tilted = dxf(&[("CIRCLE", vec![c(10, 0.0), c(20, 0.0), c(40, 1.0), c(210, 1.0), c(230, 0.0)])]);
        assert!(read(tilted.as_bytes(), None).unwrap_err().contains("not in the x-y plane"));
        let nan = dxf(&[("CIRCLE", vec![c(10, 0.0), (20, "north".into()), c(40, 1.0)])]);
        assert!(read(nan.as_bytes(), None).unwrap_err().contains("group code 20 is not a number"));
    }

    #[test]
    fn old_style_polylines_read_their_vertex_entities() {
        let mut text = String::from("0\nSECTION\n2\nENTITIES\n0\nPOLYLINE\n8\n0\n66\n1\n70\n1\n");
        for (x, y) in [(0.0, 0.0), (3.0, 0.0), (3.0, 2.0), (0.0, 2.0)] {
            text += &format!("0\nVERTEX\n8\n0\n10\n{x}\n20\n{y}\n");
        }
        text += "0\nSEQEND\n0\nCIRCLE\n10\n10\n20\n0\n40\n1\n0\nENDSEC\n0\nEOF\n";
        let d = read(text.as_bytes(), None).unwrap();
        assert_eq!(d.rings.len(), 2);
        assert_eq!(d.rings[0], vec![DVec2::ZERO, DVec2::new(3.0, 0.0), DVec2::new(3.0, 2.0), DVec2::new(0.0, 2.0)]);
    }
}
