//! A scoop's own page, `report.html` in its folder: what was run, its
//! measures beside the paper's Table 3 row for the method, the path on the
//! pile, the animation, the force plot and the cross-sections, all from the
//! files beside it.

use super::summary::ScoopSummary;
use crate::error::ScoopError;
use crate::output::html::{Figure, HtmlPage};
use std::path::Path;

/// The page's file name in the scoop's folder.
pub const RUN_PAGE: &str = "report.html";

fn num(x: f64, decimals: usize) -> String {
    if x.is_finite() {
        format!("{x:.decimals$}")
    } else {
        "-".into()
    }
}

fn opt(x: Option<f64>, decimals: usize) -> String {
    x.map_or("-".into(), |x| num(x, decimals))
}

/// The measures' table: Scoop's reading and the paper's for the method.
fn measures(s: &ScoopSummary) -> Vec<Vec<String>> {
    let p = s.paper_table3.as_ref();
    let row = |name: &str, ours: String, paper: Option<String>| {
        vec![name.to_string(), ours, paper.unwrap_or_else(|| "-".into())]
    };
    vec![
        row(
            "V_w, bulk (m3)",
            format!("{:.3e}", s.v_w_m3),
            p.map(|p| format!("{:.3e}", p.v_w_m3)),
        ),
        row(
            "zeta, full bucket rate (%)",
            num(100.0 * s.full_bucket_rate, 1),
            p.map(|p| num(100.0 * p.full_bucket_rate, 2)),
        ),
        row(
            "zeta_solid, by the particles' volume (%)",
            num(100.0 * s.full_bucket_rate_solid, 1),
            None,
        ),
        row(
            "t_w, working time (s)",
            num(s.t_w_s, 2),
            p.map(|p| num(p.t_w_s, 1)),
        ),
        row(
            "zeta_bar, rate per time (%/s)",
            num(100.0 * s.full_bucket_rate_per_s, 2),
            p.map(|p| num(100.0 * p.full_bucket_rate_per_s, 2)),
        ),
        row(
            "f_max, peak resistance, every step (N)",
            num(s.f_max_n, 1),
            p.map(|p| num(p.f_max_n, 2)),
        ),
        row(
            "f_max_sampled, of the 0.01 s means (N)",
            opt(s.f_max_sampled_n, 1),
            None,
        ),
        row("energy, the drive's work (J)", num(s.energy_j, 3), None),
        row(
            "energy_paper, along the path (J)",
            num(s.energy_paper_j, 3),
            None,
        ),
        row("held mass (kg)", num(s.m_w_kg, 3), None),
    ]
}

/// Writes `out/report.html` for the scoop whose summary is `s`.
pub fn write_run_page(out: &Path, s: &ScoopSummary) -> Result<(), ScoopError> {
    let mut page = HtmlPage::new(&format!("Scoop: {} ({})", s.scene, s.method));
    page.heading(1, &format!("Scoop: {} ({})", s.scene, s.method))
        .paragraph(&format!(
            "Scene {}; {} particles (mean diameter {} mm), pile from {}; time step {:.3e} s, {} steps, {:.0} s of \
             wall on {}.",
            s.scene_file,
            s.particles,
            opt(s.particle_diameter_m.map(|d| 1e3 * d), 1),
            s.pile.checkpoint,
            s.dt_s,
            s.steps,
            s.wall_s,
            s.adapter
        ))
        .heading(2, "Measures, beside the paper's Table 3 (EDEM)")
        .table(&["measure", "Scoop", "paper"], &measures(s))
        .paragraph(
            "The paper's zeta is by the particles' own volume and its f_max is read off saved steps 0.01 s \
             apart: compare them with zeta_solid and f_max_sampled (docs/scoop.md, Definitions). One scoop is one \
             draw: replicas (a sweep's `replicas`) give its scatter.",
        )
        .heading(2, "The scoop");
    let mut figures = vec![Figure::new(
        "preview.png",
        "The path planned on the pile: the bucket at each keyframe, the lip's path (red) and the slope it was planned on (blue)",
    )];
    if let Some(a) = &s.animation {
        figures.push(
            Figure::new(
                a.file.clone(),
                format!(
                    "The cross-section through the bucket's mid-plane, {} frames at {:.0} a simulated second, played at \
                     the simulated pace; colour: speed",
                    a.frames, a.fps
                ),
            )
            .width(a.width_px),
        );
    }
    page.figures(out, &figures)
        .figures(
            out,
            &[Figure::new(
                "force.png",
                "Resistance (interval mean and peak) and the held volume against time",
            )],
        )
        .heading(2, "Cross-sections at the phase changes");
    let snapshots: Vec<Figure> = s
        .snapshots
        .iter()
        .map(|name| {
            let stem = Path::new(name)
                .file_stem()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default();
            Figure::new(name.clone(), stem).width(600)
        })
        .collect();
    page.figures(out, &snapshots);
    crate::output::write_atomic(&out.join(RUN_PAGE), page.render().as_bytes())
}
