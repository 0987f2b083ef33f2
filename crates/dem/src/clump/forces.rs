//! Component spheres in the world frame, and the gathering of their contact
//! forces into a clump force and torque.

use super::{ClumpBody, ClumpError, Result, RigidState};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Centres of the component spheres in the world frame.
pub fn component_positions_world(body: &ClumpBody, state: &RigidState) -> Vec<DVec3> {
    body.component_offsets_body_m
        .iter()
        .map(|p| state.body_to_world(*p))
        .collect()
}

/// A contact force on one component sphere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ComponentForce {
    /// Index of the component sphere in the template.
    pub component: usize,
    /// Point of application relative to that sphere's centre, world frame, m
    /// (e.g. `-radius * normal` for a contact with normal pointing out of the other body).
    pub contact_offset_world_m: DVec3,
    /// Force, world frame, N.
    pub force_world_n: DVec3,
}

/// Sum of component forces (N) and their torque about the centre of mass (N m),
/// world frame: F = sum F_i, tau = sum (c_i + delta_i - x) x F_i.
pub fn gather_component_forces(
    body: &ClumpBody,
    state: &RigidState,
    forces: &[ComponentForce],
) -> Result<(DVec3, DVec3)> {
    let count = body.component_offsets_body_m.len();
    let mut f = DVec3::ZERO;
    let mut tau = DVec3::ZERO;
    for (index, cf) in forces.iter().enumerate() {
        let Some(offset) = body.component_offsets_body_m.get(cf.component) else {
            return Err(ClumpError::BadComponent {
                name: body.name.clone(),
                index,
                component: cf.component,
                count,
            });
        };
        let lever = state.orientation * *offset + cf.contact_offset_world_m;
        f += cf.force_world_n;
        tau += lever.cross(cf.force_world_n);
    }
    Ok((f, tau))
}
