//! The result pages in a browser: two small scoops (one-step and
//! coordinated) each write their own `report.html`, `scoop report` of the
//! two writes the report's, and headless Chromium (Debian's `chromium`,
//! which scripts/test.sh installs) opens each: no console message, every
//! image decodes, Table 3 has a row a method. A screenshot of the report at
//! 1280 px wide is kept as the test's artefact in
//! `target/artefacts/report-1280.png`.

mod common;
use common::*;
use std::path::Path;
use std::process::Command;

const PILE: &str = r#"{
  "name": "page_pile",
  "materials": [
    {"name": "ore", "density_kg_m3": 3940, "shear_modulus_pa": 5e7, "poisson_ratio": 0.25},
    {"name": "steel", "density_kg_m3": 7850, "shear_modulus_pa": 1e10, "poisson_ratio": 0.3}
  ],
  "interactions": [
    {"materials": ["ore", "ore"], "restitution": 0.5, "static_friction": 0.9, "rolling_friction": 0.15},
    {"materials": ["ore", "steel"], "restitution": 0.5, "static_friction": 0.4, "rolling_friction": 0.05}
  ],
  "domain": {"min_m": [-0.2, 0, 0], "max_m": [0.4, 0.2, 0.4]},
  "time": {"duration_s": 0.6, "output_interval_s": 0.05},
  "planes": [
    {"name": "floor", "point_m": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"},
    {"name": "back", "point_m": [0.4, 0, 0], "normal": [-1, 0, 0], "material": "steel"},
    {"name": "left", "point_m": [0, 0, 0], "normal": [0, 1, 0], "material": "steel"},
    {"name": "right", "point_m": [0, 0.2, 0], "normal": [0, -1, 0], "material": "steel"}
  ],
  "particles": [{"lattice": {"material": "ore", "region": {"min_m": [0.30, 0.001, 0.001], "max_m": [0.399, 0.199, 0.05]}, "radius_m": 0.008, "jitter": 0.1, "seed": 2}}],
  "pile": {"settle_kinetic_energy_j": 1e-7, "settle_after_s": 0.2, "check_interval_s": 0.02}
}"#;

fn scoop_scene(name: &str, trajectory: &str) -> String {
    format!(
        r#"{{
  "name": "{name}",
  "pile": {{"scene": "pile.json", "checkpoint": "pile/pile.ckpt"}},
  "trajectory": {trajectory},
  "speeds": {{"forward_m_s": 0.3, "tilt_rad_s": 2.0, "lift_m_s": 0.3, "ramp_s": 0.03}},
  "pile_geometry": {{"toe_x_m": 0.2, "floor_z_m": 0.0, "repose_deg": 35, "crest_height_m": 0.2}},
  "bulk_density_kg_m3": 2100,
  "hold_s": 0.05,
  "output_interval_s": 0.02
}}"#
    )
}

/// What the browser saw of a page.
#[derive(Debug, serde::Deserialize)]
struct Seen {
    title: String,
    images: usize,
    bad: Vec<String>,
    table_rows: i64,
}

fn chromium() -> &'static str {
    let ok = Command::new("chromium")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        ok,
        "no chromium: install it (apt-get install chromium; scripts/test.sh does) to test the result pages"
    );
    "chromium"
}

fn headless() -> Command {
    let mut c = Command::new(chromium());
    // --no-sandbox: CI runs as root, where Chromium's sandbox will not start
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--hide-scrollbars",
    ]);
    c
}

/// Opens `page` in headless Chromium: its console messages (the pages have
/// no script, so any is a fault), and, through a frame on a checking page
/// beside it, each image loaded and decoded and the first table's body rows counted.
fn open(page: &Path) -> (Seen, Vec<String>) {
    let page = page.canonicalize().unwrap();
    let dir = page.parent().unwrap();
    let checker = write(
        dir,
        "check_page.html",
        &format!(
            r#"<!DOCTYPE html><html><body><iframe id="f" src="{}" style="width:1280px;height:900px"></iframe><pre id="result">pending</pre>
<script>
const f = document.getElementById('f');
f.addEventListener('load', () => {{
  // the frame's load waits for its images: one that failed to load or
  // decode has no natural size
  const d = f.contentDocument;
  const imgs = Array.from(d.images);
  const bad = imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.getAttribute('src'));
  const t = d.querySelector('table');
  const rows = t && t.tBodies.length ? t.tBodies[0].rows.length : -1;
  document.getElementById('result').textContent = JSON.stringify({{title: d.title, images: imgs.length, bad: bad, table_rows: rows}});
}});
</script></body></html>"#,
            page.file_name().unwrap().to_string_lossy()
        ),
    );
    let out = headless()
        .args([
            "--allow-file-access-from-files",
            "--virtual-time-budget=20000",
            "--enable-logging=stderr",
            "--v=0",
            "--dump-dom",
        ])
        .arg(format!("file://{}", checker.display()))
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let result = dom
        .split("<pre id=\"result\">")
        .nth(1)
        .and_then(|r| r.split("</pre>").next())
        .unwrap_or_else(|| panic!("no result from the checking page:\n{dom}\n{stderr}"))
        .replace("&amp;", "&")
        .replace("&lt;", "<")
        .replace("&gt;", ">");
    let seen: Seen = serde_json::from_str(&result)
        .unwrap_or_else(|e| panic!("checking page said '{result}' ({e}):\n{stderr}"));
    let page_name = page.file_name().unwrap().to_string_lossy().into_owned();
    let console: Vec<String> = stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE") && l.contains(&page_name))
        .map(str::to_string)
        .collect();
    let _ = std::fs::remove_file(&checker);
    (seen, console)
}

#[test]
fn the_result_pages_load_in_a_browser_with_every_image() {
    let ctx = context();
    let dir = temp_dir("test_report_page");
    write(&dir, "pile.json", PILE);
    let methods = dir.join("methods");
    for (name, trajectory) in [
        (
            "one_step",
            r#"{"method": "one_step", "insert_m": 0.06, "tilt_deg": 30, "lift_m": 0.05}"#,
        ),
        (
            "coordinated",
            r#"{"method": "coordinated", "insert_m": 0.06, "tilt_deg": 30}"#,
        ),
    ] {
        let scene = write(
            &dir,
            &format!("{name}.json"),
            &scoop_scene(name, trajectory),
        );
        let loaded = scoop::scooping::load_scoop_scene(&scene).unwrap();
        let out = methods.join("runs").join(name);
        scoop::scooping::run_scoop(&ctx, &loaded, &out, |_, _| {}, |_| {}).unwrap();
        // the run's own page: its measures' table, the path, the film,
        // the force plot and the snapshots
        let (seen, console) = open(&out.join("report.html"));
        eprintln!("{name}: {seen:?}");
        assert!(console.is_empty(), "{name}: console: {console:#?}");
        assert!(
            seen.bad.is_empty(),
            "{name}: images that do not decode: {:?}",
            seen.bad
        );
        assert!(seen.images >= 5, "{name}: {} images", seen.images);
        assert_eq!(seen.table_rows, 10, "{name}: the measures' rows");
        assert!(seen.title.contains(name), "{}", seen.title);
    }
    let groups = scoop::report::read_groups(&methods).unwrap();
    let report = dir.join("report");
    scoop::report::write_report(
        &groups,
        &[],
        &scoop::theory::TheoryParams::default(),
        &report,
    )
    .unwrap();
    let (seen, console) = open(&report.join("report.html"));
    eprintln!("report: {seen:?}");
    assert!(console.is_empty(), "report: console: {console:#?}");
    assert!(
        seen.bad.is_empty(),
        "report: images that do not decode: {:?}",
        seen.bad
    );
    // two runs' path, film and force plot, and their snapshots
    assert!(
        seen.images >= 2 * 3 + 2 * 4,
        "report: {} images",
        seen.images
    );
    assert_eq!(seen.table_rows, 2, "Table 3: a row a method");
    let html = std::fs::read_to_string(report.join("report.html")).unwrap();
    assert!(
        html.contains("runs/one_step/scoop.gif") && html.contains("runs/coordinated/scoop.gif")
    );
    // the screenshot, kept for the reader of the test's results
    let artefacts = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/artefacts");
    std::fs::create_dir_all(&artefacts).unwrap();
    let shot = artefacts.join("report-1280.png");
    let _ = std::fs::remove_file(&shot);
    let status = headless()
        .arg(format!("--screenshot={}", shot.display()))
        .arg("--window-size=1280,2400")
        .arg(format!(
            "file://{}",
            report.join("report.html").canonicalize().unwrap().display()
        ))
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let image = image::open(&shot).unwrap();
    assert_eq!(image.width(), 1280);
    eprintln!("screenshot: {}", shot.display());
    let _ = std::fs::remove_dir_all(&dir);
}
