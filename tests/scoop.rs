//! The scoop end to end on small piles: a bucket moved through empty space
//! costs only the work against its own weight; a bucket that scoops and
//! lifts a load reads the load's weight once it is at rest; the output
//! files have the promised keys and columns; bad scoops are refused.

mod common;
use common::*;
use std::path::Path;

/// A pile scene: big spheres (8 mm, so few of them and a long time step) in
/// a channel; `particles` is the JSON of the particle groups.
fn pile_scene(particles: &str, duration_s: f64) -> String {
    pile_scene_cut(particles, duration_s, "")
}

/// The same with a `pile` section addition (e.g. a cut).
fn pile_scene_cut(particles: &str, duration_s: f64, pile_extra: &str) -> String {
    format!(
        r#"{{
  "name": "test_pile",
  "materials": [
    {{"name": "ore", "density_kg_m3": 3940, "shear_modulus_pa": 5e7, "poisson_ratio": 0.25}},
    {{"name": "steel", "density_kg_m3": 7850, "shear_modulus_pa": 1e10, "poisson_ratio": 0.3}}
  ],
  "interactions": [
    {{"materials": ["ore", "ore"], "restitution": 0.5, "static_friction": 0.9, "rolling_friction": 0.15}},
    {{"materials": ["ore", "steel"], "restitution": 0.5, "static_friction": 0.4, "rolling_friction": 0.05}}
  ],
  "domain": {{"min_m": [-0.2, 0, 0], "max_m": [0.4, 0.2, 0.4]}},
  "time": {{"duration_s": {duration_s}, "output_interval_s": 0.05}},
  "planes": [
    {{"name": "floor", "point_m": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"}},
    {{"name": "back", "point_m": [0.4, 0, 0], "normal": [-1, 0, 0], "material": "steel"}},
    {{"name": "left", "point_m": [0, 0, 0], "normal": [0, 1, 0], "material": "steel"}},
    {{"name": "right", "point_m": [0, 0.2, 0], "normal": [0, -1, 0], "material": "steel"}}
  ],
  "particles": [{particles}],
  "pile": {{"settle_kinetic_energy_j": 1e-7, "settle_after_s": 0.2, "check_interval_s": 0.02{pile_extra}}}
}}"#
    )
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("summary lacks number {key}"))
}

/// A few spheres in the far corner and a bucket driven through empty
/// space: the drive's energy is the work against the bucket's weight only,
/// M g (z_com,end - z_com,start), computed from the trajectory. Once along
/// the one-step path, once along a path of the user's (keyframes: a heel
/// rock, a slope run while curling, a lift, a dump forward about the lip),
/// whose lowering of the bucket at the end counts against the lift.
#[test]
fn a_bucket_in_empty_space_costs_only_its_weight() {
    let ctx = context();
    let dir = temp_dir("test_empty");
    let particles = r#"{"lattice": {"material": "ore", "region": {"min_m": [0.34, 0.001, 0.001], "max_m": [0.399, 0.199, 0.02]}, "radius_m": 0.008, "jitter": 0.1, "seed": 2}}"#;
    write(&dir, "pile.json", &pile_scene(particles, 0.6));
    let trajectories = [
        (
            "one_step",
            r#"{"method": "one_step", "insert_m": 0.05, "tilt_deg": 30, "lift_m": 0.05}"#,
        ),
        (
            "keyframes",
            r#"{"method": "keyframes", "phases": [
                {"name": "insert", "dx_m": 0.03},
                {"name": "rock", "pivot": "heel", "turn_deg": 20},
                {"name": "crowd", "dx_m": 0.02, "dz_m": 0.015, "turn_deg": 10, "combined": "end_together"},
                {"name": "lift", "dz_m": 0.05},
                {"name": "dump", "turn_deg": -40, "speed_m_s": 0.05}
            ]}"#,
        ),
    ];
    for (k, (method, trajectory)) in trajectories.iter().enumerate() {
        let scoop = write(
            &dir,
            &format!("scoop_{method}.json"),
            &format!(
                r#"{{
  "name": "empty_space_{method}",
  "pile": {{"scene": "pile.json", "checkpoint": "pile/pile.ckpt"}},
  "trajectory": {trajectory},
  "speeds": {{"forward_m_s": 0.2, "tilt_rad_s": 2.0, "lift_m_s": 0.2, "ramp_s": 0.03}},
  "pile_geometry": {{"toe_x_m": 0.1, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.2}},
  "bulk_density_kg_m3": 2100,
  "hold_s": 0.05,
  "output_interval_s": 0.02
}}"#
            ),
        );
        let loaded = scoop::scooping::load_scoop_scene(&scoop).unwrap();
        let out = dir.join(format!("run_{method}"));
        // the checkpoint is missing at first: the first run forms the pile
        let typed = scoop::scooping::run_scoop(&ctx, &loaded, &out, |_, _| {}, |_| {}).unwrap();
        // the typed reader reads every field the file holds, as a JSON parser does
        let read: scoop::scooping::summary::ScoopSummary =
            scoop::output::read_record(&out.join("summary.json")).unwrap();
        let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert_eq!(
            serde_json::to_value(&read).unwrap(),
            serde_json::from_str::<serde_json::Value>(&text).unwrap(),
            "summary.json reads back as written"
        );
        let summary = serde_json::to_value(&typed).unwrap();
        assert!(dir.join("pile/pile.ckpt").exists());
        assert_eq!(summary["pile"]["formation"]["formed_now"], k == 0);
        assert_eq!(summary["method"], *method);

        // the analytic work against the weight
        let b = &loaded.bucket;
        let com = scoop::scooping::metrics::mesh_centroid(&b.vertices, &b.triangles);
        let traj = scoop::trajectory::Trajectory::build_with_pivots(
            &loaded.scoop.trajectory,
            loaded.scoop.pile_geometry.as_ref().unwrap(),
            &loaded.speeds(),
            glam::DVec2::new(0.08, 0.002),
            b.spec.bottom_length_m,
            scoop::scooping::bucket_pivots(b),
        )
        .unwrap();
        let z_com = |t: f64| {
            let (p, _) = traj.pose_about(glam::DVec2::new(com.x, com.z), t);
            p.y
        };
        let work = b.spec.mass_kg * 9.81 * (z_com(traj.duration_s()) - z_com(0.0));
        let e_weight = num(&summary, "energy_weight_J");
        let e_particles = num(&summary, "energy_particles_J");
        let energy = num(&summary, "energy_J");
        eprintln!(
            "empty space, {method}: energy {energy:.6} J = weight {e_weight:.6} J + particles {e_particles:.3e} J; analytic M g dz = {work:.6} J"
        );
        assert!(work > 0.5, "the trajectory lifts the bucket ({work} J)");
        assert!(
            (e_weight - work).abs() < 2e-3 * work,
            "{method}: weight work {e_weight} vs {work}"
        );
        assert_eq!(e_particles, 0.0, "no particle touches the bucket");
        assert_eq!(energy, e_weight);
        assert_eq!(num(&summary, "f_max_N"), 0.0);
        // the paper's readings of the same: nothing resists, nothing held
        assert_eq!(num(&summary, "f_max_sampled_N"), 0.0);
        assert_eq!(num(&summary, "energy_path_J"), 0.0);
        assert_eq!(num(&summary, "energy_paper_J"), e_weight);
        assert_eq!(num(&summary, "full_bucket_rate_struck"), 0.0);
        assert_eq!(summary["held_particles"], 0);
    }
    // the keyframes' phases are the summary's, in order, after the approach
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("run_keyframes/summary.json")).unwrap(),
    )
    .unwrap();
    let phases: Vec<&str> = summary["trajectory"]["phases"]
        .as_array()
        .expect("summary.trajectory.phases")
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        phases,
        ["approach", "insert", "rock", "crowd", "lift", "dump"]
    );

    // the preview of the same scene, into the run's folder: the path the
    // run took, drawn, and the run's results left alone
    let loaded = scoop::scooping::load_scoop_scene(&dir.join("scoop_keyframes.json")).unwrap();
    let run = dir.join("run_keyframes");
    let doc = serde_json::to_value(
        scoop::scooping::preview_scoop(&ctx, &loaded, &run, false, |_, _| {}).unwrap(),
    )
    .unwrap();
    assert_eq!(doc["method"], "keyframes");
    assert!(
        run.join("summary.json").exists(),
        "the preview keeps the run's summary"
    );
    // both read back from their files (so parsed alike, to the last digit)
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("path.json")).unwrap()).unwrap();
    assert_eq!(on_disk["trajectory"], summary["trajectory"]);
    assert_eq!(on_disk["start_lip_m"], summary["start_lip_m"]);
    assert_eq!(on_disk["pile"]["geometry"], summary["pile"]["geometry"]);
    // the plough check of the same path on the same pile: the run's
    assert_eq!(on_disk["plough"], summary["plough"]);
    let plough: scoop::scooping::plough::Plough =
        serde_json::from_value(on_disk["plough"].clone()).unwrap();
    assert_eq!(on_disk["plough_area_m2"], summary["plough_area_m2"]);
    assert!(
        plough.area_m2 >= 0.0 && plough.area_m2.is_finite(),
        "{plough:?}"
    );
    let phases_checked: Vec<&str> = plough
        .by_phase_m2
        .iter()
        .map(|p| p.phase.as_str())
        .collect();
    assert_eq!(phases_checked, phases);
    let png = image::open(run.join("preview.png")).unwrap().to_rgba8();
    let red = png.pixels().filter(|p| p.0 == [200, 40, 40, 255]).count();
    assert!(red > 100, "the lip's path is drawn ({red} px)");
}

/// A small pile scooped and lifted: once the load has come to rest in the
/// raised bucket, the vertical force on it is the load's weight (within 5%),
/// and the files have their keys and columns.
#[test]
fn a_lifted_load_weighs_on_the_bucket_and_the_outputs_are_complete() {
    let ctx = context();
    let dir = temp_dir("test_lift");
    // fill, cut at 35 deg from x = 0.15 m up to a 0.07 m top, relax
    let particles = r#"{"lattice": {"material": "ore", "region": {"min_m": [0.1, 0.001, 0.001], "max_m": [0.399, 0.199, 0.12]}, "radius_m": 0.008, "radius_spread": 0.05, "jitter": 0.1, "seed": 5}}"#;
    let cut = r#", "cut": {"toe_x_m": 0.15, "angle_deg": 35, "crest_height_m": 0.07, "relax_max_s": 0.6}"#;
    write(&dir, "pile.json", &pile_scene_cut(particles, 0.5, cut));
    let scoop = write(
        &dir,
        "scoop.json",
        r#"{
  "name": "lift",
  "pile": {"scene": "pile.json", "checkpoint": "pile/pile.ckpt"},
  "trajectory": {"method": "one_step", "insert_m": 0.09, "tilt_deg": 40, "lift_m": 0.12},
  "pile_geometry": {"toe_x_m": 0.15, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.07},
  "bulk_density_kg_m3": 2100,
  "speeds": {"forward_m_s": 0.2, "tilt_rad_s": 2.2, "lift_m_s": 0.2, "ramp_s": 0.03},
  "hold_s": 0.6,
  "output_interval_s": 0.02
}"#,
    );
    let loaded = scoop::scooping::load_scoop_scene(&scoop).unwrap();
    let out = dir.join("run");
    let mut last_phase = String::new();
    let summary = serde_json::to_value(
        scoop::scooping::run_scoop(
            &ctx,
            &loaded,
            &out,
            |_, _| {},
            |p| last_phase = p.phase.to_string(),
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(last_phase, "hold");
    // the pile was formed now, by filling and cutting
    let formation = &summary["pile"]["formation"]["pile"];
    let cut = &formation["cut"];
    eprintln!("cut pile: {cut}");
    assert!(cut["kept_particles"].as_u64().unwrap() < cut["filled_particles"].as_u64().unwrap());
    assert_eq!(summary["pile"]["geometry_measured"], false);

    // summary keys
    for key in [
        "method",
        "adapter",
        "particles",
        "dt_s",
        "steps",
        "wall_s",
        "V_w_m3",
        "full_bucket_rate",
        "t_w_s",
        "f_max_N",
        "full_bucket_rate_per_s",
        "energy_J",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // the file holds the same record (numbers to printing precision)
    for (key, value) in summary.as_object().unwrap() {
        match value.as_f64() {
            Some(x) => assert!(
                (on_disk[key].as_f64().unwrap() - x).abs() <= 1e-12 * x.abs(),
                "{key}"
            ),
            None => assert!(on_disk.get(key).is_some(), "summary.json lacks {key}"),
        }
    }
    assert_eq!(summary["method"], "one_step");

    // time-series columns
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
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
        "power_W",
        "energy_J",
        "in_bucket_m3",
    ] {
        assert!(header.contains(&col), "timeseries.csv lacks column {col}");
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 50);
    assert!(out.join("force.png").exists());
    let snaps = summary["snapshots"].as_array().unwrap();
    // start, every phase change (approach, insert, tilt, lift) and the settled load
    assert_eq!(snaps.len(), 6, "{snaps:?}");
    for s in snaps {
        assert!(out.join(s.as_str().unwrap()).exists());
    }

    // the load's weight on the bucket, at rest after the lift
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let last = rows.last().unwrap();
    let held_mass = num(&summary, "M_w_kg");
    let weight = held_mass * 9.81;
    let fz = last[col("fz_N")];
    eprintln!(
        "lifted load: {} particles, {held_mass:.4} kg, weight {weight:.4} N; vertical force on the bucket {fz:.4} N \
         (V_w {:.3e} m3, zeta {:.3}, f_max {:.2} N, energy {:.3} J)",
        summary["held_particles"],
        num(&summary, "V_w_m3"),
        num(&summary, "full_bucket_rate"),
        num(&summary, "f_max_N"),
        num(&summary, "energy_J")
    );
    assert!(
        held_mass > 0.05,
        "the bucket should hold a load ({held_mass} kg)"
    );
    assert!(
        (-fz - weight).abs() < 0.05 * weight,
        "vertical force {fz} N vs the held load's weight {weight} N"
    );
    // energy: the drive does work against the particles and the weight
    assert!(num(&summary, "energy_particles_J") > 0.0);
    assert!(num(&summary, "f_max_N") > 0.0);
    // the summary's figures from the time series and the trajectory's phases:
    // the energy is the last row's running total; t_w runs from the end of
    // the approach to the end of the trajectory; f_max is the largest
    // resistance inside t_w, so it lies between the largest interval peak of
    // the rows wholly inside t_w and that of the rows reaching into it
    let energy = num(&summary, "energy_J");
    assert!(
        (last[col("energy_J")] - energy).abs() <= 1e-9 * energy.abs(),
        "last row's energy {} against the summary's {energy}",
        last[col("energy_J")]
    );
    let phases = summary["trajectory"]["phases"].as_array().unwrap();
    let work_start = phases
        .iter()
        .find(|p| p["name"] != "approach")
        .map(|p| p["t_start_s"].as_f64().unwrap())
        .unwrap();
    let duration = num(&summary, "trajectory_s");
    assert!(
        work_start > 0.0,
        "the scoop starts with an approach: {phases:?}"
    );
    assert!(
        (num(&summary, "t_w_s") - (duration - work_start)).abs() < 1e-9,
        "t_w {} against {duration} - {work_start}",
        num(&summary, "t_w_s")
    );
    let f_max = num(&summary, "f_max_N");
    let (mut inside, mut reaching) = (f64::MIN, f64::MIN);
    for w in rows.windows(2) {
        let (t0, t1, peak) = (
            w[0][col("t_s")],
            w[1][col("t_s")],
            w[1][col("resistance_peak_N")],
        );
        if t0 >= work_start && t1 <= duration {
            inside = inside.max(peak);
        }
        if t1 >= work_start && t0 <= duration {
            reaching = reaching.max(peak);
        }
    }
    eprintln!("f_max {f_max} N; interval peaks inside t_w {inside}, reaching into it {reaching}");
    assert!(
        inside <= f_max && f_max <= reaching,
        "f_max {f_max} outside [{inside}, {reaching}]"
    );
    let v_w = num(&summary, "V_w_m3");
    let v0 = loaded.bucket.struck_capacity_m3();
    assert!((num(&summary, "full_bucket_rate") - v_w / v0).abs() < 1e-12);
    // the paper's readings beside Scoop's: a 0.01 s mean cannot exceed the
    // per-step peak; the struck fill is the fill less the heap; the
    // particles' own volume is less than their bulk volume
    let sampled = num(&summary, "f_max_sampled_N");
    assert!(sampled > 0.0 && sampled <= f_max, "{sampled} vs {f_max}");
    assert_eq!(num(&summary, "f_max_sample_interval_s"), 0.01);
    let struck = num(&summary, "full_bucket_rate_struck");
    assert!(struck > 0.0 && struck <= num(&summary, "full_bucket_rate"));
    assert!((struck - num(&summary, "V_w_struck_m3") / v0).abs() < 1e-12);
    let solid = num(&summary, "full_bucket_rate_solid");
    assert!((solid - num(&summary, "V_w_solid_m3") / v0).abs() < 1e-12);
    assert!(solid < num(&summary, "full_bucket_rate"));
    assert!(
        (num(&summary, "energy_paper_J")
            - num(&summary, "energy_path_J")
            - num(&summary, "energy_weight_J"))
        .abs()
            < 1e-9
    );
}

#[test]
fn bad_scoop_scenes_are_refused_with_the_field() {
    let dir = temp_dir("test_bad");
    let particles = r#"{"lattice": {"material": "ore", "region": {"min_m": [0.34, 0.001, 0.001], "max_m": [0.399, 0.199, 0.02]}, "radius_m": 0.008, "seed": 2}}"#;
    write(&dir, "pile.json", &pile_scene(particles, 0.5));
    let base = |extra: &str| {
        format!(
            r#"{{"name": "bad", "pile": {{"scene": "pile.json", "checkpoint": "pile.ckpt"}}, "trajectory": {{"method": "one_step"}}{extra}}}"#
        )
    };
    let err = |json: &str| {
        scoop::scooping::parse_scoop_scene(json, "bad.json", &dir)
            .expect_err("refused")
            .to_string()
    };
    assert!(err(&base(r#", "hold_s": -1"#)).contains("$.hold_s"));
    for factor in ["0", "1.5", "-0.5"] {
        let e = err(&base(&format!(r#", "time_step_factor": {factor}"#)));
        assert!(
            e.contains("$.time_step_factor") && e.contains("at most 1"),
            "{e}"
        );
    }
    assert!(err(&base(r#", "bucket_material": "wood""#)).contains("$.bucket_material"));
    assert!(err(&base(r#", "colour": 1"#)).contains("colour"));
    assert!(err(&base(r#", "bucket": {"inner_width_m": -0.1}"#)).contains("inner_width_m"));
    assert!(err(&base(r#", "speeds": {"forward": 1}"#)).contains("$.speeds"));
    assert!(err(&base(r#", "animation": {"fps": 0}"#)).contains("$.animation.fps"));
    assert!(err(&base(r#", "animation": {"fps": 500}"#)).contains("$.animation.fps"));
    let e = err(&base(r#", "animation": {"width_px": 20000}"#));
    assert!(
        e.contains("$.animation.width_px") && e.contains("null"),
        "{e}"
    );
    assert!(err(&base(r#", "animation": {"frames": 3}"#)).contains("frames"));
    // a bucket material the pile scene has no interaction with the ore for
    let rubber = pile_scene(particles, 0.5).replacen(
        r#"{"name": "steel""#,
        r#"{"name": "rubber", "density_kg_m3": 1000, "shear_modulus_pa": 1e6, "poisson_ratio": 0.45},
    {"name": "steel""#,
        1,
    );
    write(&dir, "rubber_pile.json", &rubber);
    let e = err(&base(r#", "bucket_material": "rubber""#).replace("pile.json", "rubber_pile.json"));
    assert!(
        e.contains("$.bucket_material") && e.contains("pass through"),
        "{e}"
    );
    let missing = r#"{"name": "bad", "pile": {"scene": "nowhere.json", "checkpoint": "p.ckpt"}, "trajectory": {"method": "one_step"}}"#;
    assert!(err(missing).contains("$.pile.scene"));
    let unknown_method = r#"{"name": "bad", "pile": {"scene": "pile.json", "checkpoint": "p.ckpt"}, "trajectory": {"method": "shovel"}}"#;
    assert!(err(unknown_method).contains("$.trajectory"));
    // a path of the user's: the fault at its phase's JSON path
    let keyed = |phases: &str| {
        base("").replace(
            r#"{"method": "one_step"}"#,
            &format!(r#"{{"method": "keyframes", "phases": [{phases}]}}"#),
        )
    };
    for (phases, path) in [
        ("", "$.trajectory.phases:"),
        (
            r#"{"dx_m": 0.05}, {"name": "hold", "dz_m": 0.1}"#,
            "$.trajectory.phases[1].name",
        ),
        (
            r#"{"dx_m": 0.05}, {"dz_m": 0.1, "speed_m_s": -1}"#,
            "$.trajectory.phases[1].speed_m_s",
        ),
        (r#"{"dx_m": 0.05}, {}"#, "$.trajectory.phases[1]:"),
        (
            r#"{"dz_m": 0.1, "turn_deg": 95}"#,
            "$.trajectory.phases[0].turn_deg",
        ),
    ] {
        let e = err(&keyed(phases));
        assert!(e.contains(path), "{phases}: {e}");
    }
    assert!(err(&keyed(r#"{"dx_m": 0.05, "tilt": 3}"#)).contains("tilt"));
    // an output interval below the pile's time step
    let e = err(&base(r#", "output_interval_s": 1e-9"#));
    assert!(
        e.contains("$.output_interval_s: 1e-9 s is below the pile scene's time step"),
        "{e}"
    );
    // a syntax error after the first field: named at its line, not as the
    // first field a plain scene does not know
    let whole = base("");
    let e = err(&format!("{},\n}}", &whole[..whole.len() - 1]));
    assert!(e.contains("trailing comma at line 2"), "{e}");
    assert!(!e.contains("unknown field"), "{e}");
}

/// A trajectory that leaves the domain, and a start inside the pile, stop
/// before any step is run, with the reason.
#[test]
fn impossible_scoops_are_refused_before_running() {
    let ctx = context();
    let dir = temp_dir("test_refuse");
    let particles = r#"{"lattice": {"material": "ore", "region": {"min_m": [0.1, 0.001, 0.001], "max_m": [0.399, 0.199, 0.03]}, "radius_m": 0.008, "jitter": 0.1, "seed": 2}}"#;
    write(&dir, "pile.json", &pile_scene(particles, 0.4));
    let scene = |extra: &str| {
        let s = format!(
            r#"{{"name": "refuse", "pile": {{"scene": "pile.json", "checkpoint": "pile/pile.ckpt"}}, {extra}}}"#
        );
        scoop::scooping::parse_scoop_scene(&s, "refuse.json", &dir).unwrap()
    };
    // lifts 0.5 m in a 0.4 m high domain: refused when the scene is loaded,
    // before any pile is formed, on the pile its pile_geometry foresees
    let geometry = r#""pile_geometry": {"toe_x_m": 0.05, "floor_z_m": 0, "repose_deg": 35, "crest_height_m": 0.2}"#;
    let e = scoop::scooping::parse_scoop_scene(
        &format!(
            r#"{{"name": "refuse", "pile": {{"scene": "pile.json", "checkpoint": "pile/pile.ckpt"}}, "trajectory": {{"method": "one_step", "lift_m": 0.5}}, {geometry}}}"#
        ),
        "refuse.json",
        &dir,
    )
    .expect_err("refused at load")
    .to_string();
    assert!(
        e.contains("refuse.json: $.trajectory")
            && e.contains("leaves the pile's domain")
            && e.contains("foresees"),
        "{e}"
    );
    // within the load-time margin (a pile the run measures may lie a few
    // centimetres off), the run refuses it on the pile it measured
    let high = scene(&format!(
        r#""trajectory": {{"method": "one_step", "lift_m": 0.34}}, {geometry}"#
    ));
    let e = scoop::scooping::run_scoop(&ctx, &high, &dir.join("a"), |_, _| {}, |_| {})
        .expect_err("refused")
        .to_string();
    assert!(e.contains("leaves the pile's domain"), "{e}");
    // an insertion through the back wall of the default pile: refused on its
    // cut (toe, angle, crest) with no checkpoint there, so no pile is formed
    let through = scoop::scooping::parse_scoop_scene(
        &format!(
            r#"{{"name": "through", "pile": {{"scene": "{}", "checkpoint": "none/pile.ckpt"}}, "trajectory": {{"method": "one_step", "insert_m": 0.5}}}}"#,
            Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/pile.json").display()
        ),
        "through.json",
        &dir,
    )
    .expect_err("refused at load")
    .to_string();
    assert!(
        through.contains("leaves the pile's domain") && through.contains("the pile scene's cut"),
        "{through}"
    );
    assert!(!dir.join("none").exists());
    // the pile geometry says the toe is at 0.25 m but the particles start at 0.1 m
    let inside = scene(
        r#""trajectory": {"method": "one_step"}, "pile_geometry": {"toe_x_m": 0.25, "floor_z_m": 0, "repose_deg": 35, "crest_height_m": 0.2}"#,
    );
    let e = scoop::scooping::run_scoop(&ctx, &inside, &dir.join("b"), |_, _| {}, |_| {})
        .expect_err("refused")
        .to_string();
    assert!(e.contains("starts inside the pile"), "{e}");
    // a bucket at 40 m/s: the pile's time step was checked for a fall
    // through its domain, not for the bucket striking the ore at that speed
    let fast = scene(
        r#""trajectory": {"method": "one_step"}, "speeds": {"forward_m_s": 40, "tilt_rad_s": 1, "lift_m_s": 40, "ramp_s": 0.0002}, "pile_geometry": {"toe_x_m": 0.05, "floor_z_m": 0, "repose_deg": 35, "crest_height_m": 0.2}"#,
    );
    let e = scoop::scooping::run_scoop(&ctx, &fast, &dir.join("c"), |_, _| {}, |_| {})
        .expect_err("refused")
        .to_string();
    assert!(
        e.contains("refuse.json: $.speeds: the bucket's fastest point moves at 40.")
            && e.contains("at least 10 needed"),
        "{e}"
    );
    // the refusals before the first step took the folders they made with them
    for refused in ["a", "b", "c"] {
        assert!(!dir.join(refused).exists(), "{refused} left behind");
    }
    // the trajectory itself, on the scene's pile geometry: a start above
    // the crest has no slope to insert into; refused when the scene is
    // loaded (so by `scoop check` and a sweep too), at the start's path
    let behind = scoop::scooping::parse_scoop_scene(
        &format!(
            r#"{{"name": "refuse", "pile": {{"scene": "pile.json", "checkpoint": "pile/pile.ckpt"}}, {}}}"#,
            r#""trajectory": {"method": "one_step"}, "start": {"gap_m": 0.02, "height_m": 0.05}, "pile_geometry": {"toe_x_m": 0.05, "floor_z_m": 0, "repose_deg": 35, "crest_height_m": 0.01}"#
        ),
        "refuse.json",
        &dir,
    )
    .expect_err("refused")
    .to_string();
    assert!(
        behind.contains("refuse.json: $.start: ") && behind.contains("crest"),
        "{behind}"
    );
    // and the trajectory's own values, whatever the pile: a tilt of 400 deg,
    // a speed of 0, a repose angle of 95 deg, each at its own path
    for (extra, path) in [
        (
            r#""trajectory": {"method": "one_step", "tilt_deg": 400}"#,
            "$.trajectory.tilt_deg",
        ),
        (
            r#""trajectory": {"method": "one_step"}, "speeds": {"forward_m_s": 0, "tilt_rad_s": 1, "lift_m_s": 0.1, "ramp_s": 0.01}"#,
            "$.speeds.forward_m_s",
        ),
        (
            r#""trajectory": {"method": "one_step"}, "pile_geometry": {"toe_x_m": 0.05, "floor_z_m": 0, "repose_deg": 95, "crest_height_m": 0.1}"#,
            "$.pile_geometry.repose_deg",
        ),
        // runs no machine could finish, or a PNG every nanosecond
        (
            r#""trajectory": {"method": "one_step"}, "start": {"gap_m": 1e300, "height_m": 0.002}"#,
            "$.start.gap_m: the bucket's path takes inf s",
        ),
        (
            r#""trajectory": {"method": "one_step"}, "hold_s": 1e7"#,
            "$.hold_s: a hold of 1e7 s is",
        ),
        (
            r#""trajectory": {"method": "one_step"}, "snapshot_every_s": 1e-6"#,
            "$.snapshot_every_s: a snapshot every 1e-6 s",
        ),
    ] {
        let e = scoop::scooping::parse_scoop_scene(
            &format!(
                r#"{{"name": "refuse", "pile": {{"scene": "pile.json", "checkpoint": "pile/pile.ckpt"}}, {extra}}}"#
            ),
            "refuse.json",
            &dir,
        )
        .expect_err("refused")
        .to_string();
        assert!(e.contains(path), "{extra}: {e}");
    }
}

/// Work is not lost to a result path that cannot be written: a checkpoint
/// path that is a folder is refused before the pile is formed (by `scoop run`
/// of a scoop scene and by `scoop pile`), and the old summary.json of an
/// earlier run in the output folder is gone as soon as a new run starts, so
/// a run stopped part-way cannot pass for finished.
#[test]
fn unwritable_results_are_refused_before_the_work_and_old_summaries_go() {
    let ctx = context();
    let dir = temp_dir("test_unwritable");
    let particles = r#"{"lattice": {"material": "ore", "region": {"min_m": [0.1, 0.001, 0.001], "max_m": [0.399, 0.199, 0.03]}, "radius_m": 0.008, "seed": 2}}"#;
    write(&dir, "pile.json", &pile_scene(particles, 0.4));
    std::fs::create_dir_all(dir.join("pile/pile.ckpt")).unwrap();
    let scene = scoop::scooping::parse_scoop_scene(
        r#"{"name": "w", "pile": {"scene": "pile.json", "checkpoint": "pile/pile.ckpt"}, "trajectory": {"method": "one_step"}, "pile_geometry": {"toe_x_m": 0.1, "floor_z_m": 0, "repose_deg": 35, "crest_height_m": 0.03}}"#,
        "w.json",
        &dir,
    )
    .unwrap();
    let out = dir.join("run");
    std::fs::create_dir_all(&out).unwrap();
    // an earlier run's summary, as Scoop wrote it
    scoop::output::write_atomic(
        &out.join("summary.json"),
        br#"{"status": "completed", "steps": 12377}"#,
    )
    .unwrap();
    let started = std::time::Instant::now();
    let e = scoop::scooping::run_scoop(&ctx, &scene, &out, |_, _| {}, |_| {})
        .expect_err("refused")
        .to_string();
    assert!(e.contains("pile.ckpt") && e.contains("is a folder"), "{e}");
    assert!(
        started.elapsed().as_secs_f64() < 5.0,
        "refused only after {:?}",
        started.elapsed()
    );
    assert!(
        !out.join("summary.json").exists(),
        "the earlier run's summary is still there"
    );

    let pile = scoop::scene::load_scene(&dir.join("pile.json")).unwrap();
    std::fs::create_dir_all(dir.join("pile_out/pile.ckpt")).unwrap();
    let e = scoop::pile::build::form_pile(&ctx, &pile, &dir.join("pile_out"), |_, _| {})
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("is a folder"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A cut that leaves nothing says which bound did it, at its JSON path: a
/// crest below the lowest particles' centres, or a toe beyond the fill.
#[test]
fn a_cut_that_removes_every_particle_names_the_bound_to_move() {
    let ctx = context();
    let dir = temp_dir("test_cut_all");
    let particles = r#"{"lattice": {"material": "ore", "region": {"min_m": [0.2, 0.001, 0.001], "max_m": [0.399, 0.199, 0.02]}, "radius_m": 0.008, "seed": 2}}"#;
    for (cut, path) in [
        (
            r#", "cut": {"toe_x_m": 0.15, "angle_deg": 35, "crest_height_m": 0.0001, "relax_max_s": 0.1}"#,
            "$.pile.cut.crest_height_m",
        ),
        (
            r#", "cut": {"toe_x_m": 5.0, "angle_deg": 35, "relax_max_s": 0.1}"#,
            "$.pile.cut.toe_x_m",
        ),
    ] {
        let mut scene = pile_scene_cut(particles, 0.3, cut);
        scene = scene.replace(r#""settle_after_s": 0.2"#, r#""settle_after_s": 0.05"#);
        write(&dir, "pile.json", &scene);
        let pile = scoop::scene::load_scene(&dir.join("pile.json")).unwrap();
        let e = scoop::pile::build::form_pile(&ctx, &pile, &dir.join("out"), |_, _| {})
            .err()
            .expect("refused")
            .to_string();
        assert!(
            e.contains(path) && e.contains("removes every particle"),
            "{e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `vtk_every_s` (what `scoop run --vtk` sets): a ParaView series, one
/// `.pvd` naming every frame's particles and walls at its time, the times
/// a frame interval apart, and each `.vtp` read back by an independent
/// reader (vtkio) with one point a particle and every array its length,
/// the walls one polygon a bucket triangle.
#[test]
fn a_scoop_writes_a_paraview_series() {
    use vtkio::model::{Attribute, DataSet, Piece};
    let ctx = context();
    let dir = temp_dir("test_paraview");
    let particles = r#"{"lattice": {"material": "ore", "region": {"min_m": [0.34, 0.001, 0.001], "max_m": [0.399, 0.199, 0.02]}, "radius_m": 0.008, "jitter": 0.1, "seed": 2}}"#;
    write(&dir, "pile.json", &pile_scene(particles, 0.6));
    let scoop = write(
        &dir,
        "scoop.json",
        r#"{
  "name": "paraview",
  "pile": {"scene": "pile.json", "checkpoint": "pile/pile.ckpt"},
  "trajectory": {"method": "one_step", "insert_m": 0.05, "tilt_deg": 30, "lift_m": 0.05},
  "speeds": {"forward_m_s": 0.2, "tilt_rad_s": 2.0, "lift_m_s": 0.2, "ramp_s": 0.03},
  "pile_geometry": {"toe_x_m": 0.1, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.2},
  "bulk_density_kg_m3": 2100,
  "hold_s": 0.05,
  "output_interval_s": 0.02,
  "vtk_every_s": 0.04
}"#,
    );
    let loaded = scoop::scooping::load_scoop_scene(&scoop).unwrap();
    let out = dir.join("run");
    let summary = scoop::scooping::run_scoop(&ctx, &loaded, &out, |_, _| {}, |_| {}).unwrap();
    let pvd = std::fs::read_to_string(out.join("scoop.pvd")).unwrap();
    let attr = |line: &str, key: &str| -> String {
        let start = line.find(&format!("{key}=\"")).unwrap() + key.len() + 2;
        line[start..].split('"').next().unwrap().to_string()
    };
    let sets: Vec<(f64, String, String)> = pvd
        .lines()
        .filter(|l| l.contains("<DataSet"))
        .map(|l| {
            (
                attr(l, "timestep").parse().unwrap(),
                attr(l, "part"),
                attr(l, "file"),
            )
        })
        .collect();
    let frames = sets.len() / 2;
    let total = summary.trajectory_s + summary.hold_s;
    eprintln!("{frames} frames over {total:.3} s");
    assert!(
        frames >= 5 && (frames as f64) <= total / 0.04 + 2.0,
        "{frames}"
    );
    for k in 0..frames {
        let (t, part, file) = &sets[2 * k];
        let (t_walls, part_walls, walls) = &sets[2 * k + 1];
        assert_eq!((part.as_str(), part_walls.as_str(), t), ("0", "1", t_walls));
        if k > 0 {
            // two output intervals of 0.02 s apart, to the time step
            let gap = *t - sets[2 * k - 2].0;
            assert!(
                (gap - 0.04).abs() < 1e-3,
                "frame {k} at {t}: {gap} s after the last"
            );
        }
        let vtk = vtkio::Vtk::import(out.join(file)).unwrap();
        let DataSet::PolyData { pieces, .. } = vtk.data else {
            panic!("{file}: not PolyData")
        };
        let Piece::Inline(p) = &pieces[0] else {
            panic!("{file}: not inline")
        };
        let n = summary.particles as usize;
        assert_eq!(p.points.len(), 3 * n, "{file}: points");
        for a in &p.data.point {
            let Attribute::DataArray(a) = a else {
                panic!("{file}: a field")
            };
            let width = if a.name.contains("velocity") { 3 } else { 1 };
            assert_eq!(a.data.len(), width * n, "{file}: {}", a.name);
        }
        let names: Vec<&str> = p.data.point.iter().map(|a| a.name()).collect();
        for name in [
            "radius",
            "velocity",
            "speed",
            "angular_velocity",
            "material",
            "id",
            "held",
        ] {
            assert!(names.contains(&name), "{file}: no {name} in {names:?}");
        }
        let vtk = vtkio::Vtk::import(out.join(walls)).unwrap();
        let DataSet::PolyData { pieces, .. } = vtk.data else {
            panic!("{walls}")
        };
        let Piece::Inline(w) = &pieces[0] else {
            panic!("{walls}")
        };
        assert_eq!(
            w.polys.as_ref().unwrap().num_cells(),
            loaded.bucket.triangles.len(),
            "{walls}: one polygon a bucket triangle"
        );
    }
    let bytes = std::fs::metadata(out.join(&sets[0].2)).unwrap().len();
    eprintln!(
        "{bytes} bytes a particles frame of {} spheres",
        summary.particles
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scoop's animated cross-section: a looping GIF of one frame every two
/// output intervals of 0.02 s (25 a simulated second) from the start to the
/// end, each with its caption band, the bucket moving between them, the
/// frame folder gone; and none with `"animation": null`.
#[test]
fn a_scoop_writes_its_animation() {
    use image::AnimationDecoder as _;
    let ctx = context();
    let dir = temp_dir("test_animation");
    let particles = r#"{"lattice": {"material": "ore", "region": {"min_m": [0.34, 0.001, 0.001], "max_m": [0.399, 0.199, 0.02]}, "radius_m": 0.008, "jitter": 0.1, "seed": 2}}"#;
    write(&dir, "pile.json", &pile_scene(particles, 0.6));
    let scene = |animation: &str| {
        format!(
            r#"{{
  "name": "animation",
  "pile": {{"scene": "pile.json", "checkpoint": "pile/pile.ckpt"}},
  "trajectory": {{"method": "one_step", "insert_m": 0.05, "tilt_deg": 30, "lift_m": 0.05}},
  "speeds": {{"forward_m_s": 0.2, "tilt_rad_s": 2.0, "lift_m_s": 0.2, "ramp_s": 0.03}},
  "pile_geometry": {{"toe_x_m": 0.1, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.2}},
  "bulk_density_kg_m3": 2100,
  "hold_s": 0.05,
  "output_interval_s": 0.02{animation}
}}"#
        )
    };
    let loaded = scoop::scooping::load_scoop_scene(&write(&dir, "scoop.json", &scene(""))).unwrap();
    let out = dir.join("run");
    let summary = scoop::scooping::run_scoop(&ctx, &loaded, &out, |_, _| {}, |_| {}).unwrap();
    let record = summary.animation.clone().expect("an animation by default");
    assert!(!out.join("animation_frames").exists(), "the frames stayed");
    let total = summary.trajectory_s + summary.hold_s;
    let steps_per_frame = (0.04 / summary.dt_s).round();
    let expected = (summary.steps as f64 / steps_per_frame).ceil() as u64 + 1;
    eprintln!(
        "{} frames of {} x {} px over {total:.3} s, {} bytes",
        record.frames, record.width_px, record.height_px, record.bytes
    );
    assert_eq!(record.frames, expected);
    assert_eq!((record.fps, record.delay_s), (25.0, 0.04));
    assert_eq!(record.width_px, 640);
    let file = std::io::BufReader::new(std::fs::File::open(out.join("scoop.gif")).unwrap());
    let frames = image::codecs::gif::GifDecoder::new(file)
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    assert_eq!(frames.len() as u64, record.frames);
    assert_eq!(
        std::fs::metadata(out.join("scoop.gif")).unwrap().len(),
        record.bytes
    );
    for f in &frames {
        assert_eq!(f.delay().numer_denom_ms(), (40, 1));
        assert_eq!(f.buffer().dimensions(), (record.width_px, record.height_px));
    }
    // the caption band: a black rule over white with text in it
    let (w, h) = (record.width_px, record.height_px);
    let band: Vec<[u8; 4]> = (h - 20..h)
        .flat_map(|y| (0..w / 2).map(move |x| (x, y)))
        .map(|(x, y)| frames[0].buffer().get_pixel(x, y).0)
        .collect();
    let dark = band
        .iter()
        .filter(|p| p[0] < 60 && p[1] < 60 && p[2] < 60)
        .count();
    let light = band
        .iter()
        .filter(|p| p[0] > 200 && p[1] > 200 && p[2] > 200)
        .count();
    assert!(
        dark > 50 && light > dark,
        "caption: {dark} dark, {light} light"
    );
    // the bucket moves: the middle frame is not the first
    let differ = |a: &image::RgbaImage, b: &image::RgbaImage| {
        a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count()
    };
    let mid = &frames[frames.len() / 2];
    assert!(differ(frames[0].buffer(), mid.buffer()) > 500);
    // none asked: no GIF, no frames, none in the summary
    let loaded = scoop::scooping::load_scoop_scene(&write(
        &dir,
        "still.json",
        &scene(r#", "animation": null"#),
    ))
    .unwrap();
    let still = dir.join("still");
    let summary = scoop::scooping::run_scoop(&ctx, &loaded, &still, |_, _| {}, |_| {}).unwrap();
    assert!(summary.animation.is_none());
    assert!(!still.join("scoop.gif").exists() && !still.join("animation_frames").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scoop in a slice periodic across the bucket (no side walls): the pile
/// forms as a layer with no edges, the bucket scoops from it and holds ore,
/// and every particle stays inside the slice's faces (the wrap keeps them
/// in [min, max)), read back from the run's last ParaView frame.
#[test]
fn a_scoop_in_a_periodic_slice_holds_ore() {
    use vtkio::model::{DataSet, Piece};
    let ctx = context();
    let dir = temp_dir("test_periodic_scoop");
    let pile = pile_scene(
        r#"{"lattice": {"material": "ore", "region": {"min_m": [0.05, -0.1, 0.001], "max_m": [0.399, 0.1, 0.04]}, "radius_m": 0.008, "jitter": 0.1, "seed": 3}}"#,
        0.6,
    )
    .replace(
        r#""domain": {"min_m": [-0.2, 0, 0], "max_m": [0.4, 0.2, 0.4]}"#,
        r#""domain": {"min_m": [-0.2, -0.1, 0], "max_m": [0.4, 0.1, 0.4], "periodic": [false, true, false]}"#,
    )
    .replace(
        r#",
    {"name": "left", "point_m": [0, 0, 0], "normal": [0, 1, 0], "material": "steel"},
    {"name": "right", "point_m": [0, 0.2, 0], "normal": [0, -1, 0], "material": "steel"}"#,
        "",
    );
    assert!(
        pile.contains("\"periodic\"") && !pile.contains("\"left\""),
        "{pile}"
    );
    write(&dir, "pile.json", &pile);
    let scoop = write(
        &dir,
        "scoop.json",
        r#"{
  "name": "periodic",
  "pile": {"scene": "pile.json", "checkpoint": "pile/pile.ckpt"},
  "trajectory": {"method": "one_step", "insert_m": 0.08, "tilt_deg": 45, "lift_m": 0.05},
  "speeds": {"forward_m_s": 0.2, "tilt_rad_s": 2.0, "lift_m_s": 0.2, "ramp_s": 0.03},
  "pile_geometry": {"toe_x_m": 0.05, "floor_z_m": 0.0, "repose_deg": 80, "crest_height_m": 0.035},
  "bulk_density_kg_m3": 2100,
  "hold_s": 0.05,
  "output_interval_s": 0.02,
  "vtk_every_s": 1.0
}"#,
    );
    let loaded = scoop::scooping::load_scoop_scene(&scoop).unwrap();
    let out = dir.join("run");
    let summary = scoop::scooping::run_scoop(&ctx, &loaded, &out, |_, _| {}, |_| {}).unwrap();
    eprintln!(
        "periodic scoop: {} of {} particles held, f_max {:.2} N, energy {:.3} J",
        summary.held_particles, summary.particles, summary.f_max_n, summary.energy_j
    );
    assert!(summary.held_particles > 10, "{}", summary.held_particles);
    assert!(summary.f_max_n > 0.1 && summary.energy_j.is_finite());
    let frames: scoop::output::vtk_xml::VtkFrames =
        scoop::output::read_record(&out.join("vtk/frames.json")).unwrap();
    let last = frames.frames.last().unwrap();
    let vtk = vtkio::Vtk::import(out.join(&last.particles)).unwrap();
    let DataSet::PolyData { pieces, .. } = vtk.data else {
        panic!()
    };
    let Piece::Inline(p) = &pieces[0] else {
        panic!()
    };
    let xyz: Vec<f32> = p.points.clone().cast_into().unwrap();
    for c in xyz.chunks(3) {
        assert!(
            (-0.1..0.1).contains(&c[1]),
            "a particle at y = {} outside the slice",
            c[1]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The bucket meshed finely (3 mm, 28,000-odd triangles, edges under
/// half the spheres' radius, as a CAD export's; SCOOP_FINE_MESH_EDGE_M sets
/// another: 2 mm, 63,630 triangles, takes 6 minutes here, docs/scenes.md)
/// and at 5 cm scoops the same pile along the same path with the same work
/// on the particles (the resistance averaged along the path), within the
/// scatter of three coarse replicas (the bucket's plane moved across the
/// pile by a third of a diameter): |fine - mean| <= 2 s sqrt(1 + 1/3).
/// So does the coarse bucket at half the pile's time step
/// (`time_step_factor` 0.5, from the same checkpoint), in twice the steps.
#[test]
fn a_finely_meshed_bucket_or_a_halved_time_step_scoops_as_the_default_does() {
    let ctx = context();
    let dir = temp_dir("test_fine_bucket");
    let particles = r#"{"lattice": {"material": "ore", "region": {"min_m": [0.1, 0.001, 0.001], "max_m": [0.399, 0.199, 0.12]}, "radius_m": 0.008, "radius_spread": 0.05, "jitter": 0.1, "seed": 5}}"#;
    let cut = r#", "cut": {"toe_x_m": 0.15, "angle_deg": 35, "crest_height_m": 0.07, "relax_max_s": 0.6}"#;
    write(&dir, "pile.json", &pile_scene_cut(particles, 0.5, cut));
    let run_at = |name: &str, edge: f64, y: f64, time_step_factor: f64| {
        let scene = format!(
            r#"{{
  "name": "{name}",
  "pile": {{"scene": "pile.json", "checkpoint": "pile/pile.ckpt"}},
  "bucket": {{"mesh_edge_m": {edge}}},
  "time_step_factor": {time_step_factor},
  "trajectory": {{"method": "one_step", "insert_m": 0.08, "tilt_deg": 30, "lift_m": 0.03}},
  "pile_geometry": {{"toe_x_m": 0.15, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.07}},
  "bulk_density_kg_m3": 2100,
  "speeds": {{"forward_m_s": 0.25, "tilt_rad_s": 2.5, "lift_m_s": 0.25, "ramp_s": 0.03}},
  "hold_s": 0.05,
  "output_interval_s": 0.02,
  "section": {{"y_m": {y}}},
  "animation": null
}}"#
        );
        let loaded =
            scoop::scooping::load_scoop_scene(&write(&dir, &format!("{name}.json"), &scene))
                .unwrap();
        let triangles = loaded.bucket.triangles.len();
        let started = std::time::Instant::now();
        let s =
            scoop::scooping::run_scoop(&ctx, &loaded, &dir.join(name), |_, _| {}, |_| {}).unwrap();
        eprintln!(
            "{name}: {triangles} triangles, work on the particles {:.4} J, f_max {:.2} N, {:.1} s",
            s.energy_particles_j,
            s.f_max_n,
            started.elapsed().as_secs_f64()
        );
        (s.energy_particles_j, triangles, s)
    };
    let run = |name: &str, edge: f64, y: f64| {
        let (e, triangles, _) = run_at(name, edge, y, 1.0);
        (e, triangles)
    };
    let shift = 0.016 / 3.0;
    let coarse_runs: Vec<_> = [0.1, 0.1 + shift, 0.1 - shift]
        .iter()
        .enumerate()
        .map(|(k, &y)| run_at(&format!("coarse_{k}"), 0.05, y, 1.0))
        .collect();
    let coarse: Vec<f64> = coarse_runs.iter().map(|r| r.0).collect();
    let at_pile_step = &coarse_runs[0].2;
    let edge: f64 = std::env::var("SCOOP_FINE_MESH_EDGE_M")
        .ok()
        .and_then(|e| e.parse().ok())
        .unwrap_or(0.003);
    let (fine, fine_triangles) = run("fine", edge, 0.1);
    let mean = coarse.iter().sum::<f64>() / 3.0;
    let s = (coarse.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    let allowed = 2.0 * s * (1.0f64 + 1.0 / 3.0).sqrt();
    eprintln!(
        "coarse {coarse:?} J (mean {mean:.4}, s {s:.4}), fine {fine:.4} J at {fine_triangles} triangles: \
         {:.4} J apart, {allowed:.4} allowed",
        (fine - mean).abs()
    );
    assert!(fine_triangles > 10_000, "{fine_triangles}");
    assert!(mean > 0.0, "the bucket should work the ore");
    assert!(
        (fine - mean).abs() <= allowed,
        "fine {fine} J against {mean} ± {s} J"
    );
    let (halved, _, at_half_step) = run_at("half_step", 0.05, 0.1, 0.5);
    eprintln!(
        "half the time step: {halved:.4} J in {} steps against {} at dt {:.4e} s",
        at_half_step.steps, at_pile_step.steps, at_pile_step.dt_s
    );
    assert_eq!(at_half_step.dt_s, 0.5 * at_pile_step.dt_s);
    assert!(
        at_half_step.steps.abs_diff(2 * at_pile_step.steps) <= 2,
        "{} steps against {}",
        at_half_step.steps,
        at_pile_step.steps
    );
    assert!(
        (halved - mean).abs() <= allowed,
        "half the step {halved} J against {mean} ± {s} J"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
