//! STL reading (ASCII and binary) and writing (used by the tests, and handy
//! for exporting meshes).

use std::collections::HashMap;
use std::fmt::Write as _;

/// Triangles as read from a file: three vertices each, in file order.
pub(crate) type RawTriangles = Vec<[[f64; 3]; 3]>;

/// Reads an STL file's bytes. Binary if the size matches the triangle count
/// in the header (84 + 50 n bytes), else ASCII if it starts with `solid`.
/// Errors are plain messages; the caller adds the file and JSON path.
pub(crate) fn read_stl(bytes: &[u8]) -> Result<RawTriangles, String> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        if 84 + 50 * n == bytes.len() as u64 {
            return read_binary(bytes, n as usize);
        }
    }
    let head = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .map_or(&[][..], |i| &bytes[i..]);
    if head.len() >= 5 && head[..5].eq_ignore_ascii_case(b"solid") {
        let text = std::str::from_utf8(bytes).map_err(|e| {
            format!(
                "the file starts with 'solid' but is neither ASCII text ({e}) nor a binary STL \
                 of consistent size"
            )
        })?;
        return read_ascii(text);
    }
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        Err(format!(
            "not a valid STL file: as binary STL its header announces {n} triangles, which needs \
             {} bytes, but the file has {} bytes; and it does not start with 'solid' as an ASCII \
             STL would",
            84 + 50 * n,
            bytes.len()
        ))
    } else {
        Err(format!(
            "not an STL file: {} bytes, too short for binary STL (84 bytes at least) and it does \
             not start with 'solid' as an ASCII STL would",
            bytes.len()
        ))
    }
}

fn read_binary(bytes: &[u8], n: usize) -> Result<RawTriangles, String> {
    let mut out = Vec::with_capacity(n);
    for t in 0..n {
        let rec = &bytes[84 + 50 * t..84 + 50 * t + 50];
        let f = |k: usize| {
            let o = 12 + 4 * k;
            f64::from(f32::from_le_bytes([
                rec[o],
                rec[o + 1],
                rec[o + 2],
                rec[o + 3],
            ]))
        };
        let tri = [[f(0), f(1), f(2)], [f(3), f(4), f(5)], [f(6), f(7), f(8)]];
        if tri.iter().flatten().any(|x| !x.is_finite()) {
            return Err(format!(
                "triangle {t} has a non-finite coordinate (NaN or infinity)"
            ));
        }
        out.push(tri);
    }
    Ok(out)
}

fn read_ascii(text: &str) -> Result<RawTriangles, String> {
    let mut out = Vec::new();
    let mut in_solid = false;
    // Vertices of the facet being read, and the line it started on.
    let mut facet: Option<(Vec<[f64; 3]>, usize)> = None;
    for (ln, line) in text.lines().enumerate() {
        let ln = ln + 1;
        let mut tok = line.split_whitespace();
        let Some(first) = tok.next() else { continue };
        match first.to_ascii_lowercase().as_str() {
            "solid" => {
                if in_solid {
                    return Err(format!(
                        "line {ln}: 'solid' inside a solid (missing 'endsolid'?)"
                    ));
                }
                in_solid = true;
            }
            "endsolid" => {
                if facet.is_some() {
                    return Err(format!(
                        "line {ln}: 'endsolid' inside a facet (missing 'endfacet'?)"
                    ));
                }
                in_solid = false;
            }
            "facet" => {
                if !in_solid {
                    return Err(format!("line {ln}: 'facet' outside 'solid' ... 'endsolid'"));
                }
                if facet.is_some() {
                    return Err(format!(
                        "line {ln}: 'facet' inside a facet (missing 'endfacet'?)"
                    ));
                }
                facet = Some((Vec::with_capacity(3), ln));
            }
            "outer" | "endloop" => {
                if facet.is_none() {
                    return Err(format!("line {ln}: '{first}' outside a facet"));
                }
            }
            "vertex" => {
                let Some((verts, _)) = facet.as_mut() else {
                    return Err(format!("line {ln}: 'vertex' outside a facet"));
                };
                let mut v = [0.0; 3];
                for c in &mut v {
                    let s = tok
                        .next()
                        .ok_or_else(|| format!("line {ln}: 'vertex' needs 3 coordinates"))?;
                    *c = s
                        .parse::<f64>()
                        .map_err(|_| format!("line {ln}: '{s}' is not a number"))?;
                    if !c.is_finite() {
                        return Err(format!("line {ln}: coordinate '{s}' is not finite"));
                    }
                }
                verts.push(v);
            }
            "endfacet" => {
                let Some((verts, start)) = facet.take() else {
                    return Err(format!("line {ln}: 'endfacet' outside a facet"));
                };
                if verts.len() != 3 {
                    return Err(format!(
                        "facet starting at line {start} has {} vertices; STL facets must have \
                         exactly 3",
                        verts.len()
                    ));
                }
                out.push([verts[0], verts[1], verts[2]]);
            }
            other => {
                return Err(format!(
                    "line {ln}: unexpected '{other}' (expected solid, facet, outer loop, vertex, \
                     endloop, endfacet or endsolid)"
                ));
            }
        }
    }
    if facet.is_some() {
        return Err("the file ends inside a facet (missing 'endfacet')".into());
    }
    Ok(out)
}

/// Merges exactly equal vertices (`-0.0` equals `0.0`), keeping first-seen
/// order. Returns vertices and index triples, one per input triangle.
pub(crate) fn merge_vertices(raw: &[[[f64; 3]; 3]]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut map: HashMap<[u64; 3], u32> = HashMap::new();
    let mut vertices = Vec::new();
    let mut triangles = Vec::with_capacity(raw.len());
    for tri in raw {
        let mut idx = [0u32; 3];
        for (k, v) in tri.iter().enumerate() {
            // Adding 0.0 turns -0.0 into +0.0 so both merge.
            let key = v.map(|x| (x + 0.0).to_bits());
            idx[k] = *map.entry(key).or_insert_with(|| {
                vertices.push(*v);
                (vertices.len() - 1) as u32
            });
        }
        triangles.push(idx);
    }
    (vertices, triangles)
}

/// Writes triangles as ASCII STL (facet normals from the winding).
pub fn write_stl_ascii(name: &str, vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> String {
    let mut s = format!("solid {name}\n");
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices.get(i as usize).copied().unwrap_or([0.0; 3]));
        let n = unit_normal(a, b, c);
        let _ = writeln!(s, "  facet normal {:e} {:e} {:e}", n[0], n[1], n[2]);
        s.push_str("    outer loop\n");
        for v in [a, b, c] {
            let _ = writeln!(s, "      vertex {:e} {:e} {:e}", v[0], v[1], v[2]);
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    let _ = writeln!(s, "endsolid {name}");
    s
}

/// Writes triangles as binary STL (coordinates rounded to f32).
pub fn write_stl_binary(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    let header = b"binary STL written by scoop";
    out[..header.len()].copy_from_slice(header);
    out.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices.get(i as usize).copied().unwrap_or([0.0; 3]));
        for v in [unit_normal(a, b, c), a, b, c] {
            for x in v {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

fn unit_normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let n = super::mesh::cross(super::mesh::sub(b, a), super::mesh::sub(c, a));
    let l = super::mesh::norm(n);
    if l > 0.0 { n.map(|x| x / l) } else { [0.0; 3] }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_errors() {
        assert!(read_stl(b"hello").unwrap_err().contains("not an STL"));
        let e = read_stl(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n")
            .unwrap_err();
        assert!(e.contains("has 2 vertices"), "{e}");
        let e = read_stl(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 zz\n").unwrap_err();
        assert!(e.contains("line 4") && e.contains("not a number"), "{e}");
        let e = read_stl(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 nan\n").unwrap_err();
        assert!(e.contains("not finite"), "{e}");
        let e = read_stl(b"solid x\nbanana\n").unwrap_err();
        assert!(e.contains("unexpected 'banana'"), "{e}");
    }

    #[test]
    fn binary_size_mismatch() {
        let mut b = write_stl_binary(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]]);
        b.push(0);
        let e = read_stl(&b).unwrap_err();
        assert!(e.contains("announces 1 triangles"), "{e}");
    }

    #[test]
    fn merge_negative_zero() {
        let raw = [
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            [[-0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]],
        ];
        let (v, t) = merge_vertices(&raw);
        assert_eq!(v.len(), 4);
        assert_eq!(t, vec![[0, 1, 2], [0, 2, 3]]);
    }
}
