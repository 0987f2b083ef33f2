//! Legacy VTK files (ASCII POLYDATA) for ParaView: particles as points with
//! radius, velocity, speed, angular velocity, material and id; walls as
//! triangles. ParaView draws the particles with the Glyph filter (sphere
//! glyphs scaled by `radius`, scale factor 2).

use crate::engine::ParticleState;
use crate::error::ScoopError;
use glam::DVec3;
use std::fmt::Write as _;
use std::path::Path;

/// The particles as a VTK POLYDATA of vertices with point data.
pub fn particles_vtk(particles: &[ParticleState], time_s: f64) -> String {
    let n = particles.len();
    let mut s = String::with_capacity(120 * n + 512);
    let _ = writeln!(
        s,
        "# vtk DataFile Version 3.0\nScoop particles, t = {time_s:.9} s\nASCII\nDATASET POLYDATA"
    );
    let _ = writeln!(s, "FIELD FieldData 1\nTIME 1 1 double\n{time_s:.9}");
    let _ = writeln!(s, "POINTS {n} double");
    for p in particles {
        let _ = writeln!(
            s,
            "{:.9e} {:.9e} {:.9e}",
            p.position.x, p.position.y, p.position.z
        );
    }
    let _ = writeln!(s, "VERTICES {n} {}", 2 * n);
    for i in 0..n {
        let _ = writeln!(s, "1 {i}");
    }
    let _ = writeln!(s, "POINT_DATA {n}");
    let scalar = |s: &mut String, name: &str, kind: &str, f: &dyn Fn(&ParticleState) -> String| {
        let _ = writeln!(s, "SCALARS {name} {kind} 1\nLOOKUP_TABLE default");
        for p in particles {
            let _ = writeln!(s, "{}", f(p));
        }
    };
    let vector = |s: &mut String, name: &str, f: &dyn Fn(&ParticleState) -> DVec3| {
        let _ = writeln!(s, "VECTORS {name} double");
        for p in particles {
            let v = f(p);
            let _ = writeln!(s, "{:.6e} {:.6e} {:.6e}", v.x, v.y, v.z);
        }
    };
    scalar(&mut s, "radius", "double", &|p| format!("{:.9e}", p.radius));
    scalar(&mut s, "speed", "double", &|p| {
        format!("{:.6e}", p.velocity.length())
    });
    scalar(&mut s, "material", "int", &|p| p.material.to_string());
    scalar(&mut s, "id", "int", &|p| p.id.to_string());
    vector(&mut s, "velocity", &|p| p.velocity);
    vector(&mut s, "angular_velocity", &|p| p.angular_velocity);
    s
}

/// Triangles (world coordinates) as a VTK POLYDATA of polygons, with the
/// index of the mesh each belongs to as cell data.
pub fn walls_vtk(meshes: &[Vec<[DVec3; 3]>], time_s: f64) -> String {
    let n: usize = meshes.iter().map(Vec::len).sum();
    let mut s = String::with_capacity(120 * n + 256);
    let _ = writeln!(
        s,
        "# vtk DataFile Version 3.0\nScoop walls, t = {time_s:.9} s\nASCII\nDATASET POLYDATA"
    );
    let _ = writeln!(s, "POINTS {} double", 3 * n);
    for t in meshes.iter().flatten() {
        for v in t {
            let _ = writeln!(s, "{:.9e} {:.9e} {:.9e}", v.x, v.y, v.z);
        }
    }
    let _ = writeln!(s, "POLYGONS {n} {}", 4 * n);
    for k in 0..n {
        let _ = writeln!(s, "3 {} {} {}", 3 * k, 3 * k + 1, 3 * k + 2);
    }
    let _ = writeln!(s, "CELL_DATA {n}\nSCALARS mesh int 1\nLOOKUP_TABLE default");
    for (m, mesh) in meshes.iter().enumerate() {
        for _ in mesh {
            let _ = writeln!(s, "{m}");
        }
    }
    s
}

/// Write the world's particles and mesh walls as `<stem>_particles.vtk` and
/// `<stem>_walls.vtk` in `dir` (atomically).
pub fn write_world_vtk(
    dir: &Path,
    stem: &str,
    particles: &[ParticleState],
    world: &crate::engine::World,
) -> Result<(), ScoopError> {
    std::fs::create_dir_all(dir).map_err(|source| ScoopError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let t = world.time();
    super::write_atomic(
        &dir.join(format!("{stem}_particles.vtk")),
        particles_vtk(particles, t).as_bytes(),
    )?;
    let meshes: Vec<Vec<[DVec3; 3]>> = (0..world.mesh_names().len())
        .map(|m| world.mesh_triangles(m))
        .collect();
    if !meshes.is_empty() {
        super::write_atomic(
            &dir.join(format!("{stem}_walls.vtk")),
            walls_vtk(&meshes, t).as_bytes(),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grain(id: u32, x: f64) -> ParticleState {
        ParticleState {
            id,
            position: DVec3::new(x, 0.0, 0.0),
            velocity: DVec3::new(0.0, 0.0, -1.0),
            angular_velocity: DVec3::ZERO,
            radius: 0.003,
            mass: 1e-3,
            material: 1,
        }
    }

    #[test]
    fn particles_file_has_the_counts_and_fields_paraview_reads() {
        let v = particles_vtk(&[grain(0, 0.0), grain(1, 0.01)], 0.5);
        assert!(v.starts_with("# vtk DataFile Version 3.0\n"));
        assert!(v.contains("POINTS 2 double"));
        assert!(v.contains("VERTICES 2 4\n1 0\n1 1\n"));
        assert!(v.contains("POINT_DATA 2"));
        for field in [
            "SCALARS radius double",
            "SCALARS speed double",
            "SCALARS material int",
            "VECTORS velocity double",
        ] {
            assert!(v.contains(field), "{field}");
        }
        // every data line after POINTS: 2 points, then 2 vertex lines
        let points: Vec<&str> = v
            .lines()
            .skip_while(|l| !l.starts_with("POINTS"))
            .skip(1)
            .take(2)
            .collect();
        assert_eq!(points[1].split_whitespace().count(), 3);
    }

    #[test]
    fn walls_file_lists_each_triangle() {
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let v = walls_vtk(&[vec![t, t], vec![t]], 0.0);
        assert!(v.contains("POINTS 9 double"));
        assert!(v.contains("POLYGONS 3 12\n3 0 1 2\n3 3 4 5\n3 6 7 8\n"));
        assert!(v.contains("CELL_DATA 3"));
        assert!(v.ends_with("0\n0\n1\n"));
    }
}
