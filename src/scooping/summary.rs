//! A scoop's `summary.json` and a preview's `path.json`, as the types that
//! write them and read them back (`scoop report`, `scoop optimise`, the
//! sweep's records). Names follow the paper's symbols where it has one
//! (V_w, f_max, t_w); the file's keys keep the paper's capitals.
//!
//! A measure that could not be computed (a scoop with no working time has
//! no `full_bucket_rate_per_s`) is written as null, which JSON has for NaN,
//! and reads back as NaN.

use crate::output::null_as_nan;
use crate::pile::summary::PileSummary;
use crate::scooping::plough::Plough;
use crate::trajectory::{PileGeometry, Speeds, TrajectoryReport};
use serde::{Deserialize, Serialize};

/// The paper's Table 3 row of one method (EDEM), beside Scoop's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperRow {
    #[serde(rename = "V_w_m3")]
    pub v_w_m3: f64,
    pub full_bucket_rate: f64,
    pub t_w_s: f64,
    #[serde(rename = "f_max_N")]
    pub f_max_n: f64,
    pub full_bucket_rate_per_s: f64,
}

impl PaperRow {
    /// From [`crate::scooping::run::paper_table3`]'s five numbers.
    pub fn from_table3(row: [f64; 5]) -> Self {
        Self {
            v_w_m3: row[0],
            full_bucket_rate: row[1],
            t_w_s: row[2],
            f_max_n: row[3],
            full_bucket_rate_per_s: row[4],
        }
    }
}

/// Whether the scoop formed its pile, and if so the pile's record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Formation {
    pub formed_now: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pile: Option<PileSummary>,
}

impl Formation {
    /// A pile read from its checkpoint.
    pub fn reused() -> Self {
        Self {
            formed_now: false,
            pile: None,
        }
    }
}

/// The pile a scoop ran on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoopPile {
    pub checkpoint: String,
    /// the pile scene's file
    pub scene: String,
    pub geometry: PileGeometry,
    /// whether `geometry` was measured from the checkpoint (else the scene gave it)
    pub geometry_measured: bool,
    pub formation: Formation,
}

/// The bucket of a scoop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BucketRecord {
    pub mass_kg: f64,
    pub hinge_m: [f64; 3],
    pub centre_of_mass_m: [f64; 3],
    pub material: String,
    pub mid_plane_y_m: f64,
}

/// `summary.json`: what a finished scoop measured, on what, and how long it took.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoopSummary {
    pub scene: String,
    pub scene_file: String,
    pub scene_hash: String,
    pub method: String,
    pub adapter: String,
    pub particles: u32,
    pub dt_s: f64,
    pub steps: u64,
    pub wall_s: f64,
    /// the bulk volume held at the end (the paper's V_w)
    #[serde(rename = "V_w_m3", deserialize_with = "null_as_nan")]
    pub v_w_m3: f64,
    #[serde(rename = "V_w_solid_m3", deserialize_with = "null_as_nan")]
    pub v_w_solid_m3: f64,
    #[serde(rename = "M_w_kg", deserialize_with = "null_as_nan")]
    pub m_w_kg: f64,
    pub held_particles: usize,
    pub held_in_heap_particles: usize,
    pub capacity_m3: f64,
    pub bulk_density_kg_m3: f64,
    pub bulk_density_measured: bool,
    /// zeta = V_w / capacity
    #[serde(deserialize_with = "null_as_nan")]
    pub full_bucket_rate: f64,
    /// the working time (everything after the approach)
    #[serde(deserialize_with = "null_as_nan")]
    pub t_w_s: f64,
    /// zeta / t_w
    #[serde(deserialize_with = "null_as_nan")]
    pub full_bucket_rate_per_s: f64,
    /// the peak resistance over the working time, every step
    #[serde(rename = "f_max_N", deserialize_with = "null_as_nan")]
    pub f_max_n: f64,
    #[serde(deserialize_with = "null_as_nan")]
    pub f_max_at_s: f64,
    #[serde(rename = "force_max_N", deserialize_with = "null_as_nan")]
    pub force_max_n: f64,
    /// the drive's work on the particles and against the bucket's weight
    #[serde(rename = "energy_J", deserialize_with = "null_as_nan")]
    pub energy_j: f64,
    #[serde(rename = "energy_particles_J", deserialize_with = "null_as_nan")]
    pub energy_particles_j: f64,
    #[serde(rename = "energy_weight_J", deserialize_with = "null_as_nan")]
    pub energy_weight_j: f64,
    pub trajectory_s: f64,
    pub hold_s: f64,
    pub pile: ScoopPile,
    pub speeds: Speeds,
    pub start_lip_m: [f64; 2],
    pub start_gap_m: f64,
    pub bucket: BucketRecord,
    pub trajectory: TrajectoryReport,
    pub snapshots: Vec<String>,
    pub paper_table3: Option<PaperRow>,
    /// the paper's readings of the same measures (docs/scoop.md), and what
    /// the path ploughs
    pub plough_area_m2: f64,
    pub plough: Plough,
    #[serde(rename = "f_max_sampled_N")]
    pub f_max_sampled_n: Option<f64>,
    pub f_max_sampled_at_s: Option<f64>,
    pub f_max_sample_interval_s: f64,
    #[serde(rename = "energy_paper_J", deserialize_with = "null_as_nan")]
    pub energy_paper_j: f64,
    #[serde(rename = "energy_path_J", deserialize_with = "null_as_nan")]
    pub energy_path_j: f64,
    #[serde(rename = "V_w_struck_m3", deserialize_with = "null_as_nan")]
    pub v_w_struck_m3: f64,
    #[serde(deserialize_with = "null_as_nan")]
    pub full_bucket_rate_struck: f64,
    #[serde(deserialize_with = "null_as_nan")]
    pub full_bucket_rate_solid: f64,
    /// The mean diameter of the pile's particles, m: the size the bucket's
    /// width is measured against in the particle-size study (`scoop
    /// convergence`). Absent in summaries written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub particle_diameter_m: Option<f64>,
    /// The bucket's inner width between its side plates, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bucket_width_m: Option<f64>,
    /// The animated cross-section (`scoop.gif`), where one was made.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation: Option<crate::output::animation::AnimationRecord>,
    /// Where the scoop ran beside others (`scoop sweep --batch`); absent
    /// for a scoop alone. Its results are those it has alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub side_by_side: Option<SideBySide>,
}

/// A scoop run in one of the worlds of an engine stepping several side by side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SideBySide {
    /// worlds the engine stepped side by side
    pub worlds: u32,
    /// the world this scoop ran in (0-based)
    pub world: u32,
}

impl ScoopSummary {
    /// The optimised trajectory's insertion depth l (m), if this is one.
    pub fn insertion_depth_m(&self) -> Option<f64> {
        self.trajectory.optimised.map(|o| o.geometry.l_m)
    }
}

/// A number a summary holds, and the name its file gives it (the column of
/// a table of runs, the key of a mean in `report.json`).
#[derive(Clone, Copy)]
pub struct Measure {
    pub key: &'static str,
    pub of: fn(&ScoopSummary) -> f64,
}

/// The measures of a scoop by name.
pub mod measure {
    use super::Measure;

    pub const V_W: Measure = Measure {
        key: "V_w_m3",
        of: |s| s.v_w_m3,
    };
    pub const ZETA: Measure = Measure {
        key: "full_bucket_rate",
        of: |s| s.full_bucket_rate,
    };
    pub const T_W: Measure = Measure {
        key: "t_w_s",
        of: |s| s.t_w_s,
    };
    pub const F_MAX: Measure = Measure {
        key: "f_max_N",
        of: |s| s.f_max_n,
    };
    pub const ZETA_PER_S: Measure = Measure {
        key: "full_bucket_rate_per_s",
        of: |s| s.full_bucket_rate_per_s,
    };
    pub const ENERGY: Measure = Measure {
        key: "energy_J",
        of: |s| s.energy_j,
    };
    pub const ENERGY_PARTICLES: Measure = Measure {
        key: "energy_particles_J",
        of: |s| s.energy_particles_j,
    };
    pub const ENERGY_WEIGHT: Measure = Measure {
        key: "energy_weight_J",
        of: |s| s.energy_weight_j,
    };
    /// The fill by the particles' own volume (EDEM's reading of V_w).
    pub const ZETA_SOLID: Measure = Measure {
        key: "full_bucket_rate_solid",
        of: |s| s.full_bucket_rate_solid,
    };
    /// The fill by bulk volume below the strike line only (no heap).
    pub const ZETA_STRUCK: Measure = Measure {
        key: "full_bucket_rate_struck",
        of: |s| s.full_bucket_rate_struck,
    };
    /// The peak of the resistance's 0.01 s means (EDEM Analyst's reading).
    pub const F_MAX_SAMPLED: Measure = Measure {
        key: "f_max_sampled_N",
        of: |s| s.f_max_sampled_n.unwrap_or(f64::NAN),
    };
    /// The paper's energy: resistance along the lip's path plus the work
    /// against the bucket's weight.
    pub const ENERGY_PAPER: Measure = Measure {
        key: "energy_paper_J",
        of: |s| s.energy_paper_j,
    };
    pub const WALL: Measure = Measure {
        key: "wall_s",
        of: |s| s.wall_s,
    };
    /// What a sweep's groups average over their replicas, in the files' order.
    pub const GROUPED: [Measure; 8] = [
        V_W,
        ZETA,
        T_W,
        F_MAX,
        ZETA_PER_S,
        ENERGY,
        ENERGY_PARTICLES,
        ENERGY_WEIGHT,
    ];
}

/// The pile a preview planned its path on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PreviewPile {
    pub checkpoint: String,
    pub scene: String,
    pub particles: usize,
    pub geometry: PileGeometry,
    pub geometry_measured: bool,
    pub formation: Formation,
}

/// Where a preview put the bucket's mid-plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PreviewBucket {
    pub mid_plane_y_m: f64,
}

/// `path.json`: the path a scoop scene would drive, planned on its pile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathPreview {
    pub scene: String,
    pub scene_file: String,
    pub scene_hash: String,
    pub method: String,
    pub trajectory: TrajectoryReport,
    pub start_lip_m: [f64; 2],
    pub start_gap_m: f64,
    pub plough_area_m2: f64,
    pub plough: Plough,
    pub speeds: Speeds,
    pub hold_s: f64,
    pub bucket_top_speed_m_s: f64,
    pub bucket: PreviewBucket,
    pub pile: PreviewPile,
    /// the drawing, beside this file
    pub preview: String,
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A summary of made-up numbers, for tests of what reads summaries.
    pub(crate) fn example(method: &str) -> ScoopSummary {
        let pile = PileGeometry::default();
        let speeds = Speeds::default();
        ScoopSummary {
            scene: method.into(),
            scene_file: format!("scenes/{method}.json"),
            scene_hash: "0123456789abcdef".into(),
            method: method.into(),
            adapter: "test adapter".into(),
            particles: 1000,
            dt_s: 2e-5,
            steps: 1000,
            wall_s: 1.0,
            v_w_m3: 2e-4,
            v_w_solid_m3: 1.2e-4,
            m_w_kg: 0.5,
            held_particles: 300,
            held_in_heap_particles: 10,
            capacity_m3: 5.38e-4,
            bulk_density_kg_m3: 2500.0,
            bulk_density_measured: true,
            full_bucket_rate: 0.37,
            t_w_s: 2.5,
            full_bucket_rate_per_s: 0.148,
            f_max_n: 18.0,
            f_max_at_s: 1.0,
            force_max_n: 20.0,
            energy_j: 2.0,
            energy_particles_j: 1.5,
            energy_weight_j: 0.5,
            trajectory_s: 3.0,
            hold_s: 0.4,
            pile: ScoopPile {
                checkpoint: "out/pile/pile.ckpt".into(),
                scene: "scenes/pile.json".into(),
                geometry: pile,
                geometry_measured: true,
                formation: Formation::reused(),
            },
            speeds,
            start_lip_m: [0.1, 0.01],
            start_gap_m: 0.02,
            bucket: BucketRecord {
                mass_kg: 1.0,
                hinge_m: [0.1, 0.0, 0.1],
                centre_of_mass_m: [0.05, 0.0, 0.05],
                material: "steel".into(),
                mid_plane_y_m: 0.0,
            },
            trajectory: TrajectoryReport {
                method: method.into(),
                duration_s: 3.0,
                bottom_length_m: 0.1,
                pile,
                speeds,
                phases: Vec::new(),
                keyframes: Vec::new(),
                optimised: None,
            },
            snapshots: vec!["snapshots/00_start.png".into()],
            paper_table3: None,
            plough_area_m2: 0.0,
            plough: Plough {
                area_m2: 0.0,
                by_phase_m2: Vec::new(),
                worst_phase: None,
                cell_m: 1e-3,
                samples: 10,
            },
            f_max_sampled_n: Some(17.0),
            f_max_sampled_at_s: Some(1.0),
            f_max_sample_interval_s: 0.01,
            energy_paper_j: 2.1,
            energy_path_j: 1.6,
            v_w_struck_m3: 1.9e-4,
            full_bucket_rate_struck: 0.35,
            full_bucket_rate_solid: 0.22,
            particle_diameter_m: Some(0.012),
            bucket_width_m: Some(0.103),
            animation: None,
            side_by_side: None,
        }
    }

    /// [`example`] of the optimised trajectory at insertion depth `l` (m).
    pub(crate) fn at_depth(mut s: ScoopSummary, l: f64) -> ScoopSummary {
        let g = crate::trajectory::optimised_geometry(l, 36.9f64.to_radians(), 5.38e-4, 0.064, 0.5)
            .expect("a depth the paper's bucket can take");
        s.trajectory.optimised = Some(crate::trajectory::OptimisedRecord {
            geometry: g,
            constraint_h_max_ok: true,
            constraint_l_sin_beta_eq_h_cos_beta_residual_m: 0.0,
        });
        s
    }

    #[test]
    fn a_summary_reads_back_as_written_and_null_reads_as_nan() {
        let mut s = example("one_step");
        s.paper_table3 = Some(PaperRow::from_table3([1.93e-4, 0.3593, 2.5, 18.82, 0.1437]));
        let text = serde_json::to_string(&s).unwrap();
        assert!(text.contains("\"V_w_m3\"") && text.contains("\"f_max_N\""));
        let back: ScoopSummary = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
        let deep = at_depth(s.clone(), 0.06);
        assert_eq!(deep.insertion_depth_m(), Some(0.06));
        let text = serde_json::to_string(&deep).unwrap();
        assert_eq!(serde_json::from_str::<ScoopSummary>(&text).unwrap(), deep);
        // no working time: zeta / t_w is infinite, written as null
        s.t_w_s = 0.0;
        s.full_bucket_rate_per_s = s.full_bucket_rate / s.t_w_s;
        let value = serde_json::to_value(&s).unwrap();
        assert!(value["full_bucket_rate_per_s"].is_null());
        let back: ScoopSummary = serde_json::from_value(value).unwrap();
        assert!(back.full_bucket_rate_per_s.is_nan());
    }

    #[test]
    fn a_summary_missing_a_measure_is_refused_naming_it() {
        let mut value = serde_json::to_value(example("one_step")).unwrap();
        value.as_object_mut().unwrap().remove("f_max_N");
        let e = serde_json::from_value::<ScoopSummary>(value).unwrap_err();
        assert!(e.to_string().contains("f_max_N"), "{e}");
    }
}
