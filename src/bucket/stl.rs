//! Minimal STL reader (binary and ASCII), merging identical vertices.

use super::BucketError;
use glam::DVec3;
use std::collections::HashMap;

/// Parse STL bytes into shared vertices and triangles. Binary is detected by
/// the size rule (84 + 50 n bytes); otherwise the bytes are read as ASCII
/// `facet ... vertex x y z ... endfacet`. Degenerate facets are dropped.
pub fn parse_stl(bytes: &[u8]) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), BucketError> {
    let mut raw: Vec<[DVec3; 3]> = Vec::new();
    let is_binary = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        n.checked_mul(50).and_then(|m| m.checked_add(84)) == Some(bytes.len())
    };
    if is_binary {
        let n = (bytes.len() - 84) / 50;
        let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
        for k in 0..n {
            let base = 84 + 50 * k + 12; // skip the normal
            let v = |i: usize| {
                let o = base + 12 * i;
                DVec3::new(f(o) as f64, f(o + 4) as f64, f(o + 8) as f64)
            };
            raw.push([v(0), v(1), v(2)]);
        }
    } else {
        let text = std::str::from_utf8(bytes)
            .map_err(|_| BucketError::Stl("neither binary STL nor UTF-8 ASCII STL".into()))?;
        if !text.trim_start().starts_with("solid") {
            return Err(BucketError::Stl("ASCII STL must start with `solid`".into()));
        }
        let mut cur: Vec<DVec3> = Vec::new();
        for (ln, line) in text.lines().enumerate() {
            let mut w = line.split_whitespace();
            match w.next() {
                Some("vertex") => {
                    let mut c = [0.0; 3];
                    for x in &mut c {
                        *x = w
                            .next()
                            .and_then(|s| s.parse::<f64>().ok())
                            .ok_or_else(|| {
                                BucketError::Stl(format!("line {}: bad vertex", ln + 1))
                            })?;
                    }
                    cur.push(DVec3::from_array(c));
                }
                Some("endfacet") => {
                    if cur.len() != 3 {
                        return Err(BucketError::Stl(format!(
                            "line {}: facet with {} vertices",
                            ln + 1,
                            cur.len()
                        )));
                    }
                    raw.push([cur[0], cur[1], cur[2]]);
                    cur.clear();
                }
                _ => {}
            }
        }
    }
    let mut index: HashMap<[u64; 3], u32> = HashMap::new();
    let mut verts = Vec::new();
    let mut tris = Vec::new();
    for f in raw {
        if !f.iter().all(|v| v.is_finite()) {
            return Err(BucketError::Stl("non-finite vertex".into()));
        }
        if (f[1] - f[0]).cross(f[2] - f[0]).length_squared() == 0.0 {
            continue;
        }
        let mut t = [0u32; 3];
        for (i, v) in f.iter().enumerate() {
            let key = [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
            t[i] = *index.entry(key).or_insert_with(|| {
                verts.push(*v);
                (verts.len() - 1) as u32
            });
        }
        tris.push(t);
    }
    Ok((verts, tris))
}
