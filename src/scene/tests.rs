use super::*;
use serde_json::{Value, json};

fn base() -> Value {
    json!({
        "name": "mini",
        "materials": [
            {"name": "ore", "density_kg_m3": 3000, "shear_modulus_pa": 1e7, "poisson_ratio": 0.25},
            {"name": "steel", "density_kg_m3": 7850, "shear_modulus_pa": 1e10, "poisson_ratio": 0.3}
        ],
        "interactions": [
            {"materials": ["ore", "ore"], "restitution": 0.5, "static_friction": 0.5},
            {"materials": ["ore", "steel"], "restitution": 0.5, "static_friction": 0.4, "rolling_friction": 0.05}
        ],
        "domain": {"min_m": [0, 0, 0], "max_m": [1, 1, 1]},
        "time": {"duration_s": 1, "output_interval_s": 0.1},
        "planes": [{"name": "floor", "point_m": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"}],
        "particles": [
            {"list": {"material": "ore", "particles": [{"position_m": [0.5, 0.5, 0.5], "radius_m": 0.01}]}}
        ]
    })
}

fn parse(v: &Value) -> Result<LoadedScene, SceneError> {
    parse_scene(
        &v.to_string(),
        "test.json",
        Path::new("/nonexistent_scene_dir"),
    )
}

/// Sets (Some) or removes (None) the value at a JSON pointer; `-` appends.
fn edit(v: &mut Value, pointer: &str, value: Option<Value>) {
    let (parent, last) = pointer.rsplit_once('/').unwrap();
    let p = v
        .pointer_mut(parent)
        .unwrap_or_else(|| panic!("no {parent}"));
    match (p, value) {
        (Value::Object(m), Some(x)) => {
            m.insert(last.to_string(), x);
        }
        (Value::Object(m), None) => {
            m.remove(last).unwrap();
        }
        (Value::Array(a), Some(x)) if last == "-" => a.push(x),
        (Value::Array(a), Some(x)) => a[last.parse::<usize>().unwrap()] = x,
        (Value::Array(a), None) => {
            a.remove(last.parse::<usize>().unwrap());
        }
        _ => panic!("bad edit {pointer}"),
    }
}

fn lattice() -> Value {
    json!({"lattice": {"material": "ore", "region": {"min_m": [0, 0, 0], "max_m": [1, 1, 0.5]}, "radius_m": 0.05}})
}

/// A pour of 10 mm spheres from a one-layer inlet (12 x 12 spheres) high
/// in the 1 m box: 144 spheres of 12.6 g per wave, 1.81 kg.
fn pour() -> Value {
    json!({"pour": {"material": "ore", "inlet": {"min_m": [0.2, 0.2, 0.9], "max_m": [0.5, 0.5, 0.926]},
        "radius_m": 0.01, "jitter": 0.2, "mass_kg": 5.0, "mass_rate_kg_s": 10.0}})
}

fn mesh(geometry: Value) -> Value {
    json!({"name": "m", "material": "steel", "geometry": geometry})
}

#[test]
fn good_minimal_scene_and_defaults() {
    let l = parse(&base()).unwrap();
    let s = &l.scene;
    assert_eq!(l.origin, "test.json");
    assert_eq!(l.source_hash.len(), 16);
    assert_eq!(l.source_hash, fnv1a64_hex(base().to_string().as_bytes()));
    assert_eq!(s.description, "");
    assert_eq!(s.gravity_m_s2, [0.0, 0.0, -9.81]);
    assert_eq!(s.rolling_model, RollingModel::ConstantTorque);
    assert_eq!(s.time.dt_s, None);
    assert_eq!(s.time.rayleigh_fraction, 0.15);
    assert_eq!(
        s.neighbour,
        NeighbourSpec {
            skin_fraction: 0.2,
            max_neighbours: 32
        }
    );
    assert_eq!(s.interactions[0].rolling_friction, 0.0);
    let ParticleGroupSpec::List { particles, .. } = &s.particles[0] else {
        panic!()
    };
    assert_eq!(particles[0].velocity_m_s, [0.0; 3]);
    assert_eq!(particles[0].angular_velocity_rad_s, [0.0; 3]);
    assert!(s.meshes.is_empty());
    // Helpers.
    assert_eq!(s.material_index("steel"), Some(1));
    assert_eq!(s.material_index("rock"), None);
    assert_eq!(s.interaction(1, 0).unwrap().static_friction, 0.4);
    assert_eq!(s.interaction(0, 1).unwrap().static_friction, 0.4);
    assert!(s.interaction(1, 1).is_none());
    assert!(s.interaction(0, 7).is_none());
    assert_eq!((s.min_radius(), s.max_radius()), (0.01, 0.01));
    let tr = std::f64::consts::PI * 0.01 * (3000.0f64 / 1e7).sqrt() / (0.1631 * 0.25 + 0.8766);
    assert!((s.rayleigh_time_s().unwrap() - tr).abs() < 1e-15);
    assert!((s.time_step_s().unwrap() - 0.15 * tr).abs() < 1e-15);
    assert!((s.skin_m() - 0.2 * 0.02).abs() < 1e-15);
    // Serialising and parsing again gives the same scene.
    let again = parse_scene(&serde_json::to_string(s).unwrap(), "again", Path::new(".")).unwrap();
    assert_eq!(&again.scene, s);
}

#[test]
fn mesh_and_lattice_defaults() {
    let mut v = base();
    edit(&mut v, "/particles/-", Some(lattice()));
    edit(
        &mut v,
        "/meshes",
        Some(json!([mesh(
            json!({"box": {"center_m": [0.5, 0.5, 0.5], "size_m": [1, 1, 1]}})
        )])),
    );
    let s = parse(&v).unwrap().scene;
    let ParticleGroupSpec::Lattice {
        radius_spread,
        count,
        seed,
        jitter,
        velocity_m_s,
        ..
    } = &s.particles[1]
    else {
        panic!()
    };
    assert_eq!(
        (*radius_spread, *count, *seed, *jitter, *velocity_m_s),
        (0.0, None, 1, 0.1, [0.0; 3])
    );
    assert_eq!(s.meshes[0].motion, MotionSpec::Fixed);
    assert_eq!(s.meshes[0].torque_reference_m, None);
    assert!(matches!(
        s.meshes[0].geometry,
        GeometrySpec::Box {
            open_top: false,
            ..
        }
    ));
    let stl: GeometrySpec = serde_json::from_value(json!({"stl": {"path": "a.stl"}})).unwrap();
    assert_eq!(
        stl,
        GeometrySpec::Stl {
            path: "a.stl".into(),
            scale: 1.0
        }
    );
    let lin: MotionSpec =
        serde_json::from_value(json!({"linear": {"velocity_m_s": [1, 0, 0]}})).unwrap();
    assert_eq!(
        lin,
        MotionSpec::Linear {
            velocity_m_s: [1.0, 0.0, 0.0],
            start_s: 0.0,
            end_s: None
        }
    );
    let epsd: RollingModel = serde_json::from_value(json!("epsd")).unwrap();
    assert_eq!(epsd, RollingModel::Epsd);
    // the engine's names (bench --rolling, messages) are the scene's
    for (name, engine) in crate::engine::RollingModel::NAMED {
        let model: RollingModel = serde_json::from_value(json!(name)).unwrap();
        assert_eq!(crate::setup::engine_rolling(model), engine, "{name}");
        assert_eq!(serde_json::to_value(model).unwrap(), json!(name));
        assert_eq!(engine.name(), name);
    }
}

#[test]
fn bad_scenes() {
    type Edit = (&'static str, Option<Value>);
    let cases: Vec<(Vec<Edit>, &str, &str)> = vec![
        // Parse errors: path from serde_path_to_error, message from serde.
        (
            vec![("/materials/0/colour", Some(json!("red")))],
            "$.materials[0].colour",
            "unknown field `colour`",
        ),
        (
            vec![("/time/duration_s", Some(json!("long")))],
            "$.time.duration_s",
            "invalid type: string",
        ),
        (
            vec![("/time/output_interval_s", None)],
            "$.time",
            "missing field `output_interval_s`",
        ),
        (vec![("/name", None)], "$", "missing field `name`"),
        (
            vec![("/rolling_model", Some(json!("viscous")))],
            "$.rolling_model",
            "unknown variant `viscous`",
        ),
        (
            vec![("/meshes", Some(json!([mesh(json!({"sphere": {"r": 1}}))])))],
            "$.meshes[0].geometry",
            "unknown variant `sphere`",
        ),
        (
            vec![("/particles/0/list/particles/0/radius", Some(json!(1)))],
            "$.particles[0].list.particles[0].radius",
            "unknown field `radius`",
        ),
        (
            vec![(
                "/meshes",
                Some(json!([mesh(
                    json!({"box": {"center_m": [0, 0, 0], "size_m": [1, 1, 1], "open": true}})
                )])),
            )],
            "$.meshes[0].geometry.box.open",
            "unknown field `open`",
        ),
        (
            vec![("/neighbour", Some(json!({"max_neighbours": -3})))],
            "$.neighbour.max_neighbours",
            "invalid value",
        ),
        // Names.
        (
            vec![("/name", Some(json!("  ")))],
            "$.name",
            "must not be empty",
        ),
        (
            vec![("/materials/1/name", Some(json!("ore")))],
            "$.materials[1].name",
            "already used by $.materials[0]",
        ),
        (
            vec![("/materials/0/name", Some(json!("")))],
            "$.materials[0].name",
            "must not be empty",
        ),
        (
            vec![("/materials", Some(json!([])))],
            "$.materials",
            "at least one material",
        ),
        // Materials.
        (
            vec![("/materials/1/poisson_ratio", Some(json!(0.5)))],
            "$.materials[1].poisson_ratio",
            "below 0.5 (0.5 is incompressible",
        ),
        (
            vec![("/materials/1/poisson_ratio", Some(json!(-1.0)))],
            "$.materials[1].poisson_ratio",
            "above -1",
        ),
        (
            vec![("/materials/0/density_kg_m3", Some(json!(0)))],
            "$.materials[0].density_kg_m3",
            "> 0",
        ),
        (
            vec![("/materials/0/shear_modulus_pa", Some(json!(-5)))],
            "$.materials[0].shear_modulus_pa",
            "> 0",
        ),
        // Interactions.
        (
            vec![("/interactions/0/restitution", Some(json!(0)))],
            "$.interactions[0].restitution",
            "(0, 1]",
        ),
        (
            vec![("/interactions/0/restitution", Some(json!(1.01)))],
            "$.interactions[0].restitution",
            "(0, 1]",
        ),
        (
            vec![("/interactions/1/static_friction", Some(json!(-0.1)))],
            "$.interactions[1].static_friction",
            ">= 0",
        ),
        (
            vec![("/interactions/1/rolling_friction", Some(json!(-0.1)))],
            "$.interactions[1].rolling_friction",
            ">= 0",
        ),
        (
            vec![("/interactions/0/materials/1", Some(json!("rock")))],
            "$.interactions[0].materials[1]",
            "unknown material 'rock'",
        ),
        (
            vec![(
                "/interactions/-",
                Some(
                    json!({"materials": ["steel", "ore"], "restitution": 0.5, "static_friction": 0.1}),
                ),
            )],
            "$.interactions[2].materials",
            "duplicate interaction",
        ),
        (
            vec![("/interactions/1", None)],
            "$.interactions",
            "no interaction for the materials 'ore' and 'steel'",
        ),
        (
            vec![("/interactions/0", None)],
            "$.interactions",
            "add an entry {\"materials\": [\"ore\", \"ore\"]",
        ),
        // Domain and time.
        (
            vec![("/domain/max_m/2", Some(json!(-1)))],
            "$.domain.max_m[2]",
            "greater than min_m",
        ),
        (
            vec![("/time/duration_s", Some(json!(0)))],
            "$.time.duration_s",
            "> 0",
        ),
        (
            vec![("/time/output_interval_s", Some(json!(2)))],
            "$.time.output_interval_s",
            "must not exceed duration_s",
        ),
        (vec![("/time/dt_s", Some(json!(0)))], "$.time.dt_s", "> 0"),
        (
            vec![("/time/rayleigh_fraction", Some(json!(1.5)))],
            "$.time.rayleigh_fraction",
            "(0, 1]",
        ),
        (
            vec![("/interactions/1/static_friction", Some(json!(1e300)))],
            "$.interactions[1].static_friction",
            "use at most 1000",
        ),
        (
            vec![("/interactions/0/rolling_friction", Some(json!(1000.5)))],
            "$.interactions[0].rolling_friction",
            "use at most 1000",
        ),
        // Walls.
        (
            vec![("/planes/0/normal", Some(json!([0, 0, 0])))],
            "$.planes[0].normal",
            "must not be zero",
        ),
        // a floor facing down: the whole 1 m domain lies behind it
        (
            vec![("/planes/0/normal", Some(json!([0, 0, -2])))],
            "$.planes[0].normal",
            "faces away from the whole domain: its normal [0.0, 0.0, -2.0] points out of it, and particles \
             meet a plane only on the side its normal points to; reverse the normal to [0.0, 0.0, 2.0]",
        ),
        // a back wall at the domain's far face, facing out of it
        (
            vec![(
                "/planes/-",
                Some(
                    json!({"name": "back", "point_m": [1, 0, 0], "normal": [1, 0, 0], "material": "steel"}),
                ),
            )],
            "$.planes[1].normal",
            "reverse the normal to [-1.0, 0.0, 0.0]",
        ),
        // particles behind a plane would pass through it
        (
            vec![(
                "/planes/-",
                Some(
                    json!({"name": "shelf", "point_m": [0, 0, 0.6], "normal": [0, 0, 1], "material": "steel"}),
                ),
            )],
            "$.particles[0].list.particles[0].position_m",
            "[0.5, 0.5, 0.5] m lies 0.1000 m behind plane 'shelf' ($.planes[1])",
        ),
        (
            vec![
                ("/particles", Some(json!([lattice()]))),
                (
                    "/planes/-",
                    Some(
                        json!({"name": "back", "point_m": [0.8, 0, 0], "normal": [-1, 0, 0], "material": "steel"}),
                    ),
                ),
            ],
            "$.particles[0].lattice.region",
            "lies 0.2000 m behind plane 'back' ($.planes[1])",
        ),
        // the floor through a point 101 domain sizes away along it
        (
            vec![("/planes/0/point_m", Some(json!([102, 0.5, 0])))],
            "$.planes[0].point_m",
            "lies 1.010e2 m outside the domain, more than 100 times its size",
        ),
        (
            vec![(
                "/meshes",
                Some(json!([mesh(
                    json!({"plate": {"center_m": [0.5, 0.5, 0], "size_m": [1e20, 1], "normal": [0, 0, 1]}})
                )])),
            )],
            "$.meshes[0].geometry",
            "outside the domain, more than 100 times its size",
        ),
        (
            vec![("/planes/0/material", Some(json!("glass")))],
            "$.planes[0].material",
            "unknown material 'glass'",
        ),
        (
            vec![(
                "/meshes",
                Some(
                    json!([{"name": "floor", "material": "steel", "geometry": {"plate": {"center_m": [0, 0, 0], "size_m": [1, 1], "normal": [0, 0, 1]}}}]),
                ),
            )],
            "$.meshes[0].name",
            "share one namespace",
        ),
        (
            vec![(
                "/meshes",
                Some(json!([mesh(json!({"stl": {"path": "bucket.stl"}}))])),
            )],
            "$.meshes[0].geometry.stl.path",
            "cannot read STL file '/nonexistent_scene_dir/bucket.stl'",
        ),
        (
            vec![(
                "/meshes",
                Some(json!([mesh(
                    json!({"stl": {"path": "bucket.stl", "scale": 0}})
                )])),
            )],
            "$.meshes[0].geometry.stl.scale",
            "> 0",
        ),
        (
            vec![(
                "/meshes",
                Some(json!([mesh(
                    json!({"box": {"center_m": [0, 0, 0], "size_m": [1, 0, 1]}})
                )])),
            )],
            "$.meshes[0].geometry.box.size_m[1]",
            "> 0",
        ),
        (
            vec![(
                "/meshes",
                Some(json!([mesh(
                    json!({"plate": {"center_m": [0, 0, 0], "size_m": [1, 1], "normal": [0, 0, 0]}})
                )])),
            )],
            "$.meshes[0].geometry.plate.normal",
            "must not be zero",
        ),
        (
            vec![(
                "/meshes",
                Some(json!([mesh(
                    json!({"triangles": {"vertices_m": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "indices": [[0, 1, 3]]}})
                )])),
            )],
            "$.meshes[0].geometry.triangles.indices[0][2]",
            "out of range",
        ),
        (
            vec![(
                "/meshes",
                Some(json!([{"name": "m", "material": "steel",
                    "geometry": {"box": {"center_m": [0, 0, 0], "size_m": [1, 1, 1]}},
                    "motion": {"linear": {"velocity_m_s": [1, 0, 0], "start_s": 0.5, "end_s": 0.5}}}])),
            )],
            "$.meshes[0].motion.linear.end_s",
            "greater than start_s",
        ),
        // Particles.
        (
            vec![("/particles", Some(json!([])))],
            "$.particles",
            "at least one particle group",
        ),
        (
            vec![("/particles/0/list/particles", Some(json!([])))],
            "$.particles",
            "no particles",
        ),
        (
            vec![("/particles/0/list/material", Some(json!("rock")))],
            "$.particles[0].list.material",
            "unknown material",
        ),
        (
            vec![("/particles/0/list/particles/0/radius_m", Some(json!(0)))],
            "$.particles[0].list.particles[0].radius_m",
            "> 0",
        ),
        (
            vec![(
                "/particles/0/list/particles/0/position_m/0",
                Some(json!(1.5)),
            )],
            "$.particles[0].list.particles[0].position_m[0]",
            "inside the domain",
        ),
        (
            vec![
                ("/particles/-", Some(lattice())),
                ("/particles/1/lattice/region/max_m/2", Some(json!(2))),
            ],
            "$.particles[1].lattice.region",
            "inside the domain",
        ),
        (
            vec![
                ("/particles/-", Some(lattice())),
                ("/particles/1/lattice/radius_m", Some(json!(0.3))),
            ],
            "$.particles[1].lattice.region",
            "too small for the radius",
        ),
        (
            vec![
                ("/particles/-", Some(lattice())),
                ("/particles/1/lattice/region/min_m/0", Some(json!(1))),
            ],
            "$.particles[1].lattice.region.max_m[0]",
            "greater than min_m",
        ),
        (
            vec![
                ("/particles/-", Some(lattice())),
                ("/particles/1/lattice/radius_spread", Some(json!(1))),
            ],
            "$.particles[1].lattice.radius_spread",
            "[0, 1)",
        ),
        (
            vec![
                ("/particles/-", Some(lattice())),
                ("/particles/1/lattice/jitter", Some(json!(0.6))),
            ],
            "$.particles[1].lattice.jitter",
            "[0, 0.5]",
        ),
        (
            vec![
                ("/particles/-", Some(lattice())),
                ("/particles/1/lattice/count", Some(json!(0))),
            ],
            "$.particles[1].lattice.count",
            "at least 1",
        ),
        (
            vec![
                ("/particles/-", Some(lattice())),
                ("/particles/1/lattice/material", Some(json!("steel"))),
            ],
            "$.interactions",
            "'steel' and 'steel'",
        ),
        // Pour.
        (
            vec![
                ("/particles/-", Some(pour())),
                ("/particles/1/pour/count", Some(json!(100))),
            ],
            "$.particles[1].pour",
            "exactly one of `count`",
        ),
        (
            vec![
                ("/particles/-", Some(pour())),
                ("/particles/1/pour/mass_kg", None),
            ],
            "$.particles[1].pour",
            "exactly one of `count`",
        ),
        (
            vec![
                ("/particles/-", Some(pour())),
                ("/particles/1/pour/mass_kg", Some(json!(-1))),
            ],
            "$.particles[1].pour.mass_kg",
            "> 0",
        ),
        (
            vec![
                ("/particles/-", Some(pour())),
                ("/particles/1/pour/mass_rate_kg_s", Some(json!(0))),
            ],
            "$.particles[1].pour.mass_rate_kg_s",
            "> 0",
        ),
        (
            // a 1.81 kg wave every 0.018 s; falling 26 mm from rest takes 0.073 s
            vec![
                ("/particles/-", Some(pour())),
                ("/particles/1/pour/mass_rate_kg_s", Some(json!(100))),
            ],
            "$.particles[1].pour.mass_rate_kg_s",
            "would overlap",
        ),
        (
            vec![
                ("/particles/-", Some(pour())),
                ("/gravity_m_s2", Some(json!([0, 0, 0]))),
            ],
            "$.particles[1].pour.mass_rate_kg_s",
            "never leave the inlet",
        ),
        (
            vec![
                ("/particles/-", Some(pour())),
                ("/particles/1/pour/inlet/max_m/2", Some(json!(1.1))),
            ],
            "$.particles[1].pour.inlet",
            "inside the domain",
        ),
        (
            vec![
                ("/particles/-", Some(pour())),
                ("/particles/1/pour/inlet/max_m/2", Some(json!(0.91))),
            ],
            "$.particles[1].pour.inlet",
            "too small for the radius",
        ),
        (
            vec![
                ("/particles/-", Some(pour())),
                ("/particles/1/pour/start_s", Some(json!(-1))),
            ],
            "$.particles[1].pour.start_s",
            ">= 0",
        ),
        (
            vec![
                ("/particles/-", Some(pour())),
                ("/particles/1/pour/rate", Some(json!(1))),
            ],
            "$.particles[1].pour.rate",
            "unknown field `rate`",
        ),
        (
            vec![
                ("/particles/-", Some(lattice())),
                ("/particles/1/lattice/mass_kg", Some(json!(0))),
            ],
            "$.particles[1].lattice.mass_kg",
            "> 0",
        ),
        // Clumps.
        (
            vec![
                ("/particles/-", Some(lattice())),
                (
                    "/particles/1/lattice/clump",
                    Some(json!({"library": "cube"})),
                ),
            ],
            "$.particles[1].lattice.clump.library",
            "unknown clump shape 'cube'",
        ),
        (
            vec![
                ("/particles/-", Some(lattice())),
                ("/particles/1/lattice/clump", Some(json!({}))),
            ],
            "$.particles[1].lattice.clump",
            "exactly one of `library`",
        ),
        (
            vec![
                ("/particles/-", Some(lattice())),
                (
                    "/particles/1/lattice/clump",
                    Some(json!({"library": "pair", "resolution": 2})),
                ),
            ],
            "$.particles[1].lattice.clump.resolution",
            "[8, 4096]",
        ),
        (
            vec![
                ("/particles/-", Some(lattice())),
                (
                    "/particles/1/lattice/clump",
                    Some(json!({"spheres": [{"offset_m": [0, 0, 0], "radius_m": -1}]})),
                ),
            ],
            "$.particles[1].lattice.clump.spheres",
            "radius",
        ),
        (
            vec![
                ("/particles/-", Some(pour())),
                (
                    "/particles/1/pour/clump",
                    Some(json!({"library": "pair", "size": 2})),
                ),
            ],
            "$.particles[1].pour.clump.size",
            "unknown field `size`",
        ),
        // Neighbour list.
        (
            vec![("/neighbour", Some(json!({"skin_fraction": 0})))],
            "$.neighbour.skin_fraction",
            "(0, 2]",
        ),
        (
            vec![("/neighbour", Some(json!({"skin_fraction": 2.5})))],
            "$.neighbour.skin_fraction",
            "(0, 2]",
        ),
        (
            vec![("/neighbour", Some(json!({"max_neighbours": 3})))],
            "$.neighbour.max_neighbours",
            "[4, 128]",
        ),
        (
            vec![("/neighbour", Some(json!({"max_neighbours": 129})))],
            "$.neighbour.max_neighbours",
            "[4, 128]",
        ),
    ];
    assert!(cases.len() >= 15);
    let mut failures = Vec::new();
    for (edits, path, fragment) in cases {
        let mut v = base();
        for (pointer, value) in edits.iter().cloned() {
            edit(&mut v, pointer, value);
        }
        match parse(&v) {
            Ok(_) => failures.push(format!("accepted a bad scene ({edits:?})")),
            Err(e) => {
                let shown = e.to_string();
                if e.path != path
                    || !e.message.contains(fragment)
                    || e.origin != "test.json"
                    || !shown.starts_with(&format!("test.json: {path}: "))
                {
                    failures.push(format!(
                        "{edits:?}: expected {path} / '{fragment}', got: {shown}"
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A pour comes in waves of one inlet lattice each, released when the mass
/// before them has been poured at the set rate, and stops at the mass.
#[test]
fn pour_waves_follow_the_mass_rate() {
    let mut v = base();
    edit(&mut v, "/particles/-", Some(pour()));
    let loaded = parse(&v).unwrap();
    let ps = loaded.generate_particles().unwrap();
    assert_eq!(
        ps[0].release_s, 0.0,
        "the listed particle is there from the start"
    );
    let poured = &ps[1..];
    let rho = 3000.0;
    let mass = |p: &ParticleInit| 4.0 / 3.0 * std::f64::consts::PI * p.radius.powi(3) * rho;
    let total: f64 = poured.iter().map(mass).sum();
    let last = mass(poured.last().unwrap());
    assert!(
        total >= 5.0 && total - last < 5.0,
        "stops at the sphere that reaches 5 kg: {total}"
    );
    // 12 x 12 sites per wave: d = 2 r (1 + jitter) = 0.024, floor(0.3 / 0.024) = 12
    let mut before = 0.0;
    for (w, wave) in poured.chunks(144).enumerate() {
        for p in wave {
            assert!(
                (p.release_s - before / 10.0).abs() < 1e-12,
                "wave {w}: {}",
                p.release_s
            );
            assert!(p.position[2] > 0.9 && p.position[2] < 0.926);
        }
        before += wave.iter().map(mass).sum::<f64>();
    }
    assert_eq!(poured.len().div_ceil(144), 3);
    // no two spheres of a wave overlap
    for wave in poured.chunks(144) {
        for (i, a) in wave.iter().enumerate() {
            for b in &wave[i + 1..] {
                let d: f64 = (0..3)
                    .map(|k| (a.position[k] - b.position[k]).powi(2))
                    .sum::<f64>();
                assert!(d.sqrt() >= a.radius + b.radius - 1e-12);
            }
        }
    }
    // by count: exactly that many
    edit(&mut v, "/particles/1/pour/mass_kg", None);
    edit(&mut v, "/particles/1/pour/count", Some(json!(200)));
    let ps = parse(&v).unwrap().generate_particles().unwrap();
    assert_eq!(ps.len(), 201);
    assert_eq!(ps.iter().filter(|p| p.release_s > 0.0).count(), 200 - 144);
}

/// A lattice of clumps: one clump per site at a random orientation, spaced
/// by its bounding sphere; components consecutive, masses and moments of the
/// union scaled to the drawn equivalent radius.
#[test]
fn clump_lattices_place_whole_clumps() {
    let mut v = base();
    edit(&mut v, "/particles/-", Some(lattice()));
    edit(
        &mut v,
        "/particles/1/lattice/clump",
        Some(json!({"library": "tetra", "resolution": 64})),
    );
    edit(&mut v, "/particles/1/lattice/count", Some(json!(20)));
    edit(
        &mut v,
        "/particles/1/lattice/radius_spread",
        Some(json!(0.1)),
    );
    let g = parse(&v).unwrap().generate().unwrap();
    assert_eq!(g.clumps.len(), 20);
    assert_eq!(g.particles.len(), 1 + 4 * 20);
    let tetra =
        crate::clump::ClumpBody::from_template(&crate::clump::library("tetra").unwrap(), 64)
            .unwrap();
    for (c, clump) in g.clumps.iter().enumerate() {
        assert_eq!(clump.first, 1 + 4 * c);
        let q = glam::DQuat::from_array(clump.orientation_xyzw);
        assert!((q.length() - 1.0).abs() < 1e-12);
        // the drawn equivalent radius r: mass = rho V r^3, V the unit shape's
        // integrated volume (4/3 pi up to the integration's accuracy)
        let volume = tetra.mass_properties.volume_m3;
        assert!((volume / (4.0 / 3.0 * std::f64::consts::PI) - 1.0).abs() < 0.01);
        let r = (clump.mass_kg / (3000.0 * volume)).cbrt();
        assert!((0.045 - 1e-9..=0.055 + 1e-9).contains(&r), "r {r}");
        for k in 0..4 {
            let p = &g.particles[clump.first + k];
            assert_eq!(p.clump, Some(c as u32));
            let offset = glam::DVec3::from_array(clump.offsets_body_m[k]);
            let world = glam::DVec3::from_array(clump.position) + q * offset;
            assert!((world - glam::DVec3::from_array(p.position)).length() < 1e-12);
            assert!((p.radius - r * tetra.component_radii_m[k]).abs() < 1e-12);
        }
        let moments = tetra.mass_properties.principal_moments_m5 * (3000.0 * r.powi(5));
        assert!(
            (glam::DVec3::from_array(clump.principal_moments_kg_m2) - moments).length()
                < 1e-9 * moments.length()
        );
    }
    // random orientations: not all the same
    assert_ne!(g.clumps[0].orientation_xyzw, g.clumps[1].orientation_xyzw);
    // no two components of different clumps overlap at the start
    for a in 1..g.particles.len() {
        for b in a + 1..g.particles.len() {
            let (pa, pb) = (&g.particles[a], &g.particles[b]);
            if pa.clump == pb.clump {
                continue;
            }
            let d: f64 = (0..3)
                .map(|k| (pa.position[k] - pb.position[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(d >= pa.radius + pb.radius - 1e-12, "{a} {b}");
        }
    }
}

/// A lattice's mass_kg stops the filling at the sphere that reaches it.
#[test]
fn a_lattice_mass_caps_the_fill() {
    let mut v = base();
    edit(&mut v, "/particles/-", Some(lattice()));
    // 0.05 m spheres of 3000 kg/m3: 1.5708 kg each; 10 kg -> 7 spheres
    edit(&mut v, "/particles/1/lattice/mass_kg", Some(json!(10.0)));
    let ps = parse(&v).unwrap().generate_particles().unwrap();
    assert_eq!(ps.len(), 1 + 7);
    // with a count below it, the count wins
    edit(&mut v, "/particles/1/lattice/count", Some(json!(3)));
    assert_eq!(
        parse(&v).unwrap().generate_particles().unwrap().len(),
        1 + 3
    );
}

#[test]
fn syntax_errors() {
    let e = parse_scene("{\"name\": \"x\",", "s.json", Path::new(".")).unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Parse);
    assert!(
        e.message.contains("ends too early at line 1 column 13"),
        "{e}"
    );
    let text = format!("{} 3", base());
    let e = parse_scene(&text, "s.json", Path::new(".")).unwrap_err();
    assert_eq!(e.path, "$");
    assert!(e.message.contains("trailing characters"), "{e}");
    let e = parse_scene("{\"name\": 1e999}", "s.json", Path::new(".")).unwrap_err();
    assert!(e.message.contains("line 1"), "{e}");
}

/// Valid JSON of the wrong shape (serde stops with a syntax error) is
/// described by its shape at its JSON path, not called invalid JSON.
#[test]
fn wrong_shapes_are_not_called_invalid_json() {
    let mut v = base();
    edit(&mut v, "/domain/max_m/-", Some(json!(1)));
    let e = parse(&v).unwrap_err();
    assert_eq!(
        (e.kind, e.path.as_str()),
        (SceneErrorKind::Parse, "$.domain.max_m")
    );
    assert!(
        e.message.contains("more elements than expected (4 given)"),
        "{e}"
    );
    assert!(e.message.contains("[x, y, z]"), "{e}");
    assert!(!e.message.contains("not valid JSON"), "{e}");

    let mut v = base();
    edit(&mut v, "/interactions/0/materials/-", Some(json!("ore")));
    let e = parse(&v).unwrap_err();
    assert_eq!(e.path, "$.interactions[0].materials");
    assert!(e.message.contains("a pair [a, b]"), "{e}");

    let mut v = base();
    edit(
        &mut v,
        "/particles/0/lattice",
        lattice().get("lattice").cloned(),
    );
    let e = parse(&v).unwrap_err();
    assert_eq!(e.path, "$.particles[0]");
    assert!(e.message.contains("2 keys (lattice, list)"), "{e}");
    assert!(
        e.message.contains("exactly one of lattice, list, pour"),
        "{e}"
    );
    assert!(!e.message.contains("not valid JSON"), "{e}");

    let mut v = base();
    edit(&mut v, "/particles/0", Some(json!({})));
    let e = parse(&v).unwrap_err();
    assert!(e.message.contains("an empty object"), "{e}");

    let mut v = base();
    edit(&mut v, "/meshes", Some(json!([mesh(json!({}))])));
    let e = parse(&v).unwrap_err();
    assert_eq!(e.path, "$.meshes[0].geometry");
    assert!(e.message.contains("box, plate, stl, triangles"), "{e}");

    // text that is not JSON still says so
    let text = v.to_string().replacen("[0,0,0]", "[0 0 0]", 1);
    assert_ne!(text, v.to_string());
    let e = parse_scene(&text, "s.json", Path::new(".")).unwrap_err();
    assert!(e.message.contains("not valid JSON"), "{e}");
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("scoop_scene_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn load_scene_files() {
    let dir = temp_dir("load");
    // Missing file: error names it.
    let missing = dir.join("nope.json");
    let e = load_scene(&missing).unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Io);
    assert!(
        e.to_string().contains(&missing.display().to_string()),
        "{e}"
    );
    assert!(std::error::Error::source(&e).is_some());
    // STL paths resolve against the scene file's folder.
    let cube = build_mesh(
        &GeometrySpec::Box {
            center_m: [0.5; 3],
            size_m: [1.0; 3],
            open_top: true,
        },
        Path::new("."),
        "$",
    )
    .unwrap();
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::write(
        dir.join("meshes/tub.stl"),
        write_stl_ascii("tub", &cube.vertices, &cube.triangles),
    )
    .unwrap();
    let mut v = base();
    edit(
        &mut v,
        "/meshes",
        Some(json!([mesh(
            json!({"stl": {"path": "meshes/tub.stl", "scale": 0.5}})
        )])),
    );
    std::fs::write(dir.join("scene.json"), v.to_string()).unwrap();
    let l = load_scene(&dir.join("scene.json")).unwrap();
    assert_eq!(l.base_dir, dir);
    let meshes = l.build_meshes().unwrap();
    assert_eq!(meshes[0].triangles.len(), 10);
    assert_eq!(meshes[0].vertices.len(), 8);
    assert_eq!(meshes[0].bounds().unwrap(), ([0.0; 3], [0.5; 3]));
    assert_eq!(l.generate_particles().unwrap().len(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bed_scene() {
    let path = Path::new(file!())
        .parent()
        .unwrap()
        .join("../../scenes/bed.json");
    let l = load_scene(&path).unwrap();
    let s = &l.scene;
    assert_eq!(s.material_index("ore"), Some(0));
    assert_eq!(s.rolling_model, RollingModel::ConstantTorque);
    assert_eq!(s.time.dt_s, None);
    let meshes = l.build_meshes().unwrap();
    assert_eq!(meshes[0].triangles.len(), 10);
    assert_eq!(
        meshes[0].bounds().unwrap(),
        (s.domain.min_m, s.domain.max_m)
    );
    let ps = l.generate_particles().unwrap();
    // count = 8000 is a cap; the region holds 16 x 16 x 21 sites (as bed.json's description says).
    assert_eq!(ps.len(), 5376);
    for p in &ps {
        assert!(p.radius >= 0.003 * 0.95 && p.radius <= 0.003 * 1.05);
        for a in 0..3 {
            assert!(p.position[a] - p.radius > s.domain.min_m[a]);
            assert!(p.position[a] + p.radius < s.domain.max_m[a]);
        }
    }
    let dt = s.time_step_s().unwrap();
    assert!(dt > 1e-6 && dt < 1e-4, "{dt}");
}

#[test]
fn docs_examples_parse() {
    let root = Path::new(file!()).parent().unwrap().join("../..");
    let md = std::fs::read_to_string(root.join("docs/scenes.md")).unwrap();
    let blocks: Vec<&str> = md
        .split("```json\n")
        .skip(1)
        .map(|b| b.split("```").next().unwrap())
        .collect();
    assert_eq!(blocks.len(), 2);
    let dir = root.join("scenes");
    let scenes: Vec<Scene> = blocks
        .iter()
        .map(|b| parse_scene(b, "docs/scenes.md", &dir).unwrap().scene)
        .collect();
    // The first example is scenes/bed.json.
    assert_eq!(scenes[0], load_scene(&dir.join("bed.json")).unwrap().scene);
    let ps = generate_particles(&scenes[1]).unwrap();
    assert_eq!(ps.len(), 13 * 8 * 5 + 1);
    let meshes: Vec<TriMesh> = scenes[1]
        .meshes
        .iter()
        .map(|m| build_mesh(&m.geometry, &dir, "$").unwrap())
        .collect();
    assert_eq!(meshes.iter().map(|m| m.triangles.len()).sum::<usize>(), 4);
}

#[test]
fn an_output_interval_below_the_time_step_is_refused() {
    let mut v = base();
    edit(&mut v, "/time/dt_s", Some(json!(1e-4)));
    edit(&mut v, "/time/output_interval_s", Some(json!(1e-5)));
    let e = parse(&v).unwrap_err();
    assert_eq!(e.path, "$.time.output_interval_s", "{e}");
    assert!(
        e.message
            .contains("below the time step (1.0000e-4 s, $.time.dt_s)"),
        "{e}"
    );
    edit(&mut v, "/time/output_interval_s", Some(json!(1e-4)));
    parse(&v).unwrap();
    // the step from the Rayleigh time is checked too
    edit(&mut v, "/time/dt_s", None);
    edit(&mut v, "/time/output_interval_s", Some(json!(1e-9)));
    let e = parse(&v).unwrap_err();
    assert_eq!(e.path, "$.time.output_interval_s", "{e}");
    assert!(e.message.contains("from $.time.rayleigh_fraction"), "{e}");
}

#[test]
fn a_syntax_error_is_reported_at_its_line_not_as_a_field() {
    let text = "{\"name\": \"x\",\n \"materials\": [],\n}";
    let e = parse_scene(text, "t.json", Path::new(".")).unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Parse);
    assert!(
        e.to_string().contains("trailing comma at line 3 column 1"),
        "{e}"
    );
}

#[test]
fn huge_numbers_are_shown_in_exponent_form() {
    assert_eq!(show_number(1e300), "1e300");
    assert_eq!(show_number(-2.5e-9), "-2.5e-9");
    assert_eq!(show_number(0.05), "0.05");
    assert_eq!(show_number(0.0), "0");
    let mut v = base();
    edit(&mut v, "/time/duration_s", Some(json!(1e300)));
    let loaded = parse(&v).unwrap();
    let e = crate::setup::prepare(&loaded)
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("1e300 s at a time step"), "{e}");
    assert!(e.len() < 400, "{e}");
}

/// `domain.periodic` is read, left out of a scene written back when no axis
/// is periodic (so files without it are as before), and refused before any
/// work where the engine could not honour it: a period under three grid
/// cells, a plane across a periodic axis, clumps.
#[test]
fn periodic_domains_are_read_and_refused_by_field() {
    let mut v = base();
    edit(&mut v, "/domain/periodic", Some(json!([true, true, false])));
    // the floor's normal is along z: allowed
    let s = parse(&v).unwrap().scene;
    assert_eq!(s.domain.periodic, [true, true, false]);
    assert!(s.domain.is_periodic());
    let text = serde_json::to_string(&s).unwrap();
    assert!(text.contains("\"periodic\":[true,true,false]"));
    let plain = parse(&base()).unwrap().scene;
    assert!(!serde_json::to_string(&plain).unwrap().contains("periodic"));

    let refused = |v: &Value, path: &str, says: &str| {
        let e = parse(v).unwrap_err().to_string();
        assert!(e.contains(path) && e.contains(says), "{e}");
    };
    // 10 mm spheres, skin 0.2 of 20 mm: cells of 24 mm, 72 mm a period at least
    let mut short = base();
    edit(
        &mut short,
        "/domain/periodic",
        Some(json!([false, true, false])),
    );
    edit(&mut short, "/domain/max_m", Some(json!([1, 0.07, 1])));
    edit(
        &mut short,
        "/particles/0/list/particles/0/position_m",
        Some(json!([0.5, 0.03, 0.5])),
    );
    refused(&short, "$.domain.periodic[1]", "three cells");
    let mut tilted = base();
    edit(
        &mut tilted,
        "/domain/periodic",
        Some(json!([true, false, false])),
    );
    edit(&mut tilted, "/planes/0/normal", Some(json!([0.1, 0, 1])));
    refused(&tilted, "$.planes[0].normal", "periodic axis");
    let mut clumps = base();
    edit(
        &mut clumps,
        "/domain/periodic",
        Some(json!([true, false, false])),
    );
    let mut group = lattice();
    edit(
        &mut group,
        "/lattice/clump",
        Some(json!({"library": "pair"})),
    );
    edit(&mut clumps, "/particles/-", Some(group));
    refused(&clumps, "$.particles[1].clump", "spheres only");
}

/// A lattice kept below a slope: every sphere kept lies under the slope
/// and the top, the sites above are dropped (not moved), the rest are the
/// same spheres as the whole lattice's; bad clips are named by field.
#[test]
fn a_lattice_kept_below_a_slope() {
    let mut whole = base();
    edit(&mut whole, "/particles/-", Some(lattice()));
    let mut clipped = whole.clone();
    edit(
        &mut clipped,
        "/particles/1/lattice/below_slope",
        Some(json!({"toe_x_m": 0.2, "angle_deg": 45.0, "top_z_m": 0.3})),
    );
    let all = parse(&whole).unwrap().generate_particles().unwrap();
    let kept = parse(&clipped).unwrap().generate_particles().unwrap();
    assert!(
        kept.len() < all.len() && kept.len() > 1,
        "{} of {}",
        kept.len(),
        all.len()
    );
    for p in &kept[1..] {
        let [x, _, z] = p.position;
        assert!(
            z <= x - 0.2 + 1e-12 && z <= 0.3,
            "{:?} above the slope",
            p.position
        );
        assert!(
            all.iter()
                .any(|q| q.position == p.position && q.radius == p.radius)
        );
    }
    let above = all[1..]
        .iter()
        .filter(|p| p.position[2] <= p.position[0] - 0.2 && p.position[2] <= 0.3)
        .count();
    assert_eq!(kept.len() - 1, above);
    for (field, value, says) in [
        ("angle_deg", json!(0.0), "(0, 90]"),
        ("angle_deg", json!(120.0), "(0, 90]"),
        ("top_z_m", json!("high"), "invalid type"),
    ] {
        let mut bad = clipped.clone();
        edit(
            &mut bad,
            &format!("/particles/1/lattice/below_slope/{field}"),
            Some(value),
        );
        let e = parse(&bad).unwrap_err().to_string();
        assert!(
            e.contains(&format!("$.particles[1].lattice.below_slope.{field}")) || e.contains(says),
            "{e}"
        );
    }
}
