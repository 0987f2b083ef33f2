//! No command writes over, or removes, a file it did not create, and a
//! pile checkpoint that cannot serve a scoop is refused rather than formed
//! over: the layouts a user gets by copying the default scenes into a folder
//! of their own, run through the `scoop` command itself.

use std::path::{Path, PathBuf};
use std::process::Output;

const EXE: &str = env!("CARGO_BIN_EXE_scoop");

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("scoop_own_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `scoop ARGS` run in `cwd`.
fn scoop(cwd: &Path, args: &[&str]) -> Output {
    std::process::Command::new(EXE)
        .current_dir(cwd)
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn assert_ok(out: &Output) {
    assert!(out.status.success(), "{}", stderr(out));
}

fn assert_refused(out: &Output, words: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    for w in words {
        assert!(err.contains(w), "missing {w:?} in: {err}");
    }
}

/// A pile of a few dozen spheres in the channel's far corner (it settles in
/// seconds), the paper's materials.
fn pile_scene(name: &str) -> String {
    format!(
        r#"{{
  "name": "{name}",
  "materials": [
    {{"name": "ore", "density_kg_m3": 3940, "shear_modulus_pa": 5e7, "poisson_ratio": 0.25}},
    {{"name": "steel", "density_kg_m3": 7850, "shear_modulus_pa": 1e10, "poisson_ratio": 0.3}}
  ],
  "interactions": [
    {{"materials": ["ore", "ore"], "restitution": 0.5, "static_friction": 0.9, "rolling_friction": 0.15}},
    {{"materials": ["ore", "steel"], "restitution": 0.5, "static_friction": 0.4, "rolling_friction": 0.05}}
  ],
  "domain": {{"min_m": [-0.2, 0, 0], "max_m": [0.4, 0.2, 0.4]}},
  "time": {{"duration_s": 0.6, "output_interval_s": 0.05}},
  "planes": [
    {{"name": "floor", "point_m": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"}},
    {{"name": "back", "point_m": [0.4, 0, 0], "normal": [-1, 0, 0], "material": "steel"}},
    {{"name": "left", "point_m": [0, 0, 0], "normal": [0, 1, 0], "material": "steel"}},
    {{"name": "right", "point_m": [0, 0.2, 0], "normal": [0, -1, 0], "material": "steel"}}
  ],
  "particles": [{{"lattice": {{"material": "ore", "region": {{"min_m": [0.34, 0.001, 0.001], "max_m": [0.399, 0.199, 0.02]}}, "radius_m": 0.008, "jitter": 0.1, "seed": 2}}}}],
  "pile": {{"settle_kinetic_energy_j": 1e-7, "settle_after_s": 0.2, "check_interval_s": 0.02}}
}}"#
    )
}

/// A scoop of the pile scene `pile.json` from the checkpoint `checkpoint`.
fn scoop_scene(checkpoint: &str) -> String {
    format!(
        r#"{{
  "name": "own",
  "pile": {{"scene": "pile.json", "checkpoint": "{checkpoint}"}},
  "trajectory": {{"method": "one_step", "insert_m": 0.05, "tilt_deg": 30, "lift_m": 0.05}},
  "speeds": {{"forward_m_s": 0.2, "tilt_rad_s": 2.0, "lift_m_s": 0.2, "ramp_s": 0.03}},
  "pile_geometry": {{"toe_x_m": 0.1, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.2}},
  "bulk_density_kg_m3": 2100,
  "hold_s": 0.05,
  "output_interval_s": 0.02
}}"#
    )
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap()
}

/// The pile scene, the scoop scene (checkpoint `my_pile.ckpt`) and an
/// unrelated `pile.ckpt` in one folder: a preview forms nothing unless asked;
/// asked, it forms the pile into a folder of its own and writes the named
/// checkpoint, the scenes and the other file left as they were; `scoop pile`
/// into that folder is refused before any work; a checkpoint that is not
/// this pile scene's (a text file, a truncated one, one of an edited scene)
/// is refused by `check`, `preview` and `run`, and left as it is.
#[test]
fn a_scoop_writes_only_what_it_owns_and_refuses_an_unusable_checkpoint() {
    let dir = temp_dir("layout");
    std::fs::write(dir.join("pile.json"), pile_scene("own_pile")).unwrap();
    std::fs::write(dir.join("scoop.json"), scoop_scene("my_pile.ckpt")).unwrap();
    std::fs::write(dir.join("pile.ckpt"), "another pile's checkpoint").unwrap();
    let scene_bytes = bytes(&dir.join("pile.json"));

    // a preview does not form the pile unless asked, and writes nothing
    let r = scoop(&dir, &["preview", "scoop.json", "--out", "prev"]);
    assert_refused(
        &r,
        &[
            "no pile checkpoint",
            "my_pile.ckpt",
            "--form-pile",
            "scoop pile",
        ],
    );
    assert!(!dir.join("prev").exists(), "a refusal leaves no folder");
    assert!(!dir.join("my_pile.ckpt").exists());
    // `check` says what a run will do, and passes
    let r = scoop(&dir, &["check", "scoop.json"]);
    assert_ok(&r);
    let said = String::from_utf8_lossy(&r.stdout);
    assert!(
        said.contains("missing") && said.contains("my_pile_formation"),
        "{said}"
    );

    // asked, it forms the pile into a folder of its own
    let r = scoop(
        &dir,
        &["preview", "scoop.json", "--out", "prev", "--form-pile"],
    );
    assert_ok(&r);
    assert_eq!(bytes(&dir.join("pile.json")), scene_bytes, "the pile scene");
    assert_eq!(bytes(&dir.join("pile.ckpt")), b"another pile's checkpoint");
    assert!(dir.join("my_pile.ckpt").is_file());
    for f in ["pile.json", "pile.png"] {
        assert!(dir.join("my_pile_formation").join(f).is_file(), "{f}");
    }
    assert!(dir.join("prev/preview.png").is_file());
    let r = scoop(&dir, &["check", "scoop.json"]);
    assert_ok(&r);
    let said = String::from_utf8_lossy(&r.stdout);
    assert!(
        said.contains("particles at t =") && said.contains("path on it"),
        "{said}"
    );

    // `scoop pile` over its own scene, or over a file it did not write
    let r = scoop(&dir, &["pile", "pile.json", "--out", "."]);
    assert_refused(&r, &["pile.json", "pile scene", "another output folder"]);
    assert_eq!(bytes(&dir.join("pile.json")), scene_bytes);
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("pile.png"), "a user's picture").unwrap();
    let r = scoop(&dir, &["pile", "pile.json", "--out", "other"]);
    assert_refused(&r, &["pile.png", "no Scoop command wrote it"]);
    assert_eq!(bytes(&other.join("pile.png")), b"a user's picture");
    assert!(!other.join("pile.ckpt").exists(), "refused before any work");

    // a run into a folder holding a file of a result's name that is not Scoop's
    let run = dir.join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(run.join("timeseries.csv"), "a user's table").unwrap();
    let r = scoop(&dir, &["run", "scoop.json", "--out", "run"]);
    assert_refused(&r, &["timeseries.csv", "no Scoop command wrote it"]);
    assert_eq!(bytes(&run.join("timeseries.csv")), b"a user's table");

    // checkpoints that cannot serve this scoop: refused, never replaced
    let good = bytes(&dir.join("my_pile.ckpt"));
    let edited = pile_scene("own_pile").replace("\"seed\": 2", "\"seed\": 3");
    let cases: [(&str, Vec<u8>, &str, &[u8]); 3] = [
        (
            "a text file",
            b"{\"not\": \"a checkpoint\"}".to_vec(),
            "",
            b"",
        ),
        ("truncated", good[..good.len() / 2].to_vec(), "", b""),
        ("another scene's", good.clone(), "edited", edited.as_bytes()),
    ];
    for (what, ckpt, tag, scene) in cases {
        std::fs::write(dir.join("my_pile.ckpt"), &ckpt).unwrap();
        if tag == "edited" {
            std::fs::write(dir.join("pile.json"), scene).unwrap();
        }
        for args in [
            &["check", "scoop.json"][..],
            &["preview", "scoop.json", "--out", "prev"][..],
            &["preview", "scoop.json", "--out", "prev", "--form-pile"][..],
            &["run", "scoop.json", "--out", "run2"][..],
        ] {
            let r = scoop(&dir, args);
            assert_refused(&r, &["my_pile.ckpt", "scoop pile"]);
            assert!(
                !stderr(&r).contains("panicked"),
                "{what}, {args:?}: {}",
                stderr(&r)
            );
            assert_eq!(bytes(&dir.join("my_pile.ckpt")), ckpt, "{what}, {args:?}");
        }
        assert!(!dir.join("run2/summary.json").exists(), "{what}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
