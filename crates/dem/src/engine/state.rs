//! The world's state in bytes: save and restore (checkpoints, saved
//! progress), particles carried into another world, the file format.

use super::buffers::BufferId;
use super::{setup::*, world::*};
use crate::error::EngineError;
use crate::gpu::buffers::read_back;
use crate::gpu::types::*;
use glam::{DVec3, Vec3};

/// One particle's state as read back, in original order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleState {
    pub id: u32,
    pub position: DVec3,
    pub velocity: DVec3,
    pub angular_velocity: DVec3,
    pub radius: f64,
    pub mass: f64,
    pub material: u32,
}

/// Bytes of the pair-history table of `n` particles in one piece:
/// CONTACT_SLOTS slots of `history_width` vec4s each.
pub(super) fn pair_history_bytes(n: usize, history_width: u32) -> u64 {
    16 * n as u64 * u64::from(CONTACT_SLOTS) * u64::from(history_width)
}

/// The pair-history table in one piece from its halves (`lo`: each
/// particle's slots below HALF_SLOTS, `hi`: the rest), `half` bytes a
/// particle in each; see shaders/shared/pair_history.wgsl.
pub(super) fn join_pair_history<T: Copy>(lo: &[T], hi: &[T], half: usize) -> Vec<T> {
    lo.chunks_exact(half)
        .zip(hi.chunks_exact(half))
        .flat_map(|(a, b)| a.iter().chain(b).copied())
        .collect()
}

/// The halves of a pair-history table in one piece, `half` a particle each.
pub(super) fn split_pair_history<T: Copy>(table: &[T], half: usize) -> (Vec<T>, Vec<T>) {
    let rows = table.chunks_exact(2 * half);
    let lo = rows.clone().flat_map(|r| &r[..half]).copied().collect();
    let hi = rows.flat_map(|r| &r[half..]).copied().collect();
    (lo, hi)
}

/// The GPU buffers that carry a run from one step to the next; everything
/// else is rebuilt or rewritten before it is read.
pub const STATE_BUFFERS: &[BufferId] = &[
    BufferId::Control,
    BufferId::ClumpInfo,
    BufferId::ClumpMass,
    BufferId::BodyOffset,
    BufferId::ClumpPos,
    BufferId::ClumpVel,
    BufferId::ClumpQuat,
    BufferId::ClumpMomentum,
    BufferId::SlotOf,
    BufferId::Pos,
    BufferId::Vel,
    BufferId::Omega,
    BufferId::Ident,
    BufferId::RefPos,
    BufferId::NbrList,
    BufferId::ContactHist,
    BufferId::ContactHistHi,
    BufferId::WallCand,
    BufferId::WallFlag,
    BufferId::WallParticles,
    BufferId::WallArgs,
    BufferId::WallHist,
    BufferId::SlotMask,
    BufferId::TriWorld,
    BufferId::TriRef,
];

/// A world's complete state, raw and in memory order: restoring it into a
/// world built from the same setup continues the run bit for bit.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineState {
    pub step: u64,
    pub dt: f64,
    pub params: SimParams,
    pub buffers: Vec<(String, Vec<u8>)>,
}

/// The buffers that follow the particles into a world with other walls:
/// their state, pair histories, and wall histories (whose keys stay valid
/// when the new world's planes are the same and its meshes extend the old
/// ones: triangle indices of the old meshes do not change).
pub(super) const PARTICLE_BUFFERS: &[BufferId] = &[
    BufferId::ClumpInfo,
    BufferId::ClumpMass,
    BufferId::BodyOffset,
    BufferId::ClumpPos,
    BufferId::ClumpVel,
    BufferId::ClumpQuat,
    BufferId::ClumpMomentum,
    BufferId::SlotOf,
    BufferId::Pos,
    BufferId::Vel,
    BufferId::Omega,
    BufferId::Ident,
    BufferId::RefPos,
    BufferId::ContactHist,
    BufferId::ContactHistHi,
    BufferId::WallHist,
    BufferId::SlotMask,
];

/// Particles from the raw `pos`, `vel`, `omega` and `ident` buffers (memory
/// order) into their original order.
pub(super) fn decode_particles(
    pos: &[[f32; 4]],
    vel: &[[f32; 4]],
    omega: &[[f32; 4]],
    ident: &[[u32; 4]],
) -> Result<Vec<ParticleState>, EngineError> {
    let n = pos.len();
    if vel.len() < n || omega.len() < n || ident.len() < n {
        return Err(EngineError::Invalid(
            "particle buffers of different lengths".into(),
        ));
    }
    let v3 = |a: [f32; 4]| Vec3::new(a[0], a[1], a[2]).as_dvec3();
    let mut out = vec![None; n];
    for k in 0..n {
        let id = ident[k][0] as usize;
        if id >= n {
            return Err(EngineError::Invalid(format!(
                "particle id {id} out of range ({n} particles)"
            )));
        }
        out[id] = Some(ParticleState {
            id: id as u32,
            position: v3(pos[k]),
            velocity: v3(vel[k]),
            angular_velocity: v3(omega[k]),
            radius: f64::from(pos[k][3]),
            // a clump's component carries its share of the clump's mass
            mass: if ident[k][2] == NO_CLUMP {
                1.0 / f64::from(vel[k][3])
            } else {
                f64::from(f32::from_bits(ident[k][3])) / f64::from(vel[k][3])
            },
            material: ident[k][1],
        });
    }
    out.into_iter()
        .enumerate()
        .map(|(i, p)| {
            p.ok_or_else(|| EngineError::Gpu(format!("particle {i} missing from readback")))
        })
        .collect()
}

/// Magic and version of the state file format.
pub(super) const STATE_MAGIC: &[u8; 8] = b"SCOOPST\0";

/// 2: clumps (their state buffers, and `ident.z` is the clump, no longer the id).
/// 3: pair histories per original id (slot tables). 4: the list of particles near a wall.
pub const STATE_FORMAT: u32 = 4;

impl EngineState {
    /// These particles, to go on at the time step `dt` (a time-step check
    /// from one and the same pile). Nothing saved scales with the step: the
    /// integrator carries positions, velocities and spins, and the contact
    /// histories are displacements (the tangential spring) or moments
    /// (EPSD's rolling spring), so only the state's own record of its step
    /// changes, which [`World::restore_particles`] checks against the
    /// world's. A full state restored with [`World::restore_state`] must
    /// still be the world's own step: its saved parameters are the run's.
    pub fn go_on_at_time_step(&mut self, dt: f64) {
        self.dt = dt;
    }

    /// The saved bytes of buffer `id`, if the state has them (it keeps its
    /// buffers by name, the file's key).
    pub fn saved(&self, id: BufferId) -> Option<&[u8]> {
        self.buffers
            .iter()
            .find(|(n, _)| n == id.name())
            .map(|(_, bytes)| bytes.as_slice())
    }

    /// The saved particles, in their original order.
    pub fn particles(&self) -> Result<Vec<ParticleState>, EngineError> {
        let n = self.params.n_particles as usize;
        let buffer = |id: BufferId| -> Result<&[u8], EngineError> {
            self.saved(id).ok_or_else(|| {
                EngineError::Invalid(format!("the saved state has no `{}` buffer", id.name()))
            })
        };
        let vec4 = |id: BufferId| -> Result<Vec<[f32; 4]>, EngineError> {
            let bytes = buffer(id)?;
            if bytes.len() < n * 16 {
                return Err(EngineError::Invalid(format!(
                    "the saved `{}` buffer is too short",
                    id.name()
                )));
            }
            Ok(bytemuck::pod_collect_to_vec(&bytes[..n * 16]))
        };
        let ident_bytes = buffer(BufferId::Ident)?;
        if ident_bytes.len() < n * 16 {
            return Err(EngineError::Invalid(
                "the saved `ident` buffer is too short".into(),
            ));
        }
        let ident: Vec<[u32; 4]> = bytemuck::pod_collect_to_vec(&ident_bytes[..n * 16]);
        decode_particles(
            &vec4(BufferId::Pos)?,
            &vec4(BufferId::Vel)?,
            &vec4(BufferId::Omega)?,
            &ident,
        )
    }

    /// Serialise with a JSON header (`extra` carries the caller's metadata,
    /// e.g. the scene) followed by the raw buffers.
    /// The clumps of the saved state, as a setup for a world that carries
    /// them on (`World::restore_particles`): tables and pose as saved.
    pub fn clumps(&self) -> Result<Vec<ClumpSetup>, EngineError> {
        let nc = self.params.clumps[0] as usize;
        let buffer = |id: BufferId, len: usize| -> Result<Vec<[f32; 4]>, EngineError> {
            let bytes = self.saved(id).ok_or_else(|| {
                EngineError::Invalid(format!("the saved state lacks buffer '{}'", id.name()))
            })?;
            if bytes.len() < 16 * len {
                return Err(EngineError::Invalid(format!(
                    "the saved `{}` buffer is too short",
                    id.name()
                )));
            }
            Ok(bytemuck::pod_collect_to_vec(&bytes[..16 * len]))
        };
        if nc == 0 {
            return Ok(Vec::new());
        }
        let info = buffer(BufferId::ClumpInfo, nc)?;
        let mass = buffer(BufferId::ClumpMass, nc)?;
        let (x, v, q, w) = (
            buffer(BufferId::ClumpPos, nc)?,
            buffer(BufferId::ClumpVel, nc)?,
            buffer(BufferId::ClumpQuat, nc)?,
            buffer(BufferId::ClumpMomentum, nc)?,
        );
        let w: Vec<DVec3> = (0..nc)
            .map(|c| {
                DVec3::new(w[c][0].into(), w[c][1].into(), w[c][2].into())
                    / DVec3::new(mass[c][0].into(), mass[c][1].into(), mass[c][2].into())
            })
            .collect();
        let offsets = buffer(BufferId::BodyOffset, 0)?;
        let offsets: Vec<[f32; 4]> = self
            .saved(BufferId::BodyOffset)
            .map(|b| bytemuck::pod_collect_to_vec(&b[..b.len() / 16 * 16]))
            .unwrap_or(offsets);
        let d = |a: [f32; 4]| DVec3::new(a[0].into(), a[1].into(), a[2].into());
        (0..nc)
            .map(|c| {
                let (first, count) = (info[c][0].to_bits() as usize, info[c][1].to_bits() as usize);
                let members = offsets.get(first..first + count).ok_or_else(|| {
                    EngineError::Invalid(format!("saved clump {c}: components out of range"))
                })?;
                Ok(ClumpSetup {
                    first: first as u32,
                    offsets_body: members.iter().map(|o| d(*o)).collect(),
                    mass: mass[c][3].into(),
                    principal_moments: d(mass[c]),
                    state: crate::clump::RigidState {
                        position: d(x[c]),
                        velocity: d(v[c]),
                        orientation: glam::DQuat::from_xyzw(
                            q[c][0].into(),
                            q[c][1].into(),
                            q[c][2].into(),
                            q[c][3].into(),
                        ),
                        angular_velocity_body: w[c],
                    },
                })
            })
            .collect()
    }

    pub fn to_bytes(&self, extra: &serde_json::Value) -> Vec<u8> {
        let header = serde_json::json!({
            "format": STATE_FORMAT,
            // of the buffers' bytes: a damaged file is refused on reading,
            // not simulated (files without it, from before, are read as they are)
            "checksum": buffers_checksum(self.buffers.iter().map(|(_, b)| b.as_slice())),
            "step": self.step,
            "dt_bits": self.dt.to_bits(),
            "params": bytemuck::cast_slice::<SimParams, u32>(std::slice::from_ref(&self.params)),
            "buffers": self.buffers.iter().map(|(n, b)| serde_json::json!({"name": n, "bytes": b.len()})).collect::<Vec<_>>(),
            "extra": extra,
        });
        let header = header.to_string().into_bytes();
        let mut out = Vec::with_capacity(
            16 + header.len() + self.buffers.iter().map(|(_, b)| b.len()).sum::<usize>(),
        );
        out.extend_from_slice(STATE_MAGIC);
        out.extend_from_slice(&STATE_FORMAT.to_le_bytes());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        for (_, b) in &self.buffers {
            out.extend_from_slice(b);
        }
        out
    }

    /// Parse what `to_bytes` wrote; returns the state and the caller's metadata.
    pub fn from_bytes(
        bytes: &[u8],
        origin: &str,
    ) -> Result<(Self, serde_json::Value), EngineError> {
        let bad =
            |what: &str| EngineError::Invalid(format!("{origin}: not a Scoop state file ({what})"));
        if bytes.len() < 16 || &bytes[..8] != STATE_MAGIC {
            return Err(bad("wrong magic"));
        }
        let format = u32::from_le_bytes(bytes[8..12].try_into().map_err(|_| bad("short"))?);
        if format != STATE_FORMAT {
            return Err(EngineError::Invalid(format!(
                "{origin}: state format {format}, this Scoop reads format {STATE_FORMAT}; {}",
                if format > STATE_FORMAT {
                    "use a newer Scoop"
                } else {
                    "re-create the file with this Scoop"
                }
            )));
        }
        let len = u32::from_le_bytes(bytes[12..16].try_into().map_err(|_| bad("short"))?) as usize;
        let header: serde_json::Value = serde_json::from_slice(
            bytes
                .get(16..16 + len)
                .ok_or_else(|| bad("truncated header"))?,
        )
        .map_err(|e| bad(&e.to_string()))?;
        let words: Vec<u32> =
            serde_json::from_value(header["params"].clone()).map_err(|e| bad(&e.to_string()))?;
        if words.len() * 4 != std::mem::size_of::<SimParams>() {
            return Err(bad("parameter block size"));
        }
        let params: SimParams = bytemuck::pod_read_unaligned(bytemuck::cast_slice(&words));
        let mut offset = 16 + len;
        let mut buffers = Vec::new();
        for b in header["buffers"]
            .as_array()
            .ok_or_else(|| bad("no buffer list"))?
        {
            let name = b["name"]
                .as_str()
                .ok_or_else(|| bad("buffer name"))?
                .to_string();
            let n = b["bytes"].as_u64().ok_or_else(|| bad("buffer size"))? as usize;
            let data = bytes
                .get(offset..offset + n)
                .ok_or_else(|| bad("truncated buffers"))?;
            buffers.push((name, data.to_vec()));
            offset += n;
        }
        if let Some(expected) = header.get("checksum").and_then(|c| c.as_str()) {
            let actual = buffers_checksum(buffers.iter().map(|(_, b)| b.as_slice()));
            if actual != expected {
                return Err(EngineError::Invalid(format!(
                    "{origin}: the state file is damaged (checksum {actual}, written as {expected}); \
                     it has to be written again"
                )));
            }
        }
        let state = Self {
            step: header["step"].as_u64().ok_or_else(|| bad("step"))?,
            dt: f64::from_bits(header["dt_bits"].as_u64().ok_or_else(|| bad("dt"))?),
            params,
            buffers,
        };
        Ok((state, header["extra"].clone()))
    }
}

/// A saved state that does not fit the world at `place` (`here`: how the
/// message names that world's side), with what each side has.
pub(super) fn state_misfit(
    state: &EngineState,
    (place, here): (&str, &str),
    params: &SimParams,
    dt: f64,
) -> EngineError {
    let (a, b) = (&state.params, params);
    EngineError::Invalid(format!(
        "the saved state does not fit {place} (saved: {} particles, {} meshes, {} triangles, grid {:?}, \
         dt {:.4e} s; {here}: {} particles, {} meshes, {} triangles, grid {:?}, dt {:.4e} s)",
        a.n_particles,
        a.n_meshes,
        a.n_triangles,
        &a.grid_dims[..3],
        state.dt,
        b.n_particles,
        b.n_meshes,
        b.n_triangles,
        &b.grid_dims[..3],
        dt
    ))
}

/// Whether `saved` bytes fill a buffer of `size` bytes: all of it, or all
/// but its padding to a multiple of 16.
pub(super) fn fits_padded(saved: usize, size: usize) -> bool {
    saved == size || (saved < size && size - saved < 16 && size.is_multiple_of(16))
}

/// FNV-1a (64 bits) over the state's buffers in order, as hex.
pub(super) fn buffers_checksum<'a>(buffers: impl Iterator<Item = &'a [u8]>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in buffers {
        for &x in b {
            h ^= u64::from(x);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x}")
}

impl World {
    /// The pair-history table in one piece (CONTACT_SLOTS x history_width
    /// vec4s per original id), however the world keeps it.
    pub(super) fn pair_history_table(&self) -> Result<Vec<[f32; 4]>, EngineError> {
        let vec4s = pair_history_bytes(self.n_particles as usize, self.params.history_width) / 16;
        let read = |id: BufferId, count: u64| {
            read_back::<[f32; 4]>(&self.device, &self.queue, &self.buffers[id], count as usize)
        };
        if !self.pair_history_split() {
            return read(BufferId::ContactHist, vec4s);
        }
        let half = vec4s as usize / self.n_particles as usize / 2;
        Ok(join_pair_history(
            &read(BufferId::ContactHist, vec4s / 2)?,
            &read(BufferId::ContactHistHi, vec4s / 2)?,
            half,
        ))
    }

    /// Write a saved state's pair histories into this world's table(s),
    /// whichever way the state kept them: in one piece, in halves, or (saved
    /// before the halves existed) in one piece with no `contact_hist_hi`.
    pub(super) fn upload_pair_history(&self, state: &EngineState) -> Result<(), EngineError> {
        let lo = state.saved(BufferId::ContactHist).ok_or_else(|| {
            EngineError::Invalid("the saved state lacks buffer 'contact_hist'".into())
        })?;
        let n = self.n_particles as usize;
        let bytes = pair_history_bytes(n, self.params.history_width) as usize;
        let half = bytes / n / 2;
        let table = match state.saved(BufferId::ContactHistHi) {
            Some(hi) if hi.len() == lo.len() && lo.len() == bytes / 2 => {
                join_pair_history(lo, hi, half)
            }
            _ => lo.to_vec(),
        };
        if table.len() != bytes {
            return Err(EngineError::Invalid(format!(
                "the saved pair histories have {} bytes, this world's have {bytes}",
                table.len()
            )));
        }
        if self.pair_history_split() {
            let (a, b) = split_pair_history(&table, half);
            self.queue
                .write_buffer(&self.buffers[BufferId::ContactHist], 0, &a);
            self.queue
                .write_buffer(&self.buffers[BufferId::ContactHistHi], 0, &b);
        } else {
            self.queue
                .write_buffer(&self.buffers[BufferId::ContactHist], 0, &table);
        }
        Ok(())
    }

    /// Read the state back (blocks).
    pub fn save_state(&self) -> Result<EngineState, EngineError> {
        let mut buffers = Vec::new();
        for &id in STATE_BUFFERS {
            let buf = &self.buffers[id];
            let bytes: Vec<u8> = read_back(&self.device, &self.queue, buf, buf.size() as usize)?;
            buffers.push((id.name().to_string(), bytes));
        }
        Ok(EngineState {
            step: self.step,
            dt: self.dt,
            params: self.params,
            buffers,
        })
    }

    /// Continue from `state`. The world must have been built from the same
    /// setup (same particles, walls, grid and time step), else the state is
    /// refused with what differs.
    pub fn restore_state(&mut self, state: &EngineState) -> Result<(), EngineError> {
        // The released count is part of the state (a pour may be under way).
        let same_world = SimParams {
            n_particles: self.params.n_particles,
            ..state.params
        } == self.params;
        if !same_world
            || state.params.n_particles > self.n_particles
            || state.dt.to_bits() != self.dt.to_bits()
        {
            return Err(state_misfit(
                state,
                ("this world", "this world"),
                &self.params,
                self.dt,
            ));
        }
        self.upload_saved(state, STATE_BUFFERS)?;
        self.params.n_particles = state.params.n_particles;
        self.queue.write_buffer(
            &self.buffers[BufferId::Params],
            0,
            bytemuck::bytes_of(&self.params),
        );
        self.queue.submit([]);
        self.step = state.step;
        Ok(())
    }

    /// Write the saved buffers `ids` of `state` into this world's buffers
    /// (sizes checked).
    pub(super) fn upload_saved(
        &self,
        state: &EngineState,
        ids: &[BufferId],
    ) -> Result<(), EngineError> {
        for &id in ids {
            // the pair histories' one or two tables go together
            match id {
                BufferId::ContactHist => {
                    self.upload_pair_history(state)?;
                    continue;
                }
                BufferId::ContactHistHi => continue,
                _ => {}
            }
            let name = id.name();
            let bytes = state.saved(id).ok_or_else(|| {
                EngineError::Invalid(format!("the saved state lacks buffer '{name}'"))
            })?;
            let buf = &self.buffers[id];
            // a buffer may be longer than its contents by its padding to
            // 16 bytes (a world's share saved side by side has none)
            if !fits_padded(bytes.len(), buf.size() as usize) {
                return Err(EngineError::Invalid(format!(
                    "saved buffer '{name}' has {} bytes, this world's has {}",
                    bytes.len(),
                    buf.size()
                )));
            }
            self.queue.write_buffer(buf, 0, bytes);
        }
        Ok(())
    }

    /// The rest of what the particles of `state` need of the world at
    /// `place` (named in the message), which holds `triangles`: the same
    /// planes, no more triangles, the same history width and time step.
    pub(super) fn check_particles_fit(
        &self,
        state: &EngineState,
        place: &str,
        triangles: u32,
    ) -> Result<(), EngineError> {
        let (a, b) = (&state.params, &self.params);
        let differs = |what: &str, saved: u64, here: u64| {
            EngineError::Invalid(format!(
                "the saved particles do not fit {place}: {what} {saved} saved, {here} here"
            ))
        };
        if a.n_planes != b.n_planes {
            return Err(differs("planes", a.n_planes.into(), b.n_planes.into()));
        }
        if a.n_triangles > triangles {
            return Err(differs(
                "triangles (at most)",
                a.n_triangles.into(),
                triangles.into(),
            ));
        }
        // The lists are rebuilt; the histories (by original id) need the
        // same width: one vec4, or two with the EPSD rolling moment.
        if a.history_width != b.history_width {
            return Err(differs(
                "history vec4s per contact (rolling model)",
                a.history_width.into(),
                b.history_width.into(),
            ));
        }
        if state.dt.to_bits() != self.dt.to_bits() {
            return Err(EngineError::Invalid(format!(
                "the saved particles were stepped with dt = {:.6e} s, {place} uses {:.6e} s",
                state.dt, self.dt
            )));
        }
        Ok(())
    }

    /// Start from the particles of `state` (a settled pile, say) in a world
    /// with the same particles, time step and planes and with more meshes
    /// (a bucket): particle state and contact histories are carried, the
    /// neighbour lists are rebuilt on the next step, and the clock continues
    /// from the state's step (so prescribed motions stay in step).
    pub fn restore_particles(&mut self, state: &EngineState) -> Result<(), EngineError> {
        let (a, b) = (&state.params, &self.params);
        let differs = |what: &str, saved: u64, here: u64| {
            EngineError::Invalid(format!(
                "the saved particles do not fit this world: {what} {saved} saved, {here} here"
            ))
        };
        // The buffers' sizes (checked on upload) say the particle capacity;
        // the state says how many of them were released.
        if a.n_particles > self.n_particles {
            return Err(differs(
                "particles",
                a.n_particles.into(),
                self.n_particles.into(),
            ));
        }
        self.check_particles_fit(state, "this world", b.n_triangles)?;
        self.upload_saved(state, PARTICLE_BUFFERS)?;
        let control = Control {
            force_rebuild: 1,
            step_total: state.step as u32,
            error_particle: u32::MAX,
            error_step: u32::MAX,
            ..Default::default()
        };
        self.queue.write_buffer(
            &self.buffers[BufferId::Control],
            0,
            bytemuck::bytes_of(&control),
        );
        self.params.n_particles = a.n_particles;
        self.queue.write_buffer(
            &self.buffers[BufferId::Params],
            0,
            bytemuck::bytes_of(&self.params),
        );
        self.queue.submit([]);
        self.step = state.step;
        Ok(())
    }
}
