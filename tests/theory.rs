//! `scoop theory`'s outputs: the keys the Theory issue asks for, and scene
//! parameters checked with the JSON path of a bad field.

#[test]
fn theory_json_has_the_promised_keys_and_the_papers_shape() {
    let dir = std::env::temp_dir().join(format!("scoop_theory_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = scoop::theory::TheoryParams::default();
    let record = scoop::theory::record::write_theory(&p, &dir).unwrap();
    assert!((record.l_opt_mm - 29.5).abs() < 0.1, "{}", record.l_opt_mm);
    // the typed reader reads every field the file holds, as a JSON parser does
    let back: scoop::theory::record::TheoryRecord =
        scoop::output::read_record(&dir.join("theory.json")).unwrap();
    let text = std::fs::read_to_string(dir.join("theory.json")).unwrap();
    assert_eq!(
        serde_json::to_value(&back).unwrap(),
        serde_json::from_str::<serde_json::Value>(&text).unwrap()
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("theory.json")).unwrap()).unwrap();
    for key in ["omega_deg", "stationary_points_mm", "l_opt_mm", "table"] {
        assert!(json.get(key).is_some(), "theory.json lacks {key}");
    }
    let points = json["stationary_points_mm"].as_array().unwrap();
    // energy falls then rises: a minimum before a maximum, near the paper's 28.1 and 115.0 mm
    assert_eq!(points[0]["kind"], "min");
    assert!((points[0]["l_mm"].as_f64().unwrap() - 28.1).abs() < 2.0);
    assert_eq!(points[1]["kind"], "max");
    assert!((points[1]["l_mm"].as_f64().unwrap() - 115.0).abs() < 2.0);
    assert!(json["table"].as_array().unwrap().len() >= 20);
    let png = image::open(dir.join("theory.png")).expect("theory.png");
    assert!(png.width() >= 200 && png.height() >= 150);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_theory_field_in_a_scene_is_named() {
    let bad = serde_json::json!({"beta_deg": "steep"});
    let err = scoop::theory::record::params_from_scene(Some(&bad), "s.json")
        .unwrap_err()
        .to_string();
    assert!(err.contains("$.theory.beta_deg"), "{err}");
    let unknown = serde_json::json!({"colour": 1});
    let err = scoop::theory::record::params_from_scene(Some(&unknown), "s.json")
        .unwrap_err()
        .to_string();
    assert!(err.contains("colour"), "{err}");
}
