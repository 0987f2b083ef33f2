//! Pile formation by the gate method on a small pile: it settles below the
//! threshold, is measured, and its checkpoint restarts bit-identically.

mod common;
use common::*;
use std::path::Path;

const PILE: &str = concat!(
    r#"{
  "name": "small_pile",
"#,
    crate::paper_ore_and_steel!(),
    r#"  "domain": {"min_m": [0, 0, 0], "max_m": [0.16, 0.05, 0.12]},
  "time": {"duration_s": 1.5, "output_interval_s": 0.05},
  "planes": [
    {"name": "floor", "point_m": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"},
    {"name": "front", "point_m": [0, 0, 0], "normal": [1, 0, 0], "material": "steel"},
    {"name": "back", "point_m": [0.16, 0, 0], "normal": [-1, 0, 0], "material": "steel"},
    {"name": "left", "point_m": [0, 0, 0], "normal": [0, 1, 0], "material": "steel"},
    {"name": "right", "point_m": [0, 0.05, 0], "normal": [0, -1, 0], "material": "steel"}
  ],
  "meshes": [{"name": "gate", "material": "steel",
    "geometry": {"plate": {"center_m": [0.11, 0.025, 0.06], "size_m": [0.05, 0.12], "normal": [1, 0, 0]}},
    "motion": {"linear": {"velocity_m_s": [0, 0, 1.0], "start_s": 0.05, "end_s": 0.25}}}],
  "particles": [{"lattice": {"material": "ore", "region": {"min_m": [0.111, 0.0005, 0.0005], "max_m": [0.1595, 0.0495, 0.11]},
    "radius_m": 0.003, "radius_spread": 0.05, "jitter": 0.4, "seed": 3}}],
  "pile": {"settle_kinetic_energy_j": 1e-8, "settle_after_s": 0.3, "check_interval_s": 0.02}
}"#
);

#[test]
fn a_gate_pile_settles_is_measured_and_restarts_bit_identically() {
    let ctx = context();
    let dir = std::env::temp_dir().join(format!("scoop_pile_test_{}", std::process::id()));
    let loaded = scoop::scene::parse_scene(PILE, "small_pile.json", Path::new(".")).unwrap();
    let mut report = scoop::pile::build::form_pile(&ctx, &loaded, &dir, |_, _| {}).unwrap();
    let f = &report.formation;
    eprintln!(
        "small pile: {} particles, settled {} at {:.3} s, ke {:.3e} J, angle (profile) {:?}, bulk density {:?}",
        f.particles.len(),
        f.settled,
        f.time_s,
        f.mean_kinetic_energy_j,
        report.angle_profile_deg,
        report.bulk_density_kg_m3
    );
    assert!(f.settled, "the pile should settle within the time limit");
    assert!(f.mean_kinetic_energy_j < 1e-8);
    assert!(f.time_s >= 0.3);
    // the ore ran out from behind the gate: some of it lies in front of x = 0.11
    let ran_out = f.particles.iter().filter(|p| p.position.x < 0.1).count();
    eprintln!("{ran_out} particles ran out in front of the gate");
    assert!(ran_out > 20);
    let angle = report.angle_profile_deg.expect("a profile angle");
    assert!((10.0..45.0).contains(&angle), "angle of repose {angle}");
    let image_angle = report.angle_image_deg.expect("an image angle");
    eprintln!(
        "small pile: angle of repose from the image {image_angle:.2} deg, from the profile {angle:.2} deg"
    );
    for png in ["pile.png", "repose.png"] {
        let img = image::open(dir.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
        assert_eq!(img.width(), scoop::pile::build::SNAPSHOT_WIDTH_PX, "{png}");
    }

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("pile.json")).unwrap()).unwrap();
    for key in [
        "particles",
        "settle_time_s",
        "mean_kinetic_energy_J",
        "angle_of_repose_image_deg",
        "angle_of_repose_profile_deg",
        "bulk_density_kg_m3",
        "adapter",
        "wall_s",
    ] {
        assert!(summary.get(key).is_some(), "pile.json lacks {key}");
    }

    // restart from the file and continue: bit-identical to continuing in memory
    let ckpt =
        scoop::pile::checkpoint::load(&dir.join("pile.ckpt"), Some(&loaded.source_hash)).unwrap();
    let mut restarted =
        scoop::engine::World::new(&ctx, scoop::setup::prepare(&loaded).unwrap().setup).unwrap();
    restarted.restore_state(&ckpt.state).unwrap();
    let a = report.world.advance(500).unwrap();
    let b = restarted.advance(500).unwrap();
    assert_eq!(
        report.world.read_particles().unwrap(),
        restarted.read_particles().unwrap()
    );
    assert_eq!(a.steps, b.steps);

    // a checkpoint from another scene is refused
    let err = scoop::pile::checkpoint::load(&dir.join("pile.ckpt"), Some("0123456789abcdef"))
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("another scene"), "{err}");

    // a pile an older Scoop formed (its constant torque braked each
    // particle's own spin: rolling code 0) is stale for today's
    // "constant_torque", so a scoop run forms it again
    let bytes = std::fs::read(dir.join("pile.ckpt")).unwrap();
    let (mut state, extra) = scoop::engine::EngineState::from_bytes(&bytes, "pile.ckpt").unwrap();
    assert_eq!(
        state.params.grid_dims[3],
        scoop::engine::RollingModel::ConstantTorque.code()
    );
    state.params.grid_dims[3] = scoop::engine::RollingModel::ConstantTorqueOwnSpin.code();
    std::fs::write(dir.join("old.ckpt"), state.to_bytes(&extra)).unwrap();
    let err = scoop::pile::checkpoint::load(&dir.join("old.ckpt"), Some(&loaded.source_hash))
        .err()
        .expect("an own-spin pile is stale")
        .to_string();
    assert!(
        err.contains("rolling model") && err.contains("constant_torque_own_spin"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The settled pile carried into a world with one more mesh (a plate far
/// from the pile, standing in for the bucket): it stays at rest, and the
/// clock continues from the pile's.
#[test]
fn a_pile_restarts_in_a_world_with_a_bucket_added() {
    let ctx = context();
    let dir = std::env::temp_dir().join(format!("scoop_pile_bucket_{}", std::process::id()));
    let loaded = scoop::scene::parse_scene(PILE, "small_pile.json", Path::new(".")).unwrap();
    let mut report = scoop::pile::build::form_pile(&ctx, &loaded, &dir, |_, _| {}).unwrap();
    let state = report.world.save_state().unwrap();
    let mut setup = scoop::setup::prepare(&loaded).unwrap().setup;
    let mut plate = floor_plate(0.01, 0.09);
    plate.name = "bucket".into();
    setup.meshes.push(plate);
    let mut world = scoop::engine::World::new(&ctx, setup).unwrap();
    world.restore_particles(&state).unwrap();
    assert_eq!(world.steps_done(), report.world.steps_done());
    let before = world.read_particles().unwrap();
    world.advance(2000).unwrap();
    let after = world.read_particles().unwrap();
    let ke = scoop::pile::formation::mean_kinetic_energy(&after);
    let moved = before
        .iter()
        .zip(&after)
        .map(|(a, b)| a.position.distance(b.position))
        .fold(0.0, f64::max);
    // the same 2000 steps in the pile's own world, as the baseline
    let start = report.world.read_particles().unwrap();
    report.world.advance(2000).unwrap();
    let baseline = start
        .iter()
        .zip(&report.world.read_particles().unwrap())
        .map(|(a, b)| a.position.distance(b.position))
        .fold(0.0, f64::max);
    eprintln!(
        "restored pile: mean kinetic energy {ke:.3e} J after 2000 steps, largest displacement {moved:.2e} m \
         (the pile's own world: {baseline:.2e} m)"
    );
    assert!(ke < 1e-8, "the restored pile should stay at rest: {ke}");
    // contact histories carried: it creeps no more than the uninterrupted pile
    assert!(
        moved < 2.0 * baseline + 1e-4,
        "the restored pile slumps: {moved} m against {baseline} m"
    );
    let other = Bed::new(vec![sphere(glam::DVec3::ZERO, glam::DVec3::ZERO, 0.003)]).world(&ctx);
    let mut other = other;
    let err = other.restore_particles(&state).unwrap_err().to_string();
    assert!(err.contains("particles"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The default pile (`scoop pile scenes/pile.json --out out/pile` first):
/// the image method and the surface profile agree within 2 degrees.
/// Ignored by default: forming the default pile takes minutes.
#[test]
#[ignore = "needs out/pile/pile.ckpt from `scoop pile scenes/pile.json --out out/pile`"]
fn the_default_pile_image_and_profile_angles_agree() {
    let ctx = context();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let loaded = scoop::scene::load_scene(&root.join("scenes/pile.json")).unwrap();
    let ckpt =
        scoop::pile::checkpoint::load(&root.join("out/pile/pile.ckpt"), Some(&loaded.source_hash))
            .unwrap();
    let particles = ckpt.state.particles().unwrap();
    let s = &loaded.scene;
    let top = particles
        .iter()
        .map(|p| p.position.z + p.radius)
        .fold(0.0, f64::max);
    let window = [
        s.domain.min_m[0],
        s.domain.max_m[0],
        s.domain.min_m[2],
        top * 1.35,
    ];
    let (fit, drawn) =
        scoop::pile::build::repose_image(&ctx, &loaded, &particles, window, ckpt.time_s)
            .unwrap()
            .expect("an image fit");
    let (y0, half) = loaded.scene.section_plane();
    let spheres: Vec<(f64, f64, f64, f64)> = particles
        .iter()
        .map(|p| (p.position.x, p.position.y, p.position.z, p.radius))
        .collect();
    let profile = scoop::pile::repose::surface_profile(&spheres, y0, half, s.max_radius());
    let prof = scoop::pile::repose::repose_from_profile(&profile, (0.2, 0.8)).unwrap();
    eprintln!(
        "default pile: image {:.2} deg (opening {:.2}, closing {:.2}), profile {:.2} deg",
        fit.angle_deg, fit.opening.angle_deg, fit.closing.angle_deg, prof.angle_deg
    );
    scoop::output::snapshot::save_png(&drawn, &std::env::temp_dir().join("default_repose.png"))
        .unwrap();
    assert!((fit.angle_deg - prof.angle_deg).abs() < 2.0);
}

/// A small pile filled, cut at 35 deg and relaxed, for the formation that
/// is stopped and continued.
const CUT_PILE: &str = concat!(
    r#"{
  "name": "small_cut_pile",
"#,
    crate::paper_ore_and_steel!(),
    r#"  "domain": {"min_m": [0, 0, 0], "max_m": [0.16, 0.04, 0.1]},
  "time": {"duration_s": 0.6, "output_interval_s": 0.05},
  "planes": [
    {"name": "floor", "point_m": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"},
    {"name": "front", "point_m": [0, 0, 0], "normal": [1, 0, 0], "material": "steel"},
    {"name": "back", "point_m": [0.16, 0, 0], "normal": [-1, 0, 0], "material": "steel"},
    {"name": "left", "point_m": [0, 0, 0], "normal": [0, 1, 0], "material": "steel"},
    {"name": "right", "point_m": [0, 0.04, 0], "normal": [0, -1, 0], "material": "steel"}
  ],
  "particles": [{"lattice": {"material": "ore", "region": {"min_m": [0.0005, 0.0005, 0.0005], "max_m": [0.1595, 0.0395, 0.05]},
    "radius_m": 0.003, "radius_spread": 0.05, "jitter": 0.3, "seed": 5}}],
  "pile": {"settle_kinetic_energy_j": 1e-9, "settle_after_s": 0.15, "check_interval_s": 0.02,
    "cut": {"toe_x_m": 0.05, "angle_deg": 35, "relax_max_s": 0.3}}
}"#
);

/// A formation killed (SIGKILL) while filling, continued, killed again
/// while the cut pile relaxes, and continued to the end saves the same
/// pile, byte for byte, as one that ran through: the progress saved at the
/// checks (`SCOOP_AUTOSAVE_S=0`: at every one) holds the whole state, and
/// what the fill left for the summary.
#[test]
fn a_pile_formation_killed_twice_and_continued_equals_an_uninterrupted_one() {
    let root = std::env::temp_dir().join(format!("scoop_pile_resume_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let scene = root.join("cut_pile.json");
    std::fs::write(&scene, CUT_PILE).unwrap();
    // each start's log, to see where it started from
    let pile = |out: &Path, autosave: &str, log: &str| {
        scoop_logged(
            &[
                "pile".as_ref(),
                scene.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
            ],
            autosave,
            &root.join(log),
        )
    };
    let log = |name: &str| std::fs::read_to_string(root.join(name)).unwrap();
    // through, without a save on the way
    let a = root.join("a");
    assert!(pile(&a, "1000", "a.log").status().unwrap().success());
    assert!(!a.join("pile.ckpt.partial").exists());

    // stopped in the fill, then (the second start going on from there) in
    // the relaxation
    let b = root.join("b");
    let partial = b.join("pile.ckpt.partial");
    let mut seen = Vec::new();
    for (k, phase) in ["fill", "relax"].into_iter().enumerate() {
        let mut child = pile(&b, "0", &format!("b{k}.log")).spawn().unwrap();
        kill_when(&mut child, &format!("a save in the {phase}"), || {
            let saved = saved_progress(&partial);
            let at = saved
                .as_ref()
                .filter(|f| f["phase"] == phase)
                .map(|f| f["time_s"].clone());
            at.map(|t| seen.push((phase, t))).is_some()
        });
        assert!(!b.join("pile.ckpt").exists(), "killed after the end");
    }
    eprintln!("killed at {seen:?}");
    assert!(pile(&b, "0", "b2.log").status().unwrap().success());
    assert!(!partial.exists(), "the progress file outlived the pile");
    // the first start began afresh; the second went on with the fill, the
    // third with the relaxation (the fill not run again)
    assert!(!log("b0.log").contains("continuing the formation"));
    assert!(log("b1.log").contains("continuing the formation saved in"));
    assert!(log("b1.log").contains(" (fill, t = "), "{}", log("b1.log"));
    assert!(log("b2.log").contains(" (relax, t = "), "{}", log("b2.log"));
    assert!(
        !log("b2.log").contains("cut at 35 deg"),
        "the fill ran again"
    );
    assert!(log("a.log").contains("cut at 35 deg"));

    let ckpt = |dir: &Path| std::fs::read(dir.join("pile.ckpt")).unwrap();
    assert!(
        ckpt(&a) == ckpt(&b),
        "the continued pile differs from the uninterrupted one"
    );
    let summary = |dir: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("pile.json")).unwrap()).unwrap()
    };
    let (sa, sb) = (summary(&a), summary(&b));
    for key in [
        "particles",
        "settle_time_s",
        "steps",
        "cut",
        "angle_of_repose_profile_deg",
        "bulk_density_kg_m3",
    ] {
        assert_eq!(sa[key], sb[key], "{key}");
    }
    assert!(sa["cut"]["kept_particles"].as_u64().unwrap() > 0);
    let _ = std::fs::remove_dir_all(&root);
}
