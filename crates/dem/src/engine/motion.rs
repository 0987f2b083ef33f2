//! Prescribed motion of kinematic meshes (a "family with prescribed motion"
//! in DEM-Engine's words). The host evaluates it for every step of a batch
//! and uploads the poses once per batch.

use glam::{DQuat, DVec3};

/// Pose and velocities of a rigid body at one instant. The mesh's vertices
/// are given in its own frame; world = position + orientation * local.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidPose {
    pub position: DVec3,
    pub orientation: DQuat,
    pub velocity: DVec3,
    /// rad/s, world frame
    pub angular_velocity: DVec3,
}

impl RigidPose {
    pub const IDENTITY: Self = Self {
        position: DVec3::ZERO,
        orientation: DQuat::IDENTITY,
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::ZERO,
    };

    pub fn to_world(&self, local: DVec3) -> DVec3 {
        self.position + self.orientation * local
    }
}

/// A prescribed motion: the pose at any time.
pub trait MeshMotion: Send + Sync {
    fn pose_at(&self, t: f64) -> RigidPose;
}

/// A mesh that does not move.
pub struct Fixed(pub RigidPose);

impl MeshMotion for Fixed {
    fn pose_at(&self, _t: f64) -> RigidPose {
        self.0
    }
}

/// Constant velocity between `start` and `end` (at rest before and after).
pub struct Linear {
    pub origin: DVec3,
    pub velocity: DVec3,
    pub start: f64,
    pub end: f64,
}

impl MeshMotion for Linear {
    fn pose_at(&self, t: f64) -> RigidPose {
        let moving = t >= self.start && t < self.end;
        let elapsed = (t.min(self.end) - self.start).max(0.0);
        RigidPose {
            position: self.origin + self.velocity * elapsed,
            orientation: DQuat::IDENTITY,
            velocity: if moving { self.velocity } else { DVec3::ZERO },
            angular_velocity: DVec3::ZERO,
        }
    }
}

impl<F: Fn(f64) -> RigidPose + Send + Sync> MeshMotion for F {
    fn pose_at(&self, t: f64) -> RigidPose {
        self(t)
    }
}
