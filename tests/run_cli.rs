//! `scoop run` on a plain scene, through the command line.

mod common;
use common::*;
use std::path::Path;

/// An output interval longer than one `advance` may cover (`MAX_ADVANCE_STEPS`)
/// is stepped in pieces: a sphere resting on a plate for 70,000 steps in one
/// interval gives one row whose interval mean is the run's mean, the plate
/// carrying the sphere's weight (1%), the last and the peak force alike.
#[test]
fn an_output_interval_longer_than_one_advance_is_stepped_in_pieces() {
    let exe = env!("CARGO_BIN_EXE_scoop");
    let dir = std::env::temp_dir().join(format!("scoop_run_cli_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let steps = 70_000u64;
    assert!(steps > scoop::engine::MAX_ADVANCE_STEPS);
    let dt = 2e-5;
    let r = 0.003f64;
    // the sphere starts at its static overlap on the plate, so it is at rest
    let scene = format!(
        r#"{{
  "name": "resting",
  "materials": [
    {{"name": "ore", "density_kg_m3": 3940, "shear_modulus_pa": 5e7, "poisson_ratio": 0.25}},
    {{"name": "steel", "density_kg_m3": 7850, "shear_modulus_pa": 1e10, "poisson_ratio": 0.3}}],
  "interactions": [{{"materials": ["ore", "steel"], "restitution": 0.5, "static_friction": 0.5}},
    {{"materials": ["ore", "ore"], "restitution": 0.5, "static_friction": 0.5}}],
  "domain": {{"min_m": [-0.02, -0.02, -0.01], "max_m": [0.02, 0.02, 0.02]}},
  "time": {{"duration_s": {d}, "output_interval_s": {d}, "dt_s": {dt}}},
  "meshes": [{{"name": "plate", "material": "steel",
    "geometry": {{"plate": {{"center_m": [0, 0, 0], "size_m": [0.03, 0.03], "normal": [0, 0, 1]}}}}}}],
  "particles": [{{"list": {{"material": "ore", "particles": [{{"position_m": [0, 0, {z}], "radius_m": {r}}}]}}}}]
}}"#,
        d = steps as f64 * dt,
        z = r - 5.9e-7,
    );
    let path = dir.join("resting.json");
    std::fs::write(&path, scene).unwrap();
    let out = dir.join("run");
    let status = std::process::Command::new(exe)
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .env("LP_NUM_THREADS", "1")
        .status()
        .unwrap();
    assert!(status.success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps"], steps);
    assert_eq!(summary["intervals"], 1);
    let weight = 3940.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * 9.81;
    let plate = &summary["meshes"][0];
    let fz = |w: &serde_json::Value| w["force_N"][2].as_f64().unwrap();
    let run_mean = fz(&plate["run_mean"]);
    assert!(
        (-run_mean - weight).abs() < 0.01 * weight,
        "run mean {run_mean} N, weight {weight} N"
    );
    assert!((-fz(&plate["final"]) - weight).abs() < 0.01 * weight);
    let peak = plate["peak_force_N"].as_f64().unwrap();
    assert!(peak >= -run_mean && peak < 1.05 * weight, "peak {peak} N");
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 1);
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let interval_mean = rows[0][col("plate_mean_fz_N")];
    assert!(
        (interval_mean - run_mean).abs() <= 1e-9 * run_mean.abs(),
        "the interval's mean {interval_mean} against the run's {run_mean}"
    );
    assert_eq!(rows[0][col("plate_peak_force_N")], peak);
    let _ = std::fs::remove_dir_all(Path::new(&dir));
}

/// A plain run killed (SIGKILL) part way and run again into the same
/// folder goes on from the progress it saved (`SCOOP_AUTOSAVE_S=0`: at every
/// output) and ends with the time series and summary values of a run that
/// went through, byte for byte.
#[test]
fn a_plain_run_killed_part_way_continues_to_the_uninterrupted_results() {
    let dir = std::env::temp_dir().join(format!("scoop_run_resume_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // 400 spheres falling into an open box: the box (a mesh) carries them
    let scene = r#"{
  "name": "falling_into_a_box",
  "materials": [
    {"name": "ore", "density_kg_m3": 3940, "shear_modulus_pa": 5e7, "poisson_ratio": 0.25},
    {"name": "steel", "density_kg_m3": 7850, "shear_modulus_pa": 1e10, "poisson_ratio": 0.3}],
  "interactions": [{"materials": ["ore", "ore"], "restitution": 0.5, "static_friction": 0.5, "rolling_friction": 0.1},
    {"materials": ["ore", "steel"], "restitution": 0.5, "static_friction": 0.4}],
  "domain": {"min_m": [0, 0, 0], "max_m": [0.06, 0.06, 0.1]},
  "time": {"duration_s": 0.12, "output_interval_s": 0.005},
  "meshes": [{"name": "box", "material": "steel",
    "geometry": {"box": {"center_m": [0.03, 0.03, 0.05], "size_m": [0.06, 0.06, 0.1], "open_top": true}}}],
  "particles": [{"lattice": {"material": "ore", "region": {"min_m": [0.001, 0.001, 0.001], "max_m": [0.059, 0.059, 0.08]},
    "radius_m": 0.003, "radius_spread": 0.05, "count": 400, "seed": 4}}]
}"#;
    let path = dir.join("box.json");
    std::fs::write(&path, scene).unwrap();
    let run = |out: &str, autosave: &str, log: &str| {
        let out = dir.join(out);
        scoop_logged(
            &[
                "run".as_ref(),
                path.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
            ],
            autosave,
            &dir.join(log),
        )
    };
    assert!(run("a", "1000", "a.log").status().unwrap().success());
    // killed once the box carries weight in the saved tally (its summed
    // force is the tally's 10th value: steps, then last force and torque,
    // then the summed force)
    let partial = dir.join("b/run.partial");
    let mut child = run("b", "0", "b0.log").spawn().unwrap();
    kill_when(&mut child, "a tally with the box's load", || {
        saved_progress(&partial)
            .and_then(|f| f["tally_bits"][9].as_u64())
            .is_some_and(|bits| f64::from_bits(bits) != 0.0)
    });
    assert!(!dir.join("b/summary.json").exists(), "killed after the end");
    assert!(run("b", "0", "b1.log").status().unwrap().success());
    let log = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    assert!(
        log("b1.log").contains("continuing the run saved in"),
        "{}",
        log("b1.log")
    );
    assert!(!partial.exists(), "the progress file outlived the run");
    assert_same_results(
        &dir.join("a"),
        &dir.join("b"),
        &[
            "status",
            "steps",
            "intervals",
            "final_mean_kinetic_energy_J",
            "meshes",
        ],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--vtk` with a file where DIR/vtk would go is refused before the first
/// step, as `--snapshots` is: no time series, no summary, the file left as
/// it was.
#[test]
fn a_vtk_folder_that_cannot_be_made_is_refused_before_any_step() {
    let exe = env!("CARGO_BIN_EXE_scoop");
    let dir = std::env::temp_dir().join(format!("scoop_run_cli_vtk_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.join("run");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("vtk"), "a file of the user's").unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bed.json");
    let result = std::process::Command::new(exe)
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--vtk",
        ])
        .env("LP_NUM_THREADS", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{err}");
    assert!(
        err.contains("cannot create the VTK folder") && err.contains("--vtk"),
        "{err}"
    );
    assert!(!out.join("timeseries.csv").exists());
    assert!(!out.join("summary.json").exists());
    assert_eq!(
        std::fs::read_to_string(out.join("vtk")).unwrap(),
        "a file of the user's"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
