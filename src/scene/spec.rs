//! The scene file format: plain data types that mirror the JSON one to one.
//!
//! Every struct rejects unknown fields; enums are externally tagged with
//! snake_case names (`{"box": {...}}`, `"constant_torque"`). All quantities
//! are SI; the unit is part of the field name (`_m`, `_s`, `_kg_m3`, ...).
//! `docs/scenes.md` documents every field, its default and its valid range.

use serde::{Deserialize, Serialize};

/// Default gravity: 9.81 m/s² downwards (z is up).
pub(crate) fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

/// Default fraction of the Rayleigh time used as time step.
pub(crate) fn default_rayleigh_fraction() -> f64 {
    // The paper's soft ore (G = 5e7 Pa) makes Hertz contacts short: at 0.15 T_R
    // an impact at ~2 m/s still spans about 15 steps.
    0.15
}

/// Default STL scale factor.
pub(crate) fn one() -> f64 {
    1.0
}

/// Default lattice seed.
pub(crate) fn default_seed() -> u64 {
    1
}

/// Default lattice jitter (fraction of the largest radius).
pub(crate) fn default_jitter() -> f64 {
    0.1
}

/// Default Verlet skin as a fraction of the largest particle diameter.
pub(crate) fn default_skin_fraction() -> f64 {
    0.2
}

/// Default maximum number of neighbours stored per particle.
pub(crate) fn default_max_neighbours() -> u32 {
    32
}

/// A complete scene: materials, walls, particles and run control.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name of the scene (required, non-empty).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Gravitational acceleration in m/s²; z is up.
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: [f64; 3],
    /// Materials, referenced by name.
    pub materials: Vec<MaterialSpec>,
    /// Contact parameters per unordered pair of materials.
    #[serde(default)]
    pub interactions: Vec<InteractionSpec>,
    /// Rolling resistance model.
    #[serde(default)]
    pub rolling_model: RollingModel,
    /// Simulation box; particles must start inside it.
    pub domain: DomainSpec,
    /// Duration, output interval and time step.
    pub time: TimeSpec,
    /// Infinite planes (walls).
    #[serde(default)]
    pub planes: Vec<PlaneSpec>,
    /// Triangle meshes (walls), optionally moving.
    #[serde(default)]
    pub meshes: Vec<MeshSpec>,
    /// Particle groups, generated in order.
    pub particles: Vec<ParticleGroupSpec>,
    /// Neighbour list settings.
    #[serde(default)]
    pub neighbour: NeighbourSpec,
    /// Pile formation: when the pile counts as settled, the section it is
    /// looked at through, and where its checkpoint goes (`scoop pile`).
    #[serde(default)]
    pub pile: PileSpec,
    /// Parameters of the Coulomb energy model for `scoop theory` (the fields
    /// of `scoop::theory::TheoryParams`; absent: the paper's Appendix A).
    /// Checked by `scoop theory` and `scoop check`, which name the offending field.
    #[serde(default)]
    pub theory: Option<serde_json::Value>,
}

pub(crate) fn default_settle_ke() -> f64 {
    1e-8
}
pub(crate) fn default_check_interval() -> f64 {
    0.01
}
pub(crate) fn default_checkpoint() -> String {
    "pile.ckpt".into()
}

/// How a pile is formed and judged settled. The formation itself is the
/// scene: particles from their groups, walls, and a gate mesh with `linear`
/// motion for the gate method (see docs/scenes.md).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PileSpec {
    /// The pile is settled when the mean kinetic energy per particle
    /// (translation + rotation) falls below this, J.
    #[serde(default = "default_settle_ke")]
    pub settle_kinetic_energy_j: f64,
    /// Never settled before this time, s (e.g. after the gate has opened).
    #[serde(default)]
    pub settle_after_s: f64,
    /// How often the kinetic energy is checked, s.
    #[serde(default = "default_check_interval")]
    pub check_interval_s: f64,
    /// The cross-section plane y = section_y_m (default: the domain's mid-width).
    #[serde(default)]
    pub section_y_m: Option<f64>,
    /// Half-thickness of the section slab, m (default: the largest particle diameter).
    #[serde(default)]
    pub section_half_thickness_m: Option<f64>,
    /// Checkpoint file name, relative to the output folder.
    #[serde(default = "default_checkpoint")]
    pub checkpoint: String,
    /// Fill-then-cut formation: once the filled material has settled, the
    /// particles above a cut plane are removed and the rest settles again.
    #[serde(default)]
    pub cut: Option<CutSpec>,
}

/// The cut of the fill-then-cut method: a slope rising towards +x from the
/// toe at `angle_deg`, and a flat top at `crest_height_m`; every particle
/// whose centre lies above either (or in front of the toe) is removed.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CutSpec {
    /// x where the cut slope meets the floor (the domain's lowest z), m.
    pub toe_x_m: f64,
    /// Slope of the cut, degrees, in (0, 90).
    pub angle_deg: f64,
    /// Height of the flat top above the floor, m (default: no flat cut).
    #[serde(default)]
    pub crest_height_m: Option<f64>,
    /// Longest time the cut pile may take to settle again, s.
    #[serde(default = "default_relax")]
    pub relax_max_s: f64,
}

pub(crate) fn default_relax() -> f64 {
    1.0
}

impl Default for PileSpec {
    fn default() -> Self {
        Self {
            settle_kinetic_energy_j: default_settle_ke(),
            settle_after_s: 0.0,
            check_interval_s: default_check_interval(),
            section_y_m: None,
            section_half_thickness_m: None,
            checkpoint: default_checkpoint(),
            cut: None,
        }
    }
}

/// An elastic material.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Unique, non-empty name.
    pub name: String,
    /// Density in kg/m³, > 0.
    pub density_kg_m3: f64,
    /// Shear modulus in Pa, > 0.
    pub shear_modulus_pa: f64,
    /// Poisson's ratio, in (-1, 0.5).
    pub poisson_ratio: f64,
}

/// Contact parameters between two materials (unordered pair).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InteractionSpec {
    /// The two material names (may be equal).
    pub materials: [String; 2],
    /// Coefficient of restitution, in (0, 1].
    pub restitution: f64,
    /// Coulomb (sliding) friction coefficient, >= 0.
    pub static_friction: f64,
    /// Rolling friction coefficient, >= 0 (dimensionless).
    #[serde(default)]
    pub rolling_friction: f64,
}

/// Rolling resistance model.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum RollingModel {
    /// Constant directional torque (model A of Ai et al. 2011) against the
    /// spin relative to the contact partner.
    #[default]
    ConstantTorque,
    /// The same torque against each particle's own spin (Scoop's
    /// `constant_torque` before 2026-12-17).
    ConstantTorqueOwnSpin,
    /// Elastic-plastic spring-dashpot (model C of Ai et al. 2011).
    Epsd,
    /// LIGGGHTS' `rolling_friction cdt`: per contact, `mu_r F_n R_eff`
    /// along that contact's relative spin.
    Cdt,
}

/// The simulation box: two corners, and the axes along which it is
/// periodic (LIGGGHTS' `boundary p`, EDEM's periodic domain): a particle
/// leaving through one face re-enters through the other, and particles
/// meet across the boundary through their nearest image. Planes and meshes
/// stay where they are (a mesh near the boundary meets the particles on
/// both sides).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    /// Lower corner in m.
    pub min_m: [f64; 3],
    /// Upper corner in m; > `min_m` on every axis.
    pub max_m: [f64; 3],
    /// Periodic axes (x, y, z); default none.
    #[serde(default, skip_serializing_if = "no_periodic_axis")]
    pub periodic: [bool; 3],
}

fn no_periodic_axis(p: &[bool; 3]) -> bool {
    !p.iter().any(|&a| a)
}

impl DomainSpec {
    /// A box that is periodic along no axis.
    pub fn new(min_m: [f64; 3], max_m: [f64; 3]) -> Self {
        Self {
            min_m,
            max_m,
            periodic: [false; 3],
        }
    }

    /// The box alone.
    pub fn region(&self) -> BoxRegion {
        BoxRegion {
            min_m: self.min_m,
            max_m: self.max_m,
        }
    }

    /// Whether any axis is periodic.
    pub fn is_periodic(&self) -> bool {
        !no_periodic_axis(&self.periodic)
    }
}

/// Axis-aligned box given by two corners, in m.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoxRegion {
    /// Lower corner in m.
    pub min_m: [f64; 3],
    /// Upper corner in m; > `min_m` on every axis.
    pub max_m: [f64; 3],
}

/// Run control.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Simulated time in s, > 0.
    pub duration_s: f64,
    /// Time between outputs in s, in (0, duration_s].
    pub output_interval_s: f64,
    /// Fixed time step in s; `None` means `rayleigh_fraction` × Rayleigh time.
    #[serde(default)]
    pub dt_s: Option<f64>,
    /// Fraction of the Rayleigh time used when `dt_s` is absent, in (0, 1].
    #[serde(default = "default_rayleigh_fraction")]
    pub rayleigh_fraction: f64,
}

/// An infinite plane wall. Particles interact with it on both sides.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    /// Unique wall name (shared namespace with meshes).
    pub name: String,
    /// A point of the plane, in m.
    pub point_m: [f64; 3],
    /// Normal direction (any non-zero length; the engine normalises it).
    pub normal: [f64; 3],
    /// Material name.
    pub material: String,
}

/// A triangle-mesh wall.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// Unique wall name (shared namespace with planes).
    pub name: String,
    /// Material name.
    pub material: String,
    /// Shape, in the mesh frame (which coincides with the world frame at t = 0).
    pub geometry: GeometrySpec,
    /// Prescribed motion of the mesh frame.
    #[serde(default)]
    pub motion: MotionSpec,
    /// Point in the mesh frame (it moves with the mesh) about which the
    /// contact torque is reported; `None` means the frame origin.
    #[serde(default)]
    pub torque_reference_m: Option<[f64; 3]>,
}

/// Mesh shape.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum GeometrySpec {
    /// Axis-aligned box surface: 6 faces (5 with `open_top`), 2 triangles each.
    Box {
        /// Centre in m.
        center_m: [f64; 3],
        /// Edge lengths in m, > 0.
        size_m: [f64; 3],
        /// Leave out the +z face.
        #[serde(default)]
        open_top: bool,
    },
    /// One rectangle (2 triangles).
    Plate {
        /// Centre in m.
        center_m: [f64; 3],
        /// Side lengths in m, > 0 (see docs for the in-plane axes).
        size_m: [f64; 2],
        /// Normal direction, non-zero.
        normal: [f64; 3],
    },
    /// ASCII or binary STL file.
    Stl {
        /// Path, relative to the scene file's folder (or absolute).
        path: String,
        /// Factor applied to the coordinates to get metres, > 0.
        #[serde(default = "one")]
        scale: f64,
    },
    /// Explicit triangles.
    Triangles {
        /// Vertex positions in m.
        vertices_m: Vec<[f64; 3]>,
        /// Vertex indices, three per triangle.
        indices: Vec<[u32; 3]>,
    },
}

/// Prescribed mesh motion.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSpec {
    /// The mesh does not move.
    #[default]
    Fixed,
    /// Constant velocity between `start_s` and `end_s`, at rest otherwise.
    Linear {
        /// Velocity in m/s.
        velocity_m_s: [f64; 3],
        /// Time the motion starts, in s, >= 0.
        #[serde(default)]
        start_s: f64,
        /// Time the motion stops, in s, > `start_s`; `None`: never stops.
        #[serde(default)]
        end_s: Option<f64>,
    },
}

/// A group of particles.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ParticleGroupSpec {
    /// Explicitly listed particles.
    List {
        /// Material name.
        material: String,
        /// The particles.
        particles: Vec<ParticleSpec>,
    },
    /// Spheres on a jittered cubic lattice inside a region.
    Lattice {
        /// Material name.
        material: String,
        /// Region the spheres lie fully inside.
        region: BoxRegion,
        /// Mean radius in m, > 0.
        radius_m: f64,
        /// Relative half-width of the uniform radius distribution, in [0, 1).
        #[serde(default)]
        radius_spread: f64,
        /// Maximum number of spheres; `None` fills the region.
        #[serde(default)]
        count: Option<u64>,
        /// Maximum mass, kg: filling stops at the first particle that
        /// reaches it (`None`: no limit; with `count`, whichever comes first).
        #[serde(default)]
        mass_kg: Option<f64>,
        /// Random seed.
        #[serde(default = "default_seed")]
        seed: u64,
        /// Lattice jitter as a fraction of the largest radius, in [0, 0.5].
        #[serde(default = "default_jitter")]
        jitter: f64,
        /// Initial velocity of every sphere, m/s.
        #[serde(default)]
        velocity_m_s: [f64; 3],
        /// Make each particle a clump of this shape (at a random
        /// orientation) instead of a sphere; `radius_m` is then the clump's
        /// volume-equivalent radius.
        #[serde(default)]
        clump: Option<ClumpShapeSpec>,
        /// Keep only the spheres below a slope (a fill shaped like the pile
        /// it will be cut to, instead of a box mostly cut away).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        below_slope: Option<SlopeClip>,
    },
    /// Spheres poured from an inlet at a set mass rate: the inlet box is
    /// filled with one jittered lattice of spheres (a wave) at a time, and
    /// each wave enters the simulation when the mass poured so far, at
    /// `mass_rate_kg_s` from `start_s`, reaches it. Until then its spheres
    /// do not exist for the engine (no contacts, not moved, not read back).
    Pour {
        /// Material name.
        material: String,
        /// Box the spheres of each wave lie fully inside (inside the domain).
        inlet: BoxRegion,
        /// Mean radius in m, > 0.
        radius_m: f64,
        /// Relative half-width of the uniform radius distribution, in [0, 1).
        #[serde(default)]
        radius_spread: f64,
        /// Number of spheres to pour (give this or `mass_kg`).
        #[serde(default)]
        count: Option<u64>,
        /// Mass to pour, kg (give this or `count`); the pour stops at the
        /// first sphere that reaches it.
        #[serde(default)]
        mass_kg: Option<f64>,
        /// Mass rate of the pour, kg/s, > 0.
        mass_rate_kg_s: f64,
        /// Velocity of the spheres as they enter, m/s.
        #[serde(default)]
        velocity_m_s: [f64; 3],
        /// Time the first wave enters, s, >= 0.
        #[serde(default)]
        start_s: f64,
        /// Random seed.
        #[serde(default = "default_seed")]
        seed: u64,
        /// Lattice jitter as a fraction of the largest radius, in [0, 0.5].
        #[serde(default = "default_jitter")]
        jitter: f64,
        /// Pour clumps of this shape instead of spheres (as for a lattice).
        #[serde(default)]
        clump: Option<ClumpShapeSpec>,
    },
}

/// A lattice kept below a slope rising towards +x: a sphere is kept when
/// its centre lies at most `(x - toe_x_m) tan(angle_deg)` above the
/// region's floor (its lowest z) and at most `top_z_m` high.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SlopeClip {
    /// x where the slope meets the region's floor, m.
    pub toe_x_m: f64,
    /// Slope angle, degrees, in (0, 90].
    pub angle_deg: f64,
    /// Highest centre kept, m (default: no flat top).
    #[serde(default)]
    pub top_z_m: Option<f64>,
}

impl SlopeClip {
    /// Whether a centre at `x` lies below the slope over a floor at `floor_z`.
    pub fn keeps(&self, x: [f64; 3], floor_z: f64) -> bool {
        let slope = if self.angle_deg >= 90.0 {
            if x[0] >= self.toe_x_m {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            }
        } else {
            floor_z + (x[0] - self.toe_x_m) * self.angle_deg.to_radians().tan()
        };
        x[2] <= slope && self.top_z_m.is_none_or(|top| x[2] <= top)
    }
}

/// The shape of a group's clumps (multi-sphere particles, rigid unions of
/// overlapping spheres): a library shape or component spheres, scaled so
/// that the clump's volume-equivalent radius is the group's `radius_m`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ClumpShapeSpec {
    /// A shape of `scoop::clump::library_names()` (sphere, pair, triangle,
    /// tetra, elongated).
    #[serde(default)]
    pub library: Option<String>,
    /// Or component spheres (offset and radius, any one length unit).
    #[serde(default)]
    pub spheres: Option<Vec<crate::clump::ComponentSphere>>,
    /// Columns per axis of the mass-property integration of the union.
    #[serde(default = "default_clump_resolution")]
    pub resolution: usize,
}

pub(crate) fn default_clump_resolution() -> usize {
    crate::clump::DEFAULT_RESOLUTION
}

impl ParticleGroupSpec {
    /// The group's material name.
    pub fn material(&self) -> &str {
        match self {
            Self::List { material, .. }
            | Self::Lattice { material, .. }
            | Self::Pour { material, .. } => material,
        }
    }
}

/// One explicitly placed particle.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    /// Centre in m; inside the domain.
    pub position_m: [f64; 3],
    /// Radius in m, > 0.
    pub radius_m: f64,
    /// Velocity in m/s.
    #[serde(default)]
    pub velocity_m_s: [f64; 3],
    /// Angular velocity in rad/s.
    #[serde(default)]
    pub angular_velocity_rad_s: [f64; 3],
}

/// Neighbour-list settings.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NeighbourSpec {
    /// Verlet skin = `skin_fraction` × largest particle diameter; in (0, 2].
    #[serde(default = "default_skin_fraction")]
    pub skin_fraction: f64,
    /// Neighbours stored per particle, in [4, 128].
    #[serde(default = "default_max_neighbours")]
    pub max_neighbours: u32,
}

impl Default for NeighbourSpec {
    fn default() -> Self {
        Self {
            skin_fraction: default_skin_fraction(),
            max_neighbours: default_max_neighbours(),
        }
    }
}
