//! The study's commands: the report, the sensitivity to a label, the
//! optimiser and the calibration.

use super::*;

pub(crate) fn report_command(
    methods: &Path,
    depths: Option<&Path>,
    theory: Option<&Path>,
    out: &Path,
    label: Option<&str>,
) -> Result<scoop::report::record::Report> {
    let params = match theory {
        Some(path) => {
            let loaded = scoop::scene::load_scene(path)?;
            scoop::theory::record::params_from_scene(loaded.scene.theory.as_ref(), &loaded.origin)?
        }
        None => scoop::theory::TheoryParams::default(),
    };
    let m = scoop::report::read_groups(methods).with_context(|| {
        format!(
            "reading the method runs under '{}' (the --out folder of `scoop sweep scenes/sweeps/methods.json`)",
            methods.display()
        )
    })?;
    let d = match depths {
        Some(p) => scoop::report::read_groups(p).with_context(|| {
            format!(
                "reading the insertion-depth runs under '{}' (the --out folder of `scoop sweep \
                 scenes/sweeps/depths.json`)",
                p.display()
            )
        })?,
        None => Vec::new(),
    };
    if m.is_empty() {
        anyhow::bail!(
            "no finished run under '{}' (a run is a folder with a summary.json): run `scoop sweep \
             scenes/sweeps/methods.json --out {}` first, or give the folder it wrote",
            methods.join("runs").display(),
            methods.display()
        );
    }
    let (m, d) = match label {
        Some(label) => (
            scoop::report::with_label(m, label, methods)?,
            match depths {
                Some(p) => scoop::report::with_label(d, label, p)?,
                None => d,
            },
        ),
        None => (m, d),
    };
    let report = scoop::report::write_report(&m, &d, &params, out)?;
    for c in &report.conclusions {
        println!("{}: {} ({})", c.claim, c.verdict(), c.evidence);
    }
    println!("wrote {}", out.join("report.md").display());
    Ok(report)
}

/// `scoop report --labels`: a report a label, then their comparison.
pub(crate) fn sensitivity_command(
    methods: &Path,
    depths: Option<&Path>,
    theory: Option<&Path>,
    out: &Path,
    labels: &[String],
) -> Result<()> {
    if labels.is_empty() || labels.iter().any(|l| l.trim().is_empty()) {
        anyhow::bail!("--labels needs names, e.g. --labels none,cdt");
    }
    let groups = scoop::report::read_groups(methods)?;
    let mut parts = Vec::new();
    for label in labels {
        // a label whose every run failed (no pile it can start on, say) is
        // a column of dashes, said so, not the end of the comparison
        if let Err(e) = scoop::report::with_label(groups.clone(), label, methods) {
            log::warn!("label {label}: {e}; its column stays empty");
            parts.push(scoop::report::sensitivity::ReportParts::default());
            continue;
        }
        println!("label {label}:");
        let report = report_command(methods, depths, theory, &out.join(label), Some(label))?;
        parts.push(scoop::report::sensitivity::ReportParts::from(&report));
    }
    scoop::report::sensitivity::write_sensitivity(labels, &parts, out)?;
    println!("wrote {}", out.join("sensitivity.md").display());
    Ok(())
}

// ---------------------------------------------------------------- optimise

#[allow(clippy::too_many_arguments)]
pub(crate) fn optimise_command(
    scene: &Path,
    out: &Path,
    l_mm: &[f64],
    l_tol_mm: f64,
    min_fill: Option<f64>,
    (speed, speed_tol, rounds): (Option<&[f64]>, f64, usize),
    (max_evals, replicas, side_by_side): (usize, usize, bool),
    adapter: Option<AdapterChoice>,
) -> Result<()> {
    // the options were checked by clap and check_options
    let loaded = scoop::scooping::load_scoop_scene(scene)?;
    let (lo, hi) = (l_mm[0] / 1000.0, l_mm[1] / 1000.0);
    let speed_range = speed.map(|v| (v[0], v[1]));
    let options = scoop::optimise::OptimiseOptions {
        objective: match min_fill {
            Some(min_fill) => scoop::optimise::Objective::EnergyWithMinFill { min_fill },
            None => scoop::optimise::Objective::EnergyPerMass,
        },
        l_range: (lo, hi),
        l_tol: l_tol_mm / 1000.0,
        speed_range,
        speed_tol,
        max_evals,
        rounds,
        replicas,
        side_by_side,
    };
    // refuse a scene of another method before opening the GPU
    scoop::optimise::variant(&loaded, lo, None)?;
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    let result = scoop::optimise::optimise_scoop(&ctx, &loaded, &options, out, |k, l, v| {
        log::info!(
            "evaluation {k}: l = {:.2} mm{}",
            1000.0 * l,
            v.map_or(String::new(), |v| format!(", forward speed {v:.3} m/s"))
        );
    })?;
    let optimum = result
        .optimum
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("the search ended without an optimum"))?;
    println!(
        "optimum: l = {:.1} mm{} (objective {:.4}{}) after {} evaluations; the theory's optimum (paper's parameters) is {:.1} mm; wrote {}",
        1000.0 * optimum.l_opt_m,
        optimum
            .forward_m_s_opt
            .map_or(String::new(), |v| format!(", forward speed {v:.3} m/s")),
        optimum.objective_opt,
        optimum
            .objective_opt_error
            .map_or(String::new(), |e| format!(
                " +- {e:.4} over {replicas} replicas"
            )),
        result.evaluations.len(),
        1000.0 * optimum.theory_l_opt_m.unwrap_or(f64::NAN),
        out.join("optimise.json").display()
    );
    if let Some(r) = &optimum.optimum_resolution
        && let (Some(e), Some(resolved)) = (r.difference_error, r.resolved)
    {
        println!(
            "the runner-up, l = {:.1} mm, is worse by {:.4} +- {e:.4}: the optimum is {}",
            1000.0 * r.runner_up.l_m,
            r.difference,
            if resolved {
                "resolved (more than twice the error)"
            } else {
                "NOT resolved from it (within twice the error: more replicas, or finer particles)"
            }
        );
    }
    Ok(())
}

pub(crate) fn calibrate_command(
    scene: &Path,
    out: &Path,
    options: scoop::calibrate::CalibrationOptions,
    adapter: Option<AdapterChoice>,
) -> Result<()> {
    let loaded = scoop::scene::load_scene(scene)?;
    // every test scene the search can make is checked before the adapter
    // (built and prepared: the time step is checked against the test's fall)
    for value in [options.range.0, options.range.1] {
        let test = scoop::calibrate::test_scene(&loaded, &options, value, 1)?;
        scoop::setup::prepare(&test)?;
    }
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the folder '{}'", out.display()))?;
    let record = scoop::calibrate::calibrate(&ctx, &loaded, &options, out, |value, seed| {
        log::info!(
            "test pile: {} = {value:.4}, seed {seed}",
            options.parameter.name()
        );
    })?;
    let r = record
        .result
        .as_ref()
        .expect("a finished calibration has a result");
    println!(
        "{}: {} = {:.4} gives {:.2}{} deg (target {:.1} +- {:.1}){}; {}; {} trials; wrote {}",
        if r.converged {
            "calibrated"
        } else {
            "NOT calibrated"
        },
        options.parameter.name(),
        r.chosen.value,
        r.chosen.mean_deg,
        r.chosen
            .sem_deg
            .map_or(String::new(), |e| format!(" +- {e:.2}")),
        options.target_deg,
        options.tolerance_deg,
        r.interpolated_value
            .map_or(String::new(), |x| format!(", interpolated {x:.4}")),
        r.reason,
        record.trials.len(),
        out.join("calibration.json").display()
    );
    if !r.converged {
        anyhow::bail!(
            "the calibration did not reach the target within the tolerance ({}); what it found is in {}",
            r.reason,
            out.join("calibration.json").display()
        );
    }
    Ok(())
}

/// The study's commands: the report of the paper's results, the
/// optimiser of the three-phase path, the calibration of the pile.
pub fn study(command: Command) -> Result<()> {
    match command {
        Command::Report {
            methods,
            depths,
            theory,
            out,
            label,
            labels,
        } => match labels {
            Some(labels) => sensitivity_command(
                &methods,
                depths.as_deref(),
                theory.as_deref(),
                &out,
                &labels,
            ),
            None => report_command(
                &methods,
                depths.as_deref(),
                theory.as_deref(),
                &out,
                label.as_deref(),
            )
            .map(|_| ()),
        },
        Command::Convergence { sizes, out } => {
            let c = scoop::report::convergence::write_convergence(&sizes, &out)?;
            for s in c.series.iter().filter(|s| s.measure == "energy_J") {
                log::info!(
                    "{}: energy {}",
                    s.run,
                    match s.converged_from_width_over_diameter {
                        Some(w) => format!("converged from W/d = {w:.1}"),
                        None => "not converged over these sizes".into(),
                    }
                );
            }
            log::info!(
                "wrote {}, convergence.md and convergence.png",
                out.join("convergence.json").display()
            );
            Ok(())
        }
        Command::Optimise {
            scene,
            out,
            l_mm,
            l_tol_mm,
            min_fill,
            speed,
            max_evals,
            rounds,
            speed_tol,
            replicas,
            batch,
            adapter,
        } => optimise_command(
            &scene,
            &out,
            &l_mm,
            l_tol_mm,
            min_fill,
            (speed.as_deref(), speed_tol, rounds),
            (max_evals, replicas, batch),
            adapter,
        ),
        Command::Calibrate {
            scene,
            out,
            target_repose_deg,
            method,
            parameter,
            range,
            tolerance_deg,
            resolution,
            seeds,
            max_trials,
            particles,
            pour_rate,
            adapter,
        } => calibrate_command(
            &scene,
            &out,
            scoop::calibrate::CalibrationOptions {
                method,
                parameter,
                target_deg: target_repose_deg,
                tolerance_deg,
                range: range.map_or(parameter.default_range(), |v| (v[0], v[1])),
                resolution,
                seeds,
                max_trials,
                particles,
                pour_rate_kg_s: pour_rate,
            },
            adapter,
        ),
        _ => unreachable!("dispatch passes only the study's commands"),
    }
}
