//! Scene files: the JSON description of one simulation.
//!
//! * [`load_scene`] / [`parse_scene`] read, parse and validate a scene and give
//!   a [`LoadedScene`].
//! * [`generate_particles`] turns the particle groups into [`ParticleInit`]s.
//! * [`build_mesh`] turns a mesh geometry into a [`TriMesh`].
//!
//! Every error is a [`SceneError`] that names the file (`origin`), the JSON
//! path of the offending value (like `$.materials[1].poisson_ratio`) and says
//! what is expected. `docs/scenes.md` documents the format.
//!
//! This module depends only on std, serde, serde_json, serde_path_to_error,
//! thiserror and log.

mod clumps;
mod kind;
pub(crate) mod mesh;
mod particles;
mod rng;
mod spec;
mod stl;
mod validate;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use kind::{FileKind, wrong_kind};
pub(crate) use kind::{check_json_document, wrong_kind_error};
pub use mesh::{TriMesh, build_mesh};
pub use particles::{
    ClumpInit, Generated, MAX_PARTICLES, ParticleInit, generate, generate_particles,
};
pub use rng::SplitMix64;
pub use spec::*;
pub use stl::{write_stl_ascii, write_stl_binary};

/// What went wrong, broadly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneErrorKind {
    /// A file (the scene or an STL file) could not be read.
    Io,
    /// The JSON is malformed or does not match the format (unknown field,
    /// wrong type, missing field).
    Parse,
    /// The JSON is well formed but a value is out of range or inconsistent.
    Invalid,
}

/// An error in a scene, with the file and the JSON path it concerns.
///
/// Displays as `"{origin}: {path}: {message}"` (or `"{path}: {message}"`
/// when the origin is not known, e.g. from [`build_mesh`] called directly;
/// use [`SceneError::with_origin`] to fill it in).
#[derive(Debug, thiserror::Error)]
#[error("{}", render(.origin, .path, .message))]
pub struct SceneError {
    /// Broad category.
    pub kind: SceneErrorKind,
    /// The scene file (or the `origin` given to [`parse_scene`]); may be empty.
    pub origin: String,
    /// JSON path of the offending value, e.g. `$.meshes[0].geometry.stl.path`;
    /// `$` for the whole document.
    pub path: String,
    /// What is wrong, what is expected and how to fix it.
    pub message: String,
    /// The underlying I/O error, for [`SceneErrorKind::Io`].
    #[source]
    pub source: Option<std::io::Error>,
}

fn render(origin: &str, path: &str, message: &str) -> String {
    if origin.is_empty() {
        format!("{path}: {message}")
    } else {
        format!("{origin}: {path}: {message}")
    }
}

impl SceneError {
    /// A validation error (no origin yet).
    pub fn invalid(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            kind: SceneErrorKind::Invalid,
            origin: String::new(),
            path: path.into(),
            message: message.into(),
            source: None,
        }
    }

    /// A parse error (no origin yet).
    pub fn parse(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            kind: SceneErrorKind::Parse,
            ..Self::invalid(path, message)
        }
    }

    /// An I/O error (no origin yet).
    pub fn io(path: impl Into<String>, message: impl Into<String>, source: std::io::Error) -> Self {
        Self {
            kind: SceneErrorKind::Io,
            source: Some(source),
            ..Self::invalid(path, message)
        }
    }

    /// Sets the origin (the scene file) if it is not set yet.
    pub fn with_origin(mut self, origin: &str) -> Self {
        if self.origin.is_empty() {
            self.origin = origin.to_string();
        }
        self
    }
}

/// A parsed and validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedScene {
    /// The scene.
    pub scene: Scene,
    /// Folder that relative paths in the scene (STL files) are resolved against.
    pub base_dir: PathBuf,
    /// FNV-1a 64-bit hash of the JSON text, 16 lowercase hex digits.
    pub source_hash: String,
    /// Where the scene came from (file path or the `origin` given to
    /// [`parse_scene`]); used to label errors.
    pub origin: String,
}

impl LoadedScene {
    /// [`generate_particles`], with errors labelled with the scene's origin.
    pub fn generate_particles(&self) -> Result<Vec<ParticleInit>, SceneError> {
        generate_particles(&self.scene).map_err(|e| e.with_origin(&self.origin))
    }

    /// [`generate`] (particles and clumps), with errors labelled with the scene's origin.
    pub fn generate(&self) -> Result<Generated, SceneError> {
        generate(&self.scene).map_err(|e| e.with_origin(&self.origin))
    }

    /// [`build_mesh`] for every mesh, in order, with errors labelled with the
    /// scene's origin and the mesh's JSON path.
    pub fn build_meshes(&self) -> Result<Vec<TriMesh>, SceneError> {
        self.scene
            .meshes
            .iter()
            .enumerate()
            .map(|(i, m)| {
                build_mesh(
                    &m.geometry,
                    &self.base_dir,
                    &format!("$.meshes[{i}].geometry"),
                )
                .map_err(|e| e.with_origin(&self.origin))
            })
            .collect()
    }
}

/// FNV-1a, 64 bit, as 16 lowercase hex digits.
pub fn fnv1a64_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// A number from the user's file as a message shows it: as written for
/// everyday magnitudes, in exponent form beyond them (`1e300`, not a
/// 301-digit number).
pub fn show_number(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e7).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Reads, parses and validates a scene file. Relative paths inside it are
/// resolved against the file's folder.
pub fn load_scene(path: &Path) -> Result<LoadedScene, SceneError> {
    let origin = path.display().to_string();
    let json = std::fs::read_to_string(path).map_err(|e| {
        SceneError::io(
            "$",
            format!(
                "cannot read scene file '{}': {e}; check the path and that the file is \
                 readable UTF-8 JSON",
                path.display()
            ),
            e,
        )
        .with_origin(&origin)
    })?;
    let base_dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    parse_scene(&json, &origin, &base_dir)
}

/// Parses and validates scene JSON. `origin` labels errors (usually the file
/// name); `base_dir` is the folder relative paths are resolved against.
pub fn parse_scene(json: &str, origin: &str, base_dir: &Path) -> Result<LoadedScene, SceneError> {
    let source_hash = fnv1a64_hex(json.as_bytes());
    check_json_document(json, origin, FileKind::Scene)?;
    let mut de = serde_json::Deserializer::from_str(json);
    let scene: Scene = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        if let Some(wrong) = wrong_kind_error(json, origin, FileKind::Scene) {
            return wrong;
        }
        let path = json_path(e.path());
        let inner = e.into_inner();
        let message = parse_message(&inner, FileKind::Scene, json, &path);
        SceneError::parse(path, message).with_origin(origin)
    })?;
    de.end().map_err(|e| {
        SceneError::parse("$", parse_message(&e, FileKind::Scene, json, "$")).with_origin(origin)
    })?;
    validate::validate(&scene, base_dir).map_err(|e| e.with_origin(origin))?;
    Ok(LoadedScene {
        scene,
        base_dir: base_dir.to_path_buf(),
        source_hash,
        origin: origin.to_string(),
    })
}

/// serde's message with what to do; `kind` is the kind of file being read
/// (its documentation is named), `json` its text and `path` the JSON path
/// of the error. A syntax error in text that is valid JSON is a value of
/// the wrong shape (an array too long, an object of two kinds at once): it
/// says so rather than that the file is not JSON.
pub(crate) fn parse_message(
    e: &serde_json::Error,
    kind: FileKind,
    json: &str,
    path: &str,
) -> String {
    use serde_json::error::Category;
    let syntax = matches!(e.classify(), Category::Syntax | Category::Eof);
    if syntax && let Ok(doc) = serde_json::from_str::<serde_json::Value>(json) {
        let what = shape_problem(&doc, path).unwrap_or_else(|| {
            "the file is valid JSON but this value does not have the shape the field takes".into()
        });
        return format!("{what} (see {}; serde: {e})", kind.doc());
    }
    let hint = match e.classify() {
        Category::Syntax => "the file is not valid JSON".to_string(),
        Category::Eof => "the JSON ends too early (unclosed bracket or brace?)".to_string(),
        Category::Data => format!("fix the value or field name (see {})", kind.doc()),
        Category::Io => "the input could not be read".to_string(),
    };
    format!("{e}; {hint}")
}

/// The value at a JSON path `$.a.b[3].c` of `doc`.
fn value_at<'a>(doc: &'a serde_json::Value, path: &str) -> Option<&'a serde_json::Value> {
    let mut v = doc;
    let mut rest = path.strip_prefix('$')?;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix('[') {
            let end = r.find(']')?;
            v = v.get(r[..end].parse::<usize>().ok()?)?;
            rest = &r[end + 1..];
        } else {
            let r = rest.strip_prefix('.')?;
            let end = r.find(['.', '[']).unwrap_or(r.len());
            v = v.get(&r[..end])?;
            rest = &r[end..];
        }
    }
    Some(v)
}

/// What is wrong with the shape of the value at `path` when serde stopped
/// there with a syntax error although the text is valid JSON.
fn shape_problem(doc: &serde_json::Value, path: &str) -> Option<String> {
    let value = value_at(doc, path)?;
    let last = path
        .rsplit(['.', '['])
        .next()
        .unwrap_or("")
        .trim_end_matches(']');
    let is_group = path.contains(".particles[") && last.parse::<usize>().is_ok();
    let kinds = if is_group {
        "a particles group holds exactly one of lattice, list, pour"
    } else if last == "geometry" {
        "a mesh geometry holds exactly one of box, plate, stl, triangles"
    } else if last == "motion" {
        "a mesh motion is \"fixed\" or {\"linear\": {...}}"
    } else {
        "this field is one of several kinds and holds exactly one key, naming its kind"
    };
    match value {
        serde_json::Value::Array(items) => Some(format!(
            "an array with more elements than expected ({} given): {}",
            items.len(),
            if last == "materials" {
                "an interaction's materials are a pair [a, b]"
            } else {
                "a 3-vector is [x, y, z] (a few fields take pairs, e.g. a plate's size_m)"
            }
        )),
        serde_json::Value::Object(o) if o.is_empty() => Some(format!(
            "an empty object where one kind is expected: {kinds}"
        )),
        serde_json::Value::Object(o) if o.len() > 1 => Some(format!(
            "an object with {} keys ({}) where one kind is expected: {kinds}",
            o.len(),
            o.keys().cloned().collect::<Vec<_>>().join(", ")
        )),
        _ => None,
    }
}

/// Formats a serde_path_to_error path as `$.a.b[3].c`.
pub(crate) fn json_path(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut s = String::from("$");
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => {
                let _ = write!(s, "[{index}]");
            }
            Segment::Map { key } => {
                let _ = write!(s, ".{key}");
            }
            Segment::Enum { variant } => {
                let _ = write!(s, ".{variant}");
            }
            Segment::Unknown => s.push_str(".?"),
        }
    }
    s
}

impl Scene {
    /// Index of the material called `name`.
    pub fn material_index(&self, name: &str) -> Option<usize> {
        self.materials.iter().position(|m| m.name == name)
    }

    /// The interaction between materials `a` and `b` (indices into
    /// `materials`, either order).
    pub fn interaction(&self, a: usize, b: usize) -> Option<&InteractionSpec> {
        let na = &self.materials.get(a)?.name;
        let nb = &self.materials.get(b)?.name;
        self.interactions.iter().find(|i| {
            let [x, y] = &i.materials;
            (x == na && y == nb) || (x == nb && y == na)
        })
    }

    /// The section through the pile its cross-sections and repose image
    /// are drawn on: the plane's y (`pile.section_y_m`, else mid-domain) and
    /// the slab's half-thickness (`pile.section_half_thickness_m`, else two
    /// of the largest radii), m.
    pub fn section_plane(&self) -> (f64, f64) {
        let y = self
            .pile
            .section_y_m
            .unwrap_or(0.5 * (self.domain.min_m[1] + self.domain.max_m[1]));
        let h = self
            .pile
            .section_half_thickness_m
            .unwrap_or(2.0 * self.max_radius());
        (y, h)
    }

    /// Largest particle radius any group can produce, in m (`r(1+s)` for a
    /// lattice). 0 when there are no particles.
    pub fn max_radius(&self) -> f64 {
        self.particles
            .iter()
            .filter_map(|g| group_radius_range(g).map(|(_, hi)| hi))
            .fold(0.0, f64::max)
    }

    /// Smallest particle radius any group can produce, in m (`r(1-s)` for a
    /// lattice). 0 when there are no particles.
    pub fn min_radius(&self) -> f64 {
        let m = self
            .particles
            .iter()
            .filter_map(|g| group_radius_range(g).map(|(lo, _)| lo))
            .fold(f64::INFINITY, f64::min);
        if m.is_finite() { m } else { 0.0 }
    }

    /// Rayleigh time in s: the minimum over particle groups of
    /// `π r_min sqrt(ρ/G) / (0.1631 ν + 0.8766)`. `None` when no group has a
    /// known material and a particle.
    pub fn rayleigh_time_s(&self) -> Option<f64> {
        let mut best: Option<f64> = None;
        for g in &self.particles {
            let material = g.material();
            let (Some(mi), Some((r_min, _))) =
                (self.material_index(material), group_radius_range(g))
            else {
                continue;
            };
            let m = &self.materials[mi];
            let t = rayleigh_time(r_min, m);
            best = Some(best.map_or(t, |b: f64| b.min(t)));
        }
        best
    }

    /// The time step in s: `time.dt_s` if given, else
    /// `time.rayleigh_fraction * rayleigh_time_s()`.
    pub fn time_step_s(&self) -> Option<f64> {
        match self.time.dt_s {
            Some(dt) => Some(dt),
            None => self
                .rayleigh_time_s()
                .map(|t| t * self.time.rayleigh_fraction),
        }
    }

    /// Verlet skin in m: `neighbour.skin_fraction * 2 * max_radius()`.
    pub fn skin_m(&self) -> f64 {
        self.neighbour.skin_fraction * 2.0 * self.max_radius()
    }
}

/// Rayleigh time of a sphere of radius `r` of material `m`.
pub(crate) fn rayleigh_time(r: f64, m: &MaterialSpec) -> f64 {
    std::f64::consts::PI * r * (m.density_kg_m3 / m.shear_modulus_pa).sqrt()
        / (0.1631 * m.poisson_ratio + 0.8766)
}

/// (min, max) radius of a group; `None` for an empty list.
pub(crate) fn group_radius_range(g: &ParticleGroupSpec) -> Option<(f64, f64)> {
    match g {
        ParticleGroupSpec::List { particles, .. } => {
            if particles.is_empty() {
                return None;
            }
            let lo = particles
                .iter()
                .map(|p| p.radius_m)
                .fold(f64::INFINITY, f64::min);
            let hi = particles.iter().map(|p| p.radius_m).fold(0.0, f64::max);
            Some((lo, hi))
        }
        ParticleGroupSpec::Lattice {
            radius_m,
            radius_spread,
            clump,
            ..
        }
        | ParticleGroupSpec::Pour {
            radius_m,
            radius_spread,
            clump,
            ..
        } => {
            // a clump group's spheres are its components
            let (lo, hi) = match clump {
                None => (1.0, 1.0),
                Some(shape) => {
                    let shape = clumps::clump_shape("", shape).ok()?;
                    (shape.radius_min, shape.radius_max)
                }
            };
            Some((
                lo * radius_m * (1.0 - radius_spread),
                hi * radius_m * (1.0 + radius_spread),
            ))
        }
    }
}

#[cfg(test)]
mod tests;
