//! Parametric LHD bucket geometry (issue 6, item 1).
//!
//! Self-contained: uses no other module of the crate. See `docs/bucket.md`
//! for the frame, every field and the struck-capacity definition.
//!
//! Bucket frame (right-handed, metres): origin at the centre of the lip
//! (cutting edge); `x` points the way the loader drives (out of the bucket
//! mouth); `z` up; `y` across the bucket. At bucket angle 0 the bottom plate
//! lies in `z = 0` and runs from the lip back to the heel along `-x`; the
//! heel arc turns it up into the back plate, which rises to
//! `z = back_height_m`. The side plates lie in `y = +-inner_width_m / 2`.

mod stl;

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use stl::parse_stl;

/// Errors from building a bucket; every variant names what is wrong.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BucketError {
    /// A spec field has a value outside its allowed range.
    #[error("bucket.{field} = {value}: expected {expected}")]
    InvalidField {
        field: &'static str,
        value: f64,
        expected: String,
    },
    /// The fields are individually valid but the resulting shape is not.
    #[error("bucket geometry: {0}")]
    Geometry(String),
    /// An STL file could not be read or parsed.
    #[error("bucket STL: {0}")]
    Stl(String),
}

fn d_inner_width() -> f64 {
    0.103
}
fn d_bottom_length() -> f64 {
    0.09
}
fn d_back_height() -> f64 {
    DEFAULT_BACK_HEIGHT_M
}
fn d_back_angle() -> f64 {
    105.0
}
fn d_heel_radius() -> f64 {
    0.02
}
fn d_plate_thickness() -> f64 {
    0.0
}
fn d_lip_length() -> f64 {
    0.0
}
fn d_side_plates() -> bool {
    true
}
fn d_mass() -> f64 {
    1.745
}
fn d_hinge() -> [f64; 2] {
    [-0.125, 0.035]
}
fn d_arc_segments() -> u32 {
    4
}

/// Default back-plate height: chosen so that the default bucket's struck
/// capacity is the paper's V0 = 5.38e-4 m3 (the paper gives only the width,
/// bottom length, capacity and mass). Solved from the affine dependence of
/// the struck area on the back height; see the test `default_back_height_hits_v0`.
pub const DEFAULT_BACK_HEIGHT_M: f64 = 0.1001;

/// The paper's struck capacity V0 (m3).
pub const PAPER_CAPACITY_M3: f64 = 5.38e-4;

/// Parametric bucket. All SI; every field defaults to the paper's bucket, so
/// `{}` in JSON is the paper's bucket.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BucketSpec {
    /// Inner width between the side plates (m).
    #[serde(default = "d_inner_width")]
    pub inner_width_m: f64,
    /// Horizontal bottom plate, lip to heel tangent point (m).
    #[serde(default = "d_bottom_length")]
    pub bottom_length_m: f64,
    /// Height of the top edge of the back plate above the bottom plane (m).
    #[serde(default = "d_back_height")]
    pub back_height_m: f64,
    /// Angle between the bottom plate and the back plate, measured inside
    /// the bucket (deg); 90 is a vertical back, larger leans it back.
    #[serde(default = "d_back_angle")]
    pub back_angle_deg: f64,
    /// Radius of the heel arc joining bottom and back, tangent to both (m);
    /// 0 gives a sharp corner.
    #[serde(default = "d_heel_radius")]
    pub heel_radius_m: f64,
    /// Plate thickness (m). Recorded only: the mesh is zero-thickness
    /// two-sided surfaces along the inner profile.
    #[serde(default = "d_plate_thickness")]
    pub plate_thickness_m: f64,
    /// Front part of the bottom plate that is the cutting edge (m), part of
    /// `bottom_length_m`; gives a mesh seam at `x = -lip_length_m`. May be 0.
    #[serde(default = "d_lip_length")]
    pub lip_length_m: f64,
    /// Whether the mesh includes the two side plates.
    #[serde(default = "d_side_plates")]
    pub side_plates: bool,
    /// Bucket mass (kg).
    #[serde(default = "d_mass")]
    pub mass_kg: f64,
    /// Hinge (pivot) point `[x, z]` in the bucket frame (m); must lie outside
    /// the struck volume (behind the back plate, above the heel).
    #[serde(default = "d_hinge")]
    pub hinge_m: [f64; 2],
    /// Number of straight segments of the heel arc.
    #[serde(default = "d_arc_segments")]
    pub arc_segments: u32,
    /// The longest triangle edge of the mesh (m): each plate's triangles are
    /// cut into n x n similar ones, n = ceil(longest edge / this), as a CAD
    /// export's fine mesh would be; the surface is the same. Default: the
    /// fewest triangles (26 for the paper's bucket).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh_edge_m: Option<f64>,
}

/// The most triangles `mesh_edge_m` may cut a bucket into.
pub const MAX_BUCKET_TRIANGLES: usize = 2_000_000;

/// Each triangle of a mesh cut into n x n similar triangles, n = ceil(its
/// longest edge / `max_edge`) (at least 1): the same surface, every edge at
/// most `max_edge`. Vertices along a shared edge are not merged (the
/// contact law treats each triangle on its own).
pub fn refine_mesh(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    max_edge: f64,
) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut out_v = Vec::new();
    let mut out_t = Vec::new();
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        let n = cuts(a, b, c, max_edge);
        let base = out_v.len() as u32;
        // the barycentric grid: row j (towards c) holds n + 1 - j points
        let index = |i: u32, j: u32| base + j * (n + 1) - j * (j.saturating_sub(1)) / 2 + i;
        for j in 0..=n {
            for i in 0..=(n - j) {
                out_v.push(
                    a + (b - a) * (f64::from(i) / f64::from(n))
                        + (c - a) * (f64::from(j) / f64::from(n)),
                );
            }
        }
        for j in 0..n {
            for i in 0..(n - j) {
                out_t.push([index(i, j), index(i + 1, j), index(i, j + 1)]);
                if i + j + 1 < n {
                    out_t.push([index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)]);
                }
            }
        }
    }
    (out_v, out_t)
}

fn cuts(a: DVec3, b: DVec3, c: DVec3, max_edge: f64) -> u32 {
    let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
    (longest / max_edge).ceil().clamp(1.0, 1e6) as u32
}

/// How many triangles [`refine_mesh`] makes of a mesh.
pub fn refined_count(vertices: &[DVec3], triangles: &[[u32; 3]], max_edge: f64) -> usize {
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            let n = cuts(a, b, c, max_edge) as usize;
            n * n
        })
        .sum()
}

impl Default for BucketSpec {
    fn default() -> Self {
        Self {
            inner_width_m: d_inner_width(),
            bottom_length_m: d_bottom_length(),
            back_height_m: d_back_height(),
            back_angle_deg: d_back_angle(),
            heel_radius_m: d_heel_radius(),
            plate_thickness_m: d_plate_thickness(),
            lip_length_m: d_lip_length(),
            side_plates: d_side_plates(),
            mass_kg: d_mass(),
            hinge_m: d_hinge(),
            arc_segments: d_arc_segments(),
            mesh_edge_m: None,
        }
    }
}

/// Inner profile in the bucket's x-z plane: from the lip (index 0, the
/// origin) along the bottom, round the heel, up the back plate to its top
/// edge (last index). The struck polygon is this polyline closed by the
/// strike line from the last point back to the lip; it is convex and runs
/// clockwise in (x, z) with x to the right and z up.
#[derive(Clone, Debug, PartialEq)]
pub struct BucketProfile {
    pub points: Vec<DVec2>,
}

impl BucketProfile {
    /// Signed shoelace area in (x, z) (negative: clockwise).
    pub fn signed_area(&self) -> f64 {
        let p = &self.points;
        let n = p.len();
        (0..n)
            .map(|i| {
                let a = p[i];
                let b = p[(i + 1) % n];
                a.x * b.y - b.x * a.y
            })
            .sum::<f64>()
            * 0.5
    }

    /// Struck area (m2): between the profile and the strike line.
    pub fn area(&self) -> f64 {
        self.signed_area().abs()
    }

    /// Whether (x, z) lies in the closed struck polygon (boundary included).
    pub fn contains(&self, q: DVec2) -> bool {
        let p = &self.points;
        let n = p.len();
        // Convex and clockwise: inside is right of (or on) every edge.
        (0..n).all(|i| {
            let a = p[i];
            let b = p[(i + 1) % n];
            (b - a).perp_dot(q - a) <= 1e-12
        })
    }

    /// Whether the closed polygon is simple and convex (clockwise): no
    /// repeated points, every turn to the right or straight on, one winding.
    pub fn is_convex_clockwise(&self) -> bool {
        let p = &self.points;
        let n = p.len();
        if n < 3 {
            return false;
        }
        let mut total_turn = 0.0;
        for i in 0..n {
            let a = p[i];
            let b = p[(i + 1) % n];
            let c = p[(i + 2) % n];
            let (u, v) = (b - a, c - b);
            if u.length() < 1e-9 || v.length() < 1e-9 {
                return false;
            }
            let cross = u.perp_dot(v);
            let tol = 1e-12 * u.length() * v.length();
            // A left turn, or a reversal, is not allowed; straight on
            // (a seam in a plate, e.g. the lip plate) is.
            if cross > tol || (cross.abs() <= tol && u.dot(v) <= 0.0) {
                return false;
            }
            total_turn += cross.atan2(u.dot(v));
        }
        // One full clockwise winding.
        (total_turn + std::f64::consts::TAU).abs() < 1e-6
    }
}

/// A built bucket: its spec, inner profile, the zero-thickness two-sided
/// wall mesh (bucket frame) and the lip and hinge points (bucket frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Bucket {
    pub spec: BucketSpec,
    pub profile: BucketProfile,
    pub vertices: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    /// Lip (cutting-edge centre): the bucket-frame origin.
    pub lip: DVec3,
    /// Hinge point, `(hinge_m[0], 0, hinge_m[1])`.
    pub hinge: DVec3,
}

fn check_pos(field: &'static str, v: f64) -> Result<(), BucketError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(BucketError::InvalidField {
            field,
            value: v,
            expected: "a finite value > 0".into(),
        })
    }
}

fn check_nonneg(field: &'static str, v: f64) -> Result<(), BucketError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(BucketError::InvalidField {
            field,
            value: v,
            expected: "a finite value >= 0".into(),
        })
    }
}

impl BucketSpec {
    /// Check every field and the combination; the error names the field.
    pub fn validate(&self) -> Result<(), BucketError> {
        check_pos("inner_width_m", self.inner_width_m)?;
        check_pos("bottom_length_m", self.bottom_length_m)?;
        check_pos("back_height_m", self.back_height_m)?;
        check_nonneg("heel_radius_m", self.heel_radius_m)?;
        check_nonneg("plate_thickness_m", self.plate_thickness_m)?;
        check_nonneg("lip_length_m", self.lip_length_m)?;
        check_pos("mass_kg", self.mass_kg)?;
        if let Some(edge) = self.mesh_edge_m {
            check_pos("mesh_edge_m", edge)?;
        }
        let a = self.back_angle_deg;
        if !(a.is_finite() && a > 45.0 && a < 170.0) {
            return Err(BucketError::InvalidField {
                field: "back_angle_deg",
                value: a,
                expected: "an angle in (45, 170) deg".into(),
            });
        }
        if self.lip_length_m >= self.bottom_length_m {
            return Err(BucketError::InvalidField {
                field: "lip_length_m",
                value: self.lip_length_m,
                expected: format!(
                    "less than bottom_length_m = {} (the lip is part of the bottom plate)",
                    self.bottom_length_m
                ),
            });
        }
        let min_plate = self.inner_width_m.min(self.bottom_length_m);
        if self.plate_thickness_m >= 0.5 * min_plate {
            return Err(BucketError::InvalidField {
                field: "plate_thickness_m",
                value: self.plate_thickness_m,
                expected: format!(
                    "less than {} (half the smallest plate size)",
                    0.5 * min_plate
                ),
            });
        }
        // The heel arc rises to z = r (1 + cos theta); the back plate must
        // keep a straight part above it.
        let th = a.to_radians();
        let arc_top = self.heel_radius_m * (1.0 + th.cos());
        if arc_top >= self.back_height_m {
            return Err(BucketError::InvalidField {
                field: "heel_radius_m",
                value: self.heel_radius_m,
                expected: format!(
                    "less than {} (the heel arc would reach the top of the back plate, back_height_m = {})",
                    self.back_height_m / (1.0 + th.cos()),
                    self.back_height_m
                ),
            });
        }
        if self.heel_radius_m > self.bottom_length_m {
            return Err(BucketError::InvalidField {
                field: "heel_radius_m",
                value: self.heel_radius_m,
                expected: format!("at most bottom_length_m = {}", self.bottom_length_m),
            });
        }
        if self.heel_radius_m > 0.0 && !(1..=256).contains(&self.arc_segments) {
            return Err(BucketError::InvalidField {
                field: "arc_segments",
                value: self.arc_segments as f64,
                expected: "an integer in 1..=256 when heel_radius_m > 0".into(),
            });
        }
        for (i, v) in self.hinge_m.iter().enumerate() {
            if !v.is_finite() {
                return Err(BucketError::InvalidField {
                    field: if i == 0 { "hinge_m[0]" } else { "hinge_m[1]" },
                    value: *v,
                    expected: "a finite coordinate".into(),
                });
            }
        }
        Ok(())
    }

    /// The inner profile (lip, bottom, heel arc, back plate top), without
    /// validation of the combination.
    fn build_profile(&self) -> BucketProfile {
        let lb = self.bottom_length_m;
        let r = self.heel_radius_m;
        let th = self.back_angle_deg.to_radians();
        let mut pts = vec![DVec2::ZERO];
        if self.lip_length_m > 0.0 {
            pts.push(DVec2::new(-self.lip_length_m, 0.0));
        }
        pts.push(DVec2::new(-lb, 0.0));
        let mut end = DVec2::new(-lb, 0.0);
        if r > 0.0 {
            // Centre above the heel tangent point; the radius vector turns
            // from straight down (270 deg) to theta + 90 deg.
            let c = DVec2::new(-lb, r);
            let a0 = 1.5 * std::f64::consts::PI;
            let a1 = th + 0.5 * std::f64::consts::PI;
            let n = self.arc_segments.max(1);
            for k in 1..=n {
                let a = a0 + (a1 - a0) * k as f64 / n as f64;
                pts.push(c + r * DVec2::new(a.cos(), a.sin()));
            }
            end = *pts.last().unwrap();
        }
        let d = DVec2::new(th.cos(), th.sin());
        let s = (self.back_height_m - end.y) / d.y;
        pts.push(end + s * d);
        BucketProfile { points: pts }
    }

    /// Struck capacity (m3) this spec gives, without building the mesh.
    pub fn struck_capacity_m3(&self) -> Result<f64, BucketError> {
        self.validate()?;
        Ok(self.build_profile().area() * self.inner_width_m)
    }

    /// The back height that gives `capacity_m3` with every other field as
    /// in `self` (the struck area is affine in the back height).
    pub fn back_height_for_capacity(&self, capacity_m3: f64) -> Result<f64, BucketError> {
        check_pos("capacity_m3", capacity_m3)?;
        let th = self.back_angle_deg.to_radians();
        let h0 = self.heel_radius_m * (1.0 + th.cos()) + 0.01;
        let h1 = h0 + 0.1;
        let mut s = self.clone();
        s.back_height_m = h0;
        let v0 = s.struck_capacity_m3()?;
        s.back_height_m = h1;
        let v1 = s.struck_capacity_m3()?;
        let h = h0 + (capacity_m3 - v0) * (h1 - h0) / (v1 - v0);
        s.back_height_m = h;
        s.validate()?;
        Ok(h)
    }
}

/// Enclosed volume of a closed, consistently oriented triangle mesh by the
/// divergence theorem (absolute value of the signed volume).
pub fn capacity_from_mesh(vertices: &[DVec3], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let (a, b, c) = (
                vertices[t[0] as usize],
                vertices[t[1] as usize],
                vertices[t[2] as usize],
            );
            a.dot(b.cross(c))
        })
        .sum::<f64>()
        .abs()
        / 6.0
}

/// Rotate a bucket-frame x-z vector by the bucket angle (positive = tilt
/// back / curl: the lip rises above the heel).
fn rot(v: DVec2, angle_rad: f64) -> DVec2 {
    let (s, c) = angle_rad.sin_cos();
    DVec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

impl Bucket {
    /// Validate the spec and build the profile and mesh.
    pub fn new(spec: BucketSpec) -> Result<Self, BucketError> {
        spec.validate()?;
        let profile = spec.build_profile();
        if !profile.is_convex_clockwise() {
            return Err(BucketError::Geometry(
                "the struck profile is not a simple convex polygon".into(),
            ));
        }
        let cap = profile.area() * spec.inner_width_m;
        if cap.partial_cmp(&1e-12) != Some(std::cmp::Ordering::Greater) {
            return Err(BucketError::Geometry(format!(
                "struck capacity {cap} m3 is zero"
            )));
        }
        let hinge2 = DVec2::new(spec.hinge_m[0], spec.hinge_m[1]);
        if profile.contains(hinge2) {
            return Err(BucketError::InvalidField {
                field: "hinge_m",
                value: spec.hinge_m[0],
                expected: format!(
                    "a point outside the struck volume (got [{}, {}]; put it behind the back plate)",
                    spec.hinge_m[0], spec.hinge_m[1]
                ),
            });
        }
        let (mut vertices, mut triangles) =
            wall_mesh(&profile, spec.inner_width_m, spec.side_plates, false);
        if let Some(edge) = spec.mesh_edge_m {
            let count = refined_count(&vertices, &triangles, edge);
            if count > MAX_BUCKET_TRIANGLES {
                return Err(BucketError::InvalidField {
                    field: "mesh_edge_m",
                    value: edge,
                    expected: format!(
                        "an edge the mesh can be cut to in at most {MAX_BUCKET_TRIANGLES} triangles (this one \
                         makes {count})"
                    ),
                });
            }
            (vertices, triangles) = refine_mesh(&vertices, &triangles, edge);
        }
        let hinge = DVec3::new(hinge2.x, 0.0, hinge2.y);
        log::debug!(
            "bucket: struck capacity {cap:.4e} m3, {} profile points, {} vertices, {} triangles",
            profile.points.len(),
            vertices.len(),
            triangles.len()
        );
        Ok(Self {
            spec,
            profile,
            vertices,
            triangles,
            lip: DVec3::ZERO,
            hinge,
        })
    }

    /// Struck area of the profile (m2), by the shoelace formula.
    pub fn struck_area_m2(&self) -> f64 {
        self.profile.area()
    }

    /// Struck capacity (m3): struck area times inner width (ISO 7546 /
    /// SAE J742).
    pub fn struck_capacity_m3(&self) -> f64 {
        self.struck_area_m2() * self.spec.inner_width_m
    }

    /// Whether a bucket-frame point lies inside the struck volume: within
    /// the side plates and inside the polygon of the inner profile closed by
    /// the strike line (boundary included).
    pub fn contains(&self, p: DVec3) -> bool {
        p.y.abs() <= 0.5 * self.spec.inner_width_m && self.profile.contains(DVec2::new(p.x, p.z))
    }

    /// The closed struck solid: the wall mesh with both side plates and the
    /// strike plane, outward oriented (for the divergence-theorem check).
    pub fn struck_solid_mesh(&self) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        wall_mesh(&self.profile, self.spec.inner_width_m, true, true)
    }

    /// Capacity from the closed struck solid by the divergence theorem.
    pub fn struck_capacity_from_mesh_m3(&self) -> f64 {
        let (v, t) = self.struck_solid_mesh();
        capacity_from_mesh(&v, &t)
    }

    /// A bucket-frame point in the world, for a pose given by the lip's
    /// world position and the bucket angle (rad; positive tilts back, the
    /// lip rising above the heel; rotation about the bucket's y axis, which
    /// stays parallel to the world y axis).
    pub fn to_world(p: DVec3, lip_world: DVec3, angle_rad: f64) -> DVec3 {
        let r = rot(DVec2::new(p.x, p.z), angle_rad);
        lip_world + DVec3::new(r.x, p.y, r.y)
    }

    /// The hinge in the world for a pose (lip position, angle).
    pub fn hinge_world(&self, lip_world: DVec3, angle_rad: f64) -> DVec3 {
        Self::to_world(self.hinge, lip_world, angle_rad)
    }

    /// The lip's world position for a pose given by the hinge's world
    /// position and the bucket angle (inverse of `hinge_world`).
    pub fn lip_from_hinge(&self, hinge_world: DVec3, angle_rad: f64) -> DVec3 {
        hinge_world - (Self::to_world(self.hinge, DVec3::ZERO, angle_rad))
    }

    /// The struck polygon's outline (profile plus strike line, closed: the
    /// first point repeated at the end) in world x-z, for drawing.
    pub fn outline_world(&self, lip_world_xz: DVec2, angle_rad: f64) -> Vec<DVec2> {
        let mut out: Vec<DVec2> = self
            .profile
            .points
            .iter()
            .map(|&p| lip_world_xz + rot(p, angle_rad))
            .collect();
        out.push(out[0]);
        out
    }

    /// The vertices as `[f64; 3]` arrays (bucket frame), e.g. for a
    /// `TriMesh` or an STL writer.
    pub fn vertex_arrays(&self) -> Vec<[f64; 3]> {
        self.vertices.iter().map(|v| v.to_array()).collect()
    }

    /// The mesh vertices in the world for a pose.
    pub fn vertices_world(&self, lip_world: DVec3, angle_rad: f64) -> Vec<DVec3> {
        self.vertices
            .iter()
            .map(|&p| Self::to_world(p, lip_world, angle_rad))
            .collect()
    }

    /// A bucket from an STL file's bytes (ASCII or binary). The mesh is
    /// scaled by `scale` (e.g. 1e-3 for millimetres) and translated so that
    /// the given `lip` (STL coordinates after scaling, metres) becomes the
    /// bucket-frame origin; `hinge` is given the same way. The mesh must
    /// already be oriented as the bucket frame (x out of the mouth, z up).
    /// The profile and the struck capacity still come from `spec` (an
    /// imported mesh has no parametric profile); `spec.hinge_m` is replaced
    /// by the translated hinge.
    pub fn from_stl(
        bytes: &[u8],
        scale: f64,
        lip: DVec3,
        hinge: DVec3,
        spec: BucketSpec,
    ) -> Result<Self, BucketError> {
        check_pos("scale", scale)?;
        if !(lip.is_finite() && hinge.is_finite()) {
            return Err(BucketError::Stl("lip and hinge must be finite".into()));
        }
        let (vertices, triangles) = parse_stl(bytes)?;
        if triangles.is_empty() {
            return Err(BucketError::Stl("no triangles".into()));
        }
        let vertices: Vec<DVec3> = vertices.into_iter().map(|v| v * scale - lip).collect();
        let hinge = hinge - lip;
        let mut spec = spec;
        spec.hinge_m = [hinge.x, hinge.z];
        spec.validate()?;
        let profile = spec.build_profile();
        Ok(Self {
            spec,
            profile,
            vertices,
            triangles,
            lip: DVec3::ZERO,
            hinge,
        })
    }
}

/// Walls along the profile (one strip of two triangles per profile
/// segment), optionally the side plates (a fan from the polygon's vertex
/// centroid) and the strike-plane strip. Outward normals (out of the
/// struck volume).
fn wall_mesh(
    profile: &BucketProfile,
    width: f64,
    side_plates: bool,
    strike: bool,
) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let p = &profile.points;
    let n = p.len();
    let hw = 0.5 * width;
    let mut v = Vec::with_capacity(2 * n + 2);
    for q in p {
        v.push(DVec3::new(q.x, -hw, q.y)); // 2i: y = -w/2
        v.push(DVec3::new(q.x, hw, q.y)); // 2i+1: y = +w/2
    }
    let mut t = Vec::new();
    let segs = if strike { n } else { n - 1 };
    for i in 0..segs {
        let j = (i + 1) % n;
        let (am, ap, bm, bp) = (
            2 * i as u32,
            2 * i as u32 + 1,
            2 * j as u32,
            2 * j as u32 + 1,
        );
        t.push([am, bm, bp]);
        t.push([am, bp, ap]);
    }
    if side_plates {
        let c = p.iter().copied().sum::<DVec2>() / n as f64;
        let cm = v.len() as u32;
        v.push(DVec3::new(c.x, -hw, c.y));
        let cp = v.len() as u32;
        v.push(DVec3::new(c.x, hw, c.y));
        for i in 0..n {
            let j = (i + 1) % n;
            t.push([cp, 2 * i as u32 + 1, 2 * j as u32 + 1]);
            t.push([cm, 2 * j as u32, 2 * i as u32]);
        }
    }
    (v, t)
}

#[cfg(test)]
mod tests;
