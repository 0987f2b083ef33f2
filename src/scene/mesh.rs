//! Building triangle meshes from [`GeometrySpec`]s.

use std::path::Path;

use super::SceneError;
use super::spec::GeometrySpec;
use super::stl::{merge_vertices, read_stl};
use super::validate::check_finite3;

/// An indexed triangle mesh, in metres, in the mesh frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions, m.
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices, three per triangle.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Axis-aligned bounding box (min, max); `None` without vertices.
    pub fn bounds(&self) -> Option<([f64; 3], [f64; 3])> {
        let first = *self.vertices.first()?;
        Some(self.vertices.iter().fold((first, first), |(lo, hi), v| {
            (
                [0, 1, 2].map(|a| lo[a].min(v[a])),
                [0, 1, 2].map(|a| hi[a].max(v[a])),
            )
        }))
    }
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// The unit vector along a direction given at any scale: scaled by its
/// largest component first, so that [0, 0, 1e300] and [0, 0, 1e-300] are
/// [0, 0, 1] rather than an overflow or a division by zero. None for zero or
/// non-finite components.
pub(crate) fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let big = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(big > 0.0 && big.is_finite()) {
        return None;
    }
    let s = a.map(|x| x / big);
    let l = norm(s);
    Some(s.map(|x| x / l))
}

/// Vertices and triangles (indices into them).
pub(crate) type StlMesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// An STL file's triangles (ASCII or binary), exactly equal vertices merged;
/// refused with the reason: no triangles, or a zero-area triangle (named by
/// its index in the file and its vertices). Scene meshes and STL buckets
/// read their files through this one function.
pub(crate) fn stl_triangles(bytes: &[u8]) -> Result<StlMesh, String> {
    let raw = read_stl(bytes)?;
    if raw.is_empty() {
        return Err("it has no triangles".into());
    }
    let (vertices, triangles) = merge_vertices(&raw);
    if let Some(t) = first_degenerate(&vertices, &triangles) {
        let [a, b, c] = raw[t];
        return Err(format!(
            "triangle {t} (0-based, in file order) has zero area (vertices {a:?}, {b:?}, {c:?}); \
             remove degenerate triangles from the file"
        ));
    }
    Ok((vertices, triangles))
}

/// Relative tolerance for zero-area triangles: |(b-a)×(c-a)| must exceed
/// this times the longest edge squared.
const DEGENERATE_TOL: f64 = 1e-12;

/// Index of the first zero-area triangle (also: repeated vertex index).
fn first_degenerate(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> Option<usize> {
    triangles.iter().position(|t| {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        let (ab, ac, bc) = (sub(b, a), sub(c, a), sub(c, b));
        let longest = dot(ab, ab).max(dot(ac, ac)).max(dot(bc, bc));
        let area2 = norm(cross(ab, ac));
        area2.is_nan() || area2 <= DEGENERATE_TOL * longest
    })
}

/// Builds the triangles of a mesh geometry.
///
/// `base_dir` resolves a relative STL path; `json_path` is the geometry's JSON
/// path (e.g. `$.meshes[0].geometry`) and prefixes error paths, which then
/// read like `$.meshes[0].geometry.stl.path`.
///
/// * `box`: 8 vertices, 12 triangles (10 with `open_top`: no +z face).
/// * `plate`: 4 vertices, 2 triangles.
/// * `stl`: exactly equal vertices merged, `scale` applied.
/// * `triangles`: as given.
///
/// Triangles are wound counter-clockwise seen from outside a box, and from
/// the side `normal` points to for a plate; STL and explicit triangles keep
/// their order. Zero-area triangles are rejected, naming the triangle index.
pub fn build_mesh(
    spec: &GeometrySpec,
    base_dir: &Path,
    json_path: &str,
) -> Result<TriMesh, SceneError> {
    match spec {
        GeometrySpec::Box {
            center_m,
            size_m,
            open_top,
        } => {
            let p = format!("{json_path}.box");
            check_finite3(&format!("{p}.center_m"), center_m)?;
            check_sizes(&format!("{p}.size_m"), size_m)?;
            Ok(box_mesh(*center_m, *size_m, *open_top))
        }
        GeometrySpec::Plate {
            center_m,
            size_m,
            normal,
        } => {
            let p = format!("{json_path}.plate");
            check_finite3(&format!("{p}.center_m"), center_m)?;
            check_sizes(&format!("{p}.size_m"), size_m)?;
            check_finite3(&format!("{p}.normal"), normal)?;
            let Some(n) = unit(*normal) else {
                return Err(SceneError::invalid(
                    format!("{p}.normal"),
                    "the plate normal must not be zero; give the direction the plate faces, \
                     e.g. [0, 0, 1]",
                ));
            };
            Ok(plate_mesh(*center_m, *size_m, n))
        }
        GeometrySpec::Stl { path, scale } => {
            let p = format!("{json_path}.stl");
            if !(scale.is_finite() && *scale > 0.0) {
                return Err(SceneError::invalid(
                    format!("{p}.scale"),
                    format!(
                        "scale must be a finite number > 0 (e.g. 0.001 for a file in mm), \
                         got {scale}"
                    ),
                ));
            }
            if path.trim().is_empty() {
                return Err(SceneError::invalid(
                    format!("{p}.path"),
                    "the STL path must not be empty",
                ));
            }
            let resolved = base_dir.join(path);
            let bytes = std::fs::read(&resolved).map_err(|e| {
                SceneError::io(
                    format!("{p}.path"),
                    format!(
                        "cannot read STL file '{}': {e}; relative paths are resolved against the \
                         scene file's folder",
                        resolved.display()
                    ),
                    e,
                )
            })?;
            let (mut vertices, triangles) = stl_triangles(&bytes).map_err(|m| {
                SceneError::invalid(
                    format!("{p}.path"),
                    format!("STL file '{}': {m}", resolved.display()),
                )
            })?;
            for v in &mut vertices {
                *v = v.map(|x| x * scale);
            }
            if vertices.iter().flatten().any(|x| !x.is_finite()) {
                return Err(SceneError::invalid(
                    format!("{p}.scale"),
                    format!(
                        "scale {scale} makes coordinates of '{}' overflow",
                        resolved.display()
                    ),
                ));
            }
            if let Some(t) = first_degenerate(&vertices, &triangles) {
                return Err(SceneError::invalid(
                    format!("{p}.scale"),
                    format!(
                        "scale {scale} collapses triangle {t} of STL file '{}' to zero area",
                        resolved.display()
                    ),
                ));
            }
            Ok(TriMesh {
                vertices,
                triangles,
            })
        }
        GeometrySpec::Triangles {
            vertices_m,
            indices,
        } => {
            let p = format!("{json_path}.triangles");
            for (i, v) in vertices_m.iter().enumerate() {
                check_finite3(&format!("{p}.vertices_m[{i}]"), v)?;
            }
            if indices.is_empty() {
                return Err(SceneError::invalid(
                    format!("{p}.indices"),
                    "at least one triangle is required",
                ));
            }
            for (t, tri) in indices.iter().enumerate() {
                for (k, &i) in tri.iter().enumerate() {
                    if i as usize >= vertices_m.len() {
                        return Err(SceneError::invalid(
                            format!("{p}.indices[{t}][{k}]"),
                            format!(
                                "vertex index {i} is out of range: there are {} vertices (indices \
                                 are 0-based)",
                                vertices_m.len()
                            ),
                        ));
                    }
                }
            }
            if let Some(t) = first_degenerate(vertices_m, indices) {
                return Err(SceneError::invalid(
                    format!("{p}.indices[{t}]"),
                    format!(
                        "triangle {t} has zero area (repeated or collinear vertices); remove or \
                         fix it"
                    ),
                ));
            }
            Ok(TriMesh {
                vertices: vertices_m.clone(),
                triangles: indices.clone(),
            })
        }
    }
}

fn check_sizes(path: &str, size: &[f64]) -> Result<(), SceneError> {
    for (i, &s) in size.iter().enumerate() {
        if !(s.is_finite() && s > 0.0) {
            return Err(SceneError::invalid(
                format!("{path}[{i}]"),
                format!("sizes must be finite numbers > 0 (metres), got {s}"),
            ));
        }
    }
    Ok(())
}

fn box_mesh(c: [f64; 3], size: [f64; 3], open_top: bool) -> TriMesh {
    // Vertex i has bit 0 -> +x, bit 1 -> +y, bit 2 -> +z.
    let vertices: Vec<[f64; 3]> = (0..8u32)
        .map(|i| {
            [0, 1, 2].map(|a| {
                let sign = if (i >> a) & 1 == 1 { 0.5 } else { -0.5 };
                c[a] + sign * size[a]
            })
        })
        .collect();
    // Each face's corners in cyclic order.
    let mut faces: Vec<[u32; 4]> = vec![
        [0, 2, 6, 4], // -x
        [1, 3, 7, 5], // +x
        [0, 1, 5, 4], // -y
        [2, 3, 7, 6], // +y
        [0, 1, 3, 2], // -z
    ];
    if !open_top {
        faces.push([4, 5, 7, 6]); // +z
    }
    let mut triangles = Vec::with_capacity(2 * faces.len());
    for [a, b, cc, d] in faces {
        for mut t in [[a, b, cc], [a, cc, d]] {
            // Wind counter-clockwise seen from outside (normal away from centre).
            let [p, q, r] = t.map(|i| vertices[i as usize]);
            let centroid = [0, 1, 2].map(|k| (p[k] + q[k] + r[k]) / 3.0);
            if dot(cross(sub(q, p), sub(r, p)), sub(centroid, c)) < 0.0 {
                t.swap(1, 2);
            }
            triangles.push(t);
        }
    }
    TriMesh {
        vertices,
        triangles,
    }
}

/// In-plane axes (u, v) of a plate with unit normal `n`: for a vertical
/// normal u = x, v = n × u; otherwise u = normalise(z × n) (horizontal) and
/// v = n × u.
pub(crate) fn plate_axes(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let zn = cross([0.0, 0.0, 1.0], n);
    let l = norm(zn);
    let u = if l > 1e-9 {
        zn.map(|x| x / l)
    } else {
        [1.0, 0.0, 0.0]
    };
    (u, cross(n, u))
}

fn plate_mesh(c: [f64; 3], size: [f64; 2], n: [f64; 3]) -> TriMesh {
    let (u, v) = plate_axes(n);
    let corner = |su: f64, sv: f64| {
        [0, 1, 2].map(|a| c[a] + su * 0.5 * size[0] * u[a] + sv * 0.5 * size[1] * v[a])
    };
    // u × v = n, so (-,-), (+,-), (+,+), (-,+) is counter-clockwise seen from +n.
    let vertices = vec![
        corner(-1.0, -1.0),
        corner(1.0, -1.0),
        corner(1.0, 1.0),
        corner(-1.0, 1.0),
    ];
    TriMesh {
        vertices,
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    }
}

#[cfg(test)]
mod tests {
    use super::super::stl::{write_stl_ascii, write_stl_binary};
    use super::*;

    fn tri_normal(m: &TriMesh, t: usize) -> [f64; 3] {
        let [a, b, c] = m.triangles[t].map(|i| m.vertices[i as usize]);
        cross(sub(b, a), sub(c, a))
    }

    fn temp_dir(tag: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("scoop_scene_{tag}_{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn box_mesh_counts_span_and_winding() {
        let spec = GeometrySpec::Box {
            center_m: [1.0, 2.0, 3.0],
            size_m: [0.2, 0.4, 0.6],
            open_top: false,
        };
        let m = build_mesh(&spec, Path::new("."), "$.g").unwrap();
        assert_eq!(m.vertices.len(), 8);
        assert_eq!(m.triangles.len(), 12);
        let (lo, hi) = m.bounds().unwrap();
        for a in 0..3 {
            assert!((lo[a] - ([1.0, 2.0, 3.0][a] - [0.1, 0.2, 0.3][a])).abs() < 1e-12);
            assert!((hi[a] - ([1.0, 2.0, 3.0][a] + [0.1, 0.2, 0.3][a])).abs() < 1e-12);
        }
        // Outward normals; total area = 2(ab + bc + ca).
        let mut area = 0.0;
        for t in 0..12 {
            let n = tri_normal(&m, t);
            let [a, b, c] = m.triangles[t].map(|i| m.vertices[i as usize]);
            let centroid = [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0);
            assert!(dot(n, sub(centroid, [1.0, 2.0, 3.0])) > 0.0);
            area += 0.5 * norm(n);
        }
        assert!((area - 2.0 * (0.08 + 0.24 + 0.12)).abs() < 1e-12);
        let open = GeometrySpec::Box {
            center_m: [0.0; 3],
            size_m: [1.0; 3],
            open_top: true,
        };
        let m = build_mesh(&open, Path::new("."), "$.g").unwrap();
        assert_eq!(m.triangles.len(), 10);
        assert_eq!(m.bounds().unwrap(), ([-0.5; 3], [0.5; 3]));
        assert!((0..10).all(|t| tri_normal(&m, t)[2] <= 0.0));
    }

    #[test]
    fn plate_orientation() {
        for n in [
            [0.0, 0.0, 2.0],
            [0.0, 0.0, -1.0],
            [1.0, 0.0, 0.0],
            [0.3, -0.4, 0.5],
        ] {
            let spec = GeometrySpec::Plate {
                center_m: [0.5, 0.5, 0.5],
                size_m: [0.2, 0.1],
                normal: n,
            };
            let m = build_mesh(&spec, Path::new("."), "$.g").unwrap();
            assert_eq!(m.triangles.len(), 2);
            let l = norm(n);
            let mut area = 0.0;
            for t in 0..2 {
                let tn = tri_normal(&m, t);
                assert!(dot(tn, n) / (norm(tn) * l) > 1.0 - 1e-12);
                area += 0.5 * norm(tn);
            }
            assert!((area - 0.02).abs() < 1e-12);
        }
        // Non-vertical plate: first side horizontal, second side up the slope.
        let (u, v) = plate_axes([1.0, 0.0, 0.0]);
        assert!(norm(sub(u, [0.0, 1.0, 0.0])) < 1e-12 && norm(sub(v, [0.0, 0.0, 1.0])) < 1e-12);
        let (u, v) = plate_axes([0.0, 0.0, 1.0]);
        assert_eq!((u, v), ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]));
    }

    #[test]
    fn stl_round_trip_ascii_and_binary() {
        let cube = build_mesh(
            &GeometrySpec::Box {
                center_m: [0.5; 3],
                size_m: [1.0; 3],
                open_top: false,
            },
            Path::new("."),
            "$",
        )
        .unwrap();
        // Unmerged triangle soup, as exporters write it.
        let dir = temp_dir("stl");
        std::fs::write(
            dir.join("cube_a.stl"),
            write_stl_ascii("cube", &cube.vertices, &cube.triangles),
        )
        .unwrap();
        std::fs::write(
            dir.join("cube_b.stl"),
            write_stl_binary(&cube.vertices, &cube.triangles),
        )
        .unwrap();
        for (file, scale) in [
            ("cube_a.stl", 1.0),
            ("cube_b.stl", 1.0),
            ("cube_b.stl", 0.001),
        ] {
            let spec = GeometrySpec::Stl {
                path: file.into(),
                scale,
            };
            let m = build_mesh(&spec, &dir, "$.meshes[0].geometry").unwrap();
            assert_eq!(m.triangles.len(), 12, "{file}");
            assert_eq!(m.vertices.len(), 8, "{file}");
            assert_eq!(m.bounds().unwrap(), ([0.0; 3], [scale; 3]));
            // Winding preserved.
            for t in 0..12 {
                let [a, b, c] = m.triangles[t].map(|i| m.vertices[i as usize]);
                let centroid = [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0);
                assert!(dot(tri_normal(&m, t), sub(centroid, [0.5 * scale; 3])) > 0.0);
            }
        }
        // Absolute path works too.
        let abs = GeometrySpec::Stl {
            path: dir.join("cube_a.stl").display().to_string(),
            scale: 1.0,
        };
        assert_eq!(
            build_mesh(&abs, Path::new("/nonexistent"), "$")
                .unwrap()
                .triangles
                .len(),
            12
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn stl_errors() {
        let dir = temp_dir("stlerr");
        let spec = |p: &str| GeometrySpec::Stl {
            path: p.into(),
            scale: 1.0,
        };
        let e = build_mesh(&spec("missing.stl"), &dir, "$.meshes[2].geometry").unwrap_err();
        assert_eq!(e.path, "$.meshes[2].geometry.stl.path");
        assert!(
            e.message
                .contains(&dir.join("missing.stl").display().to_string()),
            "{e}"
        );
        assert_eq!(e.kind, crate::scene::SceneErrorKind::Io);
        // A degenerate triangle (collinear) as triangle 1.
        let v = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.0, 0.0],
        ];
        std::fs::write(
            dir.join("deg.stl"),
            write_stl_binary(&v, &[[0, 1, 2], [0, 1, 3]]),
        )
        .unwrap();
        let e = build_mesh(&spec("deg.stl"), &dir, "$.meshes[0].geometry").unwrap_err();
        assert!(
            e.message.contains("triangle 1 ") && e.message.contains("zero area"),
            "{e}"
        );
        std::fs::write(dir.join("empty.stl"), "solid e\nendsolid e\n").unwrap();
        let e = build_mesh(&spec("empty.stl"), &dir, "$").unwrap_err();
        assert!(e.message.contains("no triangles"), "{e}");
        let e = build_mesh(
            &GeometrySpec::Stl {
                path: "deg.stl".into(),
                scale: 0.0,
            },
            &dir,
            "$",
        )
        .unwrap_err();
        assert_eq!(e.path, "$.stl.scale");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn triangles_checks() {
        let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let ok = GeometrySpec::Triangles {
            vertices_m: v.clone(),
            indices: vec![[0, 1, 2]],
        };
        assert_eq!(
            build_mesh(&ok, Path::new("."), "$").unwrap().triangles,
            vec![[0, 1, 2]]
        );
        let e = build_mesh(
            &GeometrySpec::Triangles {
                vertices_m: v.clone(),
                indices: vec![[0, 1, 2], [0, 1, 1]],
            },
            Path::new("."),
            "$",
        )
        .unwrap_err();
        assert_eq!(e.path, "$.triangles.indices[1]");
        let e = build_mesh(
            &GeometrySpec::Triangles {
                vertices_m: v,
                indices: vec![],
            },
            Path::new("."),
            "$",
        )
        .unwrap_err();
        assert_eq!(e.path, "$.triangles.indices");
    }
}
