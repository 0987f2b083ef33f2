//! What went wrong when a run diverges, in terms a user can act on.

use glam::DVec3;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    NotFinite,
    Escaped,
    Runaway,
    /// touched more mesh triangles at once than one mask holds
    WallContacts,
    /// the meshes' triangles filled more grid-bin entries than were bounded
    TriangleBins,
}

#[derive(Clone, Debug)]
pub struct Diagnosis {
    pub failure: Failure,
    /// original index of the (lowest-numbered) offending particle
    pub particle: u32,
    /// step at which it was first seen
    pub step: u64,
    pub time_s: f64,
    pub position: DVec3,
    pub velocity: DVec3,
    pub radius: f64,
    pub dt_s: f64,
    pub runaway_speed: f64,
}

impl std::fmt::Display for Diagnosis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let what = match self.failure {
            Failure::NotFinite => "position or velocity became NaN/infinite",
            Failure::Escaped => "left the domain",
            Failure::Runaway => "exceeded the runaway speed",
            Failure::WallContacts => {
                "touched more distinct mesh contacts at once than 32 less the planes"
            }
            Failure::TriangleBins => "was near a mesh whose triangles overfilled the grid's bins",
        };
        let cause = match self.failure {
            Failure::NotFinite | Failure::Runaway => {
                "the time step is too large for the stiffest contact, or particles started deeply overlapping; \
                 lower time.rayleigh_fraction / time.dt_s, or check the particle placement"
            }
            Failure::Escaped => {
                "the domain is too small, a wall is missing, or an explosive overlap threw it out; enlarge the \
                 domain or add a wall"
            }
            Failure::WallContacts => {
                "a particle wedged among more non-coplanar mesh faces than the contact mask holds (a highly \
                 curved concave mesh, finer than the particle); smooth the mesh there or use fewer planes"
            }
            Failure::TriangleBins => {
                "a fault in the bound on the triangles' grid bins (it holds for rigid meshes of the sizes \
                 set up); please report it with the scene"
            }
        };
        write!(
            f,
            "simulation diverged at step {} (t = {:.6} s): particle {} {what} at ({:.4}, {:.4}, {:.4}) m with \
             velocity ({:.3}, {:.3}, {:.3}) m/s (radius {:.4} m, dt {:.3e} s, runaway speed {:.1} m/s). Likely \
             cause: {cause}",
            self.step,
            self.time_s,
            self.particle,
            self.position.x,
            self.position.y,
            self.position.z,
            self.velocity.x,
            self.velocity.y,
            self.velocity.z,
            self.radius,
            self.dt_s,
            self.runaway_speed
        )
    }
}
