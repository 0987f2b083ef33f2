//! What a built trajectory records of itself in a scoop's `summary.json`
//! and a preview's `path.json` (the `trajectory` block), as the types that
//! write it and read it back.

use super::{OptimisedGeometry, PileGeometry, Speeds, Trajectory};
use serde::{Deserialize, Serialize};

/// One phase of a trajectory: its name and when it runs (s from the start).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseSpan {
    pub name: String,
    pub t_start_s: f64,
    pub t_end_s: f64,
}

/// A keyframe of the path: the lip and the bucket's angle where a phase ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KeyframeRecord {
    /// the phase that ends here ("start" for the first keyframe)
    pub phase: String,
    pub t_s: f64,
    pub lip_x_m: f64,
    pub lip_z_m: f64,
    pub angle_deg: f64,
}

/// The optimised method's geometry and how well it meets its constraints.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OptimisedRecord {
    #[serde(flatten)]
    pub geometry: OptimisedGeometry,
    /// `h + L sin(beta) <= H_max`
    pub constraint_h_max_ok: bool,
    /// `l sin(beta) - h cos(beta)`: zero when phase 3 lifts the lip back
    /// onto the slope
    pub constraint_l_sin_beta_eq_h_cos_beta_residual_m: f64,
}

/// The `trajectory` block: method, duration, phases, keyframes, the pile
/// and speeds it was built for, and for the optimised method its geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryReport {
    pub method: String,
    pub duration_s: f64,
    pub bottom_length_m: f64,
    pub pile: PileGeometry,
    pub speeds: Speeds,
    pub phases: Vec<PhaseSpan>,
    pub keyframes: Vec<KeyframeRecord>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimised: Option<OptimisedRecord>,
}

impl Trajectory {
    /// The trajectory's record of itself.
    pub fn report(&self) -> TrajectoryReport {
        TrajectoryReport {
            method: self.method.to_string(),
            duration_s: self.duration_s(),
            bottom_length_m: self.bottom_length_m,
            pile: self.pile,
            speeds: self.speeds,
            phases: self
                .segments
                .iter()
                .map(|s| PhaseSpan {
                    name: s.name.clone(),
                    t_start_s: s.t0,
                    t_end_s: s.t1(),
                })
                .collect(),
            keyframes: self
                .keyframes
                .iter()
                .map(|k| KeyframeRecord {
                    phase: k.phase.clone(),
                    t_s: k.t_s,
                    lip_x_m: k.lip.x,
                    lip_z_m: k.lip.y,
                    angle_deg: k.angle_rad.to_degrees(),
                })
                .collect(),
            optimised: self.optimised.map(|g| OptimisedRecord {
                geometry: g,
                constraint_h_max_ok: g.top_height_m <= g.h_max_m * (1.0 + 1e-12),
                constraint_l_sin_beta_eq_h_cos_beta_residual_m: g.l_m
                    * g.beta_deg.to_radians().sin()
                    - g.h_m * g.beta_deg.to_radians().cos(),
            }),
        }
    }
}
