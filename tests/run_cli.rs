//! `scoop run` on a plain scene, through the command line.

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
