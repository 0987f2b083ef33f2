//! A scoop as a ParaView time series: VTK XML PolyData files (`.vtp`) with
//! binary arrays (base64, inline, a 64-bit byte count before each), one
//! for the particles and one for the walls a frame, and a collection
//! (`.pvd`) that lists them with their times, so that opening one file
//! plays the scoop. ParaView draws the particles as spheres with the Glyph
//! filter (Sphere, scale by `radius`, factor 2).
//!
//! Written by hand rather than through a VTK crate: the format is a few
//! tags around base64 arrays, and the tests read the files back with an
//! independent reader (the `vtkio` crate).

use crate::engine::ParticleState;
use crate::error::ScoopError;
use base64::Engine as _;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One array's bytes as VTK's inline binary: base64 of a UInt64 byte count
/// and the little-endian values.
fn binary(bytes: &[u8]) -> String {
    let mut all = Vec::with_capacity(8 + bytes.len());
    all.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    all.extend_from_slice(bytes);
    base64::engine::general_purpose::STANDARD.encode(all)
}

/// 32-bit floats: the engine's state is 32-bit on the adapter, so these
/// hold every bit of it at half the size of 64-bit ones.
fn f32_bytes(values: impl IntoIterator<Item = f64>) -> Vec<u8> {
    values
        .into_iter()
        .flat_map(|v| (v as f32).to_le_bytes())
        .collect()
}

fn i32_bytes(values: impl IntoIterator<Item = i32>) -> Vec<u8> {
    values.into_iter().flat_map(i32::to_le_bytes).collect()
}

fn u8_bytes(values: impl IntoIterator<Item = bool>) -> Vec<u8> {
    values.into_iter().map(u8::from).collect()
}

fn array(out: &mut String, kind: &str, name: &str, components: usize, bytes: &[u8]) {
    let _ = writeln!(
        out,
        "        <DataArray type=\"{kind}\" Name=\"{name}\" NumberOfComponents=\"{components}\" \
         format=\"binary\">\n          {}\n        </DataArray>",
        binary(bytes)
    );
}

fn vec3_bytes(values: impl IntoIterator<Item = DVec3>) -> Vec<u8> {
    f32_bytes(values.into_iter().flat_map(|v| v.to_array()))
}

fn header(out: &mut String, points: usize, verts: usize, polys: usize) {
    let _ = writeln!(
        out,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" \
         byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n    <Piece \
         NumberOfPoints=\"{points}\" NumberOfVerts=\"{verts}\" NumberOfLines=\"0\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"{polys}\">"
    );
}

fn footer(out: &mut String) {
    let _ = writeln!(out, "    </Piece>\n  </PolyData>\n</VTKFile>");
}

/// The particles as vertices with point data: radius, velocity, speed,
/// angular velocity, material, id and `held` (1 inside the bucket's
/// struck volume or heap, one flag a particle, in `held`'s order).
pub fn particles_vtp(particles: &[ParticleState], held: &[bool]) -> String {
    let n = particles.len();
    let mut s = String::with_capacity(64 * n + 2048);
    header(&mut s, n, n, 0);
    let _ = writeln!(
        s,
        "      <PointData Scalars=\"radius\" Vectors=\"velocity\">"
    );
    array(
        &mut s,
        "Float32",
        "radius",
        1,
        &f32_bytes(particles.iter().map(|p| p.radius)),
    );
    array(
        &mut s,
        "Float32",
        "velocity",
        3,
        &vec3_bytes(particles.iter().map(|p| p.velocity)),
    );
    array(
        &mut s,
        "Float32",
        "speed",
        1,
        &f32_bytes(particles.iter().map(|p| p.velocity.length())),
    );
    array(
        &mut s,
        "Float32",
        "angular_velocity",
        3,
        &vec3_bytes(particles.iter().map(|p| p.angular_velocity)),
    );
    array(
        &mut s,
        "Int32",
        "material",
        1,
        &i32_bytes(particles.iter().map(|p| p.material as i32)),
    );
    array(
        &mut s,
        "Int32",
        "id",
        1,
        &i32_bytes(particles.iter().map(|p| p.id as i32)),
    );
    array(
        &mut s,
        "UInt8",
        "held",
        1,
        &u8_bytes((0..n).map(|i| held.get(i).copied().unwrap_or(false))),
    );
    let _ = writeln!(s, "      </PointData>\n      <Points>");
    array(
        &mut s,
        "Float32",
        "Points",
        3,
        &vec3_bytes(particles.iter().map(|p| p.position)),
    );
    let _ = writeln!(s, "      </Points>\n      <Verts>");
    array(&mut s, "Int32", "connectivity", 1, &i32_bytes(0..n as i32));
    array(&mut s, "Int32", "offsets", 1, &i32_bytes(1..=n as i32));
    let _ = writeln!(s, "      </Verts>");
    footer(&mut s);
    s
}

/// The meshes' triangles (world coordinates) as polygons, with the index
/// of the mesh each belongs to as cell data.
pub fn walls_vtp(meshes: &[Vec<[DVec3; 3]>]) -> String {
    let triangles: Vec<(usize, &[DVec3; 3])> = meshes
        .iter()
        .enumerate()
        .flat_map(|(m, tris)| tris.iter().map(move |t| (m, t)))
        .collect();
    let n = triangles.len();
    let mut s = String::with_capacity(128 * n + 1024);
    header(&mut s, 3 * n, 0, n);
    let _ = writeln!(s, "      <CellData Scalars=\"mesh\">");
    array(
        &mut s,
        "Int32",
        "mesh",
        1,
        &i32_bytes(triangles.iter().map(|(m, _)| *m as i32)),
    );
    let _ = writeln!(s, "      </CellData>\n      <Points>");
    array(
        &mut s,
        "Float32",
        "Points",
        3,
        &vec3_bytes(triangles.iter().flat_map(|(_, t)| t.iter().copied())),
    );
    let _ = writeln!(s, "      </Points>\n      <Polys>");
    array(
        &mut s,
        "Int32",
        "connectivity",
        1,
        &i32_bytes(0..3 * n as i32),
    );
    array(
        &mut s,
        "Int32",
        "offsets",
        1,
        &i32_bytes((1..=n as i32).map(|k| 3 * k)),
    );
    let _ = writeln!(s, "      </Polys>");
    footer(&mut s);
    s
}

/// One frame of the series: its time and files (relative to the folder
/// the collection lies in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VtkFrame {
    pub time_s: f64,
    pub particles: String,
    pub walls: String,
}

/// `vtk/frames.json`: the frames written so far (the collection is made
/// from it, and a resumed run keeps the frames before its restart).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct VtkFrames {
    pub frames: Vec<VtkFrame>,
}

/// The collection: each frame's two files as parts 0 (particles) and 1
/// (walls) at its time.
pub fn pvd(frames: &[VtkFrame]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
         byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for f in frames {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{:.9}\" group=\"\" part=\"0\" file=\"{}\"/>\n    <DataSet \
             timestep=\"{:.9}\" group=\"\" part=\"1\" file=\"{}\"/>",
            f.time_s, f.particles, f.time_s, f.walls
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

/// A scoop's ParaView series under `out`: `out/vtk/particles_NNNNNN.vtp`,
/// `walls_NNNNNN.vtp`, `frames.json`, and `out/scoop.pvd`, written every
/// `every_s` of simulated time (at the output steps).
pub struct VtkSeries {
    out: PathBuf,
    every_s: f64,
    /// half the spacing of the times a frame may fall on (the output
    /// steps, rounded to whole time steps)
    slack_s: f64,
    frames: VtkFrames,
}

impl VtkSeries {
    /// The series of `out`, its frames due every `every_s` at output steps
    /// `output_interval_s` apart: the frames a run stopped part way wrote
    /// up to `resumed_at_s` (the time it goes on from) are kept, later ones
    /// left to be written again.
    pub fn open(
        out: &Path,
        every_s: f64,
        output_interval_s: f64,
        resumed_at_s: Option<f64>,
    ) -> Result<Self, ScoopError> {
        let dir = out.join("vtk");
        std::fs::create_dir_all(&dir).map_err(|source| ScoopError::Io {
            path: dir.display().to_string(),
            source,
        })?;
        let list = dir.join("frames.json");
        let mut frames = match resumed_at_s {
            Some(_) if list.exists() => crate::output::read_record::<VtkFrames>(&list)?,
            _ => VtkFrames::default(),
        };
        if let Some(t) = resumed_at_s {
            frames.frames.retain(|f| f.time_s <= t + 1e-12);
        }
        Ok(Self {
            out: out.to_path_buf(),
            every_s,
            slack_s: 0.5 * output_interval_s,
            frames,
        })
    }

    /// Whether a frame is due at `time_s` (the first, then one every
    /// `every_s`, to the nearest output step).
    pub fn due(&self, time_s: f64) -> bool {
        self.frames
            .frames
            .last()
            .is_none_or(|f| time_s >= f.time_s + self.every_s - self.slack_s)
    }

    /// Writes a frame and the collection; returns the particles file's size
    /// in bytes.
    pub fn write(
        &mut self,
        time_s: f64,
        particles: &[ParticleState],
        held: &[bool],
        meshes: &[Vec<[DVec3; 3]>],
    ) -> Result<u64, ScoopError> {
        let k = self.frames.frames.len();
        let frame = VtkFrame {
            time_s,
            particles: format!("vtk/particles_{k:06}.vtp"),
            walls: format!("vtk/walls_{k:06}.vtp"),
        };
        let text = particles_vtp(particles, held);
        crate::output::write_atomic(&self.out.join(&frame.particles), text.as_bytes())?;
        crate::output::write_atomic(&self.out.join(&frame.walls), walls_vtp(meshes).as_bytes())?;
        self.frames.frames.push(frame);
        crate::output::write_record_atomic(&self.out.join("vtk/frames.json"), &self.frames)?;
        crate::output::write_atomic(
            &self.out.join("scoop.pvd"),
            pvd(&self.frames.frames).as_bytes(),
        )?;
        Ok(text.len() as u64)
    }

    /// The frames written.
    pub fn frames(&self) -> &[VtkFrame] {
        &self.frames.frames
    }
}
