//! The `scoop` command's answers to mistakes: wrong folders, wrong kinds of
//! file, bad options (exit status 2), adapter filters that exclude every
//! adapter. None of these runs the simulator.

use std::path::{Path, PathBuf};
use std::process::Output;

const EXE: &str = env!("CARGO_BIN_EXE_scoop");

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("scoop_cli_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `scoop ARGS` with `env` set (and the adapter filters of the
/// caller's environment removed).
fn scoop(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = std::process::Command::new(EXE);
    c.args(args)
        .env_remove("WGPU_BACKEND")
        .env_remove("WGPU_ADAPTER_NAME")
        .env("LP_NUM_THREADS", "1")
        .env("RUST_LOG", "warn");
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The command failed with status `code` and its stderr holds every one of `words`.
fn assert_fails(out: &Output, code: i32, words: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(code), "{err}");
    for w in words {
        assert!(err.contains(w), "missing {w:?} in: {err}");
    }
}

#[test]
fn merge_refuses_a_from_that_is_not_a_folder() {
    let out = temp_dir("merge_from");
    let sweep = repo("scenes/sweeps/depths.json");
    let file = out.join("plain_file");
    std::fs::write(&file, "x").unwrap();
    let missing = out.join("no_such_folder");
    for (from, why) in [(&missing, "does not exist"), (&file, "is not a folder")] {
        let r = scoop(
            &[
                "merge",
                sweep.to_str().unwrap(),
                "--out",
                out.join("merged").to_str().unwrap(),
                "--from",
                from.to_str().unwrap(),
            ],
            &[],
        );
        assert_fails(&r, 1, &[from.to_str().unwrap(), why]);
        assert!(!out.join("merged/sweep.json").exists());
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn merge_warns_of_a_damaged_summary() {
    let out = temp_dir("merge_damaged");
    let sweep = repo("scenes/sweeps/depths.json");
    for (run, text) in [("l_50mm", "{\"scene_hash\": \"ab"), ("l_60mm", "{}")] {
        std::fs::create_dir_all(out.join("runs").join(run)).unwrap();
        std::fs::write(out.join("runs").join(run).join("summary.json"), text).unwrap();
    }
    let r = scoop(
        &[
            "merge",
            sweep.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[],
    );
    let err = stderr(&r);
    assert!(r.status.success(), "{err}");
    for run in ["l_50mm", "l_60mm"] {
        let line = err
            .lines()
            .find(|l| l.contains("WARN") && l.contains(&format!("{run}/summary.json")))
            .unwrap_or_else(|| panic!("no warning about {run}: {err}"));
        assert!(line.contains("not finished"), "{line}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn adapter_filters_that_exclude_every_adapter_say_so() {
    let r = scoop(&["adapters"], &[("WGPU_ADAPTER_NAME", "no-such-gpu-x")]);
    assert_fails(
        &r,
        1,
        &["WGPU_ADAPTER_NAME=no-such-gpu-x", "unset WGPU_ADAPTER_NAME"],
    );
    assert!(!stderr(&r).contains("apt-get"), "{}", stderr(&r));

    let r = scoop(&["adapters"], &[("WGPU_BACKEND", "foo")]);
    assert_fails(&r, 1, &["WGPU_BACKEND=foo", "unknown backend 'foo'"]);

    let dir = temp_dir("backend");
    let out = dir.join("run");
    let r = scoop(
        &[
            "run",
            repo("scenes/bed.json").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[("WGPU_BACKEND", "metal")],
    );
    assert_fails(&r, 1, &["WGPU_BACKEND=metal", "Unset WGPU_BACKEND"]);
    assert!(!stderr(&r).contains("apt-get"), "{}", stderr(&r));
    // an adapter that cannot be had: refused before the output folder is made
    let r = scoop(
        &[
            "run",
            repo("scenes/bed.json").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &[("WGPU_ADAPTER_NAME", "no-such-gpu-x")],
    );
    assert_fails(&r, 1, &["WGPU_ADAPTER_NAME=no-such-gpu-x"]);
    assert!(!out.exists(), "the refusal left {}", out.display());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_file_of_another_kind_is_named_for_what_it_is() {
    let dir = temp_dir("kind");
    let out = dir.to_str().unwrap();
    let depths = repo("scenes/sweeps/depths.json");
    let depths = depths.to_str().unwrap();
    let one_step = repo("scenes/one_step.json");
    let one_step = one_step.to_str().unwrap();
    let pile = repo("scenes/pile.json");
    let pile = pile.to_str().unwrap();
    let sweep_advice = format!("`scoop sweep {depths} --out DIR`");
    for args in [
        vec!["run", depths, "--out", out],
        vec!["pile", depths, "--out", out],
        vec!["preview", depths, "--out", out],
    ] {
        let r = scoop(&args, &[]);
        assert_fails(&r, 1, &["is a sweep file", &sweep_advice, "docs/sweeps.md"]);
        assert!(!stderr(&r).contains("unknown field"), "{}", stderr(&r));
    }
    let r = scoop(&["pile", one_step, "--out", out], &[]);
    assert_fails(&r, 1, &["is a scoop scene", "`scoop run", "'pile.json'"]);
    assert!(!stderr(&r).contains("unknown field"), "{}", stderr(&r));
    for args in [
        vec!["sweep", pile, "--out", out],
        vec!["optimise", pile, "--out", out],
        vec!["preview", pile, "--out", out],
    ] {
        let r = scoop(&args, &[]);
        assert_fails(&r, 1, &["is a plain scene"]);
        assert!(!stderr(&r).contains("unknown field"), "{}", stderr(&r));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_refuses_a_theory_section_that_theory_refuses() {
    let dir = temp_dir("theory");
    let text = std::fs::read_to_string(repo("scenes/pile.json")).unwrap();
    let mut scene: serde_json::Value = serde_json::from_str(&text).unwrap();
    for (theory, words) in [
        (
            serde_json::json!({"foo": 1}),
            vec!["$.theory.foo", "unknown field"],
        ),
        (
            serde_json::json!({"beta_deg": -5}),
            vec!["$.theory", "beta_deg = -5"],
        ),
    ] {
        scene["theory"] = theory;
        let path = dir.join("pile.json");
        std::fs::write(&path, scene.to_string()).unwrap();
        let path = path.to_str().unwrap();
        let checked = scoop(&["check", path], &[]);
        assert_fails(&checked, 1, &words);
        let theory = scoop(&["theory", path, "--out", dir.to_str().unwrap()], &[]);
        assert_fails(&theory, 1, &words);
    }
    let ok = scoop(&["check", repo("scenes/pile.json").to_str().unwrap()], &[]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let stdout = String::from_utf8_lossy(&ok.stdout);
    assert!(
        stdout.contains("theory: the paper's Appendix A"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn zero_or_inverted_options_exit_with_status_2_before_anything_runs() {
    let dir = temp_dir("options");
    let out = dir.to_str().unwrap();
    let scene = repo("scenes/optimised.json");
    let scene = scene.to_str().unwrap();
    let sweep = repo("scenes/sweeps/depths.json");
    let sweep = sweep.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--max-evals", "0"], "--max-evals"),
        (vec!["--max-evals", "1"], "--max-evals"),
        (vec!["--rounds", "0"], "--rounds"),
        (vec!["--l-mm", "90,50"], "--l-mm 90,50"),
        (vec!["--l-mm", "50"], "--l-mm"),
        (vec!["--min-fill", "2"], "--min-fill"),
        (vec!["--min-fill", "0"], "--min-fill"),
        (vec!["--speed", "0.2,0.1"], "--speed 0.2,0.1"),
        (vec!["--speed=0,0.1"], "--speed 0,0.1"),
        (vec!["--speed", "0.1"], "--speed"),
        (vec!["--speed-tol", "0"], "--speed-tol"),
        (vec!["--l-tol-mm", "0"], "--l-tol-mm"),
        (vec!["--replicas", "0"], "--replicas"),
        (vec!["--replicas", "10"], "10 is above 9"),
    ];
    for (extra, flag) in cases {
        let mut args = vec!["optimise", scene, "--out", out];
        args.extend(extra);
        let r = scoop(&args, &[]);
        assert_fails(&r, 2, &[flag]);
    }
    for (args, flag) in [
        (vec!["sweep", sweep, "--out", out, "--jobs", "0"], "--jobs"),
        (
            vec![
                "sweep", sweep, "--out", out, "--jobs", "2", "--shard", "1/2",
            ],
            "--shard",
        ),
        (vec!["bench", "--clump", "no_such_shape"], "--clump"),
        (
            vec![
                "calibrate",
                scene,
                "--out",
                out,
                "--target-repose-deg",
                "95",
            ],
            "between 0 and 90",
        ),
        (
            vec![
                "calibrate",
                scene,
                "--out",
                out,
                "--target-repose-deg",
                "36.9",
                "--range",
                "0.5,0.1",
            ],
            "--range 0.5,0.1",
        ),
        (
            vec![
                "calibrate",
                scene,
                "--out",
                out,
                "--target-repose-deg",
                "36.9",
                "--method",
                "drum",
            ],
            "pour or gate",
        ),
        (
            vec![
                "calibrate",
                scene,
                "--out",
                out,
                "--target-repose-deg",
                "36.9",
                "--parameter",
                "restitution",
            ],
            "rolling_friction or static_friction",
        ),
        (
            vec![
                "calibrate",
                scene,
                "--out",
                out,
                "--target-repose-deg",
                "36.9",
                "--particles",
                "10",
            ],
            "100 to 1000000",
        ),
        (vec!["bench", "--particles", "0"], "--particles"),
        (
            vec!["bench-export", "--particles", "4294967295", "--out", out],
            "--particles",
        ),
    ] {
        let r = scoop(&args, &[]);
        assert_fails(&r, 2, &[flag]);
    }
    // nothing ran: no evaluation folder, no pile
    assert!(!dir.join("runs").exists());
    assert!(!dir.join("optimise.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `scoop check` of a scoop scene fails where `scoop run` would refuse its
/// pile checkpoint: a file that is there but damaged (not a state file) is
/// an error naming it, the reason and the command that forms the pile, and
/// the file is left as it is.
/// The shipped optimised scoop written to `dir/file`, its pile scene by
/// absolute path and its checkpoint `checkpoint` (relative to `dir`).
fn optimised_on(dir: &Path, file: &str, checkpoint: &str) {
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(repo("scenes/optimised.json")).unwrap())
            .unwrap();
    doc["pile"]["scene"] = repo("scenes/pile.json").display().to_string().into();
    doc["pile"]["checkpoint"] = checkpoint.into();
    std::fs::write(dir.join(file), serde_json::to_string_pretty(&doc).unwrap()).unwrap();
}

#[test]
fn check_refuses_a_present_checkpoint_that_is_unusable() {
    let dir = temp_dir("ckpt");
    optimised_on(&dir, "o.json", "bad.ckpt");
    std::fs::write(dir.join("bad.ckpt"), b"not a state file at all").unwrap();
    let out = scoop(&["check", dir.join("o.json").to_str().unwrap()], &[]);
    assert_fails(
        &out,
        1,
        &[
            "bad.ckpt",
            "not a Scoop state file",
            "scoop pile",
            "scenes/pile.json",
        ],
    );
    assert_eq!(
        std::fs::read(dir.join("bad.ckpt")).unwrap(),
        b"not a state file at all"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `scoop check SWEEP` checks every run as `scoop run` would before its
/// first step: a run whose pile is still to be formed is listed as such, a
/// run on a checkpoint that cannot serve it is refused by name with why,
/// and the command fails saying how many would be; the shipped depth sweep
/// (its pile not formed here, or formed) passes.
#[test]
fn check_of_a_sweep_names_the_runs_that_would_be_refused() {
    let dir = temp_dir("check_sweep");
    optimised_on(&dir, "later.json", "later.ckpt");
    optimised_on(&dir, "bad.json", "bad.ckpt");
    std::fs::write(dir.join("bad.ckpt"), b"not a state file at all").unwrap();
    std::fs::write(
        dir.join("sweep.json"),
        r#"{"name": "two", "runs": [{"name": "first", "scene": "later.json"}, {"name": "second", "scene": "bad.json"}]}"#,
    )
    .unwrap();
    let out = scoop(&["check", dir.join("sweep.json").to_str().unwrap()], &[]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_fails(
        &out,
        1,
        &["1 of 2 runs would be refused before their first step: second"],
    );
    assert!(
        stdout.contains("sweep two") && stdout.contains("2 runs"),
        "{stdout}"
    );
    assert!(
        stdout.contains("first: optimised on") && stdout.contains("later.ckpt is formed first"),
        "{stdout}"
    );
    assert!(
        stdout.contains("second: refused:") && stdout.contains("not a Scoop state file"),
        "{stdout}"
    );
    assert_eq!(
        std::fs::read(dir.join("bad.ckpt")).unwrap(),
        b"not a state file at all"
    );
    assert!(!dir.join("later.ckpt").exists(), "check forms no pile");
    let shipped = scoop(
        &["check", repo("scenes/sweeps/depths.json").to_str().unwrap()],
        &[],
    );
    assert!(shipped.status.success(), "{}", stderr(&shipped));
    assert!(String::from_utf8_lossy(&shipped.stdout).ends_with("ok\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `scripts/setup.sh` without a GPU: the backports lavapipe where it can be
/// had, and where its fetch fails (here: a cache folder that cannot be
/// made) one line saying so and the system's driver; a bad `SCOOP_MESA` is
/// an error naming the choices; `SCOOP_MESA=system` keeps the system's.
#[test]
fn setup_falls_back_to_the_system_driver_when_the_backports_one_cannot_be_had() {
    if Path::new("/dev/nvidia0").exists()
        || std::fs::read_dir("/dev/dri").is_ok_and(|d| {
            d.flatten()
                .any(|e| e.file_name().to_string_lossy().starts_with("renderD"))
        })
    {
        eprintln!("a GPU is present: setup leaves its drivers alone, nothing to check here");
        return;
    }
    let setup = |env: &[(&str, &str)]| {
        let mut c = std::process::Command::new("bash");
        c.arg("-c")
            .arg(format!(
                "source '{}' && echo \"VK=${{VK_DRIVER_FILES:-}}\"",
                repo("scripts/setup.sh").display()
            ))
            .env_remove("VK_DRIVER_FILES")
            .env_remove("VK_ICD_FILENAMES")
            .env_remove("SCOOP_MESA");
        for (k, v) in env {
            c.env(k, v);
        }
        c.output().unwrap()
    };
    let out = setup(&[("SCOOP_MESA_DIR", "/dev/null/cannot-be-made")]);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("falling back to the system's software driver"),
        "{err}"
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("VK=\n"),
        "no driver file chosen: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let out = setup(&[("SCOOP_MESA", "system")]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("SCOOP_MESA=system"),
        "{}",
        stderr(&out)
    );
    let out = setup(&[("SCOOP_MESA", "mesa25")]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("'backports'") && stderr(&out).contains("'system'"),
        "{}",
        stderr(&out)
    );
    // insisting on the newer driver where it cannot be had is an error
    let out = setup(&[
        ("SCOOP_MESA", "backports"),
        ("SCOOP_MESA_DIR", "/dev/null/cannot-be-made"),
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("SCOOP_MESA=backports"),
        "{}",
        stderr(&out)
    );
}

/// A bad `SCOOP_AUTOSAVE_S` is an error naming it before any work.
#[test]
fn a_bad_autosave_interval_is_an_error_before_any_work() {
    let dir = temp_dir("autosave");
    let out = dir.join("out");
    let scene = repo("scenes/pile.json");
    for bad in ["abc", "-5", "inf"] {
        let r = scoop(
            &[
                "pile",
                scene.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            &[("SCOOP_AUTOSAVE_S", bad)],
        );
        assert_fails(
            &r,
            1,
            &["SCOOP_AUTOSAVE_S", &format!("'{bad}'"), "unset it"],
        );
        assert!(!out.exists(), "{bad}: the refusal left {}", out.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A JSON syntax error in a scoop scene or a sweep file is reported at its
/// line and column, not as the first field a plain scene does not know.
#[test]
fn a_syntax_error_is_named_at_its_line() {
    let dir = temp_dir("syntax");
    let text = std::fs::read_to_string(repo("scenes/optimised.json")).unwrap();
    let broken = text.trim_end().trim_end_matches('}').to_string() + ",\n}\n";
    let lines = broken.lines().count();
    let scoop_file = dir.join("scoop.json");
    std::fs::write(&scoop_file, &broken).unwrap();
    let sweep = std::fs::read_to_string(repo("scenes/sweeps/depths.json")).unwrap();
    let sweep_file = dir.join("sweep.json");
    std::fs::write(&sweep_file, format!("{} x", sweep.trim_end())).unwrap();
    let out = dir.join("out");
    let (s, w, o) = (
        scoop_file.to_str().unwrap(),
        sweep_file.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    let at = format!("trailing comma at line {lines} column 1");
    for args in [
        vec!["check", s],
        vec!["run", s, "--out", o],
        vec!["preview", s, "--out", o],
    ] {
        let r = scoop(&args, &[]);
        assert_fails(&r, 1, &["scoop.json: $: the file is not valid JSON", &at]);
        assert!(!stderr(&r).contains("unknown field"), "{}", stderr(&r));
    }
    let r = scoop(&["sweep", w, "--out", o], &[]);
    assert_fails(
        &r,
        1,
        &["sweep.json: $: the file is not valid JSON: trailing characters"],
    );
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `scoop calibrate` of a scene it cannot take a material from is refused
/// naming the field, before the adapter and without making the folder.
#[test]
fn calibrate_refuses_a_scene_without_the_materials_own_interaction() {
    let dir = temp_dir("calibrate");
    let pile: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(repo("scenes/pile.json")).unwrap()).unwrap();
    let mut bad = pile.clone();
    bad["interactions"].as_array_mut().unwrap().remove(0);
    let scene = dir.join("no_pair.json");
    std::fs::write(&scene, serde_json::to_string(&bad).unwrap()).unwrap();
    let out = dir.join("cal");
    let r = scoop(
        &[
            "calibrate",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--target-repose-deg",
            "36.9",
        ],
        &[("SCOOP_ADAPTER", "hardware")],
    );
    assert_fails(&r, 1, &["$.interactions", "'ore' and 'ore'"]);
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Refusals leave no folder behind: `scoop bench --out DIR/FILE` with an
/// adapter that cannot be had, and every other command with such an
/// adapter; and `scoop report` of a folder with no finished run is an error
/// naming the command that makes them, not an empty report.
#[test]
fn refusals_leave_no_output_folder_and_an_empty_report_is_refused() {
    let dir = temp_dir("no_folders");
    let at = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let pile = repo("scenes/pile.json");
    let pile = pile.to_str().unwrap();
    let one_step = repo("scenes/one_step.json");
    let one_step = one_step.to_str().unwrap();
    let sweep = repo("scenes/sweeps/depths.json");
    let sweep = sweep.to_str().unwrap();
    let optimised = repo("scenes/optimised.json");
    let optimised = optimised.to_str().unwrap();
    let bench_out = format!("{}/x.json", at("bench"));
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "bench".into(),
                "--particles".into(),
                "100".into(),
                "--out".into(),
                bench_out,
            ],
            "bench",
        ),
        (
            vec!["pile".into(), pile.into(), "--out".into(), at("pile")],
            "pile",
        ),
        (
            vec!["run".into(), one_step.into(), "--out".into(), at("run")],
            "run",
        ),
        (
            vec![
                "preview".into(),
                one_step.into(),
                "--out".into(),
                at("preview"),
            ],
            "preview",
        ),
        (
            vec!["sweep".into(), sweep.into(), "--out".into(), at("sweep")],
            "sweep",
        ),
        (
            vec![
                "optimise".into(),
                optimised.into(),
                "--out".into(),
                at("optimise"),
            ],
            "optimise",
        ),
        (
            vec![
                "calibrate".into(),
                pile.into(),
                "--target-repose-deg".into(),
                "36.9".into(),
                "--out".into(),
                at("calibrate"),
            ],
            "calibrate",
        ),
    ];
    for (args, name) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let r = scoop(&args, &[("SCOOP_ADAPTER", "hardware")]);
        assert_eq!(r.status.code(), Some(1), "{name}: {}", stderr(&r));
        assert!(!dir.join(name).exists(), "{name} left its folder behind");
    }
    std::fs::create_dir_all(dir.join("empty/runs")).unwrap();
    let r = scoop(
        &["report", "--methods", &at("empty"), "--out", &at("report")],
        &[],
    );
    assert_fails(
        &r,
        1,
        &["no finished run", "scoop sweep scenes/sweeps/methods.json"],
    );
    assert!(!dir.join("report").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `scoop convergence` refuses, before writing anything, fewer than two
/// size folders, and folders with no finished run (naming the sweep that
/// makes them); no folder at all is a usage error.
#[test]
fn convergence_needs_two_sizes_with_finished_runs() {
    let dir = temp_dir("convergence_refusals");
    let at = |name: &str| dir.join(name).to_str().unwrap().to_string();
    std::fs::create_dir_all(dir.join("r6/runs")).unwrap();
    std::fs::create_dir_all(dir.join("r4p5/runs")).unwrap();
    let r = scoop(&["convergence", "--out", &at("out")], &[]);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    let r = scoop(&["convergence", &at("r6"), "--out", &at("out")], &[]);
    assert_fails(&r, 1, &["at least two particle sizes"]);
    let r = scoop(
        &["convergence", &at("r6"), &at("r4p5"), "--out", &at("out")],
        &[],
    );
    assert_fails(
        &r,
        1,
        &["no finished run", "scenes/convergence/sweep_r6.json"],
    );
    assert!(!dir.join("out").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
