//! The committed `results/` are tidy data for pandas, polars and R: in every CSV, an undefined
//! value is an empty cell (never `NaN` or `inf`), and every numeric column has one fixed count
//! of decimals (at most 8), so no unrounded float (`5.284000000000099`) is left. In a long
//! table with a `metric` column (a sweep's `variants.csv`) the unit is the metric's, so the
//! count is fixed per column and metric. A sweep's key columns (between `variant` and
//! `seed` or `label`: `scene.crate.mass_kg`, `noise_std`) echo the sweep file's values as the
//! user wrote them and are exempt.

use std::collections::BTreeMap;

use std::path::{Path, PathBuf};

fn csv_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.filter_map(Result::ok).map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            csv_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "csv") {
            out.push(p);
        }
    }
}

/// What is wrong with one CSV text, if anything: a line per fault.
fn faults(name: &str, text: &str) -> Vec<String> {
    let mut rows = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let header: Vec<String> = match rows.headers() {
        Ok(h) => h.iter().map(str::to_owned).collect(),
        Err(e) => return vec![format!("{name}: unreadable header: {e}")],
    };
    let metric = header.iter().position(|h| h == "metric");
    // A sweep table: `variant`, then one column per swept key, then `seed` or `label`.
    let keys_end = if header.first().is_some_and(|h| h == "variant") {
        header
            .iter()
            .position(|h| h == "seed" || h == "label")
            .unwrap_or(1)
    } else {
        1
    };
    // Per column (and metric): the decimals of its first number, and the row where it was seen.
    let mut decimals: BTreeMap<(usize, String), (usize, usize)> = BTreeMap::new();
    let mut found = Vec::new();
    for (row, record) in rows.records().enumerate() {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                found.push(format!("{name}: row {row}: {e}"));
                continue;
            }
        };
        for (col, cell) in record.iter().enumerate() {
            let column = header.get(col).map_or("?", String::as_str);
            let lower = cell.to_ascii_lowercase();
            if ["nan", "inf", "-inf", "infinity", "-infinity"].contains(&lower.as_str()) {
                found.push(format!(
                    "{name}: {column}, row {row}: {cell:?} (undefined is empty)"
                ));
                continue;
            }
            if (1..keys_end).contains(&col) || cell.parse::<f64>().is_err() {
                continue;
            }
            let d = cell.split_once('.').map_or(0, |(_, f)| f.len());
            if d > 8 {
                found.push(format!(
                    "{name}: {column}, row {row}: {cell} has {d} decimals"
                ));
            }
            let of = metric.and_then(|m| record.get(m)).unwrap_or("").to_owned();
            match decimals.get(&(col, of.clone())) {
                None => {
                    decimals.insert((col, of), (d, row));
                }
                Some(&(first, at)) if first != d => {
                    found.push(format!(
                        "{name}: {column}: {d} decimals in row {row}, {first} in row {at}"
                    ));
                    decimals.insert((col, of), (d, row));
                }
                Some(_) => {}
            }
        }
    }
    found
}

#[test]
fn the_check_sees_an_unrounded_float_a_nan_and_mixed_decimals() {
    assert!(faults("ok", "a_m,b,label\n0.100000,1,x\n0.250000,2,y\n").is_empty());
    assert!(faults(
        "key",
        "variant,scene.mass_kg,seed,b\nv0,1,0,2\nv1,1.5,0,3\n"
    )
    .is_empty());
    assert_eq!(faults("no key", "scene.mass_kg,b\n1,2\n1.5,3\n").len(), 1);
    let unrounded = faults("t", "a_m,b\n5.284000000000099,1\n");
    assert_eq!(unrounded.len(), 1, "{unrounded:?}");
    assert!(unrounded[0].contains("15 decimals"), "{unrounded:?}");
    let nan = faults("t", "a_m,b\nNaN,1\n");
    assert!(nan[0].contains("undefined is empty"), "{nan:?}");
    let mixed = faults("t", "a_m,b\n0.1,1\n0.25,2\n");
    assert!(
        mixed[0].contains("2 decimals in row 1, 1 in row 0"),
        "{mixed:?}"
    );
    // In a long table each metric has its own unit, hence its own decimals.
    let long = "metric,mean\nerror_m,0.001000\nduration_s,1.500\nerror_m,0.002000\n";
    assert!(faults("long", long).is_empty());
    let wrong = faults("long", &format!("{long}duration_s,1.5\n"));
    assert!(
        wrong[0].contains("1 decimals in row 3, 3 in row 1"),
        "{wrong:?}"
    );
}

#[test]
fn every_committed_csv_has_fixed_decimals_and_empty_undefined_cells() {
    let results = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    let mut files = Vec::new();
    csv_files(&results, &mut files);
    // Every study writes tables: far more than a handful of files.
    assert!(
        files.len() > 40,
        "{} CSV files under {results:?}",
        files.len()
    );
    let mut found = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).expect("readable");
        let name = f.strip_prefix(&results).unwrap_or(f).display().to_string();
        found.extend(faults(&name, &text));
    }
    assert!(
        found.is_empty(),
        "{} faults, first ones:\n{}",
        found.len(),
        found
            .iter()
            .take(30)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}
