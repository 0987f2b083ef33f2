//! The `scoop` command: run a scene, check a scene, benchmark the engine,
//! list the GPU adapters.

use anyhow::{Context as _, Result};
use clap::{CommandFactory as _, Parser, Subcommand};
use scoop::bench::{BedHeight, BenchCase, DEFAULT_SETTLE_STEPS, DEFAULT_STEPS, run_bench};
use scoop::gpu::{AdapterChoice, GpuContext};
use scoop::output::write_atomic;
use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

mod bench_cmd;
mod cli;
mod progress;
mod scene_cmd;
mod scoop_cmd;
mod study_cmd;
mod sweep_cmd;

use bench_cmd::*;
use cli::*;
use progress::*;
use scene_cmd::*;
use scoop_cmd::*;
use study_cmd::*;
use sweep_cmd::*;

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info")).init();
    let cli = Cli::parse();
    // a command-line mistake exits with status 2, as clap's own do
    if let Err((name, message)) = check_options(&cli.command) {
        let mut cmd = Cli::command();
        let sub = cmd
            .find_subcommand_mut(name)
            .map(|c| c.clone().bin_name(format!("scoop {name}")));
        sub.unwrap_or(cmd)
            .error(clap::error::ErrorKind::ValueValidation, message)
            .exit();
    }
    // a bad environment variable is an error before any work
    if let Err(e) = scoop::runner::autosave_every() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
    if let Err(e) = dispatch(cli.command) {
        eprintln!("error: {}", render_error(&e));
        std::process::exit(1);
    }
}

/// The command's work: running and checking scenes, benchmarks, sweeps
/// here; the study's report, optimiser and calibration in [`study`].
fn dispatch(command: Command) -> Result<()> {
    match command {
        Command::Run {
            scene,
            out,
            adapter,
            vtk,
            vtk_every,
            snapshots,
            no_animation,
            replicas,
            batch,
        } => {
            if let Some(k) = replicas {
                if let Err(e) = std::fs::metadata(&scene) {
                    anyhow::bail!(
                        "cannot read the scene '{}': {e}; check the path",
                        scene.display()
                    );
                }
                if file_kind(&scene) != Some(scoop::scene::FileKind::Scoop) {
                    anyhow::bail!(
                        "--replicas applies to scoop scenes (a replica group moves the bucket across the pile); {} is not one",
                        scene.display()
                    );
                }
                let sweep = scoop::sweep::replica_group(&scene, k)?;
                return run_sweep_command(sweep, &scene, &out, None, adapter, no_animation, batch);
            }
            if file_kind(&scene) == Some(scoop::scene::FileKind::Scoop) {
                if snapshots {
                    log::warn!(
                        "--snapshots applies to plain scenes; a scoop writes its snapshots at every phase change (and every snapshot_every_s)"
                    );
                }
                if let Some(e) = vtk_every
                    && !(e.is_finite() && e > 0.0)
                {
                    anyhow::bail!("--vtk-every must be a time in s > 0, got {e}");
                }
                run_scoop(
                    &scene,
                    &out,
                    adapter,
                    vtk.then_some(vtk_every),
                    no_animation,
                )
            } else {
                if no_animation {
                    log::warn!(
                        "--no-animation applies to scoops; a plain scene makes no animation"
                    );
                }
                if vtk_every.is_some() {
                    log::warn!(
                        "--vtk-every applies to scoops; a plain scene writes its VTK files at every output interval"
                    );
                }
                run(&scene, &out, adapter, vtk, snapshots)
            }
        }
        Command::Pile {
            scene,
            out,
            adapter,
        } => pile(&scene, &out, adapter),
        Command::Theory { scene, out } => theory(scene.as_deref(), &out),
        Command::Preview {
            scene,
            out,
            form_pile,
            adapter,
        } => preview_scoop(&scene, &out, form_pile, adapter),
        Command::Check { scene } => match file_kind(&scene) {
            Some(scoop::scene::FileKind::Scoop) => check_scoop(&scene),
            Some(scoop::scene::FileKind::Sweep) => check_sweep(&scene),
            _ => check(&scene),
        },
        Command::Bench {
            particles,
            steps,
            settle,
            adapter,
            out,
            clump,
            layers,
            rolling,
        } => bench(
            &particles,
            &BenchCase {
                settle_steps: settle,
                steps,
                clump,
                height: bed_height(layers),
                rolling,
            },
            adapter,
            out.as_deref(),
        ),
        Command::BenchExport {
            particles,
            layers,
            out,
        } => bench_export(particles, bed_height(layers), &out),
        Command::Adapters => adapters(),
        Command::Sweep {
            sweep,
            out,
            shard,
            jobs,
            adapter,
            no_animation,
            batch,
        } => {
            if jobs > 1 {
                sweep_jobs_command(&sweep, &out, jobs, adapter, no_animation, batch)
            } else {
                sweep_command(&sweep, &out, shard, adapter, no_animation, batch)
            }
        }
        Command::Merge { sweep, out, from } => merge_command(&sweep, &out, &from),
        command @ (Command::Report { .. }
        | Command::Convergence { .. }
        | Command::Optimise { .. }
        | Command::Calibrate { .. }) => study(command),
    }
}

/// The error and its causes, like `{e:#}`, but a cause whose text the
/// message already holds (the library's errors quote their sources) is left out.
fn render_error(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

fn choose_adapter(flag: Option<AdapterChoice>) -> Result<AdapterChoice> {
    match flag {
        Some(a) => Ok(a),
        None => AdapterChoice::from_env().context("SCOOP_ADAPTER"),
    }
}

fn load(path: &Path) -> Result<(scoop::scene::LoadedScene, scoop::setup::Prepared)> {
    let loaded = scoop::scene::load_scene(path)?;
    let prepared = scoop::setup::prepare(&loaded)?;
    Ok((loaded, prepared))
}

/// The kind of JSON file at `path` by its top-level keys (None: unreadable,
/// or keys that do not say; the plain scene's loader then says what is wrong).
fn file_kind(path: &Path) -> Option<scoop::scene::FileKind> {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| scoop::scene::FileKind::of(&v))
}
