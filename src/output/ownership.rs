//! Which files of a folder Scoop wrote, so that no command writes over, or
//! removes, a file it did not create: a user's scene copied into the output
//! folder, a pile scene beside its checkpoint, an unrelated file that shares
//! a result's name.
//!
//! Every folder Scoop writes into keeps a ledger, [`LEDGER`]: one file name
//! a line, appended before the file is first written. A file that exists and
//! is not in its folder's ledger is not Scoop's. The ledger is only ever
//! appended to, one short `write` a line on a file opened for appending, so
//! processes writing into one folder side by side (the shards of a sweep)
//! do not lose each other's lines, and a torn last line (a machine lost
//! mid-write) names no file. A hand-kept ledger rather than a lock crate:
//! nothing here needs mutual exclusion, only an append that is atomic.

use crate::error::ScoopError;
use std::collections::HashSet;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The ledger's file name, in each folder Scoop writes into.
pub const LEDGER: &str = ".scoop_files";

fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

fn name_of(path: &Path) -> Result<String, ScoopError> {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| {
            ScoopError::Invalid(format!(
                "'{}' is not a file path (it has no file name)",
                path.display()
            ))
        })
}

/// The ledger of the folder `path` lies in.
pub fn ledger_of(path: &Path) -> PathBuf {
    folder_of(path).join(LEDGER)
}

/// The names the ledger of `dir` lists (none where it has no ledger).
fn listed(dir: &Path) -> HashSet<String> {
    std::fs::read_to_string(dir.join(LEDGER))
        .map(|text| text.lines().map(str::to_string).collect())
        .unwrap_or_default()
}

/// Whether Scoop wrote `path` (its folder's ledger lists it).
pub fn is_ours(path: &Path) -> bool {
    name_of(path).is_ok_and(|name| listed(folder_of(path)).contains(&name))
}

/// Before work whose results go to `files`: each is free to be written, that
/// is, missing, or written by Scoop before. Writes nothing.
pub fn check_free(files: &[&Path]) -> Result<(), ScoopError> {
    for path in files {
        let name = name_of(path)?;
        if name == LEDGER {
            return Err(ScoopError::Invalid(format!(
                "'{}': {LEDGER} is the name of Scoop's own ledger of the files it wrote; choose another name",
                path.display()
            )));
        }
        if path.is_dir() {
            return Err(ScoopError::Invalid(format!(
                "'{}' is a folder, where a result file is to be written: remove or rename it",
                path.display()
            )));
        }
        if path.symlink_metadata().is_ok() && !listed(folder_of(path)).contains(&name) {
            return Err(ScoopError::NotOurs {
                path: path.display().to_string(),
                ledger: ledger_of(path).display().to_string(),
            });
        }
    }
    Ok(())
}

/// Before `path` is written: [`check_free`], then the name goes into its
/// folder's ledger (the folder must exist).
pub fn claim(path: &Path) -> Result<(), ScoopError> {
    check_free(&[path])?;
    let name = name_of(path)?;
    let dir = folder_of(path);
    if listed(dir).contains(&name) {
        return Ok(());
    }
    let ledger = dir.join(LEDGER);
    let io = |source| ScoopError::Io {
        path: ledger.display().to_string(),
        source,
    };
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&ledger)
        .map_err(io)?;
    // a torn line from a lost machine ends without a newline: start afresh
    let torn = std::fs::read(&ledger)
        .map(|b| b.last().is_some_and(|c| *c != b'\n'))
        .unwrap_or(false);
    let line = format!("{}{name}\n", if torn { "\n" } else { "" });
    file.write_all(line.as_bytes()).map_err(io)?;
    file.sync_all().map_err(io)
}

/// Removes `path` where Scoop wrote it (a stale result); leaves a file that
/// is not Scoop's, or a missing one, alone. Returns whether it removed it.
pub fn remove_ours(path: &Path) -> Result<bool, ScoopError> {
    if !is_ours(path) || !path.is_file() {
        return Ok(false);
    }
    match std::fs::remove_file(path) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(source) => Err(ScoopError::Io {
            path: path.display().to_string(),
            source,
        }),
    }
}

/// Before work: no output is one of the command's inputs (`inputs`: what
/// each is, and its path), whatever the ledger says. Paths that do not
/// exist yet cannot be inputs.
pub fn refuse_inputs(outputs: &[&Path], inputs: &[(&str, &Path)]) -> Result<(), ScoopError> {
    let canonical: Vec<(&str, PathBuf)> = inputs
        .iter()
        .filter_map(|(what, p)| p.canonicalize().ok().map(|c| (*what, c)))
        .collect();
    for out in outputs {
        let Ok(c) = out.canonicalize() else { continue };
        if let Some((what, _)) = canonical.iter().find(|(_, i)| *i == c) {
            return Err(ScoopError::Invalid(format!(
                "'{}' is this command's {what}: writing its results there would replace it; give another output folder",
                out.display()
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("scoop-own-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_file_scoop_did_not_write_is_refused_and_one_it_wrote_is_not() {
        let dir = scratch("refuse");
        let user = dir.join("pile.json");
        std::fs::write(&user, "{\"a user's\": \"scene\"}").unwrap();
        let e = check_free(&[&user]).unwrap_err().to_string();
        assert!(e.contains("pile.json") && e.contains(LEDGER), "{e}");
        assert!(claim(&user).is_err());
        // a missing file is free, and once claimed it is Scoop's
        let ours = dir.join("summary.json");
        check_free(&[&ours]).unwrap();
        claim(&ours).unwrap();
        std::fs::write(&ours, "1").unwrap();
        check_free(&[&ours]).unwrap();
        claim(&ours).unwrap();
        let ledger = std::fs::read_to_string(dir.join(LEDGER)).unwrap();
        assert_eq!(ledger, "summary.json\n", "listed once");
        // the user's file is never removed; Scoop's is
        assert!(!remove_ours(&user).unwrap());
        assert!(user.exists());
        assert!(remove_ours(&ours).unwrap());
        assert!(!ours.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_torn_ledger_line_names_no_file_and_the_next_starts_afresh() {
        let dir = scratch("torn");
        std::fs::write(dir.join(LEDGER), "a.csv\nsumm").unwrap();
        std::fs::write(dir.join("summary.json"), "x").unwrap();
        assert!(check_free(&[&dir.join("summary.json")]).is_err());
        claim(&dir.join("b.png")).unwrap();
        assert!(is_ours(&dir.join("b.png")) && is_ours(&dir.join("a.csv")));
        assert!(!is_ours(&dir.join("summ.png")));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_output_that_is_an_input_is_refused() {
        let dir = scratch("inputs");
        let scene = dir.join("pile.json");
        std::fs::write(&scene, "{}").unwrap();
        let via = dir.join(".").join("pile.json");
        let e = refuse_inputs(&[&via], &[("pile scene", &scene)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("pile scene"), "{e}");
        refuse_inputs(&[&dir.join("other.json")], &[("pile scene", &scene)]).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_ledger_itself_and_a_folder_are_not_result_files() {
        let dir = scratch("names");
        assert!(check_free(&[&dir.join(LEDGER)]).is_err());
        std::fs::create_dir_all(dir.join("summary.json")).unwrap();
        let e = check_free(&[&dir.join("summary.json")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("is a folder"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
