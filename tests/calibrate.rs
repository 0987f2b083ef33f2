//! `scoop calibrate` on a small pile: real test piles formed, their angles
//! measured by the image method, the record written after every trial, and
//! a second run reading every pile back instead of forming it again.

mod common;
use common::*;
use scoop::calibrate::{CalibrationOptions, Parameter, TestMethod, calibrate};
use std::path::Path;

/// Large, soft spheres (r = 20 mm, G = 5 MPa) so that a test pile of 400
/// takes seconds; the recipe scales with the diameter.
const COARSE_ORE: &str = r#"{
  "name": "coarse ore",
  "materials": [
    {"name": "ore", "density_kg_m3": 3940.0, "shear_modulus_pa": 5.0e6, "poisson_ratio": 0.25},
    {"name": "steel", "density_kg_m3": 7850.0, "shear_modulus_pa": 1.0e10, "poisson_ratio": 0.30}
  ],
  "interactions": [
    {"materials": ["ore", "ore"], "restitution": 0.5, "static_friction": 0.9, "rolling_friction": 0.15},
    {"materials": ["ore", "steel"], "restitution": 0.5, "static_friction": 0.4, "rolling_friction": 0.05}
  ],
  "domain": {"min_m": [0, 0, 0], "max_m": [1, 1, 1]},
  "time": {"duration_s": 1.0, "output_interval_s": 0.1, "rayleigh_fraction": 0.07},
  "planes": [{"name": "floor", "point_m": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"}],
  "particles": [{"lattice": {"material": "ore", "region": {"min_m": [0.1, 0.1, 0.1], "max_m": [0.5, 0.5, 0.5]},
                 "radius_m": 0.02, "radius_spread": 0.1}}]
}"#;

/// Two trials (the range's ends) against a target beyond both: the search
/// stops there and says so; rolling friction 0.5 stands steeper than none;
/// every pile has its folder, pile.json and repose.png; calibration.json
/// holds both trials and calibration.png is drawn. Run again into the same
/// folder, every pile is read back and the record is the same.
#[test]
fn a_small_calibration_forms_measures_and_resumes() {
    let ctx = context();
    let dir = std::env::temp_dir().join(format!("scoop_calibrate_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let base = scoop::scene::parse_scene(COARSE_ORE, "coarse.json", Path::new(".")).unwrap();
    let options = CalibrationOptions {
        method: TestMethod::Pour,
        parameter: Parameter::RollingFriction,
        target_deg: 80.0,
        tolerance_deg: 1.0,
        range: (0.0, 0.5),
        resolution: 0.01,
        seeds: 1,
        max_trials: 2,
        particles: 400,
        pour_rate_kg_s: None,
    };
    let out = dir.join("cal");
    std::fs::create_dir_all(&out).unwrap();
    let mut formed = 0;
    let first = calibrate(&ctx, &base, &options, &out, |_, _| formed += 1).unwrap();
    assert_eq!(formed, 2);
    let result = first.result.as_ref().unwrap();
    assert!(!result.converged);
    assert!(result.reason.contains("outside"), "{}", result.reason);
    assert_eq!(first.trials.len(), 2);
    let (none, half) = (&first.trials[0], &first.trials[1]);
    eprintln!(
        "coarse ore: {:.2} deg without rolling friction, {:.2} deg at 0.5 ({:.1} s, {:.1} s)",
        none.mean_deg, half.mean_deg, none.piles[0].wall_s, half.piles[0].wall_s
    );
    assert!(
        none.mean_deg > 5.0 && half.mean_deg < 60.0,
        "{none:?} {half:?}"
    );
    assert!(half.mean_deg > none.mean_deg + 3.0, "{none:?} {half:?}");
    for t in &first.trials {
        let p = &t.piles[0];
        assert!(!p.reused);
        assert!(p.folder.join("pile.json").exists() && p.folder.join("repose.png").exists());
    }
    assert!(out.join("calibration.png").exists());
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("calibration.json")).unwrap())
            .unwrap();
    assert_eq!(record["trials"].as_array().unwrap().len(), 2);
    assert_eq!(record["options"]["parameter"], "rolling_friction");
    // again: nothing formed, the same angles
    let again = calibrate(&ctx, &base, &options, &out, |_, _| {}).unwrap();
    assert!(
        again
            .trials
            .iter()
            .all(|t| t.piles.iter().all(|p| p.reused))
    );
    let angles = |c: &scoop::calibrate::Calibration| -> Vec<f64> {
        c.trials.iter().map(|t| t.mean_deg).collect()
    };
    assert_eq!(angles(&again), angles(&first));
    // at half the recipe's rate: piles of their own, the earlier ones kept
    let recipe_rate = first.pour_rate_kg_s.expect("the pour's rate is recorded");
    assert!(recipe_rate > 0.0);
    assert_eq!(record["pour_rate_kg_s"], recipe_rate);
    let slower = CalibrationOptions {
        pour_rate_kg_s: Some(recipe_rate / 2.0),
        ..options.clone()
    };
    let mut formed = 0;
    let slow = calibrate(&ctx, &base, &slower, &out, |_, _| formed += 1).unwrap();
    assert_eq!(formed, 2);
    assert_eq!(slow.pour_rate_kg_s, Some(recipe_rate / 2.0));
    for (t, t0) in slow.trials.iter().zip(&first.trials) {
        let (p, p0) = (&t.piles[0], &t0.piles[0]);
        assert!(!p.reused && p.folder != p0.folder, "{:?}", p.folder);
        assert!(p0.folder.join("pile.json").exists());
    }
    eprintln!(
        "at {:.3} kg/s: {:.2} and {:.2} deg; at {:.3} kg/s: {:.2} and {:.2} deg",
        recipe_rate,
        first.trials[0].mean_deg,
        first.trials[1].mean_deg,
        recipe_rate / 2.0,
        slow.trials[0].mean_deg,
        slow.trials[1].mean_deg
    );
    let _ = std::fs::remove_dir_all(&dir);
}
