//! The commands on a scoop scene: check, run, preview.

use super::*;

pub(crate) fn check_scoop(path: &Path) -> Result<()> {
    let loaded = scoop::scooping::load_scoop_scene(path)?;
    let s = &loaded.scoop;
    println!(
        "scoop scene {} ({}): method {}, bucket capacity {:.4e} m3, mass {} kg, material {}",
        s.name,
        loaded.origin,
        s.trajectory.method(),
        loaded.bucket.struck_capacity_m3(),
        loaded.bucket.spec.mass_kg,
        s.bucket_material
    );
    let fineness = scoop::setup::MeshFineness::of_triangles(
        "bucket",
        &loaded.bucket.vertices,
        &loaded.bucket.triangles,
        loaded.pile.scene.max_radius(),
        loaded.pile.scene.skin_m(),
    );
    println!("{}", fineness.describe());
    if let Some(w) = fineness.warning() {
        log::warn!("{w}");
    }
    let speeds = loaded.speeds();
    println!(
        "speeds: forward {} m/s, tilt {:.4} rad/s, lift {} m/s, ramps {} s; hold {} s after the trajectory",
        speeds.forward_m_s, speeds.tilt_rad_s, speeds.lift_m_s, speeds.ramp_s, s.hold_s
    );
    // what `scoop run` would refuse before its first step is an error here too
    let path = scoop::scooping::check_scoop_path(&loaded)?;
    match &path {
        None => println!(
            "pile scene {} (hash {}); checkpoint {} missing: `scoop run` forms the pile first (into {}), \
             and checks the path on it then",
            loaded.pile.origin,
            loaded.pile.source_hash,
            loaded.checkpoint.display(),
            scoop::scooping::formation_dir(&loaded.checkpoint).display()
        ),
        Some(p) => {
            println!(
                "pile scene {} (hash {}); checkpoint {}: {} particles at t = {:.4} s",
                loaded.pile.origin,
                loaded.pile.source_hash,
                loaded.checkpoint.display(),
                p.pile_particles,
                p.pile_time_s
            );
            let g = &p.pile_geometry;
            println!(
                "path on it: {} phases, {:.3} s; pile toe at x = {:.4} m, slope {:.1} deg, crest {:.3} m; \
                 bucket top speed {:.3} m/s",
                p.phases,
                p.duration_s,
                g.toe_x_m,
                g.repose_deg,
                g.crest_height_m,
                p.bucket_top_speed_m_s
            );
            println!(
                "plough check: the plates drive through {:.2} cm2 of ore the lip has not cut{}",
                p.plough.area_m2 * 1e4,
                p.plough
                    .worst_phase
                    .as_ref()
                    .map_or(String::new(), |w| format!(" (most in phase {w})"))
            );
        }
    }
    println!("ok");
    Ok(())
}

/// `vtk`: a ParaView series, every so many seconds (None in it: the
/// scene's output interval).
pub(crate) fn run_scoop(
    scene: &Path,
    out: &Path,
    adapter: Option<AdapterChoice>,
    vtk: Option<Option<f64>>,
    no_animation: bool,
) -> Result<()> {
    let mut loaded = scoop::scooping::load_scoop_scene(scene)?;
    if no_animation {
        loaded.scoop.animation = None;
    }
    if let Some(every) = vtk {
        loaded.scoop.vtk_every_s = Some(every.unwrap_or(loaded.scoop.output_interval_s));
    }
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    log::info!(
        "scoop '{}' ({}) on {}, into {}",
        loaded.scoop.name,
        loaded.scoop.trajectory.method(),
        ctx.describe(),
        out.display()
    );
    let pile_bar: std::cell::RefCell<Option<Reporter>> = std::cell::RefCell::new(None);
    let mut bar: Option<Reporter> = None;
    let pile_total = (loaded.pile.scene.time.duration_s
        + loaded
            .pile
            .scene
            .pile
            .cut
            .as_ref()
            .map_or(0.0, |c| c.relax_max_s))
        / loaded.pile.scene.time_step_s().unwrap_or(1.0);
    let pile_dt = loaded.pile.scene.time_step_s().unwrap_or(1.0);
    let summary = scoop::scooping::run_scoop(
        &ctx,
        &loaded,
        out,
        |t, ke| {
            pile_bar
                .borrow_mut()
                .get_or_insert_with(|| Reporter::new(pile_total.ceil() as u64))
                .update(scoop::engine::Clock::new(pile_dt).step_nearest(t), t, ke);
        },
        |p| {
            if let Some(b) = pile_bar.borrow_mut().take() {
                b.finish();
            }
            bar.get_or_insert_with(|| Reporter::new(p.total_steps))
                .update_phase(p.done_steps, p.t_s, p.phase);
        },
    );
    if let Some(b) = bar {
        b.finish();
    }
    let summary = summary?;
    println!(
        "{}: V_w = {:.3e} m3, zeta = {:.1} %, t_w = {:.2} s, f_max = {:.2} N, zeta_bar = {:.2} %/s, energy = {:.3} J; \
         {} particles, {} steps in {:.0} s on {}; wrote {}",
        summary.method,
        summary.v_w_m3,
        100.0 * summary.full_bucket_rate,
        summary.t_w_s,
        summary.f_max_n,
        100.0 * summary.full_bucket_rate_per_s,
        summary.energy_j,
        summary.particles,
        summary.steps,
        summary.wall_s,
        ctx.describe(),
        out.join("summary.json").display()
    );
    Ok(())
}

pub(crate) fn preview_scoop(
    scene: &Path,
    out: &Path,
    form_pile: bool,
    adapter: Option<AdapterChoice>,
) -> Result<()> {
    let loaded = scoop::scooping::load_scoop_scene(scene)?;
    if !form_pile {
        // before any adapter: a missing or unusable checkpoint is refused
        scoop::scooping::check_scoop_path(&loaded)?.ok_or_else(|| {
            anyhow::anyhow!(
                "no pile checkpoint at {}: form it first (`scoop pile {} --out DIR`, with pile.checkpoint set to \
                 DIR/{}; or `scoop run` of this scene), or pass --form-pile to form it now (minutes)",
                loaded.checkpoint.display(),
                loaded.pile.origin,
                loaded.pile.scene.pile.checkpoint
            )
        })?;
    }
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    let doc = scoop::scooping::preview_scoop(&ctx, &loaded, out, form_pile, |_, _| {})?;
    let phases = doc.trajectory.phases.len();
    println!(
        "{}: {} phases, {:.3} s, bucket top speed {:.3} m/s, start lip at ({:.4}, {:.4}) m, ploughs {:.2} cm2; wrote {} and {}",
        doc.method,
        phases,
        doc.trajectory.duration_s,
        doc.bucket_top_speed_m_s,
        doc.start_lip_m[0],
        doc.start_lip_m[1],
        doc.plough_area_m2 * 1e4,
        out.join("preview.png").display(),
        out.join("path.json").display()
    );
    Ok(())
}
