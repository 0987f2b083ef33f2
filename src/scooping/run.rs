//! `scoop run` of a scoop scene: the pile from its checkpoint (formed first
//! if there is none), the bucket driven along its trajectory, the wrench on
//! it read back every step, and the metrics, time series, plots and
//! snapshots written as the run goes.

use super::accumulate::*;
use super::metrics::{self, BucketPose, Load};
use super::path::*;
use super::pile_source::*;
use super::preview::*;
use super::progress::*;
use super::spec::LoadedScoop;
use super::{TrajectoryMotion, bucket_wall};
use crate::engine::{Particle, ParticleState, World};
use crate::error::ScoopError;
use crate::gpu::GpuContext;
use crate::output::CsvTable;
use crate::output::plot::{PALETTE, Plot, Series};
use crate::output::section::wall_outlines;
use crate::output::snapshot::{SnapshotRenderer, save_png};
use crate::pile::{checkpoint, formation};
use crate::scooping::summary::{BucketRecord, PaperRow, ScoopPile, ScoopSummary};
use glam::DVec2;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// Width of the scoop snapshots, px.
pub const SNAPSHOT_WIDTH_PX: u32 = 1200;

/// Rows between rewrites of `timeseries.csv` during the run.
pub(crate) const CSV_EVERY_ROWS: usize = 10;

/// The paper's Table 3 (EDEM): V_w (m3), zeta, t_w (s), f_max (N), zeta_bar (1/s).
pub fn paper_table3(method: &str) -> Option<[f64; 5]> {
    match method {
        "one_step" => Some([1.93e-4, 0.3593, 2.5, 18.82, 0.1437]),
        "step_by_step" => Some([2.88e-4, 0.5353, 5.6, 795.9, 0.0956]),
        "excavation" => Some([9.40e-5, 0.1747, 2.5, 12.72, 0.0699]),
        "coordinated" => Some([2.82e-4, 0.5242, 3.1, 31.5, 0.1723]),
        _ => None,
    }
}

/// The columns of `timeseries.csv`, in order (`docs/scoop.md`).
pub const COLUMNS: &[&str] = &[
    "t_s",
    "lip_x_m",
    "lip_z_m",
    "bucket_angle_deg",
    "fx_N",
    "fy_N",
    "fz_N",
    "torque_x_hinge_Nm",
    "torque_y_hinge_Nm",
    "torque_z_hinge_Nm",
    "resistance_N",
    "resistance_peak_N",
    "power_W",
    "energy_J",
    "energy_particles_J",
    "energy_weight_J",
    "in_bucket_m3",
    "in_bucket_solid_m3",
    "in_bucket_particles",
];

/// Progress of a scoop, for a progress bar.
pub struct ScoopProgress<'a> {
    pub done_steps: u64,
    pub total_steps: u64,
    /// time since the scoop started, s
    pub t_s: f64,
    pub phase: &'a str,
}

pub(crate) fn write_force_png(
    table: &CsvTable,
    path: &Path,
    title: &str,
) -> Result<(), ScoopError> {
    let col = |name: &str| COLUMNS.iter().position(|c| *c == name).unwrap_or(0);
    let series = |name: &str, scale: f64| -> Vec<(f64, f64)> {
        table
            .rows()
            .iter()
            .map(|r| (r[0], r[col(name)] * scale))
            .collect()
    };
    let plot_err =
        |e: crate::output::plot::PlotError| ScoopError::Invalid(format!("force.png: {e}"));
    let mut top = Plot::new(
        format!("{}: resistance", title.replace('_', " ")),
        "t (s)",
        "resistance (N)",
    );
    top.height_px = 420;
    top.add(Series::new(
        "interval mean",
        series("resistance_N", 1.0),
        PALETTE[0],
    ));
    top.add(Series::new(
        "peak per interval",
        series("resistance_peak_N", 1.0),
        PALETTE[3],
    ));
    let mut bottom = Plot::new("material in the bucket", "t (s)", "volume (cm3)");
    bottom.height_px = 360;
    bottom.add(Series::new(
        "in bucket (bulk)",
        series("in_bucket_m3", 1e6),
        PALETTE[2],
    ));
    bottom.add(Series::new(
        "in bucket (solid)",
        series("in_bucket_solid_m3", 1e6),
        PALETTE[4],
    ));
    let bytes = Plot::stacked_png(&[&top, &bottom]).map_err(plot_err)?;
    crate::output::write_atomic(path, &bytes)
}

/// Run the scoop of `loaded`, writing into `out`. Returns the summary.
pub fn run_scoop(
    ctx: &GpuContext,
    loaded: &LoadedScoop,
    out: &Path,
    on_pile_check: impl FnMut(f64, f64),
    mut on_progress: impl FnMut(&ScoopProgress),
) -> Result<ScoopSummary, ScoopError> {
    let started = Instant::now();
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| ScoopError::Io { path, source }
    };
    // The folder is made (and checked) before the pile is formed, which
    // takes minutes; a refusal before the first step removes it again if
    // this run made it.
    let made_here = !out.exists();
    std::fs::create_dir_all(out).map_err(io(out))?;
    let refused = |e: ScoopError| {
        if made_here {
            let _ = std::fs::remove_dir(out);
        }
        e
    };
    // No result of an earlier run in `out` may pass for this one's: a run
    // stopped part-way leaves no summary (its time series says how far it got).
    let summary_path = out.join("summary.json");
    crate::output::check_writable(&[&summary_path, &out.join("timeseries.csv")])
        .map_err(refused)?;
    crate::output::ownership::remove_ours(&summary_path).map_err(refused)?;
    let s = &loaded.scoop;
    let pile_scene = &loaded.pile.scene;
    let bucket = &loaded.bucket;

    let ScoopPath {
        formed,
        ckpt,
        pile_particles,
        y0,
        half,
        floor_z,
        pile_geometry,
        measured,
        start,
        speeds,
        trajectory,
        plough,
    } = obtain_pile(ctx, loaded, true, on_pile_check)
        .and_then(|(formed, ckpt)| plan_path(loaded, formed, ckpt))
        .map_err(refused)?;
    let duration = trajectory.duration_s();
    let phases = trajectory.phase_times();

    // the world: the pile scene's walls, the checkpoint's particles, the bucket
    let mut prepared = crate::setup::prepare(&loaded.pile).map_err(refused)?;
    check_bucket_impacts(loaded, &mut prepared, &trajectory).map_err(refused)?;
    std::fs::create_dir_all(out.join("snapshots")).map_err(io(&out.join("snapshots")))?;
    prepared.setup.particles = pile_particles
        .iter()
        .map(|p| Particle {
            position: p.position,
            velocity: p.velocity,
            angular_velocity: p.angular_velocity,
            radius: p.radius,
            material: p.material,
        })
        .collect();
    // the checkpoint's clumps, if any, with the pile's particles
    prepared.setup.clumps = ckpt.state.clumps()?;
    prepared.setup.release_s = Vec::new();
    let dt = prepared.dt;
    let clock = prepared.clock();
    let material = pile_scene
        .material_index(&s.bucket_material)
        .map(|i| i as u32)
        .ok_or_else(|| ScoopError::Invalid(format!("no material '{}'", s.bucket_material)))?;
    let t0 = clock.time_at(ckpt.state.step);
    prepared.setup.meshes.push(bucket_wall(
        bucket,
        material,
        TrajectoryMotion {
            trajectory: trajectory.clone(),
            t0,
            y_mid: y0,
        },
    ));
    let bucket_mesh = prepared.setup.meshes.len() - 1;
    let gravity = prepared.setup.gravity;
    let mut world = World::new(ctx, prepared.setup)?;
    // a scoop stopped part way goes on from its saved progress
    let partial_path = scoop_partial_path(out);
    let pile_id = pile_identity(&loaded.checkpoint).unwrap_or_default();
    let resumed = load_scoop_partial(&partial_path, loaded, &pile_id);
    match &resumed {
        Some(p) => {
            world.restore_state(&p.state)?;
            log::info!(
                "continuing the scoop saved in {} after {} steps",
                partial_path.display(),
                p.done
            );
        }
        None => world.restore_particles(&ckpt.state)?,
    }

    let pose_at = |tau: f64| BucketPose {
        lip: trajectory.lip3(tau.clamp(0.0, duration), y0),
        angle_rad: trajectory.angle(tau.clamp(0.0, duration)),
    };
    let (bulk_density, bulk_density_measured) = match s.bulk_density_kg_m3 {
        Some(d) => (d, false),
        None => (
            formation::bulk_density(&pile_particles)
                .ok_or_else(|| {
                    ScoopError::Invalid(
                        "the pile is too thin to measure its bulk density (needed for V_w): form a larger pile \
                         or give bulk_density_kg_m3 in the scoop scene"
                            .into(),
                    )
                })?
                .0,
            true,
        ),
    };

    // the schedule: output intervals, phase changes (snapshots), extra snapshots
    let total_s = duration + s.hold_s;
    let total_steps = clock.steps_to_cover(total_s) as u64;
    let to_step = |tau: f64| clock.step_nearest(tau).min(total_steps);
    let mut events: BTreeMap<u64, Event> = BTreeMap::new();
    let every = clock.interval_steps(s.output_interval_s);
    let mut k = every;
    while k < total_steps {
        events.entry(k).or_default().output = true;
        k += every;
    }
    events.entry(0).or_default().output = true;
    events.entry(total_steps).or_default().output = true;
    let mut stems: Vec<(u64, String)> = vec![(0, "00_start".into())];
    for (i, kf) in trajectory.keyframes().iter().enumerate().skip(1) {
        stems.push((to_step(kf.t_s), format!("{i:02}_{}", kf.phase)));
    }
    stems.push((total_steps, format!("{:02}_settled", stems.len())));
    if let Some(e) = s.snapshot_every_s {
        let mut tau = e;
        while tau < total_s {
            stems.push((to_step(tau), format!("t{:07.3}", tau)));
            tau += e;
        }
    }
    for (step, stem) in stems {
        let ev = events.entry(step).or_default();
        if ev.snapshot.is_none() {
            ev.snapshot = Some(stem);
        }
    }

    // snapshots
    let (window, view) = snapshot_view(loaded, &pile_particles, &trajectory, y0, half, floor_z);
    let mut renderer = SnapshotRenderer::new(ctx)?;
    let mut snapshots: Vec<String> = Vec::new();
    let mut render = |world: &World,
                      particles: &[ParticleState],
                      tau: f64,
                      stem: &str,
                      snapshots: &mut Vec<String>|
     -> Result<(), ScoopError> {
        let mut outlines = wall_outlines(world, y0, window);
        outlines.push(held_outline(bucket, &pose_at(tau)));
        let snap = renderer.render(ctx, particles, &view, &outlines, tau)?;
        let name = format!("snapshots/{stem}.png");
        save_png(&snap, &out.join(&name))?;
        snapshots.push(name);
        Ok(())
    };

    let hinge = DVec2::new(bucket.hinge.x, bucket.hinge.z);
    let com3 = metrics::mesh_centroid(&bucket.vertices, &bucket.triangles);
    let com = DVec2::new(com3.x, com3.z);
    let mass = bucket.spec.mass_kg;
    let work_start = phases
        .iter()
        .find(|(p, _)| p != "approach")
        .map(|(_, t)| *t)
        .unwrap_or(0.0);
    let t_w = duration - work_start;

    let mut table = CsvTable::new(COLUMNS.iter().map(|c| c.to_string()).collect());
    let mut acc = Accumulator::default();
    let mut load_now = Load::default();
    let csv_path = out.join("timeseries.csv");
    let mut done = 0u64;
    let mut wall_before = 0.0;
    let mut first_event = 0u64;
    if let Some(p) = resumed {
        // its events up to the saved step are done
        first_event = p.done + 1;
        for row in p.rows {
            table.push(row)?;
        }
        acc = p.acc;
        done = p.done;
        snapshots = p.snapshots;
        wall_before = p.wall_s;
    }
    let every_save = crate::pile::build::autosave_every()?;
    let mut last_save = Instant::now();
    let capacity = bucket.struck_capacity_m3();
    for (&step, ev) in events.range(first_event..) {
        // in pieces: `advance` keeps every step's wrench
        while step > done {
            let adv = match world.advance((step - done).min(crate::engine::MAX_ADVANCE_STEPS)) {
                Ok(a) => a,
                Err(e) => {
                    table.write(&csv_path)?;
                    return Err(e.into());
                }
            };
            for (k, w) in adv.wrenches[bucket_mesh].iter().enumerate() {
                let t = adv.t_start + clock.time_at(k as u64);
                let tau = t - t0;
                let r = rates(&trajectory, tau, hinge, com);
                if r.lip_velocity.length() > 1e-9 {
                    acc.direction = r.lip_velocity.normalize();
                }
                let (p_particles, p_weight) = metrics::drive_power(w, &r, mass, gravity);
                let res = metrics::resistance(w.force, acc.direction);
                acc.energy_particles += p_particles * dt;
                acc.energy_weight += p_weight * dt;
                acc.energy_path += res * r.lip_velocity.length() * dt;
                acc.steps += 1;
                acc.force += w.force;
                acc.torque += w.torque;
                acc.resistance += res;
                acc.resistance_peak = acc.resistance_peak.max(res);
                acc.power += p_particles + p_weight;
                if tau >= work_start && tau <= duration {
                    acc.sampled.push(tau - work_start, res);
                    if res > acc.f_max {
                        acc.f_max = res;
                        acc.f_max_at = tau;
                    }
                    acc.force_max = acc.force_max.max(w.force.length());
                }
            }
            done += adv.steps;
        }
        let tau = clock.time_at(done);
        let particles = world.read_particles()?;
        load_now = metrics::load(bucket, &pose_at(tau), &particles);
        if ev.output {
            let (force, torque, res, res_peak, power) = acc.take_interval();
            let pose = pose_at(tau);
            table.push(vec![
                tau,
                pose.lip.x,
                pose.lip.z,
                pose.angle_rad.to_degrees(),
                force.x,
                force.y,
                force.z,
                torque.x,
                torque.y,
                torque.z,
                res,
                res_peak,
                power,
                acc.energy_particles + acc.energy_weight,
                acc.energy_particles,
                acc.energy_weight,
                load_now.bulk_m3(bulk_density),
                load_now.solid_m3,
                load_now.particles as f64,
            ])?;
            if table.rows().len().is_multiple_of(CSV_EVERY_ROWS) {
                table.write(&csv_path)?;
            }
        }
        if let Some(stem) = &ev.snapshot {
            render(&world, &particles, tau, stem, &mut snapshots)?;
        }
        on_progress(&ScoopProgress {
            done_steps: done,
            total_steps,
            t_s: tau,
            phase: phase_at(&phases, tau),
        });
        if done < total_steps && last_save.elapsed() >= every_save {
            // the rows so far go with it, and to the time series
            table.write(&csv_path)?;
            save_scoop_partial(
                &partial_path,
                &world,
                loaded,
                &pile_id,
                done,
                &acc,
                &table,
                &snapshots,
                wall_before + started.elapsed().as_secs_f64(),
            )?;
            last_save = Instant::now();
        }
    }
    table.write(&csv_path)?;
    write_force_png(&table, &out.join("force.png"), trajectory.method())?;

    let v_w = load_now.bulk_m3(bulk_density);
    let v_w_struck = load_now.struck_bulk_m3(bulk_density);
    let sampled = acc.sampled.peak();
    let zeta = v_w / capacity;
    let energy = acc.energy_particles + acc.energy_weight;
    let summary = ScoopSummary {
        scene: s.name.clone(),
        scene_file: loaded.origin.clone(),
        scene_hash: loaded.source_hash.clone(),
        method: trajectory.method().to_string(),
        adapter: ctx.describe(),
        particles: world.n_particles(),
        dt_s: dt,
        steps: done,
        wall_s: wall_before + started.elapsed().as_secs_f64(),
        v_w_m3: v_w,
        v_w_solid_m3: load_now.solid_m3,
        m_w_kg: load_now.mass_kg,
        held_particles: load_now.particles,
        held_in_heap_particles: load_now.heap_particles,
        capacity_m3: capacity,
        bulk_density_kg_m3: bulk_density,
        bulk_density_measured,
        full_bucket_rate: zeta,
        t_w_s: t_w,
        full_bucket_rate_per_s: zeta / t_w,
        f_max_n: acc.f_max,
        f_max_at_s: acc.f_max_at,
        force_max_n: acc.force_max,
        energy_j: energy,
        energy_particles_j: acc.energy_particles,
        energy_weight_j: acc.energy_weight,
        trajectory_s: duration,
        hold_s: s.hold_s,
        pile: ScoopPile {
            checkpoint: loaded.checkpoint.display().to_string(),
            scene: loaded.pile.origin.clone(),
            geometry: pile_geometry,
            geometry_measured: measured,
            formation: formed,
        },
        speeds,
        start_lip_m: [start.x, start.y],
        start_gap_m: pile_geometry.toe_x_m - start.x,
        bucket: BucketRecord {
            mass_kg: mass,
            hinge_m: bucket.hinge.to_array(),
            centre_of_mass_m: com3.to_array(),
            material: s.bucket_material.clone(),
            mid_plane_y_m: y0,
        },
        trajectory: trajectory.report(),
        snapshots,
        paper_table3: paper_table3(trajectory.method()).map(PaperRow::from_table3),
        plough_area_m2: plough.area_m2,
        plough,
        f_max_sampled_n: sampled.map(|s| s.0),
        f_max_sampled_at_s: sampled.map(|s| s.1 + work_start),
        f_max_sample_interval_s: SAMPLE_INTERVAL_S,
        energy_paper_j: acc.energy_path + acc.energy_weight,
        energy_path_j: acc.energy_path,
        v_w_struck_m3: v_w_struck,
        full_bucket_rate_struck: v_w_struck / capacity,
        full_bucket_rate_solid: load_now.solid_m3 / capacity,
    };
    crate::output::write_record_atomic(&summary_path, &summary)?;
    checkpoint::remove_progress(&partial_path);
    log::info!(
        "{}: V_w = {:.3e} m3 (zeta {:.1} %), t_w = {:.2} s, f_max = {:.2} N, energy {:.3} J, {:.0} s wall",
        trajectory.method(),
        v_w,
        100.0 * zeta,
        t_w,
        acc.f_max,
        energy,
        started.elapsed().as_secs_f64()
    );
    Ok(summary)
}
