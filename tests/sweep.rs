//! Sweeps end to end on a tiny pile (a few 8 mm spheres in the far corner,
//! the bucket moved fast through the space in front of them, so each run
//! takes seconds): a sweep runs, resumes without running anything again,
//! reruns only a changed run; shards merged equal the unsharded sweep; a
//! failing run is recorded and the others go on; bad sweep files are
//! refused with the JSON path; the shipped sweeps parse.

mod common;
use common::*;
use scoop::sweep::{RunOutcome, Shard, SweepRun, load_sweep, merge, run_sweep};
use std::path::{Path, PathBuf};
use std::time::Instant;

const PILE: &str = concat!(
    r#"{
  "name": "sweep_test_pile",
"#,
    crate::paper_ore_and_steel!(),
    r#"  "domain": {"min_m": [-0.2, 0, 0], "max_m": [0.4, 0.2, 0.4]},
  "time": {"duration_s": 0.4, "output_interval_s": 0.05},
  "planes": [
    {"name": "floor", "point_m": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"},
    {"name": "back", "point_m": [0.4, 0, 0], "normal": [-1, 0, 0], "material": "steel"},
    {"name": "left", "point_m": [0, 0, 0], "normal": [0, 1, 0], "material": "steel"},
    {"name": "right", "point_m": [0, 0.2, 0], "normal": [0, -1, 0], "material": "steel"}
  ],
  "particles": [{"lattice": {"material": "ore", "region": {"min_m": [0.34, 0.001, 0.001], "max_m": [0.399, 0.199, 0.02]}, "radius_m": 0.008, "jitter": 0.1, "seed": 2}}],
  "pile": {"settle_kinetic_energy_j": 1e-7, "settle_after_s": 0.1, "check_interval_s": 0.02}
}"#
);

/// A short, fast one-step scoop through the empty space before the spheres;
/// `lift_m` lifts it (0.33 m takes a corner of the bucket out of the 0.4 m
/// high domain, by less than the load-time check's margin).
fn scoop_scene(lift_m: f64) -> String {
    format!(
        r#"{{
  "name": "sweep_test_scoop",
  "pile": {{"scene": "pile.json", "checkpoint": "pile/pile.ckpt"}},
  "trajectory": {{"method": "one_step", "insert_m": 0.03, "tilt_deg": 20, "lift_m": {lift_m}}},
  "speeds": {{"forward_m_s": 0.3, "tilt_rad_s": 3.0, "lift_m_s": 0.3, "ramp_s": 0.02}},
  "pile_geometry": {{"toe_x_m": 0.1, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.2}},
  "bulk_density_kg_m3": 2100,
  "hold_s": 0.02,
  "output_interval_s": 0.02
}}"#
    )
}

/// A sweep file in `dir/sweeps/` varying the scene's lift over `lifts`,
/// runs named by their index (so a changed value keeps its run's name).
fn lift_sweep(dir: &Path, lifts: &[f64]) -> PathBuf {
    let values: Vec<String> = lifts.iter().map(|x| x.to_string()).collect();
    write(
        dir,
        "sweeps/lifts.json",
        &format!(
            r#"{{"name": "lifts", "description": "test",
  "vary": [{{"scene": "../scoop.json", "path": "trajectory.lift_m", "values": [{}], "name": "lift{{index}}"}}]}}"#,
            values.join(", ")
        ),
    )
}

/// A short scoop of the batch tests on `checkpoint` (relative to the test
/// folder), along `trajectory` (JSON), into the spheres at the far wall.
fn batch_scoop_scene(checkpoint: &str, trajectory: &str) -> String {
    format!(
        r#"{{
  "name": "batch_scoop",
  "pile": {{"scene": "pile.json", "checkpoint": "{checkpoint}"}},
  "trajectory": {trajectory},
  "speeds": {{"forward_m_s": 0.3, "tilt_rad_s": 3.0, "lift_m_s": 0.3, "ramp_s": 0.02}},
  "pile_geometry": {{"toe_x_m": 0.32, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.2}},
  "bulk_density_kg_m3": 2100,
  "hold_s": 0.1,
  "output_interval_s": 0.02
}}"#
    )
}

/// The names of the sweep file's runs, in its order.
fn run_names(sweep: &Path) -> Vec<String> {
    load_sweep(sweep)
        .unwrap()
        .runs
        .iter()
        .map(|r| r.name.clone())
        .collect()
}

/// A run's `summary.json` without what differs between a scoop alone and
/// the same scoop side by side (its wall time, where it ran) or in another
/// folder (its scene file's and pile's paths).
fn summary_as_alone(run: &Path) -> serde_json::Value {
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let o = s.as_object_mut().unwrap();
    for k in ["wall_s", "side_by_side", "scene_file", "pile"] {
        o.remove(k);
    }
    s
}

/// The records without the fields that differ between two runs of the
/// same scene.
fn comparable(records: &[serde_json::Value]) -> Vec<serde_json::Value> {
    records
        .iter()
        .map(|r| {
            let mut r = r.clone();
            r.as_object_mut().unwrap().remove("wall_s");
            r
        })
        .collect()
}

fn records(doc: &serde_json::Value) -> Vec<serde_json::Value> {
    doc["records"].as_array().unwrap().clone()
}

/// A typed record as the JSON its file holds.
fn json_of<T: serde::Serialize>(record: &T) -> serde_json::Value {
    serde_json::to_value(record).unwrap()
}

/// Runs a sweep counting the runs that reported any progress.
fn run_counting(
    ctx: &scoop::gpu::GpuContext,
    sweep: &scoop::sweep::Sweep,
    out: &Path,
    shard: Option<Shard>,
) -> (scoop::sweep::SweepResult, usize, f64) {
    let t0 = Instant::now();
    let mut started = 0;
    let mut last = String::new();
    let current = std::cell::RefCell::new(String::new());
    let result = run_sweep(
        ctx,
        sweep,
        out,
        shard,
        |s| *current.borrow_mut() = s.run.name.clone(),
        |_| {
            let now = current.borrow();
            if last != *now {
                started += 1;
                last = now.clone();
            }
        },
    )
    .unwrap();
    (result, started, t0.elapsed().as_secs_f64())
}

#[test]
fn a_sweep_runs_resumes_reruns_what_changed_and_shards_merge_to_the_same_records() {
    let ctx = context();
    let dir = temp_dir("sweep_main");
    write(&dir, "pile.json", PILE);
    write(&dir, "scoop.json", &scoop_scene(0.05));
    let out = dir.join("out");

    // three runs
    let sweep = load_sweep(&lift_sweep(&dir, &[0.03, 0.04, 0.05])).unwrap();
    let (first, started, wall) = run_counting(&ctx, &sweep, &out, None);
    eprintln!("3 runs in {wall:.1} s");
    assert_eq!((first.ran(), first.skipped(), first.failed()), (3, 0, 0));
    assert_eq!(started, 3);
    let doc = json_of(first.merged.as_ref().unwrap());
    let recs = records(&doc);
    assert_eq!(recs.len(), 3);
    for (r, (name, lift)) in recs
        .iter()
        .zip([("lift0", 0.03), ("lift1", 0.04), ("lift2", 0.05)])
    {
        assert_eq!(r["name"], name);
        assert_eq!(r["status"], "done");
        assert_eq!(r["value"], serde_json::json!(lift));
        assert_eq!(r["varied_path"], "trajectory.lift_m");
        assert_eq!(r["method"], "one_step");
        assert!(r["energy_weight_J"].as_f64().unwrap() > 0.0);
        assert!(r["steps"].as_u64().unwrap() > 0);
        assert!(out.join(format!("runs/{name}/summary.json")).exists());
        assert!(out.join(format!("runs/{name}/timeseries.csv")).exists());
    }
    // a higher lift costs more work against the bucket's weight
    let e: Vec<f64> = recs
        .iter()
        .map(|r| r["energy_weight_J"].as_f64().unwrap())
        .collect();
    assert!(e[0] < e[1] && e[1] < e[2], "{e:?}");
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(on_disk, doc);
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 4, "{csv}");
    assert!(
        lines[0].starts_with("name,status,value,method,V_w_m3,"),
        "{}",
        lines[0]
    );
    assert!(
        lines[1].starts_with("lift0,done,0.03,one_step,"),
        "{}",
        lines[1]
    );
    // the runs' curves, a colour a run
    let curves = image::open(out.join("sweep_curves.png"))
        .expect("sweep_curves.png")
        .to_rgba8();
    for (k, colour) in scoop::output::plot::PALETTE.iter().enumerate() {
        let drawn = curves.pixels().any(|p| p.0 == *colour);
        assert_eq!(drawn, k < 3, "colour {k} of the palette drawn: {drawn}");
    }

    // again: all three are skipped, nothing runs
    let (again, started, wall) = run_counting(&ctx, &sweep, &out, None);
    eprintln!("resume in {wall:.2} s");
    assert_eq!((again.ran(), again.skipped(), again.failed()), (0, 3, 0));
    assert_eq!(started, 0);
    assert!(wall < 5.0, "a resume that skips everything took {wall} s");
    assert!(matches!(again.outcomes[0].1, RunOutcome::Skipped(_)));
    assert_eq!(json_of(again.merged.as_ref().unwrap()), doc);

    // one value changed: only its run runs again
    let sweep = load_sweep(&lift_sweep(&dir, &[0.03, 0.04, 0.06])).unwrap();
    let (changed, started, _) = run_counting(&ctx, &sweep, &out, None);
    assert_eq!((changed.ran(), changed.skipped()), (1, 2));
    assert_eq!(started, 1);
    assert!(matches!(changed.outcomes[2].1, RunOutcome::Done(_)));
    let unsharded = records(&json_of(changed.merged.as_ref().unwrap()));
    assert_eq!(unsharded[2]["value"], serde_json::json!(0.06));
    assert_ne!(unsharded[2]["scene_hash"], recs[2]["scene_hash"]);
    assert_eq!(
        unsharded[0], recs[0],
        "the unchanged runs keep their records"
    );
    assert!(unsharded[2]["energy_weight_J"].as_f64() > recs[2]["energy_weight_J"].as_f64());

    // the same sweep in two shards on two "machines", then merged
    let (a, b) = (dir.join("shard_a"), dir.join("shard_b"));
    let (r1, _, _) = run_counting(&ctx, &sweep, &a, Some(Shard::parse("1/2").unwrap()));
    let (r2, _, _) = run_counting(&ctx, &sweep, &b, Some(Shard::parse("2/2").unwrap()));
    assert!(r1.merged.is_none() && r2.merged.is_none());
    let names = |r: &scoop::sweep::SweepResult| -> Vec<String> {
        r.outcomes.iter().map(|(n, _)| n.clone()).collect()
    };
    assert_eq!(names(&r1), ["lift0", "lift2"]);
    assert_eq!(names(&r2), ["lift1"]);
    // before the merge, shard a alone lacks lift1
    assert!(!a.join("runs/lift1/summary.json").exists());
    let merged = merge(&sweep, &a, std::slice::from_ref(&b)).unwrap();
    assert_eq!((merged.done, merged.failed, merged.missing), (3, 0, 0));
    assert_eq!(merged.copied, 1);
    assert!(a.join("runs/lift1/summary.json").exists());
    assert!(a.join("runs/lift1/timeseries.csv").exists());
    assert_eq!(
        comparable(&records(&json_of(&merged.document))),
        comparable(&unsharded)
    );
    // and each record is the one read from its run's summary
    for (r, run) in merged.document.records.iter().zip(&sweep.runs) {
        let s: scoop::scooping::summary::ScoopSummary =
            scoop::output::read_record(&a.join("runs").join(&run.name).join("summary.json"))
                .unwrap();
        assert_eq!(
            r,
            &scoop::sweep::SweepRecord::of(run, scoop::sweep::RunStatus::Done, Some(&s), None)
        );
    }
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(on_disk, json_of(&merged.document));
    assert_eq!(
        json_of(&scoop::sweep::read_sweep_document(&a.join("sweep.json")).unwrap()),
        on_disk,
        "sweep.json reads back as written"
    );
    // a shard merged alone reports the other shard's run missing
    let alone = merge(&sweep, &b, &[]).unwrap();
    assert_eq!((alone.done, alone.missing), (1, 2));
    assert_eq!(
        alone.document.records[0].status,
        scoop::sweep::RunStatus::Missing
    );
    assert!(b.join("sweep_curves.png").exists());
    // a folder with no run done has no curves: a stale figure of Scoop's
    // goes, a file of that name that Scoop did not write stays
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let stale = empty.join("sweep_curves.png");
    std::fs::copy(b.join("sweep_curves.png"), &stale).unwrap();
    let none = merge(&sweep, &empty, &[]).unwrap();
    assert_eq!(none.missing, 3);
    assert!(stale.exists(), "not Scoop's: left alone");
    // as an earlier merge into this folder would have written it
    std::fs::remove_file(&stale).unwrap();
    scoop::output::write_atomic(&stale, &std::fs::read(b.join("sweep_curves.png")).unwrap())
        .unwrap();
    merge(&sweep, &empty, &[]).unwrap();
    assert!(!stale.exists(), "Scoop's stale figure removed");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failing_run_is_recorded_and_the_others_go_on() {
    let ctx = context();
    let dir = temp_dir("sweep_fail");
    write(&dir, "pile.json", PILE);
    write(&dir, "good.json", &scoop_scene(0.04));
    // lifts 0.33 m in a 0.4 m high domain: a corner a few cm above it, within
    // the margin the load-time check leaves (a path farther out is refused
    // when the sweep is loaded), so the run refuses it
    write(&dir, "bad.json", &scoop_scene(0.33));
    let path = write(
        &dir,
        "sweep.json",
        r#"{"name": "failing", "runs": [{"name": "bad", "scene": "bad.json"}, {"name": "good", "scene": "good.json"}]}"#,
    );
    let sweep = load_sweep(&path).unwrap();
    let out = dir.join("out");
    let (result, _, _) = run_counting(&ctx, &sweep, &out, None);
    assert_eq!((result.ran(), result.failed()), (1, 1));
    let e = result.error().expect("the sweep reports the failure");
    assert!(e.to_string().contains("bad: "), "{e}");
    assert!(e.to_string().contains("leaves the pile's domain"), "{e}");
    let error: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("runs/bad/error.json")).unwrap())
            .unwrap();
    assert!(
        error["error"]
            .as_str()
            .unwrap()
            .contains("leaves the pile's domain"),
        "{error}"
    );
    assert_eq!(error["scene_hash"], sweep.runs[0].hash());
    assert!(!out.join("runs/bad/summary.json").exists());
    assert!(out.join("runs/good/summary.json").exists());
    let recs = records(&json_of(result.merged.as_ref().unwrap()));
    assert_eq!(recs[0]["status"], "failed");
    assert!(recs[0]["error"].as_str().unwrap().contains("leaves"));
    assert_eq!(recs[1]["status"], "done");
    assert!(result.into_result().is_err());
    // a rerun retries the failed run only (and it fails again)
    let (again, started, _) = run_counting(&ctx, &sweep, &out, None);
    assert_eq!((again.ran(), again.skipped(), again.failed()), (0, 1, 1));
    assert!(started <= 1);
    let _ = std::fs::remove_dir_all(&dir);
}

fn sweep_error(dir: &Path, text: &str) -> String {
    let path = write(dir, "bad_sweep.json", text);
    match load_sweep(&path) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_sweep_files_are_refused_with_the_json_path() {
    let dir = temp_dir("sweep_bad");
    write(&dir, "pile.json", PILE);
    write(&dir, "scoop.json", &scoop_scene(0.05));
    let cases = [
        (
            r#"{"name": "s", "runs": [{"name": "a", "scene": "scoop.json", "scen": "x"}]}"#,
            vec!["$.runs[0]", "scen"],
        ),
        (
            r#"{"name": "s", "runz": []}"#,
            vec!["runz", "docs/sweeps.md"],
        ),
        (
            // a plain scene is not a run: named for what it is, not by its first field
            r#"{"name": "s", "runs": [{"name": "a", "scene": "pile.json"}]}"#,
            vec![
                "$.runs[0].scene",
                "pile.json' is a plain scene",
                "not a scoop scene",
            ],
        ),
        (
            r#"{"name": "s", "vary": [{"scene": "pile.json", "path": "time.duration_s", "values": [1], "name": "v{index}"}]}"#,
            vec!["$.vary[0].scene", "is a plain scene"],
        ),
        (
            r#"{"name": "s", "runs": [{"name": "a", "scene": "scoop.json"}, {"name": "a", "scene": "scoop.json"}]}"#,
            vec!["$.runs[1].name", "duplicate run name 'a'"],
        ),
        (
            r#"{"name": "s", "runs": [{"name": "a", "scene": "scoop.json"}],
                "vary": [{"scene": "scoop.json", "path": "hold_s", "values": [0.1, 0.2], "name": "a"}]}"#,
            vec!["$.vary[0].values[0]", "duplicate run name 'a'"],
        ),
        (
            r#"{"name": "s", "vary": [{"scene": "scoop.json", "path": "hold_s", "values": [0.1, 0.1], "name": "h{value}"}]}"#,
            vec!["$.vary[0].values[1]", "duplicate"],
        ),
        (
            r#"{"name": "s", "vary": [{"scene": "scoop.json", "path": "hold_s.x", "values": [1], "name": "v{index}"}]}"#,
            vec!["$.vary[0].path", "$.hold_s", "not an object"],
        ),
        (
            r#"{"name": "s", "vary": [{"scene": "scoop.json", "path": "nothing.here", "values": [1], "name": "v{index}"}]}"#,
            vec!["$.vary[0].path", "$.nothing"],
        ),
        (
            r#"{"name": "s", "runs": [{"name": "a/b", "scene": "scoop.json"}]}"#,
            vec!["$.runs[0].name", "folder name"],
        ),
        (
            r#"{"name": "s", "runs": [{"name": "a", "scene": "no_such.json"}]}"#,
            vec!["$.runs[0].scene", "no_such.json"],
        ),
        (
            // the substituted value is checked by the scene's own parser
            r#"{"name": "s", "vary": [{"scene": "scoop.json", "path": "hold_s", "values": [-1], "name": "v{index}"}]}"#,
            vec!["#v0", "$.hold_s"],
        ),
        (
            // so is the trajectory a substituted value makes, before any run
            r#"{"name": "s", "vary": [{"scene": "scoop.json", "path": "trajectory.tilt_deg", "values": [5, 400], "name": "t{index}"}]}"#,
            vec!["#t1", "$.trajectory.tilt_deg", "400"],
        ),
        (
            r#"{"name": "s", "vary": [{"scene": "scoop.json", "path": "hold_s", "values": [0.1, 0.2], "labels": ["a"], "name": "h{label}"}]}"#,
            vec!["$.vary[0].labels", "1 labels for 2 values"],
        ),
        (
            r#"{"name": "s", "vary": [{"scene": "scoop.json", "path": "hold_s", "values": [0.1], "name": "h{label}"}]}"#,
            vec!["$.vary[0].name", "{label} needs `labels`"],
        ),
        (
            r#"{"name": "s", "vary": [{"scene": "scoop.json", "path": "hold_s", "values": [0.1], "set": {"hold_s.x": 1}, "name": "h{index}"}]}"#,
            vec!["$.vary[0].set.hold_s.x", "not an object"],
        ),
        (
            // a fixed change is checked by the scene's parser like a value
            r#"{"name": "s", "vary": [{"scene": "scoop.json", "path": "hold_s", "values": [0.1], "set": {"output_interval_s": -1}, "name": "h{index}"}]}"#,
            vec!["#h0", "$.output_interval_s"],
        ),
        (r#"{"name": "s"}"#, vec!["no runs"]),
        (
            r#"{"name": "s", "replicas": 0, "runs": [{"name": "a", "scene": "scoop.json"}]}"#,
            vec!["$.replicas", "1 to 9"],
        ),
        (
            r#"{"name": "s", "replicas": 10, "runs": [{"name": "a", "scene": "scoop.json"}]}"#,
            vec!["$.replicas", "1 to 9"],
        ),
        (
            r#"{"name": "s", "replicas": "three", "runs": [{"name": "a", "scene": "scoop.json"}]}"#,
            vec!["$.replicas"],
        ),
        (
            // a replica's generated name may not take an explicit run's
            r#"{"name": "s", "replicas": 3, "runs": [{"name": "a", "scene": "scoop.json"}, {"name": "a_y-5.33mm", "scene": "scoop.json"}]}"#,
            vec![
                "$.replicas",
                "duplicate run name 'a_y-5.33mm'",
                "$.runs[1].name",
            ],
        ),
    ];
    for (text, wanted) in cases {
        let e = sweep_error(&dir, text);
        for w in wanted {
            assert!(e.contains(w), "'{w}' not in: {e}");
        }
    }
    for bad in ["3/2", "0/2", "2/0", "1", "a/b"] {
        let e = Shard::parse(bad).unwrap_err().to_string();
        assert!(e.contains("1 <= i <= n"), "{bad}: {e}");
    }
    assert!(Shard { index: 3, count: 2 }.check().is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_sweeps_parse() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/sweeps");
    let depths = load_sweep(&root.join("depths.json")).unwrap();
    let names: Vec<&str> = depths.runs.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["l_50mm", "l_60mm", "l_70mm", "l_80mm", "l_90mm"]);
    let mut hashes = std::collections::HashSet::new();
    for (k, run) in depths.runs.iter().enumerate() {
        let l = 0.05 + 0.01 * k as f64;
        let traj = serde_json::to_value(&run.loaded.scoop.trajectory).unwrap();
        assert_eq!(traj["method"], "optimised");
        assert!((traj["l_m"].as_f64().unwrap() - l).abs() < 1e-12, "{traj}");
        assert!((run.varied.as_ref().unwrap().value.as_f64().unwrap() - l).abs() < 1e-12);
        // the rest of the scene is the optimised one's, paths from scenes/
        assert_eq!(run.loaded.scoop.name, "optimised");
        assert!(run.loaded.checkpoint.ends_with("out/pile/pile.ckpt"));
        assert!(run.loaded.pile.origin.ends_with("pile.json"));
        assert!(hashes.insert(run.hash().to_string()));
    }
    let methods = load_sweep(&root.join("methods.json")).unwrap();
    let expected = [
        "one_step",
        "step_by_step",
        "excavation",
        "coordinated",
        "optimised",
    ];
    let names: Vec<&str> = methods.runs.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, expected);
    for run in &methods.runs {
        assert_eq!(run.loaded.scoop.trajectory.method(), run.name);
        assert!(run.varied.is_none());
        // an explicit run's hash is its scene file's (as `scoop run` records it)
        let text = std::fs::read_to_string(&run.scene_file).unwrap();
        assert_eq!(run.hash(), scoop::scene::fnv1a64_hex(text.as_bytes()));
    }
    // a phase of a keyframes path, stepped into by index: the insertion
    // of scenes/keyframes.json at 40, 60, 80 mm, the other phases as they are
    let insert = load_sweep(&root.join("keyframes_insert.json")).unwrap();
    let names: Vec<&str> = insert.runs.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["insert_40mm", "insert_60mm", "insert_80mm"]);
    let shipped: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("../keyframes.json")).unwrap())
            .unwrap();
    let shipped: Vec<scoop::trajectory::PhaseSpec> =
        serde_json::from_value(shipped["trajectory"]["phases"].clone()).unwrap();
    for (k, run) in insert.runs.iter().enumerate() {
        let scoop::trajectory::TrajectorySpec::Keyframes { phases } = &run.loaded.scoop.trajectory
        else {
            panic!("{}: not a keyframes path", run.name);
        };
        assert!((phases[0].dx_m - (0.04 + 0.02 * k as f64)).abs() < 1e-12);
        assert_eq!(phases[0].name, shipped[0].name);
        assert_eq!(phases[1..], shipped[1..]);
    }
    // the rolling-model sweeps: each method (or depth) on each model's pile,
    // named by the labels; the piles differ in their rolling model alone
    let models = [
        "none",
        "constant_torque",
        "constant_torque_own_spin",
        "epsd",
        "cdt",
        "cdt_matched",
    ];
    let rolling = load_sweep(&root.join("rolling_methods.json")).unwrap();
    assert_eq!(rolling.runs.len(), 30);
    for (k, run) in rolling.runs.iter().enumerate() {
        let (method, model) = (expected[k / 6], models[k % 6]);
        assert_eq!(run.name, format!("{method}_{model}"));
        assert_eq!(run.loaded.scoop.trajectory.method(), method);
        let pile_model = serde_json::to_value(run.loaded.pile.scene.rolling_model).unwrap();
        let rolling_friction = run.loaded.pile.scene.interactions[0].rolling_friction;
        let expected_pile = match model {
            "none" => ("constant_torque", 0.0),
            "cdt_matched" => ("cdt", 0.30),
            m => (m, 0.15),
        };
        assert_eq!(
            (pile_model.as_str(), rolling_friction),
            (Some(expected_pile.0), expected_pile.1)
        );
        let ckpt = if model == "constant_torque" {
            "out/pile/pile.ckpt".to_string()
        } else {
            format!("out/rolling/pile_{model}.ckpt")
        };
        assert!(
            run.loaded.checkpoint.ends_with(&ckpt),
            "{}",
            run.loaded.checkpoint.display()
        );
    }
    let replicas = load_sweep(&root.join("rolling_methods_replicas.json")).unwrap();
    assert_eq!(replicas.runs.len(), 90);
    // the time-step check: the methods at half the pile's step, three
    // replicas each, on the default pile, beside methods_replicas.json
    let half = load_sweep(&root.join("time_step_replicas.json")).unwrap();
    let at_pile_step = load_sweep(&root.join("methods_replicas.json")).unwrap();
    assert_eq!(half.runs.len(), 15);
    for (run, base) in half.runs.iter().zip(&at_pile_step.runs) {
        assert_eq!(run.loaded.scoop.time_step_factor, 0.5, "{}", run.name);
        assert_eq!(
            run.loaded.checkpoint, base.loaded.checkpoint,
            "{}",
            run.name
        );
        assert_eq!(
            run.loaded.scoop.trajectory.method(),
            base.loaded.scoop.trajectory.method()
        );
        assert_ne!(run.name, base.name);
    }
    // the third leg: coordinated and the optimised path at a quarter of the
    // step, each replica beside its half-step twin (same pile, same plane)
    let quarter = load_sweep(&root.join("time_step_quarter_replicas.json")).unwrap();
    assert_eq!(quarter.runs.len(), 6);
    for run in &quarter.runs {
        assert_eq!(run.loaded.scoop.time_step_factor, 0.25, "{}", run.name);
        let twin = half
            .runs
            .iter()
            .find(|h| h.name == run.name.replace("_quarter_step", "_half_step"))
            .unwrap_or_else(|| panic!("{}: no half-step twin", run.name));
        assert_eq!(
            run.loaded.checkpoint, twin.loaded.checkpoint,
            "{}",
            run.name
        );
        assert_eq!(
            run.loaded.scoop.trajectory.method(),
            twin.loaded.scoop.trajectory.method()
        );
        assert!(
            ["coordinated", "optimised"].contains(&run.loaded.scoop.trajectory.method()),
            "{}",
            run.name
        );
    }
    // ... and beside rolling_methods_replicas.json's constant_torque runs,
    // which scoop the same default pile
    let default_pile = &at_pile_step.runs[0].loaded.checkpoint;
    let constant_torque: Vec<_> = replicas
        .runs
        .iter()
        .filter(|r| {
            let of = r
                .replica
                .as_ref()
                .map_or(r.name.as_str(), |p| p.of.as_str());
            of.ends_with("_constant_torque")
        })
        .collect();
    assert_eq!(constant_torque.len(), 15);
    for run in constant_torque {
        assert_eq!(&run.loaded.checkpoint, default_pile, "{}", run.name);
        assert_eq!(run.loaded.scoop.time_step_factor, 1.0, "{}", run.name);
    }
    // the five methods on the two piles calibrated by pouring, three replicas each
    let calibrated = load_sweep(&root.join("rolling_calibrated_replicas.json")).unwrap();
    assert_eq!(calibrated.runs.len(), 30);
    for run in &calibrated.runs {
        let of = &run.replica.as_ref().unwrap().of;
        let (model, mu) = if of.ends_with("_epsd_calibrated") {
            ("epsd", 1.0)
        } else {
            assert!(of.ends_with("_constant_torque_calibrated"), "{of}");
            ("constant_torque", 0.28)
        };
        let pile = &run.loaded.pile.scene;
        assert_eq!(
            (
                serde_json::to_value(pile.rolling_model).unwrap(),
                pile.interactions[0].rolling_friction
            ),
            (serde_json::json!(model), mu),
            "{}",
            run.name
        );
        assert!(expected.iter().any(|m| of.starts_with(m)), "{of}");
    }
    // the depth sweep on the same two calibrated piles, three replicas a depth
    let calibrated_depths =
        load_sweep(&root.join("rolling_calibrated_depths_replicas.json")).unwrap();
    assert_eq!(calibrated_depths.runs.len(), 30);
    for label in ["constant_torque_calibrated", "epsd_calibrated"] {
        let pile = calibrated
            .runs
            .iter()
            .find(|r| r.name == format!("optimised_{label}"))
            .unwrap();
        for l_mm in [50, 60, 70, 80, 90] {
            let of = format!("l_{l_mm}mm_{label}");
            let group: Vec<&SweepRun> = calibrated_depths
                .runs
                .iter()
                .filter(|r| r.replica.as_ref().is_some_and(|p| p.of == of))
                .collect();
            assert_eq!(group.len(), 3, "{of}");
            for r in group {
                assert_eq!(r.loaded.checkpoint, pile.loaded.checkpoint, "{}", r.name);
                assert_eq!(r.loaded.scoop.name, "optimised", "{}", r.name);
                let scoop::trajectory::TrajectorySpec::Optimised { l_m, .. } =
                    r.loaded.scoop.trajectory
                else {
                    panic!("{}: not the optimised path", r.name)
                };
                assert!((l_m - l_mm as f64 / 1000.0).abs() < 1e-12, "{}", r.name);
            }
        }
    }
    let depths_by_model = load_sweep(&root.join("rolling_depths.json")).unwrap();
    assert_eq!(depths_by_model.runs.len(), 30);
    for (k, run) in depths_by_model.runs.iter().enumerate() {
        let model = models[k / 5];
        assert_eq!(run.name, format!("l_{}mm_{model}", 50 + 10 * (k % 5)));
        let pile_model = serde_json::to_value(run.loaded.pile.scene.rolling_model).unwrap();
        let expected_model = match model {
            "none" => "constant_torque",
            "cdt_matched" => "cdt",
            m => m,
        };
        assert_eq!(pile_model.as_str(), Some(expected_model), "{}", run.name);
        assert_eq!(run.loaded.scoop.name, "optimised");
    }
    // its replicas: each run of rolling_depths.json three times, on its pile,
    // the run itself at the scene's plane (so it is kept when run into the
    // same folder)
    let depth_replicas = load_sweep(&root.join("rolling_depths_replicas.json")).unwrap();
    assert_eq!(depth_replicas.runs.len(), 90);
    for run in &depths_by_model.runs {
        let group: Vec<&SweepRun> = depth_replicas
            .runs
            .iter()
            .filter(|r| r.replica.as_ref().is_some_and(|p| p.of == run.name))
            .collect();
        assert_eq!(group.len(), 3, "{}", run.name);
        let own = group.iter().find(|r| r.name == run.name).unwrap();
        assert_eq!(own.hash(), run.hash(), "{}", run.name);
        for r in &group {
            assert_eq!(r.loaded.checkpoint, run.loaded.checkpoint, "{}", r.name);
        }
    }
    // the paper-scale sweeps: 30..90 mm on the paper's pile
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/paper/sweeps");
    let depths = load_sweep(&paper.join("depths.json")).unwrap();
    assert_eq!(depths.runs.len(), 7);
    assert!(
        depths.runs[0]
            .loaded
            .checkpoint
            .ends_with("out/paper/pile/pile.ckpt")
    );
    assert_eq!(
        load_sweep(&paper.join("methods.json")).unwrap().runs.len(),
        5
    );
    // the former paths share the default pile
    let variants = load_sweep(&root.join("variants.json")).unwrap();
    assert_eq!(variants.runs.len(), 4);
    for r in &variants.runs {
        assert!(
            r.loaded.checkpoint.ends_with("out/pile/pile.ckpt"),
            "{}: {}",
            r.name,
            r.loaded.checkpoint.display()
        );
    }
    // shards of the depths sweep partition it
    let shard = |i| -> Vec<usize> {
        depths
            .shard_runs(Some(Shard::new(i, 3).unwrap()))
            .iter()
            .map(|r| r.index)
            .collect()
    };
    assert_eq!(shard(1), [0, 3, 6]);
    assert_eq!(shard(2), [1, 4]);
    assert_eq!(shard(3), [2, 5]);

    // the replica sweeps: every run of methods.json and depths.json three
    // times, the first five being those runs themselves (names and hashes),
    // then each run moved by -d/3 and +d/3 across the pile
    for (folder, plain, with_replicas) in [
        (&root, "methods.json", "methods_replicas.json"),
        (&root, "depths.json", "depths_replicas.json"),
        (&paper, "methods.json", "methods_replicas.json"),
        (&paper, "depths.json", "depths_replicas.json"),
    ] {
        let plain = load_sweep(&folder.join(plain)).unwrap();
        let rep = load_sweep(&folder.join(with_replicas)).unwrap();
        assert_eq!((plain.replicas, rep.replicas), (1, 3));
        assert!(plain.runs.iter().all(|r| r.replica.is_none()));
        let n = plain.runs.len();
        assert_eq!(rep.runs.len(), 3 * n);
        let d = 2.0 * plain.runs[0].loaded.pile.scene.max_radius();
        for (layer, offset) in [0.0, -d / 3.0, d / 3.0].into_iter().enumerate() {
            for (k, base) in plain.runs.iter().enumerate() {
                let r = &rep.runs[n * layer + k];
                assert_eq!(r.index, n * layer + k);
                let replica = r.replica.as_ref().unwrap();
                assert_eq!(replica.of, base.name);
                assert!((replica.y_offset_m - offset).abs() < 1e-15);
                assert_eq!(r.name, scoop::sweep::replica_name(&base.name, offset));
                assert!(
                    (r.loaded.section_y() - base.loaded.section_y() - offset).abs() < 1e-12,
                    "{}: the bucket's plane moves by the offset",
                    r.name
                );
                assert_eq!(r.loaded.scoop.trajectory, base.loaded.scoop.trajectory);
                assert_eq!(r.varied, base.varied);
                if layer == 0 {
                    assert_eq!(r.name, base.name);
                    assert_eq!(r.hash(), base.hash(), "the plain sweep's run itself");
                } else {
                    assert_ne!(r.hash(), base.hash());
                }
            }
        }
        let step_mm = format!("{:.2}", 1000.0 * d / 3.0);
        assert_eq!(
            rep.runs[n].name,
            format!("{}_y-{step_mm}mm", plain.runs[0].name)
        );
        let hashes: std::collections::HashSet<&str> = rep.runs.iter().map(|r| r.hash()).collect();
        assert_eq!(hashes.len(), 3 * n);
    }
    // the same depths with replicas at twice the drive speeds
    let fast = load_sweep(&root.join("depths_fast_replicas.json")).unwrap();
    let slow = load_sweep(&root.join("depths_replicas.json")).unwrap();
    assert_eq!(fast.runs.len(), slow.runs.len());
    for (f, s) in fast.runs.iter().zip(&slow.runs) {
        assert_eq!(f.name, s.name);
        assert_eq!(f.loaded.scoop.trajectory, s.loaded.scoop.trajectory);
        assert_eq!(f.loaded.section_y(), s.loaded.section_y());
        let (vf, vs) = (f.loaded.speeds(), s.loaded.speeds());
        assert!(
            (vf.forward_m_s - 2.0 * vs.forward_m_s).abs() < 1e-12,
            "{}",
            f.name
        );
        assert!(
            (vf.lift_m_s - 2.0 * vs.lift_m_s).abs() < 1e-12,
            "{}",
            f.name
        );
    }
}

/// A sweep with `replicas` runs each run with the bucket moved across the
/// pile, groups them in sweep.json and sweep_groups.csv (mean and standard
/// error), resumes without running them again, and the report reads the
/// group as one row.
#[test]
fn a_sweep_with_replicas_moves_the_bucket_and_reports_each_run_as_a_mean() {
    let dir = temp_dir("sweep_replicas");
    write(&dir, "pile.json", PILE);
    write(&dir, "scoop.json", &scoop_scene(0.05));
    let path = write(
        &dir,
        "sweeps/replicas.json",
        r#"{"name": "replicas", "replicas": 3,
  "vary": [{"scene": "../scoop.json", "path": "trajectory.lift_m", "values": [0.05], "name": "lift{index}"}]}"#,
    );
    let sweep = load_sweep(&path).unwrap();
    let names: Vec<&str> = sweep.runs.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["lift0", "lift0_y-5.33mm", "lift0_y+5.33mm"]);
    let ctx = context();
    let out = dir.join("out");
    let (result, started, wall) = run_counting(&ctx, &sweep, &out, None);
    eprintln!("3 replicas in {wall:.1} s");
    assert!(result.error().is_none());
    assert_eq!((result.ran(), started), (3, 3));
    let planes: Vec<f64> = names
        .iter()
        .map(|n| {
            let s: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(out.join("runs").join(n).join("summary.json")).unwrap(),
            )
            .unwrap();
            s["bucket"]["mid_plane_y_m"].as_f64().unwrap()
        })
        .collect();
    let d = 0.016;
    assert!(
        (planes[0] - 0.1).abs() < 1e-12,
        "the pile's section: {planes:?}"
    );
    assert!((planes[1] - (0.1 - d / 3.0)).abs() < 1e-12, "{planes:?}");
    assert!((planes[2] - (0.1 + d / 3.0)).abs() < 1e-12, "{planes:?}");

    let merged = merge(&sweep, &out, &[]).unwrap();
    assert_eq!(merged.document.replicas, 3);
    assert_eq!(merged.document.groups.len(), 1);
    let g = &merged.document.groups[0];
    assert_eq!((g.name.as_str(), g.replicas, g.done), ("lift0", 3, 3));
    let f: Vec<f64> = merged
        .document
        .records
        .iter()
        .map(|r| r.f_max_n.unwrap())
        .collect();
    let (mean, error) = scoop::optimise::mean_and_error(&f);
    assert_eq!(g.f_max_n, Some(mean));
    assert_eq!(g.f_max_n_error, error);
    for r in &merged.document.records {
        assert_eq!(r.replica_of.as_deref(), Some("lift0"));
    }
    let csv = std::fs::read_to_string(out.join("sweep_groups.csv")).unwrap();
    assert!(
        csv.starts_with("name,value,method,l_m,replicas,done,failed,V_w_m3,V_w_m3_error,"),
        "{csv}"
    );
    assert!(
        csv.lines()
            .nth(1)
            .unwrap()
            .starts_with("lift0,0.05,one_step,,3,3,0,"),
        "{csv}"
    );
    // the curves: one line for the group (its first replica), not three
    let curves = image::open(out.join("sweep_curves.png"))
        .unwrap()
        .to_rgba8();
    let palette = scoop::output::plot::PALETTE;
    assert!(curves.pixels().any(|p| p.0 == palette[0]));
    assert!(
        !curves
            .pixels()
            .any(|p| p.0 == palette[1] || p.0 == palette[2])
    );

    // resumed: nothing runs again
    let (_, started, _) = run_counting(&ctx, &sweep, &out, None);
    assert_eq!(started, 0);

    let groups = scoop::report::read_groups(&out).unwrap();
    assert_eq!(groups.len(), 1);
    assert_eq!(groups[0].replicas(), 3);
    let report = scoop::report::write_report(
        &groups,
        &[],
        &scoop::theory::TheoryParams::default(),
        &dir.join("report"),
    )
    .unwrap();
    assert_eq!(report.table3[0].replicas, 3);
    assert_eq!(report.table3[0].means.f_max_n, mean);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A sweep killed (SIGKILL) right after its first run finished, then
/// started again, ends with the same records as an uninterrupted sweep: the
/// finished run is kept, the killed one is redone from the start, and the
/// engine is deterministic. The bucket touches the corner spheres here, so
/// the records hold real forces and energies. Run as two shards side by side
/// (`--jobs 2`), the sweep merges to the same records too.
#[test]
fn a_sweep_killed_mid_way_and_restarted_equals_an_uninterrupted_one() {
    let exe = env!("CARGO_BIN_EXE_scoop");
    let touching = |lift: f64| {
        format!(
            r#"{{
  "name": "sweep_kill_scoop",
  "pile": {{"scene": "pile.json", "checkpoint": "pile/pile.ckpt"}},
  "trajectory": {{"method": "one_step", "insert_m": 0.06, "tilt_deg": 20, "lift_m": {lift}}},
  "speeds": {{"forward_m_s": 0.3, "tilt_rad_s": 3.0, "lift_m_s": 0.3, "ramp_s": 0.02}},
  "pile_geometry": {{"toe_x_m": 0.32, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.2}},
  "bulk_density_kg_m3": 2100,
  "hold_s": 0.3,
  "output_interval_s": 0.02
}}"#
        )
    };
    let setup = |tag: &str| {
        let dir = temp_dir(tag);
        write(&dir, "pile.json", PILE);
        write(&dir, "scoop.json", &touching(0.05));
        let sweep = lift_sweep(&dir, &[0.04, 0.05, 0.06]);
        (dir, sweep)
    };
    let sweep_cmd_of = |exe: &Path, sweep: &Path, out: &Path| {
        let mut c = std::process::Command::new(exe);
        c.args([
            "sweep",
            sweep.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
        c
    };
    let sweep_cmd = |sweep: &Path, out: &Path| sweep_cmd_of(Path::new(exe), sweep, out);
    // uninterrupted
    let (a, sweep_a) = setup("kill_a");
    let status = sweep_cmd(&sweep_a, &a.join("out")).status().unwrap();
    assert!(status.success());
    // killed after the first run, then resumed
    let (b, sweep_b) = setup("kill_b");
    let out_b = b.join("out");
    let mut child = sweep_cmd(&sweep_b, &out_b).spawn().unwrap();
    let first = out_b.join("runs/lift0/summary.json");
    let t0 = Instant::now();
    while !first.exists() {
        assert!(t0.elapsed().as_secs() < 600, "the first run never finished");
        if let Some(s) = child.try_wait().unwrap() {
            panic!("the sweep ended before it could be killed: {s}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let killed_mid_way = !out_b.join("runs/lift2/summary.json").exists();
    assert!(
        killed_mid_way,
        "the sweep finished before the kill; lengthen the runs"
    );
    assert!(!out_b.join("sweep.json").exists());
    let status = sweep_cmd(&sweep_b, &out_b).status().unwrap();
    assert!(status.success());
    let read = |p: PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    // the two sweeps live in different folders: all else must be equal
    let without_path = |rs: Vec<serde_json::Value>| -> Vec<serde_json::Value> {
        rs.into_iter()
            .map(|mut r| {
                r.as_object_mut().unwrap().remove("scene");
                r
            })
            .collect()
    };
    let ra = without_path(comparable(&records(&read(a.join("out/sweep.json")))));
    let rb = without_path(comparable(&records(&read(out_b.join("sweep.json")))));
    assert_eq!(ra.len(), 3);
    for r in &ra {
        assert_eq!(r["status"], "done", "{r}");
        assert!(
            r["energy_particles_J"].as_f64().unwrap() > 0.0,
            "the bucket should touch the spheres: {r}"
        );
    }
    assert_eq!(ra, rb);
    // the same sweep as two shards side by side (`--jobs 2`): the pile formed
    // first, one log per shard, and the same merged records; run from a copy
    // of the binary removed as soon as it started (as a rebuild while the
    // sweep forms its pile would), whose shards still start, of that build
    let (c, sweep_c) = setup("kill_c");
    let out_c = c.join("out");
    let copy = c.join("scoop_copy");
    std::fs::copy(exe, &copy).unwrap();
    let mut child = (0..50)
        .find_map(|_| {
            // a file just written can be busy while another test's fork holds it
            match sweep_cmd_of(&copy, &sweep_c, &out_c)
                .args(["--jobs", "2"])
                .spawn()
            {
                Ok(child) => Some(child),
                Err(e) if e.raw_os_error() == Some(26) => {
                    std::thread::sleep(std::time::Duration::from_millis(20));
                    None
                }
                Err(e) => panic!("starting the copy: {e}"),
            }
        })
        .expect("the copy stayed busy");
    std::fs::remove_file(&copy).unwrap();
    let status = child.wait().unwrap();
    assert!(status.success());
    assert!(out_c.join("jobs/shard_1_of_2.log").exists());
    assert!(out_c.join("jobs/shard_2_of_2.log").exists());
    let rc = without_path(comparable(&records(&read(out_c.join("sweep.json")))));
    assert_eq!(ra, rc, "--jobs 2 against one process");
}

/// The shards of `scoop sweep --jobs 2` share the runs: a shard whose own
/// runs end at once (here every other run, refused before its first step:
/// its bulk density left to be measured in a pile too thin for it) takes the other shard's
/// runs that no shard has claimed, instead of idling; every run is run by
/// one shard only, and the merged sweep has them all.
#[test]
fn jobs_shards_take_runs_no_shard_has_claimed() {
    let exe = env!("CARGO_BIN_EXE_scoop");
    let dir = temp_dir("sweep_claims");
    write(&dir, "pile.json", PILE);
    write(&dir, "scoop.json", &scoop_scene(0.05));
    // static shards would give shard 1 the three refused runs, shard 2 the
    // three scoops
    let sweep = write(
        &dir,
        "sweeps/claims.json",
        r#"{"name": "claims", "vary": [{"scene": "../scoop.json", "path": "bulk_density_kg_m3",
  "values": [null, 2100, null, 2100, null, 2100], "labels": ["thin0", "scoop0", "thin1", "scoop1", "thin2", "scoop2"],
  "set": {"hold_s": 0.3}, "name": "{label}"}]}"#,
    );
    let out = dir.join("out");
    let status = std::process::Command::new(exe)
        .args([
            "sweep",
            sweep.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "2",
        ])
        .env("RUST_LOG", "info")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(1), "the refused runs fail the sweep");
    let log =
        |k: usize| std::fs::read_to_string(out.join(format!("jobs/shard_{k}_of_2.log"))).unwrap();
    let (one, two) = (log(1), log(2));
    let started = |log: &str, run: &str| log.matches(&format!("run {run} (")).count();
    for run in ["thin0", "scoop0", "thin1", "scoop1", "thin2", "scoop2"] {
        assert_eq!(
            started(&one, run) + started(&two, run),
            1,
            "{run} started once: shard 1\n{one}\nshard 2\n{two}"
        );
    }
    let taken_over = ["scoop0", "scoop1", "scoop2"]
        .iter()
        .filter(|r| started(&one, r) == 1)
        .count();
    assert!(
        taken_over >= 1,
        "shard 1 took none of shard 2's scoops:\n{one}"
    );
    let merged: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    let statuses: Vec<(String, String)> = merged["records"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["name"].as_str().unwrap().to_string(),
                r["status"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    for (name, status) in &statuses {
        let expected = if name.starts_with("scoop") {
            "done"
        } else {
            "failed"
        };
        assert_eq!(status, expected, "{name}");
    }
    assert_eq!(statuses.len(), 6);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A shard started by `scoop sweep --jobs` whose parent has gone stops
/// before its next run instead of running on beside its replacement (here
/// the parent it was told of, process 1, is not its parent); and a second
/// sweep into a folder whose runs a running process holds is refused with
/// that process's id.
#[test]
fn an_orphaned_shard_stops_and_a_held_sweep_folder_is_refused() {
    let exe = env!("CARGO_BIN_EXE_scoop");
    let dir = temp_dir("sweep_orphan");
    write(&dir, "pile.json", PILE);
    write(&dir, "scoop.json", &scoop_scene(0.05));
    let sweep = lift_sweep(&dir, &[0.04, 0.05]);
    let out = dir.join("out");
    let run = |shard: &str, parent: Option<&str>| {
        let mut c = std::process::Command::new(exe);
        c.args([
            "sweep",
            sweep.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--shard",
            shard,
        ]);
        if let Some(p) = parent {
            c.env(scoop::sweep::JOBS_PARENT_ENV, p);
        }
        c.output().unwrap()
    };
    let orphan = run("1/2", Some("1"));
    assert!(!orphan.status.success());
    let err = String::from_utf8_lossy(&orphan.stderr);
    assert!(
        err.contains("stopped: ")
            && err.contains("has ended")
            && err.contains("finished runs are kept"),
        "{err}"
    );
    assert!(!out.join("runs/lift0").exists(), "no run was started");
    assert!(
        !out.join(".lock.shard_1_of_2").exists(),
        "the lock went with the shard"
    );
    // process 1 holds shard 1/2: the whole sweep overlaps it
    std::fs::write(out.join(".lock.shard_1_of_2"), "1\n").unwrap();
    let mut c = std::process::Command::new(exe);
    let held = c
        .args([
            "sweep",
            sweep.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!held.status.success());
    let err = String::from_utf8_lossy(&held.stderr);
    assert!(
        err.contains("already running") && err.contains("process 1"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A one-step scoop into the spheres at the far wall, held long enough
/// after it for a kill part way to find its progress saved.
const RESUMED_SCOOP: &str = r#"{
  "name": "resumed_scoop",
  "pile": {"scene": "pile.json", "checkpoint": "pile/pile.ckpt"},
  "trajectory": {"method": "one_step", "insert_m": 0.06, "tilt_deg": 20, "lift_m": 0.05},
  "speeds": {"forward_m_s": 0.3, "tilt_rad_s": 3.0, "lift_m_s": 0.3, "ramp_s": 0.02},
  "pile_geometry": {"toe_x_m": 0.32, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.2},
  "bulk_density_kg_m3": 2100,
  "hold_s": 0.3,
  "output_interval_s": 0.02
}"#;

/// A scoop killed (SIGKILL) part way and run again into the same folder
/// goes on from the progress it saved (`SCOOP_AUTOSAVE_S=0`: at every
/// output) and ends with the time series and results of a scoop that ran
/// through, byte for byte.
#[test]
fn a_scoop_killed_part_way_continues_to_the_uninterrupted_results() {
    let scene = RESUMED_SCOOP;
    let dir = temp_dir("sweep_resume");
    write(&dir, "pile.json", PILE);
    let scoop_json = write(&dir, "scoop.json", scene);
    let run = |out: &str, autosave: &str, log: &str| {
        let out = dir.join(out);
        scoop_logged(
            &[
                "run".as_ref(),
                scoop_json.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
            ],
            autosave,
            &dir.join(log),
        )
    };
    let log = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    // through (the pile formed first, then shared)
    assert!(run("a", "1000", "a.log").status().unwrap().success());
    // killed once the bucket is in the ore (the saved energy is not 0: the
    // accumulators' first field, the energy given to the particles), then
    // run again
    let partial = dir.join("b/scoop.partial");
    let mut child = run("b", "0", "b0.log").spawn().unwrap();
    let mut done_at_kill = 0;
    kill_when(&mut child, "a save with the bucket in the ore", || {
        let saved = saved_progress(&partial).and_then(|f| {
            Some((
                f["done"].as_u64()?,
                f64::from_bits(f["acc_bits"][0].as_u64()?),
            ))
        });
        saved.is_some_and(|(done, energy)| {
            done_at_kill = done;
            energy > 0.0
        })
    });
    assert!(!dir.join("b/summary.json").exists(), "killed after the end");
    assert!(run("b", "0", "b1.log").status().unwrap().success());
    let resumed_log = log("b1.log");
    assert!(
        resumed_log.contains("continuing the scoop saved in")
            && !log("b0.log").contains("continuing"),
        "{resumed_log}"
    );
    eprintln!("killed after at least {done_at_kill} steps");
    assert!(!partial.exists(), "the progress file outlived the scoop");
    let sa = assert_same_results(
        &dir.join("a"),
        &dir.join("b"),
        &[
            "steps",
            "V_w_m3",
            "M_w_kg",
            "held_particles",
            "full_bucket_rate",
            "f_max_N",
            "f_max_at_s",
            "force_max_N",
            "energy_J",
            "energy_particles_J",
            "energy_weight_J",
            "snapshots",
        ],
    );
    assert!(
        sa["energy_particles_J"].as_f64().unwrap() > 0.0,
        "the bucket should touch the spheres"
    );
    // the frames taken before the kill stay on disk and go into the same film
    let gif = |run: &str| std::fs::read(dir.join(run).join("scoop.gif")).unwrap();
    assert!(
        gif("a") == gif("b"),
        "the resumed scoop's animation differs"
    );
    assert!(!dir.join("b/animation_frames").exists());
}

/// `scoop sweep --batch 2`: six scoops of different lengths (one-step at
/// two lifts and excavation, each with a replica) two at a time in one
/// engine, each world taking the next run when its scoop ends: every run's
/// time series, snapshots, plots and summary (less its wall time and where
/// it ran) are those it writes alone; killed part way and run again, the
/// same.
#[test]
fn a_batched_sweep_writes_each_run_as_alone_and_goes_on_after_a_kill() {
    let exe = env!("CARGO_BIN_EXE_scoop");
    let scene = |trajectory: &str| batch_scoop_scene("pile/pile.ckpt", trajectory);
    let setup = |tag: &str| {
        let dir = temp_dir(tag);
        write(&dir, "pile.json", PILE);
        write(
            &dir,
            "one_step.json",
            &scene(r#"{"method": "one_step", "insert_m": 0.06, "tilt_deg": 20, "lift_m": 0.05}"#),
        );
        write(
            &dir,
            "excavation.json",
            &scene(r#"{"method": "excavation", "insert_m": 0.03, "lift_m": 0.05}"#),
        );
        let sweep = write(
            &dir,
            "sweeps/batch.json",
            r#"{"name": "batch", "replicas": 2,
  "runs": [{"name": "excavation", "scene": "../excavation.json"}],
  "vary": [{"scene": "../one_step.json", "path": "trajectory.lift_m", "values": [0.03, 0.08], "name": "lift{index}"}]}"#,
        );
        (dir, sweep)
    };
    let sweep_cmd = |sweep: &Path, out: &Path, batch: bool| {
        let mut c = std::process::Command::new(exe);
        c.args([
            "sweep",
            sweep.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
        if batch {
            c.args(["--batch", "2"]);
        }
        c
    };
    let (a, sweep_a) = setup("batch_alone");
    let t0 = Instant::now();
    assert!(
        sweep_cmd(&sweep_a, &a.join("out"), false)
            .status()
            .unwrap()
            .success()
    );
    let alone_s = t0.elapsed().as_secs_f64();
    let names: Vec<String> = run_names(&sweep_a);
    assert_eq!(names.len(), 6);
    let files = |run: &Path| -> Vec<(String, Vec<u8>)> {
        let mut out: Vec<(String, Vec<u8>)> = ["timeseries.csv", "force.png", "preview.png"]
            .iter()
            .map(|f| (f.to_string(), std::fs::read(run.join(f)).unwrap()))
            .collect();
        let mut snaps: Vec<_> = std::fs::read_dir(run.join("snapshots"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        snaps.sort();
        assert!(snaps.len() >= 3, "{}: snapshots {snaps:?}", run.display());
        for s in snaps {
            let name = s.file_name().unwrap().to_string_lossy().to_string();
            out.push((name, std::fs::read(s).unwrap()));
        }
        out
    };
    let summary = summary_as_alone;
    let same_as_alone = |out: &Path, what: &str| {
        let mut worlds_used = std::collections::BTreeSet::new();
        let mut steps = std::collections::BTreeSet::new();
        for n in &names {
            let (ra, rb) = (a.join("out/runs").join(n), out.join("runs").join(n));
            for ((fa, ba), (fb, bb)) in files(&ra).iter().zip(files(&rb).iter()) {
                assert_eq!(fa, fb, "{what}, run {n}");
                assert!(ba == bb, "{what}, run {n}: {fa} differs from the run alone");
            }
            let (sa, sb) = (summary(&ra), summary(&rb));
            assert_eq!(sa, sb, "{what}, run {n}: summary");
            let raw: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(rb.join("summary.json")).unwrap())
                    .unwrap();
            assert_eq!(raw["side_by_side"]["worlds"], 2, "{what}, run {n}");
            worlds_used.insert(raw["side_by_side"]["world"].as_u64().unwrap());
            steps.insert(sa["steps"].as_u64().unwrap());
            assert!(
                sa["energy_particles_J"].as_f64().unwrap() > 0.0,
                "run {n}: the bucket should meet the spheres"
            );
        }
        assert_eq!(worlds_used.len(), 2, "{what}: both worlds ran scoops");
        assert!(
            steps.len() >= 2,
            "the scoops should differ in length: {steps:?}"
        );
    };
    // two at a time, uninterrupted
    let (b, sweep_b) = setup("batch_two");
    let t0 = Instant::now();
    assert!(
        sweep_cmd(&sweep_b, &b.join("out"), true)
            .status()
            .unwrap()
            .success()
    );
    eprintln!(
        "6 scoops alone in {alone_s:.1} s, two side by side in {:.1} s (with the pile)",
        t0.elapsed().as_secs_f64()
    );
    same_as_alone(&b.join("out"), "side by side");
    // killed once a scoop has ended, then run again
    let (c, sweep_c) = setup("batch_killed");
    let out_c = c.join("out");
    let mut child = sweep_cmd(&sweep_c, &out_c, true).spawn().unwrap();
    let done = |out: &Path| {
        names
            .iter()
            .filter(|n| out.join("runs").join(n).join("summary.json").exists())
            .count()
    };
    kill_when(&mut child, "a finished scoop", || done(&out_c) >= 1);
    assert!(
        done(&out_c) < names.len(),
        "the sweep finished before the kill"
    );
    assert!(
        sweep_cmd(&sweep_c, &out_c, true)
            .status()
            .unwrap()
            .success()
    );
    same_as_alone(&out_c, "killed and run again");
}

/// A batch with one diverging world: its scoop starts from a pile whose
/// first sphere flies up at 80 m/s (far past the runaway speed), so its
/// world stops at its first steps; that run is recorded as failed (the
/// failure named), its world takes the next scoop, and the other scoops'
/// files equal those of the same scoops run alone.
#[test]
fn a_diverging_world_fails_its_scoop_alone_and_the_others_end_as_alone() {
    let ctx = context();
    let dir = temp_dir("batch_diverging");
    write(&dir, "pile.json", PILE);
    let scene = batch_scoop_scene;
    let one_step = r#"{"method": "one_step", "insert_m": 0.06, "tilt_deg": 20, "lift_m": 0.05}"#;
    let excavation = r#"{"method": "excavation", "insert_m": 0.03, "lift_m": 0.05}"#;
    write(&dir, "one_step.json", &scene("pile/pile.ckpt", one_step));
    write(
        &dir,
        "excavation.json",
        &scene("pile/pile.ckpt", excavation),
    );
    write(&dir, "runaway.json", &scene("runaway/pile.ckpt", one_step));
    let alone = write(
        &dir,
        "alone.json",
        r#"{"name": "alone", "runs": [{"name": "one_step", "scene": "one_step.json"}, {"name": "excavation", "scene": "excavation.json"}]}"#,
    );
    let batch = write(
        &dir,
        "batch.json",
        r#"{"name": "batch", "runs": [{"name": "one_step", "scene": "one_step.json"}, {"name": "runaway", "scene": "runaway.json"}, {"name": "excavation", "scene": "excavation.json"}]}"#,
    );
    let (alone_result, _, _) =
        run_counting(&ctx, &load_sweep(&alone).unwrap(), &dir.join("alone"), None);
    assert_eq!(alone_result.failed(), 0);
    // the same pile, its first sphere (in memory order) sent up at 80 m/s
    let bytes = std::fs::read(dir.join("pile/pile.ckpt")).unwrap();
    let (mut state, extra) =
        scoop::engine::EngineState::from_bytes(&bytes, "pile/pile.ckpt").unwrap();
    let vel = state
        .buffers
        .iter_mut()
        .find(|(name, _)| name == scoop::engine::BufferId::Vel.name())
        .map(|(_, b)| b)
        .expect("a velocity buffer");
    vel[8..12].copy_from_slice(&80.0f32.to_le_bytes());
    std::fs::create_dir_all(dir.join("runaway")).unwrap();
    std::fs::write(dir.join("runaway/pile.ckpt"), state.to_bytes(&extra)).unwrap();
    let sweep = load_sweep(&batch).unwrap();
    let out = dir.join("batch_out");
    let result =
        scoop::sweep::run_sweep_batched(&ctx, &sweep, &out, None, Some(2), |_| {}, |_| {}).unwrap();
    assert_eq!((result.ran(), result.failed()), (2, 1));
    let e = result
        .error()
        .expect("the sweep reports the failure")
        .to_string();
    assert!(e.contains("runaway: "), "{e}");
    assert!(e.contains("runaway speed") || e.contains("speed"), "{e}");
    let error: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("runs/runaway/error.json")).unwrap(),
    )
    .unwrap();
    assert!(
        error["error"].as_str().unwrap().contains("particle"),
        "{error}"
    );
    assert!(!out.join("runs/runaway/summary.json").exists());
    for run in ["one_step", "excavation"] {
        let (a, b) = (dir.join("alone/runs").join(run), out.join("runs").join(run));
        for f in ["timeseries.csv", "force.png", "preview.png"] {
            assert!(
                std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
                "{run}: {f} differs from the scoop alone"
            );
        }
        assert_eq!(summary_as_alone(&a), summary_as_alone(&b), "{run}: summary");
    }
    // the scoop after the failure ran in the world that failed
    let raw: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("runs/excavation/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(raw["side_by_side"]["world"], 1, "{raw}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `scoop run SCENE --replicas K` is the sweep of that scene with
/// `"replicas": K`: the same runs, names and files (side by side with
/// `--batch` as well), resumed like a sweep; what it cannot do is refused.
#[test]
fn a_replica_group_of_scoop_run_is_the_sweep_of_its_scene_with_replicas() {
    let exe = env!("CARGO_BIN_EXE_scoop");
    let dir = temp_dir("replica_group");
    write(&dir, "pile.json", PILE);
    write(&dir, "scoop.json", &scoop_scene(0.04));
    let sweep = write(
        &dir,
        "group.json",
        r#"{"name": "group", "runs": [{"name": "scoop", "scene": "scoop.json"}], "replicas": 2}"#,
    );
    let scoop = |args: &[&str]| {
        std::process::Command::new(exe)
            .args(args)
            .env("RUST_LOG", "warn")
            .output()
            .unwrap()
    };
    let path = |p: &Path| p.to_str().unwrap().to_string();
    let (sweep_out, group_out, batch_out) =
        (dir.join("sweep"), dir.join("group"), dir.join("batch"));
    let scene = path(&dir.join("scoop.json"));
    let ran = scoop(&["sweep", &path(&sweep), "--out", &path(&sweep_out)]);
    assert!(
        ran.status.success(),
        "{}",
        String::from_utf8_lossy(&ran.stderr)
    );
    let ran = scoop(&["run", &scene, "--out", &path(&group_out), "--replicas", "2"]);
    assert!(
        ran.status.success(),
        "{}",
        String::from_utf8_lossy(&ran.stderr)
    );
    let stdout = String::from_utf8_lossy(&ran.stdout).to_string();
    assert!(stdout.contains("mean +- standard error"), "{stdout}");
    let ran = scoop(&[
        "run",
        &scene,
        "--out",
        &path(&batch_out),
        "--replicas",
        "2",
        "--batch",
        "2",
    ]);
    assert!(
        ran.status.success(),
        "{}",
        String::from_utf8_lossy(&ran.stderr)
    );
    let names: Vec<String> = run_names(&sweep);
    assert_eq!(names.len(), 2);
    assert_ne!(names[0], names[1]);
    for n in &names {
        let a = sweep_out.join("runs").join(n);
        for b in [
            group_out.join("runs").join(n),
            batch_out.join("runs").join(n),
        ] {
            for f in ["timeseries.csv", "force.png"] {
                assert!(
                    std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
                    "{n}: {f} of {} differs from the sweep's",
                    b.display()
                );
            }
            let hash = |p: &Path| {
                let s: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(p.join("summary.json")).unwrap())
                        .unwrap();
                (
                    s["scene_hash"].clone(),
                    s["steps"].clone(),
                    s["energy_particles_J"].clone(),
                )
            };
            assert_eq!(hash(&a), hash(&b), "{n}: {}", b.display());
        }
    }
    let table = std::fs::read_to_string(group_out.join("sweep.csv")).unwrap();
    assert_eq!(table.lines().count(), 3, "{table}");
    // again: both scoops done before, nothing runs
    let again = scoop(&["run", &scene, "--out", &path(&group_out), "--replicas", "2"]);
    assert!(again.status.success());
    let stdout = String::from_utf8_lossy(&again.stdout).to_string();
    assert!(stdout.contains("0 ran, 2 skipped"), "{stdout}");
    // refused before any work
    let refused = |args: &[&str], says: &str| {
        let r = scoop(args);
        assert!(!r.status.success(), "{args:?} accepted");
        let err = String::from_utf8_lossy(&r.stderr).to_string();
        assert!(err.contains(says), "{args:?}: {err}");
    };
    let other = path(&dir.join("other"));
    refused(
        &["run", &scene, "--out", &other, "--replicas", "1"],
        "2 or more",
    );
    refused(
        &["run", &scene, "--out", &other, "--batch", "2"],
        "--replicas",
    );
    refused(
        &["run", &scene, "--out", &other, "--replicas", "2", "--vtk"],
        "--vtk",
    );
    refused(
        &[
            "run",
            &path(&dir.join("pile.json")),
            "--out",
            &other,
            "--replicas",
            "2",
        ],
        "applies to scoop scenes",
    );
    refused(
        &[
            "run",
            &path(&dir.join("none.json")),
            "--out",
            &other,
            "--replicas",
            "2",
        ],
        "cannot read the scene",
    );
    assert!(!dir.join("other").exists(), "a refused command wrote");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `scoop optimise --replicas 2 --batch` runs each evaluation's replicas
/// side by side: the same evaluations, objectives and optimum as without
/// `--batch`, and every scoop's files those of the scoop alone. The pile is
/// a layer of spheres on the floor in front of the bucket, so that each
/// scoop holds some and the objective (energy per kg) is finite.
#[test]
fn the_optimisers_replicas_side_by_side_equal_them_alone() {
    let exe = env!("CARGO_BIN_EXE_scoop");
    let dir = temp_dir("optimise_batch");
    write(
        &dir,
        "pile.json",
        &PILE.replace(
            r#""min_m": [0.34, 0.001, 0.001], "max_m": [0.399, 0.199, 0.02]"#,
            r#""min_m": [0.1, 0.03, 0.001], "max_m": [0.2, 0.17, 0.035]"#,
        ),
    );
    let scene = write(
        &dir,
        "optimised.json",
        r#"{
  "name": "optimise_test",
  "pile": {"scene": "pile.json", "checkpoint": "pile/pile.ckpt"},
  "trajectory": {"method": "optimised", "l_m": 0.06, "tilt_deg": 30},
  "speeds": {"forward_m_s": 0.3, "tilt_rad_s": 3.0, "lift_m_s": 0.3, "ramp_s": 0.02},
  "pile_geometry": {"toe_x_m": 0.1, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.2},
  "bulk_density_kg_m3": 2100,
  "hold_s": 0.1,
  "output_interval_s": 0.02
}"#,
    );
    let optimise = |out: &Path, batch: bool| {
        let mut c = std::process::Command::new(exe);
        c.args([
            "optimise",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--l-mm",
            "30,60",
            "--max-evals",
            "2",
            "--replicas",
            "2",
        ])
        .env("RUST_LOG", "warn");
        if batch {
            c.arg("--batch");
        }
        let r = c.output().unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let text = std::fs::read_to_string(out.join("optimise.json")).unwrap();
        // the record names its runs by folder
        serde_json::from_str::<serde_json::Value>(&text.replace(&out.display().to_string(), "OUT"))
            .unwrap()
    };
    let (alone, batch) = (dir.join("alone"), dir.join("batch"));
    let mut record_alone = optimise(&alone, false);
    let record_batch = optimise(&batch, true);
    assert_eq!(record_alone["options"]["side_by_side"], false);
    assert_eq!(record_batch["options"]["side_by_side"], true);
    record_alone["options"]["side_by_side"] = true.into();
    assert_eq!(
        record_alone, record_batch,
        "the search differs side by side"
    );
    assert_eq!(record_batch["finished"], true);
    let evaluations = record_batch["evaluations"].as_array().unwrap();
    assert!(evaluations.len() >= 2, "{record_batch}");
    assert!(
        record_batch["objective_opt"]
            .as_f64()
            .is_some_and(f64::is_finite),
        "{record_batch}"
    );
    let mut runs: Vec<_> = std::fs::read_dir(batch.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    runs.sort();
    assert_eq!(runs.len(), 2 * evaluations.len(), "{runs:?}");
    for run in runs {
        let (a, b) = (alone.join("runs").join(&run), batch.join("runs").join(&run));
        for f in ["timeseries.csv", "force.png", "preview.png"] {
            assert!(
                std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
                "{run:?}: {f} differs from the scoop alone"
            );
        }
        let raw: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(b.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(raw["side_by_side"]["worlds"], 2, "{run:?}");
        assert_eq!(
            summary_as_alone(&a),
            summary_as_alone(&b),
            "{run:?}: summary"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A sweep killed part way through its scoops (their progress saved at
/// every output: `SCOOP_AUTOSAVE_S=0`) and run again goes on from what was
/// saved, whichever way each leg ran: alone then side by side, side by side
/// then side by side (the scoops' progress saved from worlds 0 and 1), side
/// by side then alone; every run ends with the files of the sweep
/// uninterrupted.
#[test]
fn a_stopped_scoop_goes_on_from_its_progress_alone_or_side_by_side() {
    let dir = temp_dir("batch_resume");
    write(&dir, "pile.json", PILE);
    write(&dir, "scoop.json", RESUMED_SCOOP);
    let sweep = write(
        &dir,
        "sweep.json",
        r#"{"name": "resume", "replicas": 2, "runs": [{"name": "scoop", "scene": "scoop.json"}]}"#,
    );
    let names: Vec<String> = run_names(&sweep);
    let run = |out: &str, autosave: &str, log: &str, batch: bool| {
        let out = dir.join(out);
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "sweep".as_ref(),
            sweep.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ];
        if batch {
            args.push(std::ffi::OsStr::new("--batch"));
            args.push(std::ffi::OsStr::new("2"));
        }
        scoop_logged(&args, autosave, &dir.join(log))
    };
    assert!(run("a", "1000", "a.log", false).status().unwrap().success());
    let in_ore = |partial: &Path| {
        saved_progress(partial)
            .and_then(|f| f["acc_bits"][0].as_u64())
            .is_some_and(|bits| f64::from_bits(bits) > 0.0)
    };
    for (out, first_batch, then_batch) in
        [("b", false, true), ("c", true, true), ("d", true, false)]
    {
        let partials: Vec<PathBuf> = names
            .iter()
            .map(|n| dir.join(out).join("runs").join(n).join("scoop.partial"))
            .collect();
        let mut child = run(out, "0", &format!("{out}0.log"), first_batch)
            .spawn()
            .unwrap();
        // side by side both scoops are under way at once: both saved
        let wanted = if first_batch { 2 } else { 1 };
        kill_when(&mut child, "saves with the bucket in the ore", || {
            partials.iter().filter(|p| in_ore(p)).count() >= wanted
        });
        let log = format!("{out}1.log");
        assert!(run(out, "0", &log, then_batch).status().unwrap().success());
        let log = std::fs::read_to_string(dir.join(&log)).unwrap();
        assert!(
            log.matches("continuing the scoop saved in").count() >= wanted,
            "{out}: {log}"
        );
        for (n, partial) in names.iter().zip(&partials) {
            assert!(
                !partial.exists(),
                "{out}: the progress file outlived the scoop"
            );
            let (a, b) = (
                dir.join("a/runs").join(n),
                dir.join(out).join("runs").join(n),
            );
            assert_same_results(
                &a,
                &b,
                &[
                    "steps",
                    "V_w_m3",
                    "f_max_N",
                    "energy_J",
                    "energy_particles_J",
                    "snapshots",
                ],
            );
            assert!(
                std::fs::read(a.join("force.png")).unwrap()
                    == std::fs::read(b.join("force.png")).unwrap(),
                "{out}, {n}: force.png"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
