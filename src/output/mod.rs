//! Result files. Every file is written atomically: the bytes go to a
//! temporary file in the same folder, which is flushed to disk and then
//! renamed over the target, so a reader (or a run that is killed) sees
//! either the old file or the new one, never half of one.

pub mod animation;
mod csv;
mod font;
pub mod html;
pub mod ownership;
pub mod plot;
pub mod raster;
pub mod section;
pub mod snapshot;
pub mod vtk;
pub mod vtk_xml;

pub use csv::CsvTable;

use crate::error::ScoopError;
use std::io::Write as _;
use std::path::Path;

fn io_error(path: &Path, source: std::io::Error) -> ScoopError {
    ScoopError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder,
/// fsync, rename). The folder must exist. Never over a file that Scoop did
/// not write ([`ownership`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ScoopError> {
    ownership::claim(path)?;
    let name = path.file_name().ok_or_else(|| {
        ScoopError::Invalid(format!(
            "'{}' is not a file path (it has no file name)",
            path.display()
        ))
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp.{}", std::process::id()));
    let tmp = dir.join(tmp_name);
    let result = (|| {
        let mut file = std::fs::File::create(&tmp).map_err(|e| io_error(&tmp, e))?;
        file.write_all(bytes).map_err(|e| io_error(&tmp, e))?;
        file.sync_all().map_err(|e| io_error(&tmp, e))?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(|e| io_error(path, e))
    })();
    if result.is_err() {
        // best effort: do not leave the temporary file behind
        let _ = std::fs::remove_file(&tmp);
        return result;
    }
    // Make the rename itself durable where the platform allows opening a folder.
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Before long work whose results go to `files`: each can be written, so a
/// run does not find out at its end (a path that is a folder, a read-only
/// folder, a file there that Scoop did not write) and lose what it
/// computed. Writes and removes a probe file in each file's folder.
pub fn check_writable(files: &[&Path]) -> Result<(), ScoopError> {
    ownership::check_free(files)?;
    for path in files {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let probe = dir.join(format!(".scoop_write_probe.{}", std::process::id()));
        std::fs::File::create(&probe).map_err(|e| io_error(&probe, e))?;
        let _ = std::fs::remove_file(&probe);
    }
    Ok(())
}

/// Writes `value` as pretty-printed JSON (with a final newline) to `path`
/// atomically.
pub fn write_json_atomic(path: &Path, value: &serde_json::Value) -> Result<(), ScoopError> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| ScoopError::Invalid(format!("cannot encode {}: {e}", path.display())))?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// Writes a typed record (a summary, a search's record) as pretty-printed
/// JSON to `path` atomically. Its keys come out sorted, as the result files
/// always have them, whatever the order of the type's fields.
pub fn write_record_atomic<T: serde::Serialize>(path: &Path, record: &T) -> Result<(), ScoopError> {
    let value = serde_json::to_value(record)
        .map_err(|e| ScoopError::Invalid(format!("cannot encode {}: {e}", path.display())))?;
    write_json_atomic(path, &value)
}

/// A typed record read back from `path`; a file that is not one (another
/// version's, a truncated one) is an error naming the file and the field.
pub fn read_record<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ScoopError> {
    let text = std::fs::read_to_string(path).map_err(|e| io_error(path, e))?;
    serde_json::from_str(&text).map_err(|e| {
        ScoopError::Invalid(format!(
            "{}: not the record Scoop writes there ({e}); run it again into a fresh folder",
            path.display()
        ))
    })
}

/// For `#[serde(deserialize_with)]`: a number, or null (what a NaN or an
/// infinity is written as) read as NaN.
pub fn null_as_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// A finite f64 as JSON; NaN and infinities (which JSON cannot hold) as null.
pub fn json_number(x: f64) -> serde_json::Value {
    serde_json::Number::from_f64(x)
        .map(serde_json::Value::Number)
        .unwrap_or(serde_json::Value::Null)
}

/// A 3-vector as a JSON array of numbers (non-finite components as null).
pub fn json_vec3(v: glam::DVec3) -> serde_json::Value {
    serde_json::Value::Array(v.to_array().into_iter().map(json_number).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("scoop-output-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn atomic_write_replaces_the_file_and_leaves_no_temporary() {
        let dir = scratch("atomic");
        let path = dir.join("a.txt");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        let mut names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        assert_eq!(
            names,
            vec![
                std::ffi::OsString::from(ownership::LEDGER),
                std::ffi::OsString::from("a.txt")
            ]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn atomic_write_into_a_missing_folder_names_the_path() {
        let path = std::env::temp_dir().join("scoop-no-such-folder-9f3a/b.json");
        let e = write_json_atomic(&path, &serde_json::json!({"a": 1})).unwrap_err();
        assert!(e.to_string().contains("scoop-no-such-folder-9f3a"), "{e}");
    }

    #[test]
    fn non_finite_numbers_become_null() {
        assert_eq!(json_number(f64::NAN), serde_json::Value::Null);
        assert_eq!(json_number(1.5), serde_json::json!(1.5));
    }
}
