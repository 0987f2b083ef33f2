//! The scoop: the bucket as a kinematic mesh wall whose prescribed motion
//! is its trajectory ([`TrajectoryMotion`], [`bucket_wall`]), scoop scenes
//! ([`spec`]), the measures of a scoop ([`metrics`]) and the run that
//! writes them ([`run`]).

mod accumulate;
pub mod metrics;
pub mod page;
mod path;
mod pile_source;
pub mod plough;
mod preview;
mod progress;
pub mod run;
pub mod side_by_side;
pub mod spec;
pub mod summary;

pub use path::{PathCheck, bucket_pivots, bucket_top_speed, check_scoop_path, measure_pile};
pub use pile_source::{ensure_checkpoint, formation_dir, usable_checkpoint};
pub use preview::preview_scoop;
pub use progress::scoop_partial_path;
pub use run::{ScoopProgress, run_scoop};
pub use spec::{
    LoadedScoop, ScoopScene, derived_hash, is_scoop_scene, load_scoop_scene, parse_scoop_scene,
};

use crate::bucket::Bucket;
use crate::engine::{MeshMotion, MeshWall, RigidPose};
use crate::trajectory::Trajectory;
use glam::{DQuat, DVec3};

/// The bucket frame's pose over time: origin at the lip, rotation `-theta`
/// about +y (the trajectory's and the bucket's common convention), on the
/// section plane y = `y_mid`. The trajectory's time 0 is world time `t0`;
/// before and after it the bucket rests at its first and last pose.
pub struct TrajectoryMotion {
    pub trajectory: Trajectory,
    pub t0: f64,
    pub y_mid: f64,
}

impl MeshMotion for TrajectoryMotion {
    fn pose_at(&self, t: f64) -> RigidPose {
        let tau = t - self.t0;
        let moving = tau >= 0.0 && tau < self.trajectory.duration_s();
        let tau = tau.clamp(0.0, self.trajectory.duration_s());
        let lip = self.trajectory.lip(tau);
        let (v, w) = if moving {
            let v = self.trajectory.lip_velocity(tau);
            (
                DVec3::new(v.x, 0.0, v.y),
                self.trajectory.angular_velocity3(tau),
            )
        } else {
            (DVec3::ZERO, DVec3::ZERO)
        };
        RigidPose {
            position: DVec3::new(lip.x, self.y_mid, lip.y),
            orientation: DQuat::from_rotation_y(-self.trajectory.angle(tau)),
            velocity: v,
            angular_velocity: w,
        }
    }
}

/// The bucket as an engine mesh wall of `material`, moving along `motion`,
/// with its torque reported about the hinge. The bucket frame's y is centred
/// on its mid-plane, so the mesh is placed on y = `motion.y_mid`.
pub fn bucket_wall(bucket: &Bucket, material: u32, motion: TrajectoryMotion) -> MeshWall {
    MeshWall {
        name: "bucket".into(),
        material,
        vertices: bucket.vertices.clone(),
        triangles: bucket.triangles.clone(),
        torque_reference: bucket.hinge,
        motion: Box::new(motion),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bucket::BucketSpec;
    use crate::trajectory::{PileGeometry, Speeds, TrajectorySpec};
    use glam::DVec2;

    #[test]
    fn the_mesh_follows_the_trajectory_and_the_bucket_frame() {
        let bucket = Bucket::new(BucketSpec::default()).unwrap();
        let spec: TrajectorySpec =
            serde_json::from_str(r#"{"method": "optimised", "l_m": 0.06}"#).unwrap();
        let pile = PileGeometry::default();
        let speeds = Speeds::equal(0.1, bucket.spec.bottom_length_m, 0.05);
        let traj = Trajectory::build(
            &spec,
            &pile,
            &speeds,
            DVec2::new(-0.05, 0.0),
            bucket.spec.bottom_length_m,
        )
        .unwrap();
        let duration = traj.duration_s();
        let motion = TrajectoryMotion {
            trajectory: traj,
            t0: 1.0,
            y_mid: 0.08,
        };
        for tau in [0.0, 0.3 * duration, 0.7 * duration, duration] {
            let t = 1.0 + tau;
            let pose = motion.pose_at(t);
            let lip = motion.trajectory.lip(tau);
            let angle = motion.trajectory.angle(tau);
            for &v in bucket.vertices.iter().take(6) {
                let by_engine = pose.to_world(v);
                let by_bucket = Bucket::to_world(v, DVec3::new(lip.x, 0.08, lip.y), angle);
                assert!(
                    by_engine.distance(by_bucket) < 1e-12,
                    "t {t}: {by_engine} vs {by_bucket}"
                );
            }
            // the rigid-body velocity of the hinge matches the trajectory's
            if tau > 0.0 && tau < duration {
                let h = bucket.hinge;
                let v_engine = pose.velocity + pose.angular_velocity.cross(pose.orientation * h);
                let v_traj = motion.trajectory.point_velocity(DVec2::new(h.x, h.z), tau);
                assert!((v_engine - DVec3::new(v_traj.x, 0.0, v_traj.y)).length() < 1e-9);
            }
        }
        // at rest before the start
        assert_eq!(motion.pose_at(0.5).velocity, DVec3::ZERO);
    }
}
