//! One world's complete state among worlds side by side: saved as the world
//! alone would save it, and restored into any world's place, so that a
//! world stopped side by side goes on, bit for bit, alone or side by side.
//!
//! World `w` of K holds slots `w N .. (w + 1) N` of every per-particle
//! buffer and triangles `w T .. (w + 1) T`; what its buffers hold that
//! names a slot, an id or a triangle (ids, the slot map, neighbour-list
//! entries, pair partners, wall candidates, the wall list, wall-history
//! keys) is a world alone's plus `w N` or `w T`. A state alone is those
//! shares with the shifts taken off; the rest (the lists' order, the
//! rebuild state in the world's `Control`) is the world's own already.

use super::buffers::BufferId;
use super::state::{EngineState, STATE_BUFFERS, join_pair_history, split_pair_history};
use super::world::World;
use crate::error::EngineError;
use crate::gpu::buffers::{read_back, read_back_ranges};
use crate::gpu::types::{Control, SimParams, WorldStep};

/// A neighbour-list entry's partner slot (the rest are its contact flags).
const INDEX_MASK: u32 = 0x07ff_ffff;

/// How world `w`'s share of a buffer differs from the same buffer of the
/// world alone: by `slot` in what names a slot or an id, by `triangle` in
/// what names a triangle (wrapping: `World::save_world_state` adds their
/// negatives).
#[derive(Clone, Copy)]
pub(super) struct Shift {
    slot: u32,
    triangle: u32,
    n_planes: u32,
    history_width: usize,
}

impl Shift {
    fn back(self) -> Self {
        Self {
            slot: self.slot.wrapping_neg(),
            triangle: self.triangle.wrapping_neg(),
            ..self
        }
    }

    /// `bytes` of buffer `id` (one world's share, `rows` rows of it) with
    /// the shift applied to what names a slot, an id or a triangle.
    pub(super) fn apply(self, id: BufferId, bytes: &[u8], rows: usize) -> Vec<u8> {
        let mut words: Vec<u32> = bytemuck::pod_collect_to_vec(bytes);
        let row = words.len() / rows.max(1);
        let hw = self.history_width;
        match id {
            // the original id in a slot's x
            BufferId::Ident => words
                .iter_mut()
                .step_by(4)
                .for_each(|x| *x = x.wrapping_add(self.slot)),
            // id -> slot, and the wall list's slots
            BufferId::SlotOf | BufferId::WallParticles => words
                .iter_mut()
                .for_each(|x| *x = x.wrapping_add(self.slot)),
            // a row: its count, then partner slots with their contact flags
            BufferId::NbrList => {
                for r in words.chunks_exact_mut(row) {
                    let count = (r[0] as usize).min(row - 1);
                    for e in &mut r[1..=count] {
                        let partner = (*e & INDEX_MASK).wrapping_add(self.slot) & INDEX_MASK;
                        *e = partner | (*e & !INDEX_MASK);
                    }
                }
            }
            // a row: its count, then triangles
            BufferId::WallCand => {
                for r in words.chunks_exact_mut(row) {
                    let count = (r[0] as usize).min(row - 1);
                    for t in &mut r[1..=count] {
                        *t = t.wrapping_add(self.triangle);
                    }
                }
            }
            // the partner's id in the w of a contact slot's first vec4
            BufferId::ContactHist => words
                .iter_mut()
                .skip(3)
                .step_by(4 * hw)
                .for_each(|x| *x = x.wrapping_add(self.slot)),
            // a contact's key: a plane's index, or past them a triangle's
            BufferId::WallHist => words
                .iter_mut()
                .skip(3)
                .step_by(4 * hw)
                .filter(|k| **k > self.n_planes)
                .for_each(|k| *k = k.wrapping_add(self.triangle)),
            _ => {}
        }
        bytemuck::cast_slice(&words).to_vec()
    }
}

/// Where world `w`'s share of a buffer of `size` bytes lies, in bytes, and
/// how many rows (slots or triangles) it has; None for a buffer the worlds
/// share whole (a placeholder) or that the host forms anew. A buffer may be
/// longer than its rows by its padding to 16 bytes.
fn share(
    id: BufferId,
    size: usize,
    w: usize,
    worlds: usize,
    n: usize,
    t: usize,
) -> Option<(std::ops::Range<usize>, usize)> {
    let per_slot = |rows: usize| {
        let bytes = size / (worlds * rows) * rows;
        Some((w * bytes..(w + 1) * bytes, rows))
    };
    match id {
        BufferId::Control => {
            let c = std::mem::size_of::<Control>();
            Some((w * c..(w + 1) * c, 1))
        }
        BufferId::Pos
        | BufferId::Vel
        | BufferId::Omega
        | BufferId::Ident
        | BufferId::RefPos
        | BufferId::BodyOffset
        | BufferId::SlotOf
        | BufferId::SlotMask
        | BufferId::NbrList
        | BufferId::WallCand
        | BufferId::WallFlag
        | BufferId::WallParticles
        | BufferId::WallHist => per_slot(n),
        BufferId::TriWorld | BufferId::TriRef if t > 0 => per_slot(t),
        _ => None,
    }
}

impl World {
    /// What world `w`'s parameters are in a world alone: a K-th of the
    /// particles, cells, meshes and triangles, and its own runaway speed.
    fn world_params(&self, w: usize) -> SimParams {
        let k = self.worlds;
        let mut p = self.params;
        p.n_particles /= k;
        p.n_cells /= k;
        p.n_meshes /= k;
        p.n_triangles /= k;
        p.domain_max[3] = self.runaway_speeds[w] as f32;
        p
    }

    pub(super) fn world_shift(&self, w: usize) -> Shift {
        Shift {
            slot: w as u32 * self.particles_per_world(),
            triangle: w as u32 * (self.params.n_triangles / self.worlds),
            n_planes: self.params.n_planes,
            history_width: self.params.history_width as usize,
        }
    }

    fn check_world(&self, w: usize) -> Result<(), EngineError> {
        if w >= self.worlds as usize {
            return Err(EngineError::Invalid(format!(
                "world {w}: this engine has {} worlds side by side",
                self.worlds
            )));
        }
        if self.params.clumps[0] != 0 {
            return Err(EngineError::Invalid(
                "worlds side by side hold spheres only (for now)".into(),
            ));
        }
        Ok(())
    }

    /// World `w`'s complete state as the world alone would save it
    /// ([`World::save_state`] of a world built from its setup alone, at
    /// its own step): its share of every state buffer with ids, partners,
    /// list entries and triangle keys those of a world alone, its own
    /// step, its own parameters. Restored into a world alone
    /// ([`World::restore_state`]) or into any world's place side by side
    /// ([`World::restore_world_state`]), it goes on bit for bit as world
    /// `w` would have.
    pub fn save_world_state(&self, w: usize) -> Result<EngineState, EngineError> {
        self.check_world(w)?;
        let (worlds, n) = (self.worlds as usize, self.particles_per_world() as usize);
        let t = (self.params.n_triangles / self.worlds) as usize;
        let back = self.world_shift(w).back();
        // what to read: world w's share of each buffer (its pair-history
        // rows from each half where the table is split), all in one
        // submission
        let row = super::state::pair_history_bytes(1, self.params.history_width);
        let own = |bytes: u64| (w as u64 * n as u64 * bytes)..((w as u64 + 1) * n as u64 * bytes);
        let mut reads: Vec<(BufferId, std::ops::Range<u64>)> = Vec::new();
        if self.pair_history_split() {
            reads.push((BufferId::ContactHist, own(row / 2)));
            reads.push((BufferId::ContactHistHi, own(row / 2)));
        } else {
            reads.push((BufferId::ContactHist, own(row)));
        }
        for &id in STATE_BUFFERS {
            if matches!(
                id,
                BufferId::ContactHist | BufferId::ContactHistHi | BufferId::WallArgs
            ) {
                continue;
            }
            let size = self.buffers[id].size() as usize;
            let range = share(id, size, w, worlds, n, t).map_or(0..size, |(r, _)| r);
            reads.push((id, range.start as u64..range.end as u64));
        }
        let sources: Vec<_> = reads
            .iter()
            .map(|(id, r)| (&self.buffers[*id], r.clone()))
            .collect();
        let words = read_back_ranges(&self.device, &self.queue, &sources)?;
        let read: std::collections::HashMap<BufferId, Vec<u32>> =
            reads.iter().map(|(id, _)| *id).zip(words).collect();
        let bytes_of = |id: BufferId| -> &[u8] { bytemuck::cast_slice(&read[&id]) };
        let control: Control = bytemuck::pod_read_unaligned(bytes_of(BufferId::Control));
        let mut buffers = Vec::new();
        for &id in STATE_BUFFERS {
            let bytes: Vec<u8> = match id {
                BufferId::ContactHist => {
                    let table = if self.pair_history_split() {
                        join_pair_history(
                            bytes_of(BufferId::ContactHist),
                            bytes_of(BufferId::ContactHistHi),
                            (row / 2) as usize,
                        )
                    } else {
                        bytes_of(BufferId::ContactHist).to_vec()
                    };
                    back.apply(id, &table, n)
                }
                // the table is whole in contact_hist: a world alone takes
                // it so whichever way it keeps its own
                BufferId::ContactHistHi => vec![0; 16],
                BufferId::WallArgs => {
                    bytemuck::cast_slice(&wall_args(control.wall_group_count)).to_vec()
                }
                _ => {
                    let size = self.buffers[id].size() as usize;
                    match share(id, size, w, worlds, n, t) {
                        Some((_, rows)) => back.apply(id, bytes_of(id), rows),
                        None => bytes_of(id).to_vec(),
                    }
                }
            };
            buffers.push((id.name().to_string(), bytes));
        }
        Ok(EngineState {
            step: self.world_steps(w),
            dt: self.dt,
            params: self.world_params(w),
            buffers,
        })
    }

    /// Continue world `w` of worlds side by side from `state`, a complete
    /// state of a world alone of the same structure (saved alone, or by
    /// [`World::save_world_state`] from any world's place), while the
    /// others go on: its shares of the buffers written with the shifts of
    /// world `w`, its clock set to the state's step, its failure
    /// forgotten. Its meshes keep their motions and its runaway speed
    /// stays (set them for the scoop that takes the place). From here world
    /// `w` steps, bit for bit, as the world the state came from.
    pub fn restore_world_state(
        &mut self,
        w: usize,
        state: &EngineState,
    ) -> Result<(), EngineError> {
        self.check_world(w)?;
        let own = self.world_params(w);
        let as_here = SimParams {
            domain_max: [
                state.params.domain_max[0],
                state.params.domain_max[1],
                state.params.domain_max[2],
                own.domain_max[3],
            ],
            ..state.params
        };
        if as_here != own || state.dt.to_bits() != self.dt.to_bits() {
            return Err(super::state::state_misfit(
                state,
                (&format!("world {w}"), "a world here"),
                &own,
                self.dt,
            ));
        }
        let (worlds, n) = (self.worlds as usize, self.particles_per_world() as usize);
        let t = (self.params.n_triangles / self.worlds) as usize;
        let shift = self.world_shift(w);
        let saved = |id: BufferId| {
            state.saved(id).ok_or_else(|| {
                EngineError::Invalid(format!("the saved state lacks buffer '{}'", id.name()))
            })
        };
        for &id in STATE_BUFFERS {
            match id {
                BufferId::ContactHist => self.write_world_pair_history(w, state, shift)?,
                BufferId::ContactHistHi | BufferId::WallArgs => {}
                _ => {
                    let size = self.buffers[id].size() as usize;
                    let Some((range, rows)) = share(id, size, w, worlds, n, t) else {
                        continue;
                    };
                    let bytes = saved(id)?;
                    if !super::state::fits_padded(range.len(), bytes.len()) {
                        return Err(EngineError::Invalid(format!(
                            "saved buffer '{}' has {} bytes, a world's share here {}",
                            id.name(),
                            bytes.len(),
                            range.len()
                        )));
                    }
                    let bytes = shift.apply(id, &bytes[..range.len()], rows);
                    self.queue
                        .write_buffer(&self.buffers[id], range.start as u64, &bytes);
                }
            }
        }
        self.world_origin[w] = state.step as i64 - self.step as i64;
        self.world_failures[w] = None;
        self.place_wall_groups()
    }

    /// The pair histories of `state` into world `w`'s rows, whichever way
    /// the state and this engine keep their tables.
    pub(super) fn write_world_pair_history(
        &self,
        w: usize,
        state: &EngineState,
        shift: Shift,
    ) -> Result<(), EngineError> {
        let n = self.particles_per_world() as usize;
        let row = super::state::pair_history_bytes(1, self.params.history_width) as usize;
        let lo = state.saved(BufferId::ContactHist).ok_or_else(|| {
            EngineError::Invalid("the saved state lacks buffer 'contact_hist'".into())
        })?;
        let table = match state.saved(BufferId::ContactHistHi) {
            Some(hi) if hi.len() == lo.len() && lo.len() == n * row / 2 => {
                join_pair_history(lo, hi, row / 2)
            }
            _ => lo.to_vec(),
        };
        if table.len() != n * row {
            return Err(EngineError::Invalid(format!(
                "the saved pair histories have {} bytes, a world's here {}",
                table.len(),
                n * row
            )));
        }
        let table = shift.apply(BufferId::ContactHist, &table, n);
        if self.pair_history_split() {
            let (lo, hi) = split_pair_history(&table, row / 2);
            let half = (n * row / 2) as u64;
            self.queue
                .write_buffer(&self.buffers[BufferId::ContactHist], w as u64 * half, &lo);
            self.queue
                .write_buffer(&self.buffers[BufferId::ContactHistHi], w as u64 * half, &hi);
        } else {
            self.queue.write_buffer(
                &self.buffers[BufferId::ContactHist],
                (w * n * row) as u64,
                &table,
            );
        }
        Ok(())
    }

    /// Each world's first workgroup of `wall_forces` and the dispatch over
    /// all of them, from the worlds' wall lists as they now stand: what
    /// `wall_list` writes at a list build, for a world put in place
    /// without one.
    fn place_wall_groups(&mut self) -> Result<(), EngineError> {
        let controls: Vec<Control> = read_back(
            &self.device,
            &self.queue,
            &self.buffers[BufferId::Control],
            self.worlds as usize,
        )?;
        let size = std::mem::size_of::<WorldStep>();
        let mut before = 0u32;
        for (w, c) in controls.iter().enumerate() {
            self.queue.write_buffer(
                &self.buffers[BufferId::WorldSteps],
                (w * size + std::mem::offset_of!(WorldStep, wall_group_start)) as u64,
                bytemuck::bytes_of(&before),
            );
            before += c.wall_group_count;
        }
        self.queue.write_buffer(
            &self.buffers[BufferId::WallArgs],
            0,
            bytemuck::cast_slice(&wall_args(before)),
        );
        self.queue.submit([]);
        Ok(())
    }
}

/// `wall_forces`' indirect dispatch over `groups` workgroups, as
/// `wall_list` forms it (2-D past 65,535).
fn wall_args(groups: u32) -> [u32; 4] {
    let x = groups.min(65_535);
    [
        x,
        if groups > 0 {
            groups.div_ceil(x.max(1))
        } else {
            0
        },
        u32::from(groups > 0),
        0,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shifts taken off and put back give the bytes again, and touch
    /// only what names a slot, an id or a triangle.
    #[test]
    fn a_shift_and_its_inverse_leave_a_share_as_it_was() {
        let shift = Shift {
            slot: 216,
            triangle: 12,
            n_planes: 4,
            history_width: 1,
        };
        // a neighbour row of 4 words: 2 partners, one in contact in slot 3
        let nbr: Vec<u32> = vec![2, 220, 0x8000_0000 | (3 << 27) | 300, 999];
        let bytes: Vec<u8> = bytemuck::cast_slice(&nbr).to_vec();
        let alone = shift.back().apply(BufferId::NbrList, &bytes, 1);
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(&alone);
        assert_eq!(words, vec![2, 4, 0x8000_0000 | (3 << 27) | 84, 999]);
        assert_eq!(shift.apply(BufferId::NbrList, &alone, 1), bytes);
        // wall-history keys: a plane's stays, a triangle's moves
        let hist: Vec<u32> = vec![0, 0, 0, 3, 0, 0, 0, 4 + 12 + 2];
        let bytes: Vec<u8> = bytemuck::cast_slice(&hist).to_vec();
        let alone: Vec<u32> =
            bytemuck::pod_collect_to_vec(&shift.back().apply(BufferId::WallHist, &bytes, 1));
        assert_eq!(alone, vec![0, 0, 0, 3, 0, 0, 0, 4 + 2]);
        let ident: Vec<u32> = vec![216 + 5, 1, 2, 3];
        let alone: Vec<u32> = bytemuck::pod_collect_to_vec(&shift.back().apply(
            BufferId::Ident,
            bytemuck::cast_slice(&ident),
            1,
        ));
        assert_eq!(alone, vec![5, 1, 2, 3]);
    }

    #[test]
    fn the_wall_dispatch_is_2d_past_65535_groups() {
        assert_eq!(wall_args(0), [0, 0, 0, 0]);
        assert_eq!(wall_args(7), [7, 1, 1, 0]);
        assert_eq!(wall_args(70_000), [65_535, 2, 1, 0]);
    }
}
