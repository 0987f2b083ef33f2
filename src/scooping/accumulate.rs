//! What a scoop adds up step by step: the drive's energy, the wrench and
//! the resistance, their peaks; and the schedule's events.

use super::metrics::{self, BucketRates};
use crate::trajectory::Trajectory;
use glam::{DVec2, DVec3};

/// Per-step accumulation of the wrench, power and energy.
pub(crate) struct Accumulator {
    pub(crate) energy_particles: f64,
    pub(crate) energy_weight: f64,
    /// over the current output interval
    pub(crate) steps: u64,
    pub(crate) force: DVec3,
    pub(crate) torque: DVec3,
    pub(crate) resistance: f64,
    pub(crate) resistance_peak: f64,
    pub(crate) power: f64,
    /// over the working time
    pub(crate) f_max: f64,
    pub(crate) f_max_at: f64,
    pub(crate) force_max: f64,
    /// direction of the lip's last motion
    pub(crate) direction: DVec3,
    /// the resistance's means over [`SAMPLE_INTERVAL_S`] windows, over the
    /// working time (the peak a post-processor of saved steps reads)
    pub(crate) sampled: metrics::WindowedPeak,
    /// the resistance integrated along the lip's path (J)
    pub(crate) energy_path: f64,
}

/// The interval of the saved steps EDEM Analyst reads forces from (s): the
/// paper's f_max is read this way, so `f_max_sampled_N` is the peak of the
/// resistance's means over windows this long.
pub const SAMPLE_INTERVAL_S: f64 = 0.01;

impl Default for Accumulator {
    fn default() -> Self {
        Self {
            energy_particles: 0.0,
            energy_weight: 0.0,
            steps: 0,
            force: DVec3::ZERO,
            torque: DVec3::ZERO,
            resistance: 0.0,
            resistance_peak: f64::MIN,
            power: 0.0,
            f_max: 0.0,
            f_max_at: 0.0,
            force_max: 0.0,
            direction: DVec3::ZERO,
            sampled: metrics::WindowedPeak::new(SAMPLE_INTERVAL_S),
            energy_path: 0.0,
        }
    }
}

/// When the bucket works: from the end of the approach to the end of the
/// path (s from the trajectory's start); the hold after it is not work.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WorkingTime {
    pub(crate) start_s: f64,
    pub(crate) end_s: f64,
}

impl WorkingTime {
    /// The working time of a path with these phases and duration.
    pub(crate) fn of(phases: &[(String, f64)], duration_s: f64) -> Self {
        let start_s = phases
            .iter()
            .find(|(p, _)| p != "approach")
            .map(|(_, t)| *t)
            .unwrap_or(0.0);
        Self {
            start_s,
            end_s: duration_s,
        }
    }

    /// t_w, the paper's working time.
    pub(crate) fn span_s(&self) -> f64 {
        self.end_s - self.start_s
    }

    pub(crate) fn contains(&self, tau: f64) -> bool {
        tau >= self.start_s && tau <= self.end_s
    }
}

impl Accumulator {
    /// One step's wrench `w` on the bucket moving at `r`, at `tau` s into
    /// the path: the drive's power on the particles and against the weight
    /// into energy, the resistance along the lip's motion into the
    /// interval's means and the run's peaks.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add_step(
        &mut self,
        w: &crate::engine::Wrench,
        r: &BucketRates,
        mass: f64,
        gravity: DVec3,
        dt: f64,
        tau: f64,
        working: &WorkingTime,
    ) {
        if r.lip_velocity.length() > 1e-9 {
            self.direction = r.lip_velocity.normalize();
        }
        let (p_particles, p_weight) = metrics::drive_power(w, r, mass, gravity);
        let res = metrics::resistance(w.force, self.direction);
        self.energy_particles += p_particles * dt;
        self.energy_weight += p_weight * dt;
        self.energy_path += res * r.lip_velocity.length() * dt;
        self.steps += 1;
        self.force += w.force;
        self.torque += w.torque;
        self.resistance += res;
        self.resistance_peak = self.resistance_peak.max(res);
        self.power += p_particles + p_weight;
        if working.contains(tau) {
            self.sampled.push(tau - working.start_s, res);
            if res > self.f_max {
                self.f_max = res;
                self.f_max_at = tau;
            }
            self.force_max = self.force_max.max(w.force.length());
        }
    }
}

impl Accumulator {
    pub(crate) fn take_interval(&mut self) -> (DVec3, DVec3, f64, f64, f64) {
        let n = self.steps.max(1) as f64;
        let out = (
            self.force / n,
            self.torque / n,
            self.resistance / n,
            if self.steps == 0 {
                0.0
            } else {
                self.resistance_peak
            },
            self.power / n,
        );
        self.steps = 0;
        self.force = DVec3::ZERO;
        self.torque = DVec3::ZERO;
        self.resistance = 0.0;
        self.resistance_peak = f64::MIN;
        self.power = 0.0;
        out
    }
}

impl Accumulator {
    /// Every field as f64 bit patterns, for a run's saved progress (JSON's
    /// decimal floats need not parse back to the same bits).
    pub(crate) fn to_bits(&self) -> Vec<u64> {
        let mut v = vec![
            self.energy_particles,
            self.energy_weight,
            self.resistance,
            self.resistance_peak,
            self.power,
            self.f_max,
            self.f_max_at,
            self.force_max,
        ];
        for a in [self.force, self.torque, self.direction] {
            v.extend(a.to_array());
        }
        let mut bits: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
        bits.push(self.steps);
        bits.push(self.energy_path.to_bits());
        bits.extend(self.sampled.to_bits());
        bits
    }

    pub(crate) fn from_bits(bits: &[u64]) -> Option<Self> {
        if bits.len() != 26 {
            return None;
        }
        let f = |i: usize| f64::from_bits(bits[i]);
        let v = |i: usize| DVec3::new(f(i), f(i + 1), f(i + 2));
        Some(Self {
            energy_particles: f(0),
            energy_weight: f(1),
            resistance: f(2),
            resistance_peak: f(3),
            power: f(4),
            f_max: f(5),
            f_max_at: f(6),
            force_max: f(7),
            force: v(8),
            torque: v(11),
            direction: v(14),
            steps: bits[17],
            energy_path: f(18),
            sampled: metrics::WindowedPeak::from_bits(&bits[19..26])?,
        })
    }
}

/// What happens at one step offset of the schedule.
#[derive(Default, Clone)]
pub(crate) struct Event {
    pub(crate) output: bool,
    /// snapshot file stem, e.g. "02_insert"
    pub(crate) snapshot: Option<String>,
    /// the animation's frame taken here (always at an output)
    pub(crate) animation_frame: Option<u64>,
}

pub(crate) fn rates(traj: &Trajectory, tau: f64, hinge: DVec2, com: DVec2) -> BucketRates {
    if !(tau >= 0.0 && tau < traj.duration_s()) {
        return BucketRates::default();
    }
    let v3 = |v: DVec2| DVec3::new(v.x, 0.0, v.y);
    BucketRates {
        hinge_velocity: v3(traj.point_velocity(hinge, tau)),
        com_velocity: v3(traj.point_velocity(com, tau)),
        lip_velocity: v3(traj.lip_velocity(tau)),
        angular_velocity: traj.angular_velocity3(tau),
    }
}

pub(crate) fn phase_at(phases: &[(String, f64)], tau: f64) -> &str {
    let mut name = "start";
    for (p, t0) in phases {
        if p != "end" && tau >= *t0 {
            name = p;
        }
    }
    if let Some((_, end)) = phases.last()
        && tau >= *end
    {
        name = "hold";
    }
    name
}
