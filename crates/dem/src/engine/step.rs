//! The step encoder: the kernels of one step (and the neighbour-list
//! rebuild, dispatched indirectly as the GPU decides) in order, and their
//! timing by kernel.

use super::buffers::BufferId;
use super::world::*;
use crate::error::EngineError;
use crate::gpu::buffers::map_read;
use crate::gpu::types::*;

// Slots of the rebuild dispatch arguments.
pub(super) const SLOT_PARTICLES: usize = 0;

pub(super) const SLOT_CELLS: usize = 1;

pub(super) const SLOT_TRIANGLES: usize = 2;

/// One workgroup (wall_list).
pub(super) const SLOT_ONE: usize = 3;

pub(super) const SLOT_SCAN: usize = 4;

/// Where a step's dispatches go: into one long pass, or (profiling) each
/// kernel into its own pass with timestamps at its start and end.
pub(super) enum Passes<'p, 'e> {
    One(&'p mut wgpu::ComputePass<'e>),
    Timed {
        encoder: &'p mut wgpu::CommandEncoder,
        queries: &'p wgpu::QuerySet,
        labels: &'p mut Vec<&'static str>,
    },
}

impl Passes<'_, '_> {
    pub(super) fn run(&mut self, label: &'static str, f: impl FnOnce(&mut wgpu::ComputePass<'_>)) {
        match self {
            Passes::One(pass) => f(pass),
            Passes::Timed {
                encoder,
                queries,
                labels,
            } => {
                let i = 2 * labels.len() as u32;
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(label),
                    timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                        query_set: queries,
                        beginning_of_pass_write_index: Some(i),
                        end_of_pass_write_index: Some(i + 1),
                    }),
                });
                f(&mut pass);
                labels.push(label);
            }
        }
    }
}

impl World {
    pub(super) fn dispatch(&self, passes: &mut Passes, kernel: &'static str, groups: u32) {
        passes.run(kernel, |pass| {
            pass.set_pipeline(&self.kernels.get(kernel).pipeline);
            pass.set_bind_group(0, &self.bind_groups[kernel], &[]);
            let [x, y, z] = dispatch_dims(groups);
            pass.dispatch_workgroups(x, y, z);
        });
    }

    pub(super) fn dispatch_rebuild(&self, passes: &mut Passes, kernel: &'static str, slot: usize) {
        self.dispatch_indirect(passes, kernel, BufferId::RebuildArgs, 12 * slot as u64);
    }

    /// Dispatch `kernel` with the workgroup counts at `offset` in buffer `args`.
    pub(super) fn dispatch_indirect(
        &self,
        passes: &mut Passes,
        kernel: &'static str,
        args: BufferId,
        offset: u64,
    ) {
        passes.run(kernel, |pass| {
            pass.set_pipeline(&self.kernels.get(kernel).pipeline);
            pass.set_bind_group(0, &self.bind_groups[kernel], &[]);
            pass.dispatch_workgroups_indirect(&self.buffers[args], offset);
        });
    }

    /// The steps of a batch: each step's kernels, with the end of one step
    /// and the start of the next in one dispatch (`step_turn`) between them.
    pub(super) fn encode_steps(&self, pass: &mut Passes, steps: u32) {
        for s in 0..steps {
            self.encode_step(pass, s == 0);
        }
        if steps > 0 {
            self.dispatch(pass, "step_end", 1);
        }
    }

    /// One step, from its start (in `step_begin` for the batch's first step,
    /// else in `step_turn` after the previous step's end) to its last force
    /// and integration kernels; the step ends in the next dispatch.
    pub(super) fn encode_step(&self, pass: &mut Passes, first_in_batch: bool) {
        let p_groups = self.n_particles.div_ceil(WG);
        let has_tri = self.params.n_triangles > 0;
        let has_walls = has_tri || self.params.n_planes > 0;
        // the meshes placed and the rebuild decided, in one workgroup
        let begin = if first_in_batch {
            "step_begin"
        } else {
            "step_turn"
        };
        self.dispatch(pass, begin, 1);
        // The rebuild: every dispatch sized by step_begin (zero when not needed).
        self.dispatch_rebuild(pass, "grid_clear", SLOT_CELLS);
        self.dispatch_rebuild(pass, "grid_count", SLOT_PARTICLES);
        let args = &self.buffers[BufferId::RebuildArgs];
        pass.run("scan", |pass| {
            self.scan.encode(pass, &self.kernels, |pass, level| {
                pass.dispatch_workgroups_indirect(args, 12 * (SLOT_SCAN + level) as u64);
            })
        });
        self.dispatch_rebuild(pass, "grid_scatter", SLOT_PARTICLES);
        self.dispatch_rebuild(pass, "grid_cell_sort", SLOT_CELLS);
        self.dispatch_rebuild(pass, "reorder_gather", SLOT_PARTICLES);
        self.dispatch_rebuild(pass, "reorder_commit", SLOT_PARTICLES);
        self.dispatch_rebuild(pass, "neighbour_build", SLOT_PARTICLES);
        if has_tri {
            // the triangles into the grid's cells (shaders/shared/tri_bins.wgsl)
            self.dispatch_rebuild(pass, "tri_bin_clear", SLOT_CELLS);
            self.dispatch_rebuild(pass, "tri_bin_count", SLOT_TRIANGLES);
            self.dispatch_rebuild(pass, "tri_bin_scan", SLOT_ONE);
            self.dispatch_rebuild(pass, "tri_bin_scatter", SLOT_TRIANGLES);
            self.dispatch_rebuild(pass, "tri_bin_sort", SLOT_CELLS);
        }
        self.dispatch_rebuild(pass, "wall_candidates", SLOT_PARTICLES);
        if has_walls {
            self.dispatch_rebuild(pass, "wall_list", SLOT_ONE);
        }
        if has_tri {
            self.dispatch_rebuild(pass, "mesh_ref", SLOT_TRIANGLES);
        }
        self.dispatch(pass, "contact_forces", p_groups);
        if has_walls {
            // only the particles near a wall (wall_list's list)
            self.dispatch_indirect(pass, "wall_forces", BufferId::WallArgs, 0);
        }
        self.dispatch(pass, "integrate", p_groups);
        if self.n_clumps > 0 {
            self.dispatch(pass, "clump_step", self.n_clumps.div_ceil(WG));
        }
    }

    /// Time each kernel over `steps` steps (at most 32) with timestamp queries,
    /// one timed pass per kernel; returns (kernel, mean ms per step), in step
    /// order. The steps are real: the world advances. Needs an adapter with
    /// timestamp queries (lavapipe has them).
    pub fn profile(&mut self, steps: u32) -> Result<Vec<(String, f64)>, EngineError> {
        if !self
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
        {
            return Err(EngineError::Invalid(format!(
                "adapter '{}' has no timestamp queries",
                self.adapter
            )));
        }
        let steps = steps.clamp(1, 32);
        let per_step = 24u32;
        let count = 2 * per_step * steps;
        let queries = self.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("scoop.profile"),
            ty: wgpu::QueryType::Timestamp,
            count,
        });
        let resolve = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scoop.profile.resolve"),
            size: 8 * u64::from(count),
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scoop.profile.staging"),
            size: 8 * u64::from(count),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.upload_batch(steps, self.step);
        let mut labels = Vec::new();
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("scoop.profile"),
            });
        {
            let mut passes = Passes::Timed {
                encoder: &mut encoder,
                queries: &queries,
                labels: &mut labels,
            };
            self.encode_steps(&mut passes, steps);
        }
        let used = 2 * labels.len() as u32;
        encoder.resolve_query_set(&queries, 0..used, &resolve, 0);
        encoder.copy_buffer_to_buffer(&resolve, 0, &staging, 0, 8 * u64::from(used));
        self.queue.submit([encoder.finish()]);
        let ticks: Vec<u64> = map_read(&self.device, &staging, 8 * u64::from(used))?;
        self.step += u64::from(steps);
        let period_ms = f64::from(self.queue.get_timestamp_period()) * 1e-6;
        let mut out: Vec<(String, f64)> = Vec::new();
        for (k, label) in labels.iter().enumerate() {
            let ms =
                ticks[2 * k + 1].saturating_sub(ticks[2 * k]) as f64 * period_ms / f64::from(steps);
            match out.iter_mut().find(|(l, _)| l == label) {
                Some((_, total)) => *total += ms,
                None => out.push((label.to_string(), ms)),
            }
        }
        Ok(out)
    }
}
