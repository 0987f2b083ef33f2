//! Reading the world back: particles and clumps for results, neighbour
//! lists, wall lists and contact histories for tests and diagnoses.

use super::buffers::BufferId;
use super::{state::*, world::*};
use crate::error::EngineError;
use crate::gpu::buffers::{read_back, read_back_words};
use crate::gpu::types::*;
use glam::DVec3;

impl World {
    /// The clumps' state (centre of mass, velocity, orientation, body-frame
    /// angular velocity), in setup order.
    pub fn read_clumps(&self) -> Result<Vec<crate::clump::RigidState>, EngineError> {
        let nc = self.n_clumps as usize;
        if nc == 0 {
            return Ok(Vec::new());
        }
        let read = |id: BufferId| -> Result<Vec<[f32; 4]>, EngineError> {
            read_back(&self.device, &self.queue, &self.buffers[id], nc)
        };
        let (x, v, q, pi) = (
            read(BufferId::ClumpPos)?,
            read(BufferId::ClumpVel)?,
            read(BufferId::ClumpQuat)?,
            read(BufferId::ClumpMomentum)?,
        );
        let inertia = read(BufferId::ClumpMass)?;
        let v3 = |a: [f32; 4]| DVec3::new(a[0].into(), a[1].into(), a[2].into());
        Ok((0..nc)
            .map(|c| crate::clump::RigidState {
                position: v3(x[c]),
                velocity: v3(v[c]),
                orientation: glam::DQuat::from_xyzw(
                    q[c][0].into(),
                    q[c][1].into(),
                    q[c][2].into(),
                    q[c][3].into(),
                ),
                angular_velocity_body: v3(pi[c]) / v3(inertia[c]),
            })
            .collect())
    }

    /// The particles' state, in their original order.
    /// Particles still to be released are not there, and not returned.
    pub fn read_particles(&self) -> Result<Vec<ParticleState>, EngineError> {
        let n = self.params.n_particles as usize;
        let bytes = 16 * n as u64;
        let ids = [
            BufferId::Pos,
            BufferId::Vel,
            BufferId::Omega,
            BufferId::Ident,
        ];
        let sources: Vec<(&wgpu::Buffer, u64)> =
            ids.iter().map(|&id| (&self.buffers[id], bytes)).collect();
        let words = read_back_words(&self.device, &self.queue, &sources)?;
        let vec4 = |w: &[u32]| -> Vec<[f32; 4]> { bytemuck::pod_collect_to_vec(w) };
        let ident: Vec<[u32; 4]> = bytemuck::pod_collect_to_vec(&words[3]);
        decode_particles(&vec4(&words[0]), &vec4(&words[1]), &vec4(&words[2]), &ident)
    }

    /// Original ids in memory order (cell order after the last rebuild).
    pub fn memory_order(&self) -> Result<Vec<u32>, EngineError> {
        let ident: Vec<[u32; 4]> = read_back(
            &self.device,
            &self.queue,
            &self.buffers[BufferId::Ident],
            self.params.n_particles as usize,
        )?;
        Ok(ident.iter().map(|m| m[0]).collect())
    }

    /// Each particle's neighbour-list entries, in memory order.
    pub(super) fn neighbour_entries(&self) -> Result<Vec<Vec<u32>>, EngineError> {
        let n = self.params.n_particles as usize;
        let stride = self.params.max_neighbours as usize + 1;
        let list: Vec<u32> = read_back(
            &self.device,
            &self.queue,
            &self.buffers[BufferId::NbrList],
            n * stride,
        )?;
        Ok(list
            .chunks(stride)
            .map(|row| row[1..=row[0] as usize].to_vec())
            .collect())
    }

    /// Each particle's candidate triangles at the last list build (the
    /// triangles within its radius plus the skin, ascending), by original
    /// id; for the tests of the triangles' grid bins.
    pub fn wall_candidate_lists(&self) -> Result<Vec<Vec<u32>>, EngineError> {
        let n = self.params.n_particles as usize;
        let stride = self.wall_candidates as usize + 1;
        let rows: Vec<u32> = read_back(
            &self.device,
            &self.queue,
            &self.buffers[BufferId::WallCand],
            n * stride,
        )?;
        let mut by_id = vec![Vec::new(); n];
        for (row, id) in rows.chunks(stride).zip(self.memory_order()?) {
            if let Some(slot) = by_id.get_mut(id as usize) {
                *slot = row[1..=(row[0] as usize).min(stride - 1)].to_vec();
            }
        }
        Ok(by_id)
    }

    /// The particles `wall_forces` visits (those near a wall at the last list
    /// build), as memory indices in list order; for the compaction tests.
    pub fn wall_listed(&self) -> Result<Vec<u32>, EngineError> {
        let control: Vec<Control> = read_back(
            &self.device,
            &self.queue,
            &self.buffers[BufferId::Control],
            1,
        )?;
        let count = control[0].wall_particle_count as usize;
        if count == 0 {
            return Ok(Vec::new());
        }
        read_back(
            &self.device,
            &self.queue,
            &self.buffers[BufferId::WallParticles],
            count,
        )
    }

    /// Particle-particle contacts (pairs, counted once) and particle-wall
    /// contacts touching at the last step.
    pub fn contact_counts(&self) -> Result<(u64, u64), EngineError> {
        let n = self.params.n_particles as usize;
        let pp = self
            .neighbour_entries()?
            .iter()
            .flatten()
            .filter(|&&e| e & IN_CONTACT != 0)
            .count() as u64;
        let hw = self.params.history_width as usize;
        let slots = WALL_SLOTS as usize;
        let hist: Vec<[f32; 4]> = read_back(
            &self.device,
            &self.queue,
            &self.buffers[BufferId::WallHist],
            n * slots * hw,
        )?;
        let walls = (0..n * slots)
            .filter(|&s| hist[s * hw][3].to_bits() != 0)
            .count() as u64;
        Ok((pp / 2, walls))
    }

    /// Every pair of the current neighbour lists (or only those touching at
    /// the last step) as (id, id) with id < id, sorted; for the all-pairs
    /// comparison tests.
    pub fn neighbour_pairs(&self, touching_only: bool) -> Result<Vec<(u32, u32)>, EngineError> {
        let n = self.params.n_particles as usize;
        let list = self.neighbour_entries()?;
        let order = self.memory_order()?;
        let mut pairs = Vec::new();
        for i in 0..n {
            for &e in &list[i] {
                if touching_only && e & IN_CONTACT == 0 {
                    continue;
                }
                let (a, b) = (order[i], order[(e & INDEX_MASK) as usize]);
                pairs.push((a.min(b), a.max(b)));
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        Ok(pairs)
    }

    /// Every pair contact history held, as (id, partner id, slot, tangential
    /// spring) by original ids, sorted, and the touching list entries as
    /// (id, partner id, slot), sorted: each entry must name a held slot whose
    /// partner is the entry's, for the history-table tests.
    #[allow(clippy::type_complexity)]
    pub fn pair_histories(
        &self,
    ) -> Result<(Vec<(u32, u32, u32, [f32; 3])>, Vec<(u32, u32, u32)>), EngineError> {
        let n = self.params.n_particles as usize;
        let hw = self.params.history_width as usize;
        let slots = CONTACT_SLOTS as usize;
        let hist = self.pair_history_table()?;
        let masks: Vec<[u32; 2]> = read_back(
            &self.device,
            &self.queue,
            &self.buffers[BufferId::SlotMask],
            n,
        )?;
        let mut held = Vec::new();
        for (id, mask) in masks.iter().enumerate() {
            for s in 0..slots {
                if mask[0] & (1 << s) != 0 {
                    let h = hist[(id * slots + s) * hw];
                    held.push((id as u32, h[3].to_bits(), s as u32, [h[0], h[1], h[2]]));
                }
            }
        }
        held.sort_by_key(|h| (h.0, h.1, h.2));
        let list = self.neighbour_entries()?;
        let order = self.memory_order()?;
        let mut entries = Vec::new();
        for i in 0..n {
            for &e in &list[i] {
                if e & IN_CONTACT != 0 {
                    let slot = (e >> SLOT_SHIFT) & SLOT_BITS;
                    entries.push((order[i], order[(e & INDEX_MASK) as usize], slot));
                }
            }
        }
        entries.sort_unstable();
        Ok((held, entries))
    }

    /// Whether the pair histories are kept in two halves (a table in one
    /// piece would outgrow a storage binding on this adapter).
    pub fn pair_history_split(&self) -> bool {
        self.buffers[BufferId::ContactHistHi].size() == self.buffers[BufferId::ContactHist].size()
    }

    /// A GPU buffer of the world (for tests and tools that inspect the state).
    pub fn buffer(&self, id: BufferId) -> &wgpu::Buffer {
        &self.buffers[id]
    }

    pub fn params(&self) -> &SimParams {
        &self.params
    }
}
