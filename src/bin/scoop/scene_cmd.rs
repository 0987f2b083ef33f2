//! The commands on a plain scene: check, run, pile, and the theory.

use super::*;

pub(crate) fn check(path: &Path) -> Result<()> {
    let (loaded, prepared) = load(path)?;
    // as `scoop theory` reads it
    let theory =
        scoop::theory::record::params_from_scene(loaded.scene.theory.as_ref(), &loaded.origin)?;
    let s = &loaded.scene;
    let setup = &prepared.setup;
    let intervals = prepared.steps.div_ceil(prepared.output_steps);
    println!(
        "scene {} ({}), hash {}",
        s.name,
        path.display(),
        loaded.source_hash
    );
    println!(
        "particles {} (radius {:.3e} to {:.3e} m)",
        setup.particles.len(),
        setup
            .particles
            .iter()
            .map(|p| p.radius)
            .fold(f64::INFINITY, f64::min),
        setup.particles.iter().map(|p| p.radius).fold(0.0, f64::max)
    );
    if !setup.clumps.is_empty() {
        println!(
            "clumps {} (their components are the particles above)",
            setup.clumps.len()
        );
    }
    if let Some(last) = setup.release_s.last() {
        let later = setup.release_s.iter().filter(|&&t| t > 0.0).count();
        let mut waves: Vec<f64> = setup.release_s.clone();
        waves.dedup();
        println!(
            "poured: {later} of them enter after t = 0, in {} waves, the last at {last:.3} s",
            waves.len()
        );
    }
    let rayleigh = s.rayleigh_time_s().unwrap_or(f64::NAN);
    println!(
        "dt {:.3e} s ({:.3} of the Rayleigh time {:.3e} s), {} steps = {} s, output every {} steps ({} intervals)",
        prepared.dt,
        prepared.dt / rayleigh,
        rayleigh,
        prepared.steps,
        s.time.duration_s,
        prepared.output_steps,
        intervals
    );
    println!(
        "materials: {}",
        s.materials
            .iter()
            .map(|m| format!(
                "{} (rho {} kg/m3, G {:.3e} Pa, nu {})",
                m.name, m.density_kg_m3, m.shear_modulus_pa, m.poisson_ratio
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut walls: Vec<String> = s
        .planes
        .iter()
        .map(|p| format!("plane {} ({})", p.name, p.material))
        .collect();
    walls.extend(
        setup
            .meshes
            .iter()
            .map(|m| scoop::setup::MeshFineness::of(m, s.max_radius(), setup.skin).describe()),
    );
    println!(
        "walls: {}",
        if walls.is_empty() {
            "none".to_string()
        } else {
            walls.join(", ")
        }
    );
    let periodic: Vec<&str> = ["x", "y", "z"]
        .into_iter()
        .zip(s.domain.periodic)
        .filter_map(|(a, p)| p.then_some(a))
        .collect();
    println!(
        "domain {:?} to {:?} m{}, skin {:.3e} m, max_neighbours {}, rolling {:?}",
        s.domain.min_m,
        s.domain.max_m,
        if periodic.is_empty() {
            String::new()
        } else {
            format!(" (periodic along {})", periodic.join(", "))
        },
        setup.skin,
        setup.max_neighbours,
        setup.rolling
    );
    println!(
        "theory: {} (beta {} deg, width {} m, capacity {:.3e} m3, K0 {})",
        if s.theory.is_some() {
            "the scene's parameters"
        } else {
            "the paper's Appendix A"
        },
        theory.beta_deg,
        theory.width_m,
        theory.capacity_m3,
        theory.k0
    );
    println!("ok");
    Ok(())
}

pub(crate) fn theory(scene: Option<&Path>, out: &Path) -> Result<()> {
    let params = match scene {
        Some(path) => {
            let loaded = scoop::scene::load_scene(path)?;
            scoop::theory::record::params_from_scene(loaded.scene.theory.as_ref(), &loaded.origin)?
        }
        None => scoop::theory::TheoryParams::default(),
    };
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the output folder '{}'", out.display()))?;
    let record = scoop::theory::record::write_theory(&params, out)?;
    let kind = |k: scoop::theory::StationaryKind| match k {
        scoop::theory::StationaryKind::Min => "min",
        scoop::theory::StationaryKind::Max => "max",
        scoop::theory::StationaryKind::Inflection => "inflection",
    };
    println!(
        "omega = {:.4} deg; stationary points (mm): {}; l_opt = {:.1} mm (paper: 28.1 and 115.0 mm); wrote {}",
        record.omega_deg,
        record
            .stationary_points_mm
            .iter()
            .map(|s| format!("{:.1} ({})", s.l_mm, kind(s.kind)))
            .collect::<Vec<_>>()
            .join(", "),
        record.l_opt_mm,
        out.join("theory.json").display()
    );
    Ok(())
}

pub(crate) fn pile(scene: &Path, out: &Path, adapter: Option<AdapterChoice>) -> Result<()> {
    let (loaded, prepared) = load(scene)?;
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    let total = prepared.steps;
    let dt = prepared.dt;
    log::info!(
        "forming pile '{}' on {} (at most {:.2} s, {total} steps), into {}",
        loaded.scene.name,
        ctx.describe(),
        loaded.scene.time.duration_s,
        out.display()
    );
    let mut reporter = Reporter::new(total);
    let report = scoop::pile::build::form_prepared_pile(&ctx, &loaded, prepared, out, |t, ke| {
        reporter.update(
            scoop::engine::Clock::new(dt).step_nearest(t).min(total),
            t,
            ke,
        )
    });
    reporter.finish();
    let report = report?;
    let f = &report.formation;
    log::info!(
        "{} at t = {:.3} s: {} particles, mean kinetic energy {:.3e} J, angle of repose (profile) {}, bulk density {}; wrote {} and {}",
        if f.settled { "settled" } else { "NOT settled" },
        f.time_s,
        f.particles.len(),
        f.mean_kinetic_energy_j,
        report
            .angle_profile_deg
            .map_or("n/a".into(), |a| format!("{a:.1} deg")),
        report
            .bulk_density_kg_m3
            .map_or("n/a".into(), |d| format!("{d:.0} kg/m3")),
        report.checkpoint.display(),
        out.join("pile.json").display()
    );
    if !f.settled {
        anyhow::bail!(
            "the pile did not settle within time.duration_s = {} s (mean kinetic energy {:.3e} J per particle, threshold {:.3e} J); \
             the checkpoint holds the state reached: lengthen time.duration_s or raise pile.settle_kinetic_energy_j",
            loaded.scene.time.duration_s,
            f.mean_kinetic_energy_j,
            loaded.scene.pile.settle_kinetic_energy_j
        );
    }
    Ok(())
}

pub(crate) fn run(
    scene: &Path,
    out: &Path,
    adapter: Option<AdapterChoice>,
    vtk: bool,
    snapshots: bool,
) -> Result<()> {
    let (loaded, prepared) = load(scene)?;
    let choice = choose_adapter(adapter)?;
    // the adapter first: a refusal there leaves no folder behind
    let ctx = GpuContext::new(choice)?;
    let mut reporter = Reporter::new(prepared.steps);
    let result = scoop::simulation::run_scene(
        &ctx,
        &loaded,
        prepared,
        out,
        scoop::simulation::IntervalExtras { vtk, snapshots },
        |p| reporter.update(p.done_steps, p.t_s, p.mean_kinetic_energy_j),
    );
    reporter.finish();
    result?;
    Ok(())
}
