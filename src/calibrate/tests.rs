use super::*;

fn linear(slope: f64, at_zero: f64) -> impl FnMut(f64) -> Result<(f64, Option<f64>), ScoopError> {
    move |x| Ok((at_zero + slope * x, None))
}

/// A rising straight line: the search ends within the tolerance, and the
/// interpolation between the bracket's ends finds the root.
#[test]
fn bisection_finds_the_value_of_a_rising_line() {
    let s = bisect_to_target(linear(40.0, 30.0), (0.0, 0.5), 36.9, 0.2, 1e-4, 20).unwrap();
    assert!(s.converged, "{s:?}");
    assert!((s.chosen.mean_deg - 36.9).abs() <= 0.2);
    assert!((s.chosen.value - 0.1725).abs() <= 0.2 / 40.0 + 1e-12);
    let x = s.interpolated_value.unwrap();
    assert!((x - 0.1725).abs() < 1e-12, "{x}");
    assert_eq!((s.probes[0].value, s.probes[1].value), (0.0, 0.5));
    assert!(s.probes.len() <= 20);
}

/// A falling line (a coefficient that lowers the angle) is found as well.
#[test]
fn bisection_follows_a_falling_line() {
    let s = bisect_to_target(linear(-40.0, 50.0), (0.0, 0.5), 36.9, 0.1, 1e-4, 20).unwrap();
    assert!(s.converged);
    assert!((s.chosen.value - 13.1 / 40.0).abs() <= 0.1 / 40.0 + 1e-12);
}

/// A target outside the range's angles stops after the two ends, the
/// nearer chosen and the reason saying what to do.
#[test]
fn a_target_outside_the_range_is_reported_not_chased() {
    let s = bisect_to_target(linear(10.0, 20.0), (0.0, 0.5), 36.9, 0.5, 1e-3, 8).unwrap();
    assert!(!s.converged);
    assert_eq!(s.probes.len(), 2);
    assert_eq!(s.chosen.value, 0.5);
    assert!(
        s.reason.contains("outside") && s.reason.contains("widen"),
        "{}",
        s.reason
    );
    assert_eq!(s.interpolated_value, None);
}

/// The trial budget and the resolution end a search that the tolerance
/// does not: a step function never comes within 0.01 deg.
#[test]
fn the_budget_and_the_resolution_end_the_search() {
    let step = |x: f64| Ok((if x < 0.2 { 30.0 } else { 40.0 }, None));
    let s = bisect_to_target(step, (0.0, 0.5), 36.9, 0.01, 1e-9, 6).unwrap();
    assert_eq!(s.probes.len(), 6);
    assert!(!s.converged);
    assert!(s.reason.contains("6 trials"), "{}", s.reason);
    // the step lies inside the final bracket
    assert!(s.bracket.0 < 0.2 && s.bracket.1 >= 0.2, "{:?}", s.bracket);
    let s = bisect_to_target(step, (0.0, 0.5), 36.9, 0.01, 0.05, 100).unwrap();
    assert!(s.bracket.1 - s.bracket.0 <= 0.05);
    assert!(s.reason.contains("resolution"), "{}", s.reason);
}

/// With scatter on the angle (a fixed pseudo-random +-0.3 deg), the search
/// still ends within a tolerance wider than the scatter, at a value whose
/// noise-free angle is within tolerance plus scatter of the target.
#[test]
fn bisection_tolerates_scatter_smaller_than_the_tolerance() {
    let mut state = 12345u64;
    let noisy = |x: f64| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = (state >> 11) as f64 / (1u64 << 53) as f64;
        Ok((30.0 + 40.0 * x + 0.6 * (u - 0.5), Some(0.17)))
    };
    let s = bisect_to_target(noisy, (0.0, 0.5), 36.9, 0.5, 1e-4, 12).unwrap();
    assert!(s.converged, "{s:?}");
    let truth = 30.0 + 40.0 * s.chosen.value;
    assert!((truth - 36.9).abs() <= 0.8, "{truth}");
}

#[test]
fn bad_search_settings_are_refused() {
    assert!(bisect_to_target(linear(1.0, 0.0), (0.5, 0.0), 1.0, 0.1, 0.01, 5).is_err());
    assert!(bisect_to_target(linear(1.0, 0.0), (0.0, 1.0), 1.0, 0.0, 0.01, 5).is_err());
    assert!(bisect_to_target(linear(1.0, 0.0), (0.0, 1.0), 1.0, 0.1, 0.01, 1).is_err());
    assert!(bisect_to_target(linear(1.0, 0.0), (0.0, f64::NAN), 1.0, 0.1, 0.01, 5).is_err());
}

fn default_pile() -> LoadedScene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/pile.json");
    crate::scene::load_scene(&path).unwrap()
}

fn options(method: TestMethod, parameter: Parameter) -> CalibrationOptions {
    CalibrationOptions {
        method,
        parameter,
        target_deg: 36.9,
        tolerance_deg: 1.0,
        range: parameter.default_range(),
        resolution: 0.01,
        seeds: 2,
        max_trials: 8,
        particles: 800,
        pour_rate_kg_s: None,
    }
}

/// The test piles keep the pile scene's materials, rolling model and time
/// step settings, change only the calibrated coefficient of the ore with
/// itself, and scale the recipes by the particle diameter (12 mm: the
/// recipes' own sizes).
#[test]
fn test_piles_keep_the_material_and_change_one_coefficient() {
    let base = default_pile();
    for method in [TestMethod::Pour, TestMethod::Gate] {
        for parameter in [Parameter::RollingFriction, Parameter::StaticFriction] {
            let t = test_scene(&base, &options(method, parameter), 0.33, 7).unwrap();
            let s = &t.scene;
            assert_eq!(s.materials, base.scene.materials);
            assert_eq!(s.rolling_model, base.scene.rolling_model);
            assert_eq!(s.time.dt_s, base.scene.time.dt_s);
            assert_eq!(s.time.rayleigh_fraction, base.scene.time.rayleigh_fraction);
            assert_eq!(s.gravity_m_s2, base.scene.gravity_m_s2);
            let ore = &s.interactions[0];
            let was = &base.scene.interactions[0];
            assert_eq!(ore.materials, ["ore".to_string(), "ore".to_string()]);
            match parameter {
                Parameter::RollingFriction => {
                    assert_eq!(
                        (ore.rolling_friction, ore.static_friction),
                        (0.33, was.static_friction)
                    )
                }
                Parameter::StaticFriction => {
                    assert_eq!(
                        (ore.static_friction, ore.rolling_friction),
                        (0.33, was.rolling_friction)
                    )
                }
            }
            assert_eq!(s.interactions[1], base.scene.interactions[1]);
            assert!((s.domain.max_m[0] - 0.45).abs() < 1e-12);
            assert!(s.planes.iter().all(|p| p.material == "steel"));
            assert!(s.pile.cut.is_none());
            let n = t.generate_particles().unwrap().len();
            match (method, &s.particles[0]) {
                (TestMethod::Pour, ParticleGroupSpec::Pour { count, seed, .. }) => {
                    assert_eq!((*count, *seed, n), (Some(800), 7, 800));
                }
                (TestMethod::Gate, ParticleGroupSpec::Lattice { count, seed, .. }) => {
                    assert_eq!((*count, *seed, n), (Some(800), 7, 800));
                    assert_eq!(s.meshes.len(), 1);
                }
                (m, g) => panic!("{m:?}: {g:?}"),
            }
        }
    }
    // half the particle size: half the lengths
    let mut small = base.clone();
    if let ParticleGroupSpec::Lattice { radius_m, .. } = &mut small.scene.particles[0] {
        *radius_m = 0.003;
    }
    let t = test_scene(
        &small,
        &options(TestMethod::Pour, Parameter::RollingFriction),
        0.1,
        1,
    )
    .unwrap();
    assert!((t.scene.domain.max_m[0] - 0.225).abs() < 1e-12);
}

/// A scene without a size distribution, or without the material's own
/// interaction, is refused naming the field.
#[test]
fn scenes_calibrate_cannot_use_are_refused() {
    let base = default_pile();
    let mut no_pair = base.clone();
    no_pair.scene.interactions.remove(0);
    let e = test_scene(
        &no_pair,
        &options(TestMethod::Pour, Parameter::RollingFriction),
        0.1,
        1,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("$.interactions") && e.contains("ore"), "{e}");
    let mut listed = base.clone();
    listed.scene.particles = vec![ParticleGroupSpec::List {
        material: "ore".into(),
        particles: Vec::new(),
    }];
    let e = test_scene(
        &listed,
        &options(TestMethod::Gate, Parameter::RollingFriction),
        0.1,
        1,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("$.particles[0]") && e.contains("list"), "{e}");
}

/// `pour_rate_kg_s` pours the test's particles at that rate (the pour
/// lasting their mass over it, the settling after it as before); without
/// it the recipe pours them in 2 s. A rate for the gate test, one that is
/// not above 0, and one that pours for longer than MAX_POUR_S are refused
/// naming the option.
#[test]
fn the_pour_rate_sets_how_long_the_test_pours() {
    let base = default_pile();
    let pour = |rate: Option<f64>| {
        let o = CalibrationOptions {
            pour_rate_kg_s: rate,
            ..options(TestMethod::Pour, Parameter::RollingFriction)
        };
        test_scene(&base, &o, 0.15, 1)
    };
    let rate_and_time = |t: &LoadedScene| match &t.scene.particles[0] {
        ParticleGroupSpec::Pour { mass_rate_kg_s, .. } => (
            *mass_rate_kg_s,
            t.scene.time.duration_s,
            t.scene.pile.settle_after_s,
        ),
        g => panic!("{g:?}"),
    };
    let (r0, d0, s0) = rate_and_time(&pour(None).unwrap());
    // 800 spheres of 6 mm (+- their spread) of 3940 kg/m3: 2.85 kg in 2 s
    assert!((1.3..1.6).contains(&r0), "{r0}");
    let mass = 2.0 * r0;
    let (r, d, settle) = rate_and_time(&pour(Some(0.25)).unwrap());
    assert_eq!(r, 0.25);
    let pour_s = mass / 0.25;
    assert!((d - (pour_s + 3.0)).abs() < 1e-9, "{d} {pour_s}");
    assert!((settle - (pour_s + 0.5)).abs() < 1e-9, "{settle}");
    assert!((d0 - 5.0).abs() < 1e-9 && (s0 - 2.5).abs() < 1e-9);
    for bad in [0.0, -1.0, f64::NAN] {
        let e = pour(Some(bad)).unwrap_err().to_string();
        assert!(e.contains("pour_rate_kg_s") && e.contains("above 0"), "{e}");
    }
    let e = pour(Some(mass / (MAX_POUR_S + 1.0)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--pour-rate") && e.contains("at least"), "{e}");
    let gate = CalibrationOptions {
        pour_rate_kg_s: Some(1.0),
        ..options(TestMethod::Gate, Parameter::RollingFriction)
    };
    let e = test_scene(&base, &gate, 0.15, 1).unwrap_err().to_string();
    assert!(e.contains("gate") && e.contains("--pour-rate"), "{e}");
}
