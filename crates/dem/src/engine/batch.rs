//! Many steps to one submission: the host uploads every step's mesh poses
//! for a batch, and reads back once per batch (the control block and every
//! step's mesh wrenches), with two staging buffers in turn.

use super::buffers::BufferId;
use super::diagnosis::{Diagnosis, Failure};
use super::motion::RigidPose;
use super::{step::*, world::*};
use crate::error::EngineError;
use crate::gpu::buffers::map_read_after;
use crate::gpu::types::*;
use glam::DVec3;

/// Most steps encoded in one submission.
pub const MAX_BATCH: u32 = 256;

/// Force and torque (about the mesh's reference point) exerted by the particles on a mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    pub force: DVec3,
    pub torque: DVec3,
}

/// Whether `World::advance` keeps one batch in flight while it encodes the
/// next and reads the one before back: on a GPU, so that the host's
/// encoding and readback hide behind the adapter's work (not measured yet:
/// no GPU has been lent); not on a CPU adapter, whose device is the host's
/// own cores: on lavapipe (2 cores) the optimised scoop took 127 s
/// overlapped against 114 s in turn with the driver's two worker threads,
/// and 124 against 120 s on its single queue thread (`LP_NUM_THREADS=0`).
/// `SCOOP_OVERLAP_BATCHES=1` or `0` overrides; the results are the same
/// bit for bit either way.
pub fn overlap_batches(info: &wgpu::AdapterInfo) -> bool {
    let default = info.device_type != wgpu::DeviceType::Cpu;
    match std::env::var("SCOOP_OVERLAP_BATCHES")
        .as_deref()
        .map(str::trim)
    {
        Err(_) => default,
        Ok("1") => true,
        Ok("0") => false,
        Ok(other) => {
            log::warn!(
                "SCOOP_OVERLAP_BATCHES={other:?} is neither 0 nor 1: batches {} on this adapter",
                if default { "overlap" } else { "run in turn" }
            );
            default
        }
    }
}

/// A batch submitted and not yet read back.
pub(super) struct InFlight {
    pub(super) batch: u32,
    /// Which of the two staging buffers its readback goes to.
    pub(super) slot: usize,
    pub(super) submission: wgpu::SubmissionIndex,
}

/// What one call to `advance` did: every step's wrench on every mesh.
#[derive(Clone, Debug, Default)]
pub struct Advance {
    pub steps: u64,
    pub t_start: f64,
    /// Each world's own step count at the start (side by side, a world
    /// started again part way keeps a clock of its own:
    /// [`World::world_steps`]).
    pub world_start_steps: Vec<u64>,
    pub dt: f64,
    /// wrenches[mesh][step]
    pub wrenches: Vec<Vec<Wrench>>,
}

impl Advance {
    /// The wrench at the last step (the value at the output time).
    pub fn last(&self, mesh: usize) -> Wrench {
        self.wrenches[mesh].last().copied().unwrap_or_default()
    }

    /// The mean over all steps (the interval average: keeps the work).
    pub fn mean(&self, mesh: usize) -> Wrench {
        let w = &self.wrenches[mesh];
        if w.is_empty() {
            return Wrench::default();
        }
        let n = w.len() as f64;
        Wrench {
            force: w.iter().map(|x| x.force).sum::<DVec3>() / n,
            torque: w.iter().map(|x| x.torque).sum::<DVec3>() / n,
        }
    }

    /// The largest force magnitude over the steps (keeps the peak).
    pub fn peak_force(&self, mesh: usize) -> f64 {
        self.wrenches[mesh]
            .iter()
            .map(|w| w.force.length())
            .fold(0.0, f64::max)
    }
}

/// The steps one call to [`World::advance`] should cover at most: it keeps
/// every step's wrench on every mesh (48 bytes each), so longer stretches are
/// advanced in pieces of this size (3 MiB a mesh).
pub const MAX_ADVANCE_STEPS: u64 = 1 << 16;

impl World {
    /// Advance `steps` time steps, in batches of at most MAX_BATCH steps per
    /// submission. Stops with a diagnosis if the run diverges.
    pub fn advance(&mut self, steps: u64) -> Result<Advance, EngineError> {
        let mut out = Advance {
            steps: 0,
            t_start: self.time(),
            world_start_steps: (0..self.worlds as usize)
                .map(|w| self.world_steps(w))
                .collect(),
            dt: self.dt,
            wrenches: vec![
                Vec::with_capacity(steps.min(MAX_ADVANCE_STEPS) as usize);
                self.meshes.len()
            ],
        };
        let mut left = steps;
        // With `overlap_batches`, the next batch is encoded and submitted
        // before the host waits for the one in flight, so the adapter is not
        // idle while the host encodes (16-29 us a step on lavapipe, as much
        // as a small scene's whole step on a GPU) and reads back. The GPU
        // work and its order are those of one batch after the other.
        let mut in_flight: Option<InFlight> = None;
        loop {
            if !self.overlap_batches
                && let Some(done) = in_flight.take()
            {
                self.finish_batch(done, &mut out)?;
            }
            let next = if left > 0 {
                let first = self.step + in_flight.as_ref().map_or(0, |f| u64::from(f.batch));
                self.release_due(first);
                // A batch ends where the next particles enter.
                let until_release = self
                    .releases
                    .iter()
                    .find(|(step, count)| *step > first && *count > self.params.n_particles)
                    .map_or(u64::MAX, |(step, _)| step - first);
                let batch = left.min(u64::from(MAX_BATCH)).min(until_release) as u32;
                left -= u64::from(batch);
                let slot = in_flight.as_ref().map_or(0, |f| 1 - f.slot);
                Some(self.submit_batch(batch, first, slot))
            } else {
                None
            };
            if let Some(done) = in_flight.take()
                && let Err(e) = self.finish_batch(done, &mut out)
            {
                // A divergence froze the state (the integrators stop on the
                // error flag), so the batch behind it changed nothing; a
                // list overflow does not freeze it, but ends the run (no
                // caller goes on from one). Let the batch drain before the
                // caller reads the world for its diagnosis.
                if next.is_some() {
                    let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
                }
                return Err(e);
            }
            match next {
                Some(f) => in_flight = Some(f),
                None => break,
            }
        }
        Ok(out)
    }

    /// Bring in the particles whose release step has come by step `at`:
    /// they already wait in the slots past the released ones (a rebuild only
    /// sorts released particles), so raising the count and forcing a list
    /// rebuild is all.
    pub(super) fn release_due(&mut self, at: u64) {
        let due = self
            .releases
            .iter()
            .take_while(|(step, _)| *step <= at)
            .map(|(_, count)| *count)
            .last()
            .unwrap_or(0);
        if due > self.params.n_particles {
            log::debug!(
                "step {at}: {} particles enter ({} in all)",
                due - self.params.n_particles,
                due
            );
            self.set_released(due);
        }
    }

    /// Rebuild the neighbour and wall lists at the next step, needed or not:
    /// for timing a rebuild. The lists' order, and so the last bits of the
    /// sums over them, may then differ from a run that was not asked.
    pub fn request_rebuild(&mut self) {
        self.write_every_control(std::mem::offset_of!(Control, force_rebuild), 1);
    }

    /// One field (at byte `offset`) of every world's control block.
    pub(super) fn write_every_control(&self, offset: usize, value: u32) {
        let size = std::mem::size_of::<Control>();
        for w in 0..self.worlds as usize {
            self.queue.write_buffer(
                &self.buffers[BufferId::Control],
                (w * size + offset) as u64,
                bytemuck::bytes_of(&value),
            );
        }
    }

    /// Set the number of released particles and rebuild the lists on the next step.
    pub(super) fn set_released(&mut self, count: u32) {
        self.params.n_particles = count;
        self.queue.write_buffer(
            &self.buffers[BufferId::Params],
            0,
            bytemuck::bytes_of(&self.params),
        );
        self.write_every_control(std::mem::offset_of!(Control, force_rebuild), 1);
    }

    /// Encode and submit `batch` steps from step `first_step`, their
    /// readback into staging buffer `slot`.
    pub(super) fn submit_batch(&mut self, batch: u32, first_step: u64, slot: usize) -> InFlight {
        let n_meshes = self.meshes.len();
        self.upload_batch(batch, first_step);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("scoop.batch"),
            });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("scoop.steps"),
                timestamp_writes: None,
            });
            let mut passes = Passes::One(&mut pass);
            self.encode_steps(&mut passes, batch);
        }
        let control_bytes = std::mem::size_of::<Control>() as u64 * u64::from(self.worlds);
        let series_bytes = 32 * u64::from(batch) * n_meshes as u64;
        let staging = &self.staging[slot];
        encoder.copy_buffer_to_buffer(
            &self.buffers[BufferId::Control],
            0,
            staging,
            0,
            control_bytes,
        );
        if series_bytes > 0 {
            encoder.copy_buffer_to_buffer(
                &self.buffers[BufferId::WrenchSeries],
                0,
                staging,
                control_bytes,
                series_bytes,
            );
        }
        let submission = self.queue.submit([encoder.finish()]);
        InFlight {
            batch,
            slot,
            submission,
        }
    }

    /// Wait for a submitted batch, read its control block and wrenches back
    /// into `out`, and move the world's clock on by it (or stop it at the
    /// failing step).
    pub(super) fn finish_batch(
        &mut self,
        done: InFlight,
        out: &mut Advance,
    ) -> Result<(), EngineError> {
        let InFlight {
            batch,
            slot,
            submission,
        } = done;
        let n_meshes = self.meshes.len();
        let control_bytes = std::mem::size_of::<Control>() as u64 * u64::from(self.worlds);
        let series_bytes = 32 * u64::from(batch) * n_meshes as u64;
        let raw: Vec<u32> = map_read_after(
            &self.device,
            &self.staging[slot],
            control_bytes + series_bytes,
            Some(submission),
        )?;
        let words = std::mem::size_of::<Control>() / 4;
        let controls: Vec<Control> = (0..self.worlds as usize)
            .map(|w| {
                bytemuck::pod_read_unaligned(bytemuck::cast_slice(&raw[w * words..(w + 1) * words]))
            })
            .collect();
        // Side by side, a world that failed is frozen (its particles stop,
        // it rebuilds no more) and reported; the others go on. Alone, or
        // once every world has failed, the failure ends the run.
        if self.worlds > 1 {
            for (w, c) in controls.iter().enumerate() {
                if c.error_code != 0
                    && self.world_failures[w].is_none()
                    && let EngineError::Diverged(d) = self.diagnose(c, w)
                {
                    log::warn!("world {w} of {} stopped: {d}", self.worlds);
                    self.world_failures[w] = Some(*d);
                }
            }
        }
        let all_failed = self.world_failures.iter().all(Option::is_some);
        let mut control = combined_control(&controls);
        if self.worlds > 1 && !all_failed {
            control.error_code = 0;
        }
        let series: &[f32] = bytemuck::cast_slice(&raw[self.worlds as usize * words..]);
        for s in 0..batch as usize {
            for (m, trace) in out.wrenches.iter_mut().enumerate() {
                let o = 8 * (s * n_meshes + m);
                let v = |k: usize| {
                    DVec3::new(
                        series[o + k] as f64,
                        series[o + k + 1] as f64,
                        series[o + k + 2] as f64,
                    )
                };
                trace.push(Wrench {
                    force: v(0),
                    torque: v(4),
                });
            }
        }
        let first_step = self.step;
        let previous_overflow = self.stats.contact_slot_overflow;
        let previous_mesh_overflow = self.stats.mesh_share_overflow;
        let previous_wall_overflow = self.stats.wall_slot_overflow;
        let (mesh_overflow, wall_overflow) = control.overflows();
        self.step += u64::from(batch);
        out.steps += u64::from(batch);
        self.stats = Stats {
            steps: self.step,
            rebuilds: control.rebuild_count,
            max_neighbours_seen: self
                .stats
                .max_neighbours_seen
                .max(control.max_neighbours_seen),
            max_wall_candidates_seen: self
                .stats
                .max_wall_candidates_seen
                .max(control.max_wall_candidates_seen),
            contact_slot_overflow: self
                .stats
                .contact_slot_overflow
                .max(control.contact_slot_overflow),
            mesh_share_overflow: self.stats.mesh_share_overflow.max(mesh_overflow),
            wall_slot_overflow: self.stats.wall_slot_overflow.max(wall_overflow),
        };
        if wall_overflow > previous_wall_overflow {
            log::warn!(
                "a particle touched {} walls at once; the {} beyond the first {WALL_SLOTS} were evaluated \
                 without tangential history (friction underestimated there): fewer planes, or a mesh \
                 without folds finer than a particle, keep contacts within the slots",
                wall_overflow,
                wall_overflow - WALL_SLOTS
            );
        }
        if mesh_overflow > previous_mesh_overflow {
            log::warn!(
                "a particle touched more than {MESH_SHARES} meshes at once ({} contacts beyond them): the \
                 forces and torques read back for the meshes miss its reaction on the others (its own \
                 motion is right); join meshes that meet at a corner into one mesh, or make fixed walls planes",
                mesh_overflow - MESH_SHARES
            );
        }
        if control.contact_slot_overflow > previous_overflow {
            log::warn!(
                "a particle held {} contacts at once; the {} beyond the first {CONTACT_SLOTS} were evaluated \
                 without tangential history (friction underestimated there): a size distribution this wide \
                 needs more contact slots than Scoop keeps",
                control.contact_slot_overflow,
                control.contact_slot_overflow - CONTACT_SLOTS
            );
        }
        if control.error_code != 0 {
            // The state froze at the failing step: the world's clock stops there too.
            self.step = (u64::from(control.error_step) + 1).clamp(first_step, self.step);
            return Err(self.diagnose(&control, 0));
        }
        if control.max_neighbours_seen > self.params.max_neighbours {
            return Err(EngineError::NeighbourOverflow {
                seen: control.max_neighbours_seen,
                capacity: self.params.max_neighbours,
            });
        }
        if control.max_wall_candidates_seen > self.wall_candidates {
            return Err(EngineError::WallCandidateOverflow {
                seen: control.max_wall_candidates_seen,
                capacity: self.wall_candidates,
            });
        }
        Ok(())
    }

    /// How world `w` of worlds side by side failed, if it did (it is then
    /// frozen at the failing step while the others go on).
    pub fn world_failure(&self, w: usize) -> Option<&Diagnosis> {
        self.world_failures.get(w).and_then(Option::as_ref)
    }

    /// What failed, in world `w` (`control` its block).
    pub(super) fn diagnose(&self, control: &Control, w: usize) -> EngineError {
        let failure = match control.error_code {
            ERR_NAN => Failure::NotFinite,
            ERR_ESCAPED => Failure::Escaped,
            ERR_WALL_TOUCH => Failure::WallContacts,
            ERR_TRI_BINS => Failure::TriangleBins,
            _ => Failure::Runaway,
        };
        let state = self.read_particles().ok();
        let p = state
            .as_ref()
            .and_then(|s| s.get(control.error_particle as usize).copied());
        let step = u64::from(control.error_step);
        EngineError::Diverged(Box::new(Diagnosis {
            failure,
            particle: control.error_particle,
            step,
            time_s: step as f64 * self.dt,
            position: p.map(|p| p.position).unwrap_or(DVec3::NAN),
            velocity: p.map(|p| p.velocity).unwrap_or(DVec3::NAN),
            radius: p.map(|p| p.radius).unwrap_or(f64::NAN),
            dt_s: self.dt,
            runaway_speed: self.runaway_speeds[w],
        }))
    }

    /// Upload every step's mesh poses for the `batch` steps from step
    /// `first_step`, and restart the batch's step counter.
    pub(super) fn upload_batch(&self, batch: u32, first_step: u64) {
        let n_meshes = self.meshes.len();
        if n_meshes > 0 {
            let mut poses = Vec::with_capacity(batch as usize * n_meshes);
            let per_world = n_meshes / self.worlds as usize;
            for s in 0..batch {
                for (k, m) in self.meshes.iter().enumerate() {
                    // each mesh moves on its own world's clock
                    let own = (first_step + u64::from(s))
                        .wrapping_add_signed(self.world_origin[k / per_world]);
                    let p: RigidPose = m.motion.pose_at(own as f64 * self.dt);
                    let q = p.orientation.normalize();
                    poses.push(MeshPose {
                        position: f4(p.position, 0.0),
                        orientation: [q.x as f32, q.y as f32, q.z as f32, q.w as f32],
                        velocity: f4(p.velocity, 0.0),
                        angular_velocity: f4(p.angular_velocity, 0.0),
                        torque_reference: f4(p.to_world(m.torque_reference), 0.0),
                    });
                }
            }
            self.queue.write_buffer(
                &self.buffers[BufferId::MeshPose],
                0,
                bytemuck::cast_slice(&poses),
            );
        }
        // step_in_batch is the first field of the control block
        self.write_every_control(0, 0);
    }
}

/// The worlds' control blocks as one: the counters at their largest, the
/// overflow bits together, and the first world's error that stopped (a
/// world alone: its own block).
fn combined_control(controls: &[Control]) -> Control {
    let mut c = controls[0];
    for o in &controls[1..] {
        c.rebuild_count = c.rebuild_count.max(o.rebuild_count);
        c.max_neighbours_seen = c.max_neighbours_seen.max(o.max_neighbours_seen);
        c.max_wall_candidates_seen = c.max_wall_candidates_seen.max(o.max_wall_candidates_seen);
        c.contact_slot_overflow = c.contact_slot_overflow.max(o.contact_slot_overflow);
        c.wall_overflow_bits |= o.wall_overflow_bits;
        if c.error_code == 0 && o.error_code != 0 {
            c.error_code = o.error_code;
            c.error_particle = o.error_particle;
            c.error_step = o.error_step;
        }
    }
    c
}
