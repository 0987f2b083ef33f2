//! A small CSV table: one header line, then rows of numbers.

use crate::error::ScoopError;
use std::fmt::Write as _;
use std::path::Path;

/// A header and rows of f64, written as RFC 4180 CSV (fields that hold a
/// comma, a quote or a line break are quoted). Numbers are written in
/// Rust's shortest round-trip form (`0.1`, `2.0`, `1e-5`, `NaN`, `inf`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CsvTable {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn quote(field: &str) -> String {
    if field.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_string()
    }
}

impl CsvTable {
    pub fn new(header: Vec<String>) -> Self {
        Self {
            header,
            rows: Vec::new(),
        }
    }

    pub fn header(&self) -> &[String] {
        &self.header
    }

    pub fn rows(&self) -> &[Vec<f64>] {
        &self.rows
    }

    /// The rows as exact bit patterns (what a saved progress keeps, so
    /// that a resumed run writes the same digits).
    pub fn row_bits(&self) -> Vec<Vec<u64>> {
        self.rows
            .iter()
            .map(|r| r.iter().map(|x| x.to_bits()).collect())
            .collect()
    }

    /// Column `y` against column `x` of a table written by [`CsvTable::write`]
    /// (a run's `timeseries.csv`); rows whose fields do not parse are left out.
    pub fn read_series(path: &Path, x: &str, y: &str) -> Result<Vec<(f64, f64)>, ScoopError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScoopError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
        let find = |name: &str| {
            header
                .iter()
                .position(|h| *h == name)
                .ok_or_else(|| ScoopError::Invalid(format!("{}: no column {name}", path.display())))
        };
        let (xi, yi) = (find(x)?, find(y)?);
        Ok(lines
            .filter_map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                Some((f.get(xi)?.parse().ok()?, f.get(yi)?.parse().ok()?))
            })
            .collect())
    }

    /// Adds a row; it must have one value per column.
    pub fn push(&mut self, row: Vec<f64>) -> Result<(), ScoopError> {
        if row.len() != self.header.len() {
            return Err(ScoopError::Invalid(format!(
                "CSV row has {} values but the header has {} columns",
                row.len(),
                self.header.len()
            )));
        }
        self.rows.push(row);
        Ok(())
    }

    /// The whole table as CSV text, lines ending in `\n`.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        let header: Vec<String> = self.header.iter().map(|h| quote(h)).collect();
        s.push_str(&header.join(","));
        s.push('\n');
        for row in &self.rows {
            for (i, x) in row.iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                let _ = write!(s, "{x:?}");
            }
            s.push('\n');
        }
        s
    }

    /// Writes the table to `path` atomically (see [`super::write_atomic`]).
    pub fn write(&self, path: &Path) -> Result<(), ScoopError> {
        super::write_atomic(path, self.to_csv().as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_and_rows() {
        let mut t = CsvTable::new(vec!["t_s".into(), "box,lid_fx_N".into()]);
        t.push(vec![0.01, -2.5e-7]).unwrap();
        t.push(vec![0.02, f64::NAN]).unwrap();
        assert_eq!(t.to_csv(), "t_s,\"box,lid_fx_N\"\n0.01,-2.5e-7\n0.02,NaN\n");
    }

    #[test]
    fn a_row_of_the_wrong_length_is_refused() {
        let mut t = CsvTable::new(vec!["a".into(), "b".into()]);
        assert!(t.push(vec![1.0]).is_err());
        assert!(t.rows().is_empty());
    }
}
