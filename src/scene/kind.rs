//! What kind of file a JSON document is (a plain scene, a scoop scene, a
//! sweep), from its top-level keys, so that a file given where another kind
//! is expected is named for what it is rather than by its first unknown field.

use super::SceneError;
use serde_json::Value;

/// The three kinds of JSON file Scoop reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A plain scene (docs/scenes.md): `materials`, `domain`, `particles`, ...
    Scene,
    /// A scoop scene (docs/scoop.md): a `trajectory` and the `pile` it scoops.
    Scoop,
    /// A sweep file (docs/sweeps.md): `runs` and/or `vary`.
    Sweep,
}

/// Top-level keys only a plain scene has.
const SCENE_KEYS: [&str; 9] = [
    "materials",
    "interactions",
    "domain",
    "time",
    "planes",
    "meshes",
    "particles",
    "gravity_m_s2",
    "rolling_model",
];

impl FileKind {
    /// The kind of `json` by its top-level keys, or `None` when they do not say.
    pub fn of(json: &Value) -> Option<Self> {
        let o = json.as_object()?;
        if o.contains_key("trajectory") {
            Some(Self::Scoop)
        } else if o.contains_key("vary") || o.contains_key("runs") {
            Some(Self::Sweep)
        } else if SCENE_KEYS.iter().any(|k| o.contains_key(*k)) {
            Some(Self::Scene)
        } else {
            None
        }
    }

    /// "a plain scene", "a scoop scene", "a sweep file".
    pub fn name(self) -> &'static str {
        match self {
            Self::Scene => "a plain scene",
            Self::Scoop => "a scoop scene",
            Self::Sweep => "a sweep file",
        }
    }

    /// The file's documentation.
    pub fn doc(self) -> &'static str {
        match self {
            Self::Scene => "docs/scenes.md",
            Self::Scoop => "docs/scoop.md",
            Self::Sweep => "docs/sweeps.md",
        }
    }
}

/// What is wrong when `json` (the text of `origin`) is of another kind than
/// `wanted`: "is a sweep file (...), not a plain scene: run it with ...", to
/// follow the file's name; `None` when it is of that kind or its kind is
/// unclear (the parser's own error then says what is wrong).
pub fn wrong_kind(json: &str, origin: &str, wanted: FileKind) -> Option<String> {
    let value: Value = serde_json::from_str(json).ok()?;
    let found = FileKind::of(&value)?;
    if found == wanted {
        return None;
    }
    let file = origin;
    let (why, what_to_do) = match found {
        FileKind::Sweep => (
            "it has `vary` or `runs`",
            format!("run it with `scoop sweep {file} --out DIR` (docs/sweeps.md)"),
        ),
        FileKind::Scoop => (
            "it has a `trajectory`",
            format!(
                "run it with `scoop run {file} --out DIR` or check it with `scoop check {file}` \
                 (docs/scoop.md){}",
                match (wanted, value.pointer("/pile/scene").and_then(Value::as_str)) {
                    (FileKind::Scene, Some(pile)) =>
                        format!("; its pile is the plain scene its `pile.scene` names, '{pile}'"),
                    _ => String::new(),
                }
            ),
        ),
        FileKind::Scene => (
            "it has no `trajectory`",
            format!(
                "run it with `scoop run {file} --out DIR` or form its pile with `scoop pile {file} \
                 --out DIR` (docs/scenes.md); {}",
                match wanted {
                    FileKind::Sweep => {
                        "a sweep's runs are scoop scenes, each naming a plain scene as its `pile.scene` (docs/sweeps.md)"
                    }
                    _ => "a scoop scene names it as its `pile.scene` (docs/scoop.md)",
                }
            ),
        ),
    };
    Some(format!(
        "is {} ({why}), not {}: {what_to_do}",
        found.name(),
        wanted.name()
    ))
}

/// [`wrong_kind`] as the parse error of the whole document `origin`.
pub(crate) fn wrong_kind_error(json: &str, origin: &str, wanted: FileKind) -> Option<SceneError> {
    wrong_kind(json, origin, wanted)
        .map(|m| SceneError::parse("$", format!("this file {m}")).with_origin(origin))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn the_kind_comes_from_the_top_level_keys() {
        let of = |v: Value| FileKind::of(&v);
        assert_eq!(of(json!({"name": "x", "vary": []})), Some(FileKind::Sweep));
        assert_eq!(of(json!({"name": "x", "runs": []})), Some(FileKind::Sweep));
        assert_eq!(
            of(json!({"name": "x", "pile": {}, "trajectory": {}})),
            Some(FileKind::Scoop)
        );
        assert_eq!(
            of(json!({"name": "x", "materials": [], "particles": []})),
            Some(FileKind::Scene)
        );
        assert_eq!(of(json!({"name": "x"})), None);
        assert_eq!(of(json!([1, 2])), None);
    }

    #[test]
    fn a_file_of_another_kind_is_named_with_the_command_for_it() {
        let sweep = r#"{"name": "d", "vary": []}"#;
        let e = wrong_kind_error(sweep, "d.json", FileKind::Scene)
            .unwrap()
            .to_string();
        assert!(e.contains("d.json: $: this file is a sweep file"), "{e}");
        assert!(e.contains("`scoop sweep d.json --out DIR`"), "{e}");
        assert!(e.contains("docs/sweeps.md"), "{e}");
        assert!(wrong_kind(sweep, "d.json", FileKind::Sweep).is_none());

        let scoop = r#"{"name": "s", "pile": {"scene": "pile.json"}, "trajectory": {}}"#;
        let e = wrong_kind(scoop, "s.json", FileKind::Scene).unwrap();
        assert!(e.starts_with("is a scoop scene"), "{e}");
        assert!(e.contains("`scoop run s.json --out DIR`"), "{e}");
        assert!(e.contains("'pile.json'"), "{e}");

        let scene = r#"{"name": "p", "materials": [], "gravity_m_s2": [0, 0, -9.81]}"#;
        let e = wrong_kind(scene, "p.json", FileKind::Scoop).unwrap();
        assert!(e.starts_with("is a plain scene"), "{e}");
        assert!(e.contains("not a scoop scene"), "{e}");
        let e = wrong_kind(scene, "p.json", FileKind::Sweep).unwrap();
        assert!(e.contains("a sweep's runs are scoop scenes"), "{e}");

        assert!(wrong_kind("{bad", "x.json", FileKind::Scene).is_none());
        assert!(wrong_kind(r#"{"name": "x"}"#, "x.json", FileKind::Scene).is_none());
    }
}
