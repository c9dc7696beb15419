//! Output files of an experiment: tidy CSV tables with units in the header, and a manifest of
//! the exact parameters. Every file is written atomically (temporary file, then rename).

use std::path::Path;

use crate::io::write_atomic;

/// A CSV table built in memory and written in one go.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CsvTable {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl CsvTable {
    /// Column names carry their unit as a suffix (`_m`, `_s`, `_n`, `_n_per_m`, ...).
    pub fn new(header: &[&str]) -> CsvTable {
        CsvTable {
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row; it must have one field per column.
    pub fn push(&mut self, row: Vec<String>) {
        assert_eq!(
            row.len(),
            self.header.len(),
            "row width must match the header"
        );
        self.rows.push(row);
    }

    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    pub fn header(&self) -> &[String] {
        &self.header
    }

    pub fn rows(&self) -> &[Vec<String>] {
        &self.rows
    }

    /// The index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The table with only the named columns, in that order (unknown names are skipped).
    pub fn select(&self, names: &[&str]) -> CsvTable {
        let idx: Vec<usize> = names.iter().filter_map(|n| self.column(n)).collect();
        CsvTable {
            header: idx.iter().map(|&i| self.header[i].clone()).collect(),
            rows: self
                .rows
                .iter()
                .map(|r| idx.iter().map(|&i| r[i].clone()).collect())
                .collect(),
        }
    }

    /// The table with only the rows for which `keep` is true.
    pub fn filter(&self, keep: impl Fn(&[String]) -> bool) -> CsvTable {
        CsvTable {
            header: self.header.clone(),
            rows: self.rows.iter().filter(|r| keep(r)).cloned().collect(),
        }
    }

    /// The CSV text.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = csv::Writer::from_writer(Vec::new());
        // Writing to memory cannot fail.
        w.write_record(&self.header).expect("in-memory CSV");
        for row in &self.rows {
            w.write_record(row).expect("in-memory CSV");
        }
        w.into_inner().expect("in-memory CSV")
    }

    /// Writes the table to `path` atomically.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, &self.to_bytes())
    }
}

/// A number for a time-series column: fixed six decimals (µm, µs, mN), which keeps logs small
/// and byte-identical across runs.
pub fn f6(x: f64) -> String {
    fixed(x, 6)
}

/// `x` with `decimals` fixed decimals; a negative zero is written as zero.
pub fn fixed(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    // "-0.000" and "0.000" are the same value: write one form.
    if s.trim_start_matches('-')
        .bytes()
        .all(|b| b == b'0' || b == b'.')
    {
        s.trim_start_matches('-').to_owned()
    } else {
        s
    }
}

/// A number for a summary column: the shortest form that reads back exactly.
pub fn exact(x: f64) -> String {
    format!("{x}")
}

/// Writes `manifest.json` into `dir`: the experiment name, the crate version, the git revision
/// it was built from, the MuJoCo version, and
/// the exact parameters. No wall-clock time, so that equal runs give equal bytes.
pub fn write_manifest(
    dir: &Path,
    experiment: &str,
    parameters: &impl serde::Serialize,
) -> std::io::Result<()> {
    let manifest = serde_json::json!({
        "experiment": experiment,
        "crate_version": env!("CARGO_PKG_VERSION"),
        "git_revision": env!("SIMPLE_GIT_REVISION"),
        "mujoco_version": crate::mujoco::library_version(),
        "parameters": parameters,
    });
    let text = crate::app::json::to_pretty(&manifest);
    write_atomic(&dir.join("manifest.json"), text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_zero_and_rounding_are_written_one_way() {
        assert_eq!(f6(-1e-9), "0.000000");
        assert_eq!(f6(0.0), "0.000000");
        assert_eq!(f6(-0.25), "-0.250000");
        let mut t = CsvTable::new(&["a_m", "b_s"]);
        t.push(vec![f6(1.0), exact(0.1)]);
        assert_eq!(
            String::from_utf8(t.to_bytes()).unwrap(),
            "a_m,b_s\n1.000000,0.1\n"
        );
    }
}
