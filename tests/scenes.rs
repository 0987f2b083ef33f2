//! From scene files to a world: the shipped scenes prepare, and bad set-ups
//! are refused with errors that give the numbers and the fix.

mod common;
use common::*;
use std::path::Path;

fn scene(json: &str) -> scoop::scene::LoadedScene {
    scoop::scene::parse_scene(json, "test.json", Path::new(".")).expect("scene parses")
}

const BASE: &str = r#"{
  "name": "two",
  "materials": [{"name": "ore", "density_kg_m3": 3940, "shear_modulus_pa": 5e7, "poisson_ratio": 0.25}],
  "interactions": [{"materials": ["ore", "ore"], "restitution": 0.5, "static_friction": 0.5}],
  "domain": {"min_m": [-0.1, -0.1, -0.1], "max_m": [0.1, 0.1, 0.1]},
  "time": {"duration_s": 0.01, "output_interval_s": 0.005 DT},
  "particles": [{"list": {"material": "ore", "particles": [
      {"position_m": [0, 0, 0], "radius_m": 0.003},
      {"position_m": [0.0065, 0, 0], "radius_m": 0.003, "velocity_m_s": [-1, 0, 0]}]}}]
}"#;

/// The rolling-model piles (scenes/rolling/) are the default pile with
/// their rolling model (or, for `none`, `cdt_matched` and the calibrated
/// piles, the ore's rolling coefficient) changed and nothing else: the sensitivity sweeps compare
/// models, not piles.
#[test]
fn the_rolling_model_piles_differ_from_the_default_in_the_model_alone() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let strip = |mut v: serde_json::Value| {
        let o = v.as_object_mut().unwrap();
        for key in ["name", "description", "rolling_model"] {
            o.remove(key);
        }
        for it in o["interactions"].as_array_mut().unwrap() {
            it.as_object_mut().unwrap().remove("rolling_friction");
        }
        v
    };
    let base = read(&root.join("pile.json"));
    let mut seen = 0;
    for (name, model, coefficients) in [
        ("none", "constant_torque", [0.0, 0.0]),
        (
            "constant_torque_own_spin",
            "constant_torque_own_spin",
            [0.15, 0.05],
        ),
        ("epsd", "epsd", [0.15, 0.05]),
        ("cdt", "cdt", [0.15, 0.05]),
        ("cdt_matched", "cdt", [0.30, 0.05]),
        (
            "constant_torque_calibrated",
            "constant_torque",
            [0.28, 0.05],
        ),
        ("epsd_calibrated", "epsd", [1.0, 0.05]),
    ] {
        let pile = read(&root.join(format!("rolling/pile_{name}.json")));
        assert_eq!(pile["rolling_model"], model, "{name}");
        let mu: Vec<f64> = pile["interactions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| i["rolling_friction"].as_f64().unwrap())
            .collect();
        assert_eq!(mu, coefficients, "{name}");
        assert_eq!(
            strip(pile),
            strip(base.clone()),
            "{name}: differs from pile.json"
        );
        seen += 1;
    }
    assert_eq!(
        seen,
        std::fs::read_dir(root.join("rolling")).unwrap().count()
    );
    let mu: Vec<f64> = base["interactions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["rolling_friction"].as_f64().unwrap())
        .collect();
    assert_eq!(mu, [0.15, 0.05]);
}

/// Every shipped scene (scenes/, scenes/paper/, scenes/variants/, scenes/rolling/ and
/// scenes/convergence/) loads: plain scenes prepare a world, scoop scenes parse with
/// their pile scene and bucket, the convergence sweeps expand to their 27 scoops
/// (their parts and time-step checks to theirs).
#[test]
fn the_shipped_scenes_prepare() {
    let mut plain = 0;
    let mut scoops = 0;
    let mut sweeps = 0;
    for dir in [
        "scenes",
        "scenes/paper",
        "scenes/variants",
        "scenes/rolling",
        "scenes/convergence",
    ] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "json") {
                continue;
            }
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if name.starts_with("sweep_") {
                check_convergence_sweep(&dir, &path, &name);
                sweeps += 1;
                continue;
            }
            let json: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            if scoop::scooping::is_scoop_scene(&json) {
                let loaded = scoop::scooping::load_scoop_scene(&path)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                assert!((loaded.bucket.struck_capacity_m3() - 5.38e-4).abs() < 0.02 * 5.38e-4);
                scoops += 1;
            } else {
                let loaded = scoop::scene::load_scene(&path)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                let p = scoop::setup::prepare(&loaded)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                assert!(p.steps > 0 && p.dt > 0.0);
                plain += 1;
            }
        }
    }
    assert_eq!(
        (plain, scoops, sweeps),
        (16, 26, 7),
        "bed, pile, gate, pour, pour_clumps, paper pile, seven rolling-model piles, three convergence piles; \
         five scoops twice, optimised_fast, keyframes, four former paths, the finely meshed bucket, three \
         methods at three sizes; a convergence sweep a size, two parts of the 3 mm one, and the time-step \
         checks on the 6 and 4.5 mm slices"
    );
}

#[test]
fn a_default_time_step_is_a_fraction_of_the_rayleigh_time() {
    let p = scoop::setup::prepare(&scene(&BASE.replace(" DT", ""))).unwrap();
    let t_r = scoop::physics::material::rayleigh_time(0.003, &ORE);
    assert!(
        (p.dt - 0.15 * t_r).abs() < 1e-12,
        "dt {} vs 0.15 T_R {}",
        p.dt,
        0.15 * t_r
    );
}

#[test]
fn a_time_step_too_coarse_for_the_contacts_is_refused_with_the_numbers() {
    let err = scoop::setup::prepare(&scene(&BASE.replace(" DT", r#", "dt_s": 4e-5"#)))
        .err()
        .expect("refused")
        .to_string();
    assert!(err.contains("4.000e-5"), "names the step: {err}");
    assert!(
        err.contains("steps") && err.contains("time.dt_s <="),
        "says what to do: {err}"
    );
    let err = scoop::setup::prepare(&scene(&BASE.replace(" DT", r#", "dt_s": 2e-4"#)))
        .err()
        .expect("refused")
        .to_string();
    assert!(err.contains("Rayleigh time"), "{err}");
}

/// The time-step refusal names the scene file and the field that sets the
/// step; a run of more steps than a run may take is refused naming the
/// duration, the step and the count.
#[test]
fn step_errors_name_the_file_and_the_field() {
    let err = scoop::setup::prepare(&scene(&BASE.replace(" DT", r#", "dt_s": 2e-4"#)))
        .err()
        .unwrap()
        .to_string();
    assert!(err.starts_with("test.json: $.time.dt_s: "), "{err}");
    let long = BASE
        .replace(r#""duration_s": 0.01"#, r#""duration_s": 1e300"#)
        .replace(" DT", "");
    let err = scoop::setup::prepare(&scene(&long))
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.starts_with("test.json: $.time.duration_s: ") && err.contains("steps"),
        "{err}"
    );
}

/// Values beyond the range Scoop simulates are unit slips: refused with the
/// field, before any step (not a time step of 1e147 s or a radius the f32
/// state cannot hold).
#[test]
fn values_outside_the_simulated_range_are_refused_with_the_field() {
    let base = BASE.replace(" DT", "");
    for (from, to, path) in [
        (
            r#""density_kg_m3": 3940"#,
            r#""density_kg_m3": 1e308"#,
            "$.materials[0].density_kg_m3",
        ),
        (
            r#""shear_modulus_pa": 5e7"#,
            r#""shear_modulus_pa": 1e30"#,
            "$.materials[0].shear_modulus_pa",
        ),
        (
            r#""radius_m": 0.003}"#,
            r#""radius_m": 1e-300}"#,
            "$.particles[0].list.particles[0].radius_m",
        ),
    ] {
        let json = base.replacen(from, to, 1);
        assert_ne!(json, base, "{from}");
        let err = scoop::scene::parse_scene(&json, "test.json", Path::new("."))
            .err()
            .unwrap_or_else(|| panic!("{to} accepted"))
            .to_string();
        assert!(err.contains(path) && err.contains("range"), "{to}: {err}");
    }
    let heavy = base.replacen(
        r#""materials""#,
        r#""gravity_m_s2": [0, 0, -1e30], "materials""#,
        1,
    );
    let err = scoop::scene::parse_scene(&heavy, "test.json", Path::new("."))
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("$.gravity_m_s2"), "{err}");
}

/// A plane normal is a direction at any scale: [0, 0, 1e300] and
/// [0, 0, 1e-300] face up like [0, 0, 1].
#[test]
fn a_plane_normal_at_any_scale_is_a_unit_vector() {
    for n in ["1e300", "1e-300", "7"] {
        let json = BASE.replace(" DT", "").replacen(
            r#""particles""#,
            &format!(
                r#""planes": [{{"name": "floor", "point_m": [0, 0, -0.05], "normal": [0, 0, {n}], "material": "ore"}}], "particles""#
            ),
            1,
        );
        let p = scoop::setup::prepare(&scene(&json)).unwrap();
        assert_eq!(
            p.setup.planes[0].normal,
            glam::DVec3::Z,
            "normal [0, 0, {n}]"
        );
    }
}

#[test]
fn a_scene_runs_from_json_to_a_collision() {
    let ctx = context();
    let p = scoop::setup::prepare(&scene(&BASE.replace(" DT", ""))).unwrap();
    let mut world = scoop::engine::World::new(&ctx, p.setup).unwrap();
    world.advance(p.steps).unwrap();
    let s = world.read_particles().unwrap();
    // head-on at 1 m/s with e = 0.5 and gravity: the pair separates at 0.5 m/s
    let dv = s[1].velocity.x - s[0].velocity.x;
    assert!((dv - 0.5).abs() < 0.01, "separation speed {dv}");
}

#[test]
fn a_scene_too_large_for_the_adapter_is_refused() {
    let ctx = context();
    // neighbour lists of 200,000 particles x 513 entries x 4 bytes = 410 MB
    let n = 200_000usize;
    let limit = ctx.limits.max_storage_buffer_binding_size;
    let needed = 4 * n as u64 * 513;
    let mut bed = Bed::new(lattice(
        glam::DVec3::splat(-0.19),
        [100, 100, 20],
        0.0065,
        0.003,
        0.0,
        1,
    ));
    bed.gravity = glam::DVec3::ZERO;
    let (materials, pairs) = materials(bed.ore_ore, bed.ore_steel, bed.ore_side);
    let setup = scoop::engine::WorldSetup {
        materials,
        pairs,
        particles: bed.particles,
        release_s: Vec::new(),
        clumps: Vec::new(),
        planes: vec![],
        meshes: vec![],
        gravity: bed.gravity,
        dt: 1e-5,
        domain_min: bed.domain.0,
        domain_max: bed.domain.1,
        periodic: [false; 3],
        skin: 0.001,
        max_neighbours: 512,
        rolling: scoop::engine::RollingModel::ConstantTorque,
        runaway_speed: 10.0,
    };
    match scoop::engine::World::new(&ctx, setup) {
        Err(e) => {
            let text = e.to_string();
            assert!(needed > limit, "refused although it fits: {text}");
            assert!(
                text.contains("too small") && text.contains("max_neighbours"),
                "{text}"
            );
        }
        Ok(_) => assert!(
            needed <= limit,
            "a {needed}-byte binding was accepted over the {limit}-byte limit"
        ),
    }
}

/// A convergence sweep of scenes/convergence/: the full sweep of a size
/// expands to its 27 scoops; a part of the 3 mm one holds the full sweep's
/// runs by name and scene hash; a time-step check pairs each half-step run
/// with its twin at the pile's step.
fn check_convergence_sweep(dir: &Path, path: &Path, name: &str) {
    let sweep =
        scoop::sweep::load_sweep(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let subset: Option<&[&str]> = match name {
        // the first look at 3 mm: the three methods at l = 60 mm
        "sweep_r3_l60.json" => Some(&["one_step_l_60mm", "coordinated_l_60mm", "optimised_l_60mm"]),
        // the depth of least energy at 3 mm: the optimised path's
        // other two depths
        "sweep_r3_optimised_depths.json" => Some(&["optimised_l_30mm", "optimised_l_90mm"]),
        _ => None,
    };
    if let Some(size) = name.strip_prefix("sweep_time_step_") {
        // the time-step check on a slice: its runs at the pile's
        // step are the full sweep's, by name and scene hash; each
        // half-step run is its twin at half the step
        let full = scoop::sweep::load_sweep(&dir.join(format!("sweep_{size}"))).unwrap();
        assert_eq!(
            (sweep.runs.len(), sweep.replicas),
            (12, 3),
            "{}",
            path.display()
        );
        let mut halves = 0;
        for run in &sweep.runs {
            if run.name.contains("_half_step") {
                let twin_name = run.name.replace("_half_step", "");
                let twin = sweep.runs.iter().find(|r| r.name == twin_name).unwrap();
                assert_eq!(run.loaded.scoop.time_step_factor, 0.5, "{}", run.name);
                assert_eq!(
                    run.replica.as_ref().map(|r| r.y_offset_m),
                    twin.replica.as_ref().map(|r| r.y_offset_m),
                    "{}",
                    run.name
                );
                halves += 1;
            } else {
                let twin = full.runs.iter().find(|r| r.name == run.name).unwrap();
                assert_eq!(run.hash(), twin.hash(), "{}", run.name);
                assert_eq!(run.loaded.scoop.time_step_factor, 1.0, "{}", run.name);
            }
        }
        assert_eq!(halves, 6, "{}", path.display());
        return;
    }
    if let Some(expected) = subset {
        // a part of the full 3 mm sweep, by name and scene hash,
        // so that the full sweep keeps its runs as done
        let full = scoop::sweep::load_sweep(&dir.join("sweep_r3.json")).unwrap();
        let names: Vec<&str> = sweep.runs.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, expected, "{}", path.display());
        for run in &sweep.runs {
            let twin = full.runs.iter().find(|r| r.name == run.name).unwrap();
            assert_eq!(run.hash(), twin.hash(), "{}", run.name);
        }
        return;
    }
    assert_eq!(
        (sweep.runs.len(), sweep.replicas),
        (27, 3),
        "{}",
        path.display()
    );
}
