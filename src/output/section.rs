//! The walls as seen in a cross-section y = y0: planes and mesh triangles cut
//! by the section plane, as outlines for snapshots.

use super::snapshot::Outline;
use crate::engine::{PlaneWall, World};
use glam::{DVec2, DVec3};

/// Colour and width of wall outlines.
pub const WALL_RGBA: [u8; 4] = [40, 40, 40, 255];
pub const WALL_WIDTH_PX: f32 = 2.0;

/// Clip the line {p : a . p = c} (in x-z) to the window [x0, x1] x [z0, z1].
fn clip_line(a: DVec2, c: f64, window: [f64; 4]) -> Option<[DVec2; 2]> {
    let [x0, x1, z0, z1] = window;
    let mut pts: Vec<DVec2> = Vec::new();
    if a.y.abs() > 1e-12 {
        for x in [x0, x1] {
            let z = (c - a.x * x) / a.y;
            if (z0..=z1).contains(&z) {
                pts.push(DVec2::new(x, z));
            }
        }
    }
    if a.x.abs() > 1e-12 {
        for z in [z0, z1] {
            let x = (c - a.y * z) / a.x;
            if (x0..=x1).contains(&x) {
                pts.push(DVec2::new(x, z));
            }
        }
    }
    pts.dedup_by(|p, q| p.distance(*q) < 1e-12);
    (pts.len() >= 2).then(|| [pts[0], pts[pts.len() - 1]])
}

/// One triangle cut by the plane y = y0: the segment, if it crosses.
fn cut_triangle(t: &[DVec3; 3], y0: f64) -> Option<[DVec2; 2]> {
    let mut pts = Vec::with_capacity(2);
    for k in 0..3 {
        let (a, b) = (t[k], t[(k + 1) % 3]);
        let (da, db) = (a.y - y0, b.y - y0);
        if (da < 0.0) != (db < 0.0) {
            let p = a + (b - a) * (da / (da - db));
            pts.push(DVec2::new(p.x, p.z));
        }
    }
    (pts.len() == 2).then(|| [pts[0], pts[1]])
}

/// Every wall of the world cut by y = y0, within the window.
pub fn wall_outlines(world: &World, y0: f64, window: [f64; 4]) -> Vec<Outline> {
    let meshes: Vec<Vec<[DVec3; 3]>> = (0..world.mesh_names().len())
        .map(|m| world.mesh_triangles(m))
        .collect();
    section_outlines(world.planes(), &meshes, y0, window)
}

/// These planes and meshes (triangles in the world) cut by y = y0, within
/// the window.
pub fn section_outlines(
    planes: &[PlaneWall],
    meshes: &[Vec<[DVec3; 3]>],
    y0: f64,
    window: [f64; 4],
) -> Vec<Outline> {
    let mut out = Vec::new();
    let line = |p: [DVec2; 2]| Outline {
        points: vec![p[0].to_array(), p[1].to_array()],
        closed: false,
        rgba: WALL_RGBA,
        width_px: WALL_WIDTH_PX,
    };
    for plane in planes {
        let n = plane.normal;
        // n . (x, y0, z) = n . p0  ->  n_x x + n_z z = n . p0 - n_y y0
        let c = n.dot(plane.point) - n.y * y0;
        if let Some(seg) = clip_line(DVec2::new(n.x, n.z), c, window) {
            out.push(line(seg));
        }
    }
    for t in meshes.iter().flatten() {
        if let Some(seg) = cut_triangle(t, y0) {
            out.push(line(seg));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_floor_line_spans_the_window() {
        let seg = clip_line(DVec2::new(0.0, 1.0), 0.0, [-1.0, 2.0, -1.0, 1.0]).unwrap();
        assert_eq!(seg[0], DVec2::new(-1.0, 0.0));
        assert_eq!(seg[1], DVec2::new(2.0, 0.0));
    }

    #[test]
    fn a_triangle_crossing_the_plane_gives_a_segment() {
        let t = [
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 2.0),
        ];
        let s = cut_triangle(&t, 0.0).unwrap();
        assert!(s.contains(&DVec2::new(0.0, 0.0)) && s.contains(&DVec2::new(0.0, 1.0)));
        assert!(cut_triangle(&t, 5.0).is_none());
    }
}
