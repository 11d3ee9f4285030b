//! STL files, ASCII and binary: triangles in the file's units. Which of the two a file is goes by
//! its length (a binary file is exactly 84 bytes plus 50 per triangle its header counts), since
//! many binary exporters begin their header with the word `solid` too.

use glam::DVec3;

/// The triangles of an STL file, in the file's units and its vertex order.
pub fn read(bytes: &[u8]) -> Result<Vec<[DVec3; 3]>, String> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if n.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
            return Ok(binary(&bytes[84..], n));
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| {
        "neither binary STL (its length does not match the triangle count in its header) nor ASCII STL text".to_string()
    })?;
    ascii(text)
}

fn binary(body: &[u8], n: usize) -> Vec<[DVec3; 3]> {
    let f = |b: &[u8]| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64;
    (0..n)
        .map(|t| {
            // Each record: normal (ignored: the vertex order defines the side), 3 vertices, 2
            // attribute bytes.
            let r = &body[50 * t + 12..50 * t + 48];
            let v = |k: usize| DVec3::new(f(&r[12 * k..]), f(&r[12 * k + 4..]), f(&r[12 * k + 8..]));
            [v(0), v(1), v(2)]
        })
        .collect()
}

fn ascii(text: &str) -> Result<Vec<[DVec3; 3]>, String> {
    let mut words = text.split_ascii_whitespace().peekable();
    // The line of each word, for messages.
    let line_of = |w: &str| {
        let at = w.as_ptr() as usize - text.as_ptr() as usize;
        text[..at].matches('\n').count() + 1
    };
    let expect = |want: &str, words: &mut std::iter::Peekable<std::str::SplitAsciiWhitespace>| match words.next() {
        Some(w) if w.eq_ignore_ascii_case(want) => Ok(()),
        Some(w) => Err(format!("line {}: expected `{want}`, found `{w}`", line_of(w))),
        None => Err(format!("the file ends where `{want}` was expected")),
    };
    expect("solid", &mut words)?;
    // The solid's name: anything up to the first `facet` (or `endsolid` for an empty solid).
    while let Some(w) = words.peek() {
        if w.eq_ignore_ascii_case("facet") || w.eq_ignore_ascii_case("endsolid") {
            break;
        }
        words.next();
    }
    let mut tris = Vec::new();
    loop {
        match words.next() {
            Some(w) if w.eq_ignore_ascii_case("endsolid") => break,
            Some(w) if w.eq_ignore_ascii_case("facet") => {}
            Some(w) => return Err(format!("line {}: expected `facet` or `endsolid`, found `{w}`", line_of(w))),
            None => return Err("the file ends inside its solid (no `endsolid`)".into()),
        }
        expect("normal", &mut words)?;
        for _ in 0..3 {
            number(&mut words, &line_of)?;
        }
        expect("outer", &mut words)?;
        expect("loop", &mut words)?;
        let mut v = [DVec3::ZERO; 3];
        for vk in &mut v {
            expect("vertex", &mut words)?;
            *vk =
                DVec3::new(number(&mut words, &line_of)?, number(&mut words, &line_of)?, number(&mut words, &line_of)?);
        }
        expect("endloop", &mut words)?;
        expect("endfacet", &mut words)?;
        tris.push(v);
    }
    Ok(tris)
}

fn number<'a>(words: &mut impl Iterator<Item = &'a str>, line_of: &impl Fn(&str) -> usize) -> Result<f64, String> {
    match words.next() {
        Some(w) => match w.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(format!("line {}: `{w}` is not a number", line_of(w))),
        },
        None => Err("the file ends inside a facet".into()),
    }
}

/// The triangles as binary STL (for tests and for writing meshes out).
pub fn to_binary(tris: &[[DVec3; 3]]) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
        for v in std::iter::once(n).chain(t.iter().copied()) {
            for x in [v.x, v.y, v.z] {
                out.extend((x as f32).to_le_bytes());
            }
        }
        out.extend([0, 0]);
    }
    out
}

/// The triangles as ASCII STL.
pub fn to_ascii(name: &str, tris: &[[DVec3; 3]]) -> String {
    let mut s = format!("solid {name}\n");
    for t in tris {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
        s += &format!("  facet normal {} {} {}\n    outer loop\n", n.x, n.y, n.z);
        for v in t {
            s += &format!("      vertex {} {} {}\n", v.x, v.y, v.z);
        }
        s += "    endloop\n  endfacet\n";
    }
    s + &format!("endsolid {name}\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> Vec<[DVec3; 3]> {
        let (o, x, y, z) = (DVec3::ZERO, DVec3::X, DVec3::Y * 2.0, DVec3::Z * 0.5);
        vec![[o, y, x], [o, x, z], [o, z, y], [x, y, z]]
    }

    #[test]
    fn both_encodings_read_back() {
        let t = tetra();
        assert_eq!(read(&to_binary(&t)).unwrap(), t);
        assert_eq!(read(to_ascii("tetra", &t).as_bytes()).unwrap(), t);
        // A binary file whose header starts with `solid`, as many exporters write.
        let mut b = to_binary(&t);
        b[..5].copy_from_slice(b"solid");
        assert_eq!(read(&b).unwrap(), t);
    }

    #[test]
    fn malformed_files_say_where() {
        let bad = to_ascii("t", &tetra()).replace("vertex 1 0 0", "vertex 1 zero 0");
        let e = read(bad.as_bytes()).unwrap_err();
        assert!(e.contains("line ") && e.contains("`zero` is not a number"), "{e}");
        let cut = &to_ascii("t", &tetra())[..200];
        assert!(read(cut.as_bytes()).is_err());
        assert!(read(&[0xff; 90]).unwrap_err().contains("neither binary STL"));
    }
}
