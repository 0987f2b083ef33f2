//! `scoop bench` on a tiny bed: the fields scripts read, the layered bed, and
//! the errors for impossible cases. Timings are never asserted.

mod common;

use common::*;
use scoop::bench::{BedHeight, BenchCase, run_bench};

#[test]
fn a_layered_bed_is_timed_with_its_layers_and_settles_into_contacts() {
    let ctx = context();
    let case = BenchCase {
        settle_steps: 3000,
        steps: 20,
        clump: None,
        height: BedHeight::Layers(3),
        rolling: Default::default(),
    };
    // 300 spheres in 3 layers: 121 + 100 + 121 sites on an 11 x 11 base
    let r = run_bench(&ctx, 300, &case).unwrap();
    assert_eq!((r.particles, r.layers, r.steps), (300, 3, 20));
    assert!(r.wall_s > 0.0 && r.particle_steps_per_s > 0.0);
    // a bed three layers deep, fallen onto the floor (0.052 s): every sphere
    // rests on spheres below or on the floor, so about three contacts a
    // sphere (0.1 after 600 steps, while the layers still fall)
    assert!(
        (2.0..8.0).contains(&r.contacts_per_particle),
        "{}",
        r.contacts_per_particle
    );
    // the memory a sphere costs is reported from the world's buffers
    assert!(
        (300.0..4000.0).contains(&r.bytes_per_particle),
        "{}",
        r.bytes_per_particle
    );
    let line = r.to_string();
    for key in [
        "particles=300 ",
        " layers=3 ",
        " steps=20 ",
        " particle_steps_per_s=",
        " contacts_per_particle=",
        " bytes_per_particle=",
        " adapter=",
        " backend=",
        " rolling=constant_torque",
        " overlap=",
    ] {
        assert!(line.contains(key), "{key} not in {line}");
    }
    // batches overlap on GPUs, not on CPU adapters (docs/performance.md)
    if std::env::var_os("SCOOP_OVERLAP_BATCHES").is_none() {
        assert_eq!(r.overlap_batches, r.device_type != "Cpu", "{line}");
    }
    assert!(line.ends_with(&format!(" overlap={}", u8::from(r.overlap_batches))));
}

#[test]
fn the_bench_command_writes_its_record_and_refuses_a_bed_without_layers() {
    let exe = env!("CARGO_BIN_EXE_scoop");
    let dir = std::env::temp_dir().join(format!("scoop-bench-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("bench.json");
    // a tiny layered bed, with `extra` arguments
    let tiny_bench = |extra: &[&str]| {
        std::process::Command::new(exe)
            .args([
                "bench",
                "--particles",
                "200",
                "--layers",
                "2",
                "--settle",
                "10",
                "--steps",
                "5",
            ])
            .args(extra)
            .env("RUST_LOG", "warn")
            .output()
            .unwrap()
    };
    let out = tiny_bench(&["--out", json.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.starts_with("particles=200 "), "{stdout}");
    assert!(stdout.contains(" layers=2 "), "{stdout}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["results"][0]["particles"], 200);
    assert_eq!(doc["results"][0]["layers"], 2);
    assert_eq!(doc["results"][0]["rolling"], "constant_torque");

    // another rolling model: named in the line, and the own-spin brake needs
    // no partner spins (16 bytes a sphere less of load)
    let own = tiny_bench(&["--rolling", "constant_torque_own_spin"]);
    let own_line = String::from_utf8_lossy(&own.stdout);
    assert!(
        own_line.contains(" rolling=constant_torque_own_spin"),
        "{own_line}"
    );
    let bytes = |line: &str| -> f64 {
        let field = line
            .split_whitespace()
            .find_map(|kv| kv.strip_prefix("bytes_per_particle="))
            .unwrap_or_else(|| panic!("no bytes_per_particle in {line}"));
        field.parse().unwrap()
    };
    assert!(
        (bytes(&stdout) - bytes(&own_line) - 16.0).abs() <= 1.0,
        "{stdout} / {own_line}"
    );
    let refused = std::process::Command::new(exe)
        .args(["bench", "--particles", "200", "--rolling", "sticky"])
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("sticky") && err.contains("constant_torque_own_spin"),
        "{err}"
    );

    let refused = std::process::Command::new(exe)
        .args(["bench", "--particles", "200", "--layers", "0"])
        .output()
        .unwrap();
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("--layers"), "{err}");
    // more spheres than any adapter binds: refused before the bed is built
    // on the host (which aborted on an allocation of 88 GB for 1e9)
    let refused = std::process::Command::new(exe)
        .args([
            "bench",
            "--particles",
            "4000000000",
            "--steps",
            "1",
            "--settle",
            "0",
        ])
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(1));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("too small") && err.contains("use at most"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
