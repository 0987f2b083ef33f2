//! The sweep file: its format, the runs it names and generates, shards.

use crate::error::ScoopError;
use crate::optimise::{MAX_REPLICAS, replica_offsets};
use crate::scene::{FileKind, SceneError, wrong_kind};
use crate::scooping::{LoadedScoop, derived_hash, parse_scoop_scene};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The sweep file as written (see docs/sweeps.md).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    runs: Vec<RunEntry>,
    #[serde(default)]
    vary: Vec<VaryEntry>,
    /// Scoops per run, the bucket moved across the pile between them
    /// (1: the runs as given).
    #[serde(default)]
    replicas: Option<usize>,
}

/// An explicit run: a name and a scoop scene (relative to the sweep file).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RunEntry {
    name: String,
    scene: String,
}

/// Generated runs: `values` substituted at the dot `path` of `scene`'s JSON,
/// named by the template `name` (`{value}`, `{value_mm}`, `{index}`, and
/// `{label}` from `labels`, one a value, for values that are no names:
/// objects, paths).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct VaryEntry {
    scene: String,
    path: String,
    values: Vec<serde_json::Value>,
    #[serde(default)]
    labels: Option<Vec<String>>,
    /// Fixed changes made to the scene before each value is put in: dot
    /// paths and their values (another pile for a whole depth sweep, say).
    #[serde(default)]
    set: std::collections::BTreeMap<String, serde_json::Value>,
    name: String,
}

/// The value a generated run substitutes, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct Varied {
    /// The dot path into the scene's JSON, e.g. `trajectory.l_m`.
    pub path: String,
    /// The value put there.
    pub value: serde_json::Value,
}

/// Which replica of a sweep run a run is (sweeps with `replicas` > 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Replica {
    /// The run it replicates: the name the sweep file gives (or generates),
    /// shared by all its replicas; the report's rows are these groups.
    pub of: String,
    /// The bucket's mid-plane across the channel from the scene's, m.
    pub y_offset_m: f64,
}

/// One run of a sweep, its scene parsed.
pub struct SweepRun {
    /// Position in the sweep's run order (0-based): explicit runs first,
    /// then the generated ones, in file order.
    pub index: usize,
    /// Unique, file-system-safe name: the run's folder is `OUT/runs/<name>`.
    pub name: String,
    /// The scene file the run comes from.
    pub scene_file: PathBuf,
    /// The substituted value, for a generated run.
    pub varied: Option<Varied>,
    /// The run's scene (origin `<sweep file>#<name>`; relative paths resolve
    /// from the scene file's folder).
    pub loaded: LoadedScoop,
    /// Its group and offset, in a sweep with replicas.
    pub replica: Option<Replica>,
}

impl SweepRun {
    /// The hash of the run's scene JSON: a finished run whose summary
    /// carries this `scene_hash` is not run again.
    pub fn hash(&self) -> &str {
        &self.loaded.source_hash
    }
}

/// A loaded sweep.
pub struct Sweep {
    pub name: String,
    pub description: String,
    /// The sweep file, as given.
    pub origin: String,
    /// Scoops per named run (1: no replicas).
    pub replicas: usize,
    pub runs: Vec<SweepRun>,
}

impl Sweep {
    /// The runs of `shard` (all runs for `None`), in sweep order.
    pub fn shard_runs(&self, shard: Option<Shard>) -> Vec<&SweepRun> {
        self.runs
            .iter()
            .filter(|r| shard.is_none_or(|s| s.contains(r.index)))
            .collect()
    }
}

/// Shard `index` of `count` (1-based): the runs whose sweep index `k` has
/// `k % count == index - 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Shard `index`/`count`, refused unless 1 <= index <= count.
    pub fn new(index: usize, count: usize) -> Result<Self, ScoopError> {
        if count == 0 || index == 0 || index > count {
            return Err(ScoopError::Invalid(format!(
                "shard {index}/{count}: a shard is i/n with 1 <= i <= n (e.g. --shard 1/4)"
            )));
        }
        Ok(Self { index, count })
    }

    /// Parses `i/n`.
    pub fn parse(text: &str) -> Result<Self, ScoopError> {
        let bad = || {
            ScoopError::Invalid(format!(
                "shard '{text}': write i/n with 1 <= i <= n (e.g. --shard 1/4)"
            ))
        };
        let (i, n) = text.trim().split_once('/').ok_or_else(bad)?;
        let i: usize = i.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        Self::new(i, n)
    }

    /// Whether the run at sweep index `k` belongs to this shard.
    pub fn contains(&self, k: usize) -> bool {
        k % self.count == self.index - 1
    }

    /// Refuses a shard built by hand with out-of-range numbers.
    pub fn check(&self) -> Result<(), ScoopError> {
        Self::new(self.index, self.count).map(|_| ())
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = ScoopError;
    fn from_str(s: &str) -> Result<Self, ScoopError> {
        Self::parse(s)
    }
}

fn invalid(origin: &str, path: &str, message: impl Into<String>) -> ScoopError {
    ScoopError::Scene(SceneError::invalid(path, message).with_origin(origin))
}

fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Reads and parses a sweep file and every run's scene.
pub fn load_sweep(path: &Path) -> Result<Sweep, ScoopError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        ScoopError::Scene(
            SceneError::io(
                "$",
                format!("cannot read sweep file '{origin}': {e}; check the path"),
                e,
            )
            .with_origin(&origin),
        )
    })?;
    parse_sweep(&text, &origin, &folder_of(path))
}

/// The replica group of one scoop scene (`scoop run SCENE --replicas K`):
/// a sweep of that scene alone, its run named after the file, with
/// `replicas` scoops placed as a sweep file's `"replicas": K` places them,
/// so the runs, their names and their scene hashes are those of such a
/// sweep (a group run this way and one run by a sweep file reuse each
/// other's finished scoops).
pub fn replica_group(scene: &Path, replicas: usize) -> Result<Sweep, ScoopError> {
    let origin = format!("{} --replicas {replicas}", scene.display());
    let file_name = scene
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .ok_or_else(|| invalid(&origin, "$", "give the scene's file, not a folder"))?;
    let stem = scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut name: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '+' | '.') {
                c
            } else {
                '_'
            }
        })
        .take(80)
        .collect();
    if name.is_empty() || name.starts_with('.') {
        name = format!("scene{name}");
    }
    let json = serde_json::json!({
        "name": name,
        "description": format!("{replicas} replicas of {}", scene.display()),
        "runs": [{"name": name, "scene": file_name}],
        "replicas": replicas,
    });
    parse_sweep(&json.to_string(), &origin, &folder_of(scene))
}

/// Whether `name` can be a folder name everywhere: letters, digits, `_`,
/// `-`, `+`, `.`, not starting with `.`, at most 100 characters.
fn name_problem(name: &str) -> Option<String> {
    if name.is_empty() {
        return Some("a run name may not be empty".into());
    }
    if name.len() > 100 {
        return Some(format!("run name '{name}' is longer than 100 characters"));
    }
    if name.starts_with('.') {
        return Some(format!("run name '{name}' may not start with '.'"));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '+' | '.')))
    {
        return Some(format!(
            "run name '{name}' holds '{c}'; a run name is a folder name: use letters, digits, '_', '-', '+' and '.'"
        ));
    }
    None
}

/// The text of `{value}`: a string as itself, anything else as JSON.
fn value_text(value: &serde_json::Value) -> String {
    match value {
        serde_json::Value::String(s) => s.clone(),
        v => v.to_string(),
    }
}

/// Expands a run-name template.
fn expand_name(
    template: &str,
    value: &serde_json::Value,
    index: usize,
    label: Option<&str>,
) -> Result<String, String> {
    let mut name = template.replace("{index}", &index.to_string());
    if name.contains("{label}") {
        let label = label.ok_or_else(|| {
            "{label} needs `labels`, one a value (e.g. \"labels\": [\"cdt\", \"epsd\"])".to_string()
        })?;
        name = name.replace("{label}", label);
    }
    if name.contains("{value_mm}") {
        let x = value
            .as_f64()
            .ok_or_else(|| format!("{{value_mm}} needs a number, but the value is {value}"))?;
        let mm = (x * 1000.0).round();
        name = name.replace("{value_mm}", &format!("{mm:.0}"));
    }
    name = name.replace("{value}", &value_text(value));
    if let Some(open) = name.find('{') {
        return Err(format!(
            "the name template '{template}' has an unknown placeholder at '{}'; use {{value}}, {{value_mm}}, {{index}} or {{label}}",
            &name[open..]
        ));
    }
    Ok(name)
}

/// Puts `value` at the dot `path` of `doc`: every key but the last must
/// exist and be an object; the last is replaced or created.
fn substitute(
    doc: &mut serde_json::Value,
    path: &str,
    value: serde_json::Value,
) -> Result<(), String> {
    let keys: Vec<&str> = path.split('.').collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(format!(
            "'{path}' is not a dot path like trajectory.l_m (empty key)"
        ));
    }
    let mut here = doc;
    let mut walked = String::from("$");
    for (i, key) in keys.iter().enumerate() {
        let kind = json_kind(here);
        // a list's entry by its index (a keyframes trajectory's phases):
        // it must exist, the last key of the path included
        if let serde_json::Value::Array(list) = here {
            let len = list.len();
            let entry = key
                .parse::<usize>()
                .ok()
                .and_then(|k| list.get_mut(k))
                .ok_or_else(|| {
                    format!(
                        "'{path}' goes through {walked}, a list of {len}: '{key}' is not an index in 0..{len}"
                    )
                })?;
            walked.push_str(&format!("[{key}]"));
            if i + 1 == keys.len() {
                *entry = value;
                return Ok(());
            }
            here = entry;
            continue;
        }
        let obj = here.as_object_mut().ok_or_else(|| {
            format!("'{path}' goes through {walked}, which is {kind}, not an object")
        })?;
        if i + 1 == keys.len() {
            obj.insert(key.to_string(), value);
            return Ok(());
        }
        walked.push('.');
        walked.push_str(key);
        here = obj.get_mut(*key).ok_or_else(|| {
            format!("'{path}': the scene has no {walked} (only the last key may be new)")
        })?;
    }
    unreachable!("a split yields at least one key")
}

fn json_kind(v: &serde_json::Value) -> &'static str {
    match v {
        serde_json::Value::Null => "null",
        serde_json::Value::Bool(_) => "a boolean",
        serde_json::Value::Number(_) => "a number",
        serde_json::Value::String(_) => "a string",
        serde_json::Value::Array(_) => "an array",
        serde_json::Value::Object(_) => "an object",
    }
}

/// An error at `at` of the sweep `origin` when the scene `file` (its text
/// `text`) is not a scoop scene but another kind of file.
fn not_a_scoop(text: &str, file: &Path, origin: &str, at: &str) -> Result<(), ScoopError> {
    match wrong_kind(text, &file.display().to_string(), FileKind::Scoop) {
        Some(m) => Err(invalid(
            origin,
            at,
            format!("the scene '{}' {m}", file.display()),
        )),
        None => Ok(()),
    }
}

/// Parses sweep JSON; scene paths resolve against `base` (the sweep file's
/// folder). Every run's scene is parsed (the pile scenes too), nothing runs.
pub fn parse_sweep(json: &str, origin: &str, base: &Path) -> Result<Sweep, ScoopError> {
    let file = deserialize_sweep(json, origin)?;
    if file.name.trim().is_empty() {
        return Err(invalid(origin, "$.name", "give the sweep a name"));
    }
    if file.runs.is_empty() && file.vary.is_empty() {
        return Err(invalid(
            origin,
            "$",
            "the sweep has no runs: give `runs` or `vary` (see docs/sweeps.md)",
        ));
    }
    let mut names = RunNames::new(origin);
    let mut runs = Vec::new();
    for (i, entry) in file.runs.iter().enumerate() {
        let run = explicit_run(entry, i, runs.len(), origin, base, &mut names)?;
        runs.push(run);
    }
    for (i, entry) in file.vary.iter().enumerate() {
        generated_runs(entry, i, origin, base, &mut names, &mut runs)?;
    }
    let replicas = replica_count(file.replicas, origin)?;
    let runs = if replicas > 1 {
        with_replicas(runs, replicas, &mut |name: &str, at: &str| {
            names.check(name, at)
        })?
    } else {
        runs
    };
    Ok(Sweep {
        name: file.name,
        description: file.description,
        origin: origin.to_string(),
        replicas,
        runs,
    })
}

/// The JSON as a [`SweepFile`]: a sweep's document (not another kind of
/// Scoop file), its fields by the format, and nothing after it.
fn deserialize_sweep(json: &str, origin: &str) -> Result<SweepFile, ScoopError> {
    crate::scene::check_json_document(json, origin, FileKind::Sweep)?;
    let mut de = serde_json::Deserializer::from_str(json);
    let file: SweepFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        if let Some(wrong) = crate::scene::wrong_kind_error(json, origin, FileKind::Sweep) {
            return ScoopError::Scene(wrong);
        }
        let path = crate::scene::json_path(e.path());
        let inner = e.into_inner();
        let message = crate::scene::parse_message(&inner, FileKind::Sweep, json, &path);
        ScoopError::Scene(SceneError::parse(path, message).with_origin(origin))
    })?;
    de.end().map_err(|e| {
        let message = crate::scene::parse_message(&e, FileKind::Sweep, json, "$");
        ScoopError::Scene(SceneError::parse("$", message).with_origin(origin))
    })?;
    Ok(file)
}

/// The run names given so far and where each comes from: a run's name is
/// its folder under `OUT/runs`, so it must be a folder name and unique.
struct RunNames<'a> {
    /// The sweep file, for the errors.
    origin: &'a str,
    /// Name -> the JSON path it was first given at.
    seen: HashMap<String, String>,
}

impl<'a> RunNames<'a> {
    fn new(origin: &'a str) -> Self {
        Self {
            origin,
            seen: HashMap::new(),
        }
    }

    /// Refuses `name` (given at `at`) if it is no folder name or already
    /// taken; else takes it.
    fn check(&mut self, name: &str, at: &str) -> Result<(), ScoopError> {
        if let Some(problem) = name_problem(name) {
            return Err(invalid(self.origin, at, problem));
        }
        if let Some(first) = self.seen.get(name) {
            return Err(invalid(
                self.origin,
                at,
                format!("duplicate run name '{name}' (first at {first}); run names must be unique"),
            ));
        }
        self.seen.insert(name.to_string(), at.to_string());
        Ok(())
    }
}

/// Reads the scene `rel` (relative to `base`) that the sweep names at `at`;
/// its path and text.
fn read_scene(
    base: &Path,
    origin: &str,
    rel: &str,
    at: &str,
) -> Result<(PathBuf, String), ScoopError> {
    let file = base.join(rel);
    let text = std::fs::read_to_string(&file).map_err(|e| {
        ScoopError::Scene(
            SceneError::io(
                at,
                format!("cannot read the scene '{}': {e}", file.display()),
                e,
            )
            .with_origin(origin),
        )
    })?;
    Ok((file, text))
}

/// Explicit run `i` of `$.runs`, at `index` in the sweep: its name, then its
/// scene file (a scoop scene, parsed with its pile scene).
fn explicit_run(
    entry: &RunEntry,
    i: usize,
    index: usize,
    origin: &str,
    base: &Path,
    names: &mut RunNames,
) -> Result<SweepRun, ScoopError> {
    names.check(&entry.name, &format!("$.runs[{i}].name"))?;
    let at = format!("$.runs[{i}].scene");
    let (scene_file, text) = read_scene(base, origin, &entry.scene, &at)?;
    not_a_scoop(&text, &scene_file, origin, &at)?;
    let loaded = parse_scoop_scene(
        &text,
        &format!("{origin}#{}", entry.name),
        &folder_of(&scene_file),
    )?;
    Ok(SweepRun {
        index,
        name: entry.name.clone(),
        scene_file,
        varied: None,
        loaded,
        replica: None,
    })
}

/// The runs of `$.vary[i]`, one a value, appended to `runs`: the entry's
/// scene as JSON with its `set` changes made first, then for each value its
/// name from the template, the value put at `path`, and the scene parsed.
fn generated_runs(
    entry: &VaryEntry,
    i: usize,
    origin: &str,
    base: &Path,
    names: &mut RunNames,
    runs: &mut Vec<SweepRun>,
) -> Result<(), ScoopError> {
    let at = format!("$.vary[{i}]");
    let (scene_file, doc) = vary_base_scene(entry, &at, origin, base)?;
    for (j, value) in entry.values.iter().enumerate() {
        let label = entry.labels.as_ref().map(|l| l[j].as_str());
        let name = expand_name(&entry.name, value, j, label)
            .map_err(|m| invalid(origin, &format!("{at}.name"), m))?;
        names.check(&name, &format!("{at}.values[{j}]"))?;
        let mut scene = doc.clone();
        substitute(&mut scene, &entry.path, value.clone())
            .map_err(|m| invalid(origin, &format!("{at}.path"), m))?;
        let scene_text = serde_json::to_string_pretty(&scene)
            .map_err(|e| invalid(origin, &at, format!("cannot encode the scene: {e}")))?;
        let loaded = parse_scoop_scene(
            &scene_text,
            &format!("{origin}#{name}"),
            &folder_of(&scene_file),
        )?;
        runs.push(SweepRun {
            index: runs.len(),
            name,
            scene_file: scene_file.clone(),
            varied: Some(Varied {
                path: entry.path.clone(),
                value: value.clone(),
            }),
            loaded,
            replica: None,
        });
    }
    Ok(())
}

/// What a vary entry (at `at`) starts every run from, before its values go
/// in: at least one value, the scene file read, valid JSON and a scoop
/// scene, with the entry's `set` changes made, and labels (if any) one a
/// value. Its path and JSON.
fn vary_base_scene(
    entry: &VaryEntry,
    at: &str,
    origin: &str,
    base: &Path,
) -> Result<(PathBuf, serde_json::Value), ScoopError> {
    if entry.values.is_empty() {
        return Err(invalid(
            origin,
            &format!("{at}.values"),
            "give at least one value",
        ));
    }
    let (scene_file, text) = read_scene(base, origin, &entry.scene, &format!("{at}.scene"))?;
    let doc: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        invalid(
            origin,
            &format!("{at}.scene"),
            format!(
                "the scene '{}' is not valid JSON: {e}",
                scene_file.display()
            ),
        )
    })?;
    not_a_scoop(&text, &scene_file, origin, &format!("{at}.scene"))?;
    let mut doc = doc;
    for (path, value) in &entry.set {
        substitute(&mut doc, path, value.clone())
            .map_err(|m| invalid(origin, &format!("{at}.set.{path}"), m))?;
    }
    if let Some(labels) = &entry.labels
        && labels.len() != entry.values.len()
    {
        return Err(invalid(
            origin,
            &format!("{at}.labels"),
            format!(
                "{} labels for {} values; give one label a value, in the same order",
                labels.len(),
                entry.values.len()
            ),
        ));
    }
    Ok((scene_file, doc))
}

/// Scoops per run, 1 when not given: at most [`MAX_REPLICAS`].
fn replica_count(replicas: Option<usize>, origin: &str) -> Result<usize, ScoopError> {
    let replicas = replicas.unwrap_or(1);
    if !(1..=MAX_REPLICAS).contains(&replicas) {
        return Err(invalid(
            origin,
            "$.replicas",
            format!(
                "{replicas} replicas: give 1 to {MAX_REPLICAS} scoops per run (1 runs each scene \
                 once; 3 or 5 give each run's mean and its standard error)"
            ),
        ));
    }
    Ok(replicas)
}

/// The name of the replica of run `of` with the bucket moved `y_offset` m
/// across the pile (`of` itself at offset 0): `one_step_y+2.64mm`.
pub fn replica_name(of: &str, y_offset: f64) -> String {
    if y_offset == 0.0 {
        of.to_string()
    } else {
        format!("{of}_y{:+.2}mm", 1000.0 * y_offset)
    }
}

/// Every run of `runs` as `replicas` scoops with the bucket's mid-plane at
/// [`replica_offsets`] across the pile (a run's particle diameter over
/// `replicas` apart). The replica at offset 0 (odd counts) is the run
/// itself, with its name and hash, so a sweep given replicas later keeps
/// the runs it has. Order: every run's replica nearest the scene's plane
/// first, then the next nearest of every run, and so on, so that a sweep
/// cut short has its runs' first replicas done.
fn with_replicas(
    runs: Vec<SweepRun>,
    replicas: usize,
    check_name: &mut impl FnMut(&str, &str) -> Result<(), ScoopError>,
) -> Result<Vec<SweepRun>, ScoopError> {
    let mut layers: Vec<Vec<SweepRun>> = (0..replicas).map(|_| Vec::new()).collect();
    for run in runs {
        let mut offsets = replica_offsets(replicas, 2.0 * run.loaded.pile.scene.max_radius());
        // nearest first; of a pair, the negative side first
        offsets.sort_by(|a, b| a.abs().total_cmp(&b.abs()).then(a.total_cmp(b)));
        for (layer, &y) in layers.iter_mut().zip(&offsets) {
            let name = replica_name(&run.name, y);
            let mut loaded = run.loaded.clone();
            if y != 0.0 {
                check_name(
                    &name,
                    &format!("$.replicas ({name}, replica of {})", run.name),
                )?;
                loaded.move_across(y);
                loaded.source_hash = derived_hash(&run.loaded.source_hash, &loaded.scoop)?;
                // `<sweep file>#<replica name>`, as a run's origin reads
                loaded.origin = replica_name(&run.loaded.origin, y);
            }
            layer.push(SweepRun {
                index: 0,
                name,
                scene_file: run.scene_file.clone(),
                varied: run.varied.clone(),
                loaded,
                replica: Some(Replica {
                    of: run.name.clone(),
                    y_offset_m: y,
                }),
            });
        }
    }
    let mut out: Vec<SweepRun> = layers.into_iter().flatten().collect();
    for (i, r) in out.iter_mut().enumerate() {
        r.index = i;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn names_expand_and_bad_templates_are_refused() {
        assert_eq!(
            expand_name("l_{value_mm}mm", &json!(0.03), 0, None).unwrap(),
            "l_30mm"
        );
        assert_eq!(
            expand_name("v{index}_{value}", &json!(2.5), 3, None).unwrap(),
            "v3_2.5"
        );
        assert_eq!(
            expand_name("m_{value}", &json!("fast"), 0, None).unwrap(),
            "m_fast"
        );
        assert!(expand_name("x_{value_mm}", &json!("a"), 0, None).is_err());
        assert!(expand_name("x_{nope}", &json!(1), 0, None).is_err());
        assert_eq!(
            expand_name(
                "one_step_{label}",
                &json!({"scene": "a/b.json"}),
                1,
                Some("cdt")
            )
            .unwrap(),
            "one_step_cdt"
        );
        let without = expand_name("x_{label}", &json!(1), 0, None).unwrap_err();
        assert!(without.contains("labels"), "{without}");
        assert!(name_problem("a/b").is_some());
        assert!(name_problem("..").is_some());
        assert!(name_problem("").is_some());
        assert!(name_problem("l_30mm-v1.2").is_none());
    }

    #[test]
    fn substitution_creates_the_last_key_only_through_objects() {
        let mut doc = json!({"trajectory": {"l_m": 0.07}, "hold_s": 0.4});
        substitute(&mut doc, "trajectory.l_m", json!(0.03)).unwrap();
        substitute(&mut doc, "trajectory.tilt_deg", json!(40)).unwrap();
        assert_eq!(doc["trajectory"], json!({"l_m": 0.03, "tilt_deg": 40}));
        let e = substitute(&mut doc, "hold_s.x", json!(1)).unwrap_err();
        assert!(e.contains("$.hold_s") && e.contains("a number"), "{e}");
        let e = substitute(&mut doc, "speeds.forward_m_s", json!(1)).unwrap_err();
        assert!(e.contains("$.speeds"), "{e}");
        assert!(substitute(&mut doc, "a..b", json!(1)).is_err());
        // through a list by index, never past its end
        let mut doc = json!({"trajectory": {"phases": [{"dx_m": 0.06}, {"dz_m": 0.1}]}});
        substitute(&mut doc, "trajectory.phases.1.turn_deg", json!(20)).unwrap();
        substitute(&mut doc, "trajectory.phases.0.dx_m", json!(0.08)).unwrap();
        assert_eq!(
            doc["trajectory"]["phases"],
            json!([{"dx_m": 0.08}, {"dz_m": 0.1, "turn_deg": 20}])
        );
        for bad in [
            "trajectory.phases.2.dx_m",
            "trajectory.phases.x.dx_m",
            "trajectory.phases.-1",
        ] {
            let e = substitute(&mut doc, bad, json!(1)).unwrap_err();
            assert!(e.contains("$.trajectory.phases, a list of 2"), "{bad}: {e}");
        }
        let e = substitute(&mut doc, "trajectory.phases.1.turn_deg.x", json!(1)).unwrap_err();
        assert!(e.contains("$.trajectory.phases[1].turn_deg"), "{e}");
    }

    #[test]
    fn shards_parse_and_partition() {
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
        for bad in ["3/2", "0/2", "1/0", "x", "1/2/3", "-1/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        let s = Shard::parse("2/3").unwrap();
        let taken: Vec<usize> = (0..7).filter(|&k| s.contains(k)).collect();
        assert_eq!(taken, vec![1, 4]);
    }
}
