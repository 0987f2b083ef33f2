//! Mutation fuzzing of the parsers of Scoop's input files: the plain-scene,
//! scoop-scene and sweep parsers, the bucket STL reader and the pile
//! checkpoint reader. Each case takes
//! a shipped file (or a valid STL), applies a few random mutations (bytes
//! flipped, ranges cut, repeated or truncated, JSON tokens and extreme
//! numbers spliced in) and parses the result. Every case must return (no
//! panic), an error must say something, and no case may allocate more than
//! [`ALLOC_BOUND`] bytes at once (a counting allocator wraps the system's).
//!
//! A few thousand cases per parser run with the suite; the long run
//! (`cargo test --release --test fuzz -- --ignored`) takes 10^5 per parser.

mod common;
use scoop::scene::SplitMix64;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The most any one parse may hold allocated at once (bytes). A scene's
/// parse holds its text, its tree and the validated structs: a few MiB for
/// the largest shipped file; 64 MiB leaves room and still catches a count
/// from the file used as an allocation size.
const ALLOC_BOUND: usize = 64 << 20;

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size >= layout.size() {
                let now = LIVE.fetch_add(new_size - layout.size(), Ordering::Relaxed)
                    + (new_size - layout.size());
                PEAK.fetch_max(now, Ordering::Relaxed);
            } else {
                LIVE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
            }
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// One parse at a time, so that the peak is that parse's.
static SERIAL: Mutex<()> = Mutex::new(());

const TOKENS: [&str; 22] = [
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "\"",
    "null",
    "true",
    "-1",
    "0",
    "1e400",
    "1e300",
    "-1e300",
    "4294967295",
    "18446744073709551616",
    "NaN",
    "\"\"",
    "\\u0000",
    "\u{feff}",
    "[[[[[[[[",
    "\"radius_m\": 0",
];

fn below(rng: &mut SplitMix64, n: usize) -> usize {
    (rng.next_u64() % n.max(1) as u64) as usize
}

/// A few random mutations of `seed`.
fn mutate(rng: &mut SplitMix64, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..1 + below(rng, 4) {
        let len = b.len();
        match below(rng, 6) {
            0 if len > 0 => {
                let i = below(rng, len);
                b[i] ^= 1 << below(rng, 8);
            }
            1 if len > 0 => {
                let i = below(rng, len);
                let n = below(rng, 64.min(len - i) + 1);
                b.drain(i..i + n);
            }
            2 if len > 0 => {
                let i = below(rng, len);
                let n = below(rng, 256.min(len - i) + 1);
                let piece = b[i..i + n].to_vec();
                let at = below(rng, len);
                b.splice(at..at, piece);
            }
            3 => {
                let at = below(rng, len + 1);
                let t = TOKENS[below(rng, TOKENS.len())].as_bytes().to_vec();
                b.splice(at..at, t);
            }
            4 if len > 0 => b.truncate(below(rng, len)),
            _ => {
                // a number in the text replaced by an extreme one
                let digits: Vec<usize> = (0..len).filter(|&i| b[i].is_ascii_digit()).collect();
                if let Some(&i) = digits.get(below(rng, digits.len().max(1))) {
                    let t = ["1e308", "-0", "0", "1e-320", "9999999999"][below(rng, 5)];
                    b.splice(i..i + 1, t.bytes());
                }
            }
        }
    }
    b
}

/// Runs `cases` mutations of `seed` through `parse` (text or bytes): no
/// panic, a non-empty message for every refusal, the allocation bound
/// kept. Returns how many cases were refused.
fn fuzz(
    name: &str,
    seed: &[u8],
    cases: usize,
    parse: impl Fn(&[u8]) -> Result<(), String>,
) -> usize {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut rng = SplitMix64::new(
        0x5c00_f022
            ^ name
                .bytes()
                .fold(0u64, |h, c| h.wrapping_mul(31).wrapping_add(u64::from(c))),
    );
    let mut refused = 0;
    for case in 0..cases {
        let input = mutate(&mut rng, seed);
        let base = LIVE.load(Ordering::Relaxed);
        PEAK.store(base, Ordering::Relaxed);
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| parse(&input)));
        let peak = PEAK.load(Ordering::Relaxed).saturating_sub(base);
        let text = String::from_utf8_lossy(&input);
        match outcome {
            Err(_) => panic!("{name} case {case} panicked on:\n{text}"),
            Ok(Err(message)) => {
                assert!(
                    !message.trim().is_empty(),
                    "{name} case {case}: empty message"
                );
                refused += 1;
            }
            Ok(Ok(())) => {}
        }
        assert!(
            peak <= ALLOC_BOUND,
            "{name} case {case} allocated {peak} bytes at once on:\n{text}"
        );
    }
    refused
}

fn repo(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn text(bytes: &[u8]) -> Result<&str, String> {
    std::str::from_utf8(bytes).map_err(|e| format!("not UTF-8: {e}"))
}

fn scene_case(bytes: &[u8]) -> Result<(), String> {
    let dir = repo("scenes");
    scoop::scene::parse_scene(text(bytes)?, "fuzz.json", &dir)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn scoop_case(bytes: &[u8]) -> Result<(), String> {
    let dir = repo("scenes");
    scoop::scooping::parse_scoop_scene(text(bytes)?, "fuzz.json", &dir)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn sweep_case(bytes: &[u8]) -> Result<(), String> {
    let dir = repo("scenes/sweeps");
    scoop::sweep::parse_sweep(text(bytes)?, "fuzz.json", &dir)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn stl_case(bytes: &[u8]) -> Result<(), String> {
    scoop::bucket::Bucket::from_stl(
        bytes,
        1.0,
        glam::DVec3::ZERO,
        glam::DVec3::new(-0.125, 0.0, 0.035),
        scoop::bucket::BucketSpec::default(),
    )
    .map(|_| ())
    .map_err(|e| e.to_string())
}

/// The default bucket as STL, binary and ASCII.
fn stl_seeds() -> (Vec<u8>, Vec<u8>) {
    let b = scoop::bucket::Bucket::new(scoop::bucket::BucketSpec::default()).unwrap();
    let v: Vec<[f64; 3]> = b.vertices.iter().map(|p| p.to_array()).collect();
    (
        scoop::scene::write_stl_binary(&v, &b.triangles),
        scoop::scene::write_stl_ascii("bucket", &v, &b.triangles).into_bytes(),
    )
}

fn checkpoint_case(bytes: &[u8], hash: &str) -> Result<(), String> {
    scoop::pile::checkpoint::parse(bytes, "fuzz.ckpt", Some(hash))
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// A pile checkpoint of a few spheres that have touched (so that it holds
/// contact histories), and its scene's hash.
fn checkpoint_seed() -> (Vec<u8>, String) {
    let scene = r#"{"name": "fuzz pile",
      "materials": [{"name": "ore", "density_kg_m3": 3940, "shear_modulus_pa": 5e7, "poisson_ratio": 0.25}],
      "interactions": [{"materials": ["ore", "ore"], "restitution": 0.5, "static_friction": 0.5, "rolling_friction": 0.1}],
      "domain": {"min_m": [0, 0, 0], "max_m": [0.05, 0.05, 0.05]},
      "time": {"duration_s": 0.01, "output_interval_s": 0.01},
      "planes": [{"name": "floor", "point_m": [0, 0, 0], "normal": [0, 0, 1], "material": "ore"}],
      "particles": [{"lattice": {"material": "ore", "region": {"min_m": [0.01, 0.01, 0.0], "max_m": [0.03, 0.03, 0.02]},
                     "radius_m": 0.003, "count": 12}}]}"#;
    let loaded = scoop::scene::parse_scene(scene, "fuzz.json", Path::new(".")).unwrap();
    let ctx = common::context();
    let mut world =
        scoop::engine::World::new(&ctx, scoop::setup::prepare(&loaded).unwrap().setup).unwrap();
    world.advance(200).unwrap();
    let dir = std::env::temp_dir().join(format!("scoop_fuzz_ckpt_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("pile.ckpt");
    scoop::pile::checkpoint::save(&path, &world, &loaded).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (bytes, loaded.source_hash)
}

fn run_all(cases: usize) {
    let read = |p: &str| std::fs::read(repo(p)).unwrap();
    // each seed parses as it is
    assert!(scene_case(&read("scenes/pile.json")).is_ok());
    assert!(scoop_case(&read("scenes/optimised.json")).is_ok());
    assert!(sweep_case(&read("scenes/sweeps/depths.json")).is_ok());
    let (binary, ascii) = stl_seeds();
    assert!(stl_case(&binary).is_ok() && stl_case(&ascii).is_ok());
    for (name, seed, parse) in [
        (
            "scene",
            read("scenes/pile.json"),
            scene_case as fn(&[u8]) -> Result<(), String>,
        ),
        ("scene_clumps", read("scenes/pour_clumps.json"), scene_case),
        ("scoop_keyframes", read("scenes/keyframes.json"), scoop_case),
        ("scoop_optimised", read("scenes/optimised.json"), scoop_case),
        ("sweep", read("scenes/sweeps/depths.json"), sweep_case),
        ("stl_binary", binary.clone(), stl_case),
        ("stl_ascii", ascii.clone(), stl_case),
    ] {
        let refused = fuzz(name, &seed, cases, parse);
        // the mutations reach past the syntax: some parse, most are refused
        assert!(refused > 0, "{name}: no case refused");
    }
    let (ckpt, hash) = checkpoint_seed();
    assert!(checkpoint_case(&ckpt, &hash).is_ok());
    let refused = fuzz("checkpoint", &ckpt, cases, |b| checkpoint_case(b, &hash));
    eprintln!(
        "checkpoint ({} bytes): {refused} of {cases} mutations refused",
        ckpt.len()
    );
    assert!(refused > 0, "checkpoint: no case refused");
}

#[test]
fn mutated_inputs_are_refused_without_a_panic_within_the_allocation_bound() {
    run_all(1500);
}

#[test]
#[ignore = "the long run: 10^5 cases per parser (minutes)"]
fn long_run_of_mutated_inputs() {
    run_all(100_000);
}

/// The harness itself: a parser that panics, or that holds more than the
/// bound at once, fails the run.
#[test]
fn the_harness_catches_a_panic_and_an_allocation_past_the_bound() {
    let panics = std::panic::catch_unwind(|| fuzz("panics", b"{}", 3, |_| panic!("a parser bug")));
    assert!(panics.is_err());
    let greedy = std::panic::catch_unwind(|| {
        fuzz("greedy", b"{}", 3, |_| {
            let held = vec![1u8; ALLOC_BOUND + 1];
            Err(format!("held {}", std::hint::black_box(held).len()))
        })
    });
    assert!(greedy.is_err());
    let fine = fuzz("fine", b"{}", 3, |_| Err("refused".into()));
    assert_eq!(fine, 3);
}
