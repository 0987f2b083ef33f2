//! The plough check: how much of the pile that the lip has not cut the
//! bucket's plates drive through along a path, found on the geometry alone
//! (the pile's cross-section before the run and the bucket's outline on its
//! path), before any simulation.
//!
//! In the section plane, the pile is the region between the floor and its
//! surface `s(x)`. The lip cuts it: at each x the lip has reached, what lies
//! above the lowest height the lip has passed there is cut (it goes into
//! the bucket or over it); what lies below, and everything the lip has not
//! reached, is uncut. A path that keeps the bucket's underside and heel on
//! or above the lip's cut sweeps no uncut ore; one that drives the heel
//! below it (a curl about the lip in the pile, a tilt that lowers the
//! heel) ploughs the area its plates sweep through below the cut. That
//! area, rasterised on a fine grid, is the check's answer; the plates are
//! the bucket's profile (bottom plate, heel, back plate), the strike line
//! (the open mouth) is not.

use glam::DVec2;

/// What a path ploughs: the uncut area the plates sweep (m2), by phase in
/// the path's order, the phase where it is largest, and the raster used.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plough {
    pub area_m2: f64,
    pub by_phase_m2: Vec<PhasePlough>,
    pub worst_phase: Option<String>,
    pub cell_m: f64,
    pub samples: usize,
}

#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhasePlough {
    pub phase: String,
    pub area_m2: f64,
}

/// Above this a path is warned about before its run (1 cm2).
pub const PLOUGH_WARN_M2: f64 = 1e-4;

/// The pile's cross-section: its surface as a polyline `(x, z)` sorted by
/// x (the tops of the section's highest spheres, or an analytic outline),
/// over the floor. Where x lies outside the polyline there is no pile.
#[derive(Clone, Debug)]
pub struct PileSection {
    pub surface: Vec<(f64, f64)>,
    pub floor_z: f64,
}

impl PileSection {
    /// The top of the pile at `x` (the floor where there is none).
    pub fn top(&self, x: f64) -> f64 {
        let s = &self.surface;
        let (Some(first), Some(last)) = (s.first(), s.last()) else {
            return self.floor_z;
        };
        if x < first.0 || x > last.0 {
            return self.floor_z;
        }
        let i = s.partition_point(|p| p.0 <= x).clamp(1, s.len().max(1)) - 1;
        let (a, b) = (s[i], s[(i + 1).min(s.len() - 1)]);
        if b.0 > a.0 {
            a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
        } else {
            a.1
        }
        .max(self.floor_z)
    }
}

/// The bucket along its path, as the check needs it: at time `t` (s) the
/// profile's points in the section plane `(x, z)` (lip first, as the
/// bucket's profile runs) and the lip.
pub trait PathGeometry {
    fn profile_at(&self, t: f64) -> Vec<DVec2>;
    fn lip_at(&self, t: f64) -> DVec2;
}

/// The plough check of `path` over `[0, duration]` in `samples` steps on
/// cells of `cell` (m), `phases` the names and start times of the path's
/// phases (in order). Between two samples each plate segment sweeps the
/// quadrilateral between its two positions; the quadrilaterals of
/// successive samples tile what it sweeps.
pub fn plough(
    pile: &PileSection,
    path: &impl PathGeometry,
    phases: &[(String, f64)],
    duration: f64,
    samples: usize,
    cell: f64,
) -> Plough {
    let samples = samples.max(1);
    let empty = Plough {
        area_m2: 0.0,
        by_phase_m2: phases
            .iter()
            .map(|(p, _)| PhasePlough {
                phase: p.clone(),
                area_m2: 0.0,
            })
            .collect(),
        worst_phase: None,
        cell_m: cell,
        samples,
    };
    let (Some(first), Some(last)) = (pile.surface.first(), pile.surface.last()) else {
        return empty;
    };
    if !(cell > 0.0 && duration.is_finite() && duration >= 0.0) {
        return empty;
    }
    let x0 = first.0;
    let nx = (((last.0 - x0) / cell).ceil() as usize).max(1);
    let top: Vec<f64> = (0..nx)
        .map(|j| pile.top(x0 + (j as f64 + 0.5) * cell))
        .collect();
    let z_top = top.iter().copied().fold(pile.floor_z, f64::max);
    let nz = (((z_top - pile.floor_z) / cell).ceil() as usize).max(1);
    // the lowest height the lip has passed in each column (none: uncut)
    let mut cut = vec![f64::INFINITY; nx];
    // which phase first swept each cell (0: none)
    let mut swept = vec![0u16; nx * nz];
    let mut by_phase = vec![0usize; phases.len()];
    let column = |x: f64| ((x - x0) / cell).floor();
    let phase_of = |t: f64| phases.iter().rposition(|(_, t0)| t >= *t0).unwrap_or(0);
    let mut lip_prev = path.lip_at(0.0);
    let mut profile_prev = path.profile_at(0.0);
    for k in 1..=samples {
        let t = duration * k as f64 / samples as f64;
        let lip = path.lip_at(t);
        // the lip cuts every column it crosses, at its height there
        let (ja, jb) = (column(lip_prev.x), column(lip.x));
        let (lo, hi) = (ja.min(jb).max(0.0), ja.max(jb).min(nx as f64 - 1.0));
        let mut j = lo;
        while j <= hi {
            let xc = x0 + (j + 0.5) * cell;
            let z = if (lip.x - lip_prev.x).abs() > 1e-15 {
                let f = ((xc - lip_prev.x) / (lip.x - lip_prev.x)).clamp(0.0, 1.0);
                lip_prev.y + f * (lip.y - lip_prev.y)
            } else {
                lip.y.min(lip_prev.y)
            };
            let c = &mut cut[j as usize];
            *c = c.min(z);
            j += 1.0;
        }
        let profile = path.profile_at(t);
        let phase = phase_of(0.5 * (t + duration * (k - 1) as f64 / samples as f64));
        for (seg_prev, seg) in profile_prev.windows(2).zip(profile.windows(2)) {
            let quad = [seg_prev[0], seg_prev[1], seg[1], seg[0]];
            fill(&quad, x0, pile.floor_z, cell, nx, nz, |j, i| {
                let z = pile.floor_z + (i as f64 + 0.5) * cell;
                let cell_index = i * nx + j;
                if z < top[j] && z < cut[j] && swept[cell_index] == 0 {
                    swept[cell_index] = phase as u16 + 1;
                    if let Some(n) = by_phase.get_mut(phase) {
                        *n += 1;
                    }
                }
            });
        }
        lip_prev = lip;
        profile_prev = profile;
    }
    let a = cell * cell;
    let by_phase_m2: Vec<PhasePlough> = phases
        .iter()
        .zip(&by_phase)
        .map(|((p, _), n)| PhasePlough {
            phase: p.clone(),
            area_m2: *n as f64 * a,
        })
        .collect();
    let worst_phase = by_phase_m2
        .iter()
        .filter(|p| p.area_m2 > 0.0)
        .max_by(|x, y| x.area_m2.total_cmp(&y.area_m2))
        .map(|p| p.phase.clone());
    Plough {
        area_m2: by_phase.iter().sum::<usize>() as f64 * a,
        by_phase_m2,
        worst_phase,
        cell_m: cell,
        samples,
    }
}

/// Calls `mark(column, row)` for every cell of the grid (origin `(x0,
/// z0)`, `nx` by `nz` cells of `cell`) whose centre lies inside the
/// polygon (even-odd rule).
fn fill(
    polygon: &[DVec2],
    x0: f64,
    z0: f64,
    cell: f64,
    nx: usize,
    nz: usize,
    mut mark: impl FnMut(usize, usize),
) {
    let (zmin, zmax) = polygon
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    let i0 = (((zmin - z0) / cell - 0.5).ceil()).max(0.0) as usize;
    let i1 = ((zmax - z0) / cell - 0.5).floor();
    if i1 < 0.0 {
        return;
    }
    let i1 = (i1 as usize).min(nz.saturating_sub(1));
    let mut xs: Vec<f64> = Vec::with_capacity(polygon.len());
    for i in i0..=i1 {
        let z = z0 + (i as f64 + 0.5) * cell;
        xs.clear();
        for (k, a) in polygon.iter().enumerate() {
            let b = polygon[(k + 1) % polygon.len()];
            if (a.y <= z) != (b.y <= z) {
                xs.push(a.x + (z - a.y) * (b.x - a.x) / (b.y - a.y));
            }
        }
        xs.sort_by(f64::total_cmp);
        for span in xs.chunks_exact(2) {
            let ja = (((span[0] - x0) / cell - 0.5).ceil()).max(0.0);
            let jb = ((span[1] - x0) / cell - 0.5).floor().min(nx as f64 - 1.0);
            let mut j = ja;
            while j <= jb {
                mark(j as usize, i);
                j += 1.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A profile given in the lip's frame, moved by a function of time.
    struct Moving<F: Fn(f64) -> (DVec2, f64)> {
        /// points relative to the lip, before the turn
        points: Vec<DVec2>,
        /// lip position and turn (rad, counter-clockwise) at t
        pose: F,
    }

    impl<F: Fn(f64) -> (DVec2, f64)> PathGeometry for Moving<F> {
        fn profile_at(&self, t: f64) -> Vec<DVec2> {
            let (lip, turn) = (self.pose)(t);
            let r = DVec2::from_angle(turn);
            self.points.iter().map(|p| lip + r.rotate(*p)).collect()
        }
        fn lip_at(&self, t: f64) -> DVec2 {
            (self.pose)(t).0
        }
    }

    /// A flat pile 0.1 m high from x = 0 to 0.5 m.
    fn block() -> PileSection {
        PileSection {
            surface: vec![(0.0, 0.1), (0.5, 0.1)],
            floor_z: 0.0,
        }
    }

    fn phases() -> Vec<(String, f64)> {
        vec![("approach".into(), 0.0), ("insert".into(), 0.5)]
    }

    /// A bottom plate level with the lip cuts its own way: nothing
    /// ploughed. A heel hanging `d` below it, driven `D` into the pile,
    /// ploughs the rectangle `D d` below the cut.
    #[test]
    fn a_heel_below_the_lip_driven_in_ploughs_its_depth_times_the_distance() {
        let (lb, d, depth_from_top) = (0.09, 0.016, 0.05);
        let z_lip = 0.1 - depth_from_top;
        let drive = |t: f64| (DVec2::new(-0.1 + 0.3 * t, z_lip), 0.0);
        let flat = Moving {
            points: vec![DVec2::ZERO, DVec2::new(-lb, 0.0), DVec2::new(-lb, 0.06)],
            pose: drive,
        };
        let p = plough(&block(), &flat, &phases(), 1.0, 300, 5e-4);
        assert!(p.area_m2 < 1e-7, "a level bottom ploughs {} m2", p.area_m2);
        assert_eq!(p.worst_phase, None);
        let heel = Moving {
            points: vec![
                DVec2::ZERO,
                DVec2::new(-lb, 0.0),
                DVec2::new(-lb, -d),
                DVec2::new(-lb, 0.06),
            ],
            pose: drive,
        };
        let p = plough(&block(), &heel, &phases(), 1.0, 300, 5e-4);
        // the heel enters the pile at t = (0.1 + lb) / 0.3 and reaches x = 0.2 - lb
        let distance = 0.2 - lb;
        let expected = distance * d;
        assert!(
            (p.area_m2 - expected).abs() < 0.05 * expected,
            "{} m2 against {expected}",
            p.area_m2
        );
        assert_eq!(p.worst_phase.as_deref(), Some("insert"));
        assert_eq!(p.by_phase_m2[0].area_m2, 0.0, "the heel is still outside");
    }

    /// A bottom plate of length `lb` turned by `theta` about the lip in the
    /// pile, its heel going down, sweeps the sector lb^2 theta / 2 below the
    /// cut.
    #[test]
    fn a_curl_about_the_lip_in_the_pile_ploughs_the_heels_sector() {
        let (lb, theta) = (0.09, 0.4f64);
        let lip = DVec2::new(0.3, 0.06);
        // driven in level, then turned counter-clockwise (the heel, behind
        // the lip, goes down)
        let path = Moving {
            points: vec![DVec2::ZERO, DVec2::new(-lb, 0.0)],
            pose: move |t: f64| {
                if t < 0.5 {
                    (DVec2::new(lip.x - 0.35 + 0.7 * t, lip.y), 0.0)
                } else {
                    (lip, (t - 0.5) * 2.0 * theta)
                }
            },
        };
        let p = plough(&block(), &path, &phases(), 1.0, 2000, 2.5e-4);
        let expected = 0.5 * lb * lb * theta;
        assert!(
            (p.area_m2 - expected).abs() < 0.05 * expected,
            "{} m2 against {expected}",
            p.area_m2
        );
        // the same turn the other way lifts the heel into cut ore: nothing
        let back = Moving {
            points: path.points.clone(),
            pose: move |t: f64| {
                let (l, turn) = (path.pose)(t);
                (l, -turn)
            },
        };
        let p = plough(&block(), &back, &phases(), 1.0, 2000, 2.5e-4);
        assert!(p.area_m2 < 1e-7, "{}", p.area_m2);
    }

    /// On a slope the uncut ore the heel meets is only what lies under the
    /// surface: the area is the integral of the heel's depth band that is
    /// under the slope.
    #[test]
    fn on_a_slope_only_the_ore_under_the_surface_counts() {
        let (tan, d, z_lip) = (0.75f64, 0.02, 0.05);
        let slope = PileSection {
            surface: vec![(0.0, 0.0), (0.4, 0.3), (0.6, 0.3)],
            floor_z: 0.0,
        };
        // a lone hanging heel (no lip plate ahead of it): from x = -0.1 to 0.3
        let path = Moving {
            points: vec![DVec2::ZERO, DVec2::new(0.0, -d)],
            pose: |t: f64| (DVec2::new(-0.1 + 0.4 * t, z_lip), 0.0),
        };
        let p = plough(&slope, &path, &phases(), 1.0, 400, 2.5e-4);
        // band [z_lip - d, z_lip] under s(x) = tan x, for x in [0, 0.3]; the
        // heel is the lip's own column, cut at z_lip: all of the band is below
        let band = |x: f64| ((tan * x).min(z_lip) - (z_lip - d)).max(0.0);
        let n = 100_000;
        let expected: f64 = (0..n)
            .map(|i| band(0.3 * (i as f64 + 0.5) / n as f64) * 0.3 / n as f64)
            .sum();
        assert!(
            (p.area_m2 - expected).abs() < 0.05 * expected,
            "{} m2 against {expected}",
            p.area_m2
        );
    }

    #[test]
    fn the_section_top_interpolates_and_is_the_floor_outside() {
        let s = PileSection {
            surface: vec![(0.0, 0.0), (0.4, 0.3), (0.6, 0.3)],
            floor_z: -0.01,
        };
        assert!((s.top(0.2) - 0.15).abs() < 1e-12);
        assert_eq!(s.top(0.5), 0.3);
        assert_eq!(s.top(-0.1), -0.01);
        assert_eq!(s.top(0.7), -0.01);
        let none = PileSection {
            surface: vec![],
            floor_z: 0.0,
        };
        assert_eq!(none.top(0.0), 0.0);
    }
}
