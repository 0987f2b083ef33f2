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

/// The text of a Scoop JSON file as a whole, before any field is read: a
/// JSON object, or a parse error at `$` saying what is wrong and where.
/// The typed parsers read field by field and would stop at the first field
/// of another kind of file (a scoop scene read as a plain scene) before
/// they reach a syntax error further on; this names the syntax error
/// itself, at its line and column.
pub(crate) fn check_json_document(
    json: &str,
    origin: &str,
    kind: FileKind,
) -> Result<(), SceneError> {
    let fail = |m: String| Err(SceneError::parse("$", m).with_origin(origin));
    if json.starts_with('\u{feff}') {
        return fail(
            "the file starts with a UTF-8 byte order mark (U+FEFF), which JSON does not allow; \
             save it as UTF-8 without a byte order mark"
                .into(),
        );
    }
    match serde_json::from_str::<Value>(json) {
        Ok(Value::Object(_)) => Ok(()),
        Ok(v) => fail(format!(
            "the file holds a JSON {}, not an object: {} is a JSON object {{\"name\": ..., ...}} \
             (see {})",
            match v {
                Value::Array(_) => "array",
                Value::String(_) => "string",
                Value::Number(_) => "number",
                Value::Bool(_) => "boolean",
                _ => "null",
            },
            kind.name(),
            kind.doc()
        )),
        Err(e) => fail(syntax_message(&e)),
    }
}

/// What a syntax error of serde_json means, with its line and column.
fn syntax_message(e: &serde_json::Error) -> String {
    let at = format!("line {} column {}", e.line(), e.column());
    let text = e.to_string();
    if e.classify() == serde_json::error::Category::Eof {
        format!("the JSON ends too early at {at} (an unclosed bracket, brace or string?)")
    } else if text.starts_with("recursion limit exceeded") {
        format!(
            "the JSON nests deeper than 128 levels at {at}; no Scoop file nests so deep (a \
             bracket opened again and again?)"
        )
    } else if text.starts_with("number out of range") {
        format!(
            "a number at {at} is beyond the range of a 64-bit float (about 1.8e308); write a \
             finite number"
        )
    } else {
        let what = text.split(" at line ").next().unwrap_or(&text);
        format!("the file is not valid JSON: {what} at {at}")
    }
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

    #[test]
    fn a_syntax_error_is_named_at_its_line_and_column_before_any_field() {
        let msg = |json: &str| {
            check_json_document(json, "s.json", FileKind::Scoop)
                .unwrap_err()
                .to_string()
        };
        // a scoop scene's first field would be unknown to a plain scene: the
        // syntax error further on is what is reported
        let e = msg("{\"pile\": {\"scene\": \"p.json\"},\n \"trajectory\": {},\n}");
        assert!(
            e.starts_with(
                "s.json: $: the file is not valid JSON: trailing comma at line 3 column 1"
            ),
            "{e}"
        );
        let e = msg("{\"a\": 1\n \"b\": 2}");
        assert!(
            e.contains("not valid JSON: expected `,` or `}` at line 2 column 2"),
            "{e}"
        );
        let e = msg("{\"a\": 1} x");
        assert!(e.contains("trailing characters at line 1 column 10"), "{e}");
        let e = msg("{\"a\": 1e400}");
        assert!(e.contains("beyond the range of a 64-bit float"), "{e}");
        assert!(e.contains("line 1 column"), "{e}");
        let e = msg("{\"a\": [");
        assert!(e.contains("ends too early"), "{e}");
        let deep = format!("{{\"a\": {}{}}}", "[".repeat(200), "]".repeat(200));
        let e = msg(&deep);
        assert!(
            e.starts_with("s.json: $: the JSON nests deeper than 128 levels"),
            "{e}"
        );
        let e = msg("\u{feff}{\"a\": 1}");
        assert!(e.contains("byte order mark"), "{e}");
        let e = msg("[1, 2]");
        assert!(
            e.contains("holds a JSON array, not an object: a scoop scene is a JSON object"),
            "{e}"
        );
        assert!(e.contains("docs/scoop.md"), "{e}");
        assert!(check_json_document("{\"a\": 1}", "s.json", FileKind::Scoop).is_ok());
    }
}
