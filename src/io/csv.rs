//! Tidy CSV from typed records: a record type declares its columns once, with the unit in each
//! column name (`_m`, `_s`, `_n`, `_n_per_m`, ...), and the same declaration writes the header
//! and every row, so the two cannot drift apart. Text is made only here, at the writer.
//!
//! Every number is written with fixed decimals: a column's unit sets how many
//! ([`decimals_for`]: 6 for metres, i.e. µm; 3 for seconds, one 1 kHz cycle; ...), unless its
//! declaration says otherwise with [`Fixed`]. A value that is not defined (NaN, infinite) is an
//! empty cell, which pandas, polars and R read as missing.
//!
//! ```
//! use simple_bimanual::io::csv::{self, Fixed};
//! struct Sample { t: f64, x: f64, sigma: f64, ok: bool }
//! simple_bimanual::csv_record!(Sample as s {
//!     "t_s" => s.t,
//!     "x_m" => s.x,
//!     "sigma" => Fixed(s.sigma, 3),
//!     "ok" => s.ok,
//! });
//! let rows = [Sample { t: 0.5, x: 0.25, sigma: f64::NAN, ok: true }];
//! assert_eq!(csv::to_bytes(&rows), b"t_s,x_m,sigma,ok\n0.500,0.250000,,true\n");
//! ```

use std::path::Path;

use super::atomic::{write_atomic, IoError};
use super::number::fixed;

/// The decimals of a number in a column named `column`, from the unit its name ends with: the
/// resolution the quantity has in this simulation (1 µm, 1 ms = one control cycle, 1 mN,
/// 0.1 mm/s, ...). A name without a unit (a ratio, a rate, σ, β) gets 6.
pub fn decimals_for(column: &str) -> usize {
    // Longest suffixes first: "_n_per_m" also ends with "_m", "_m_per_s" with "_s".
    const UNITS: &[(&str, usize)] = &[
        ("_nm_per_ms", 4),
        ("_n_per_m", 1),
        ("_nm_per_rad", 2),
        ("_m_per_s", 4),
        ("_rad_per_s", 4),
        ("_ns", 3),
        ("_nm", 4),
        ("_n", 3),
        ("_j", 4),
        ("_kg", 4),
        ("_deg", 3),
        ("_rad", 5),
        ("_hz", 3),
        ("_mb", 2),
        ("_s", 3),
        ("_m", 6),
    ];
    UNITS
        .iter()
        .find(|(suffix, _)| column.ends_with(suffix))
        .map_or(6, |(_, d)| *d)
}

/// A value that can fill one CSV cell.
pub trait Cell {
    /// Appends the cell's text (without quoting: the writer quotes); a plain number takes
    /// `decimals`, its column's (see [`decimals_for`]).
    fn write_cell(&self, out: &mut String, decimals: usize);
}

/// A number written with its own count of decimals instead of its column's (see [`fixed`]);
/// NaN writes an empty cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fixed(pub f64, pub usize);

impl Cell for Fixed {
    fn write_cell(&self, out: &mut String, _decimals: usize) {
        self.0.write_cell(out, self.1);
    }
}

/// A number with its column's decimals; NaN and ±∞ write an empty cell.
impl Cell for f64 {
    fn write_cell(&self, out: &mut String, decimals: usize) {
        if self.is_finite() {
            out.push_str(&fixed(*self, decimals));
        }
    }
}

macro_rules! display_cell {
    ($($t:ty),*) => {$(
        impl Cell for $t {
            fn write_cell(&self, out: &mut String, _decimals: usize) {
                use std::fmt::Write as _;
                let _ = write!(out, "{self}");
            }
        }
    )*};
}
display_cell!(usize, u64, u32, i64, i32, bool, str, String);

impl<T: Cell + ?Sized> Cell for &T {
    fn write_cell(&self, out: &mut String, decimals: usize) {
        (**self).write_cell(out, decimals)
    }
}

/// A missing value is an empty cell (pandas and polars read it as null).
impl<T: Cell> Cell for Option<T> {
    fn write_cell(&self, out: &mut String, decimals: usize) {
        if let Some(v) = self {
            v.write_cell(out, decimals);
        }
    }
}

/// A row type of a CSV table: its header and, for each row, one cell per column.
pub trait Record {
    /// Column names, with units.
    const HEADER: &'static [&'static str];
    /// Calls `cell` once per column, in header order.
    fn cells(&self, cell: &mut dyn FnMut(&dyn Cell));
}

impl<T: Record> Record for &T {
    const HEADER: &'static [&'static str] = T::HEADER;
    fn cells(&self, cell: &mut dyn FnMut(&dyn Cell)) {
        (**self).cells(cell)
    }
}

/// Declares a [`Record`]: `csv_record!(Type as r { "column_unit" => expression of r, ... })`.
/// Every expression is a [`Cell`]: a number, text, a bool, an `Option`, or [`Fixed`].
#[macro_export]
macro_rules! csv_record {
    ($ty:ty as $r:ident { $($name:literal => $value:expr),+ $(,)? }) => {
        impl $crate::io::csv::Record for $ty {
            const HEADER: &'static [&'static str] = &[$($name),+];
            fn cells(&self, cell: &mut dyn FnMut(&dyn $crate::io::csv::Cell)) {
                let $r = self;
                $( cell(&$value); )+
            }
        }
    };
}

/// Appends one CSV line for `fields` (RFC 4180 quoting where needed).
fn push_line(out: &mut Vec<u8>, fields: &[String]) {
    for (i, f) in fields.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        if f.contains([',', '"', '\n', '\r']) {
            out.push(b'"');
            out.extend_from_slice(f.replace('"', "\"\"").as_bytes());
            out.push(b'"');
        } else {
            out.extend_from_slice(f.as_bytes());
        }
    }
    out.push(b'\n');
}

/// The CSV text of `rows`, header first.
pub fn to_bytes<R: Record>(rows: &[R]) -> Vec<u8> {
    let header: Vec<String> = R::HEADER.iter().map(|h| h.to_string()).collect();
    let decimals: Vec<usize> = R::HEADER.iter().map(|h| decimals_for(h)).collect();
    let mut out = Vec::new();
    push_line(&mut out, &header);
    let mut fields: Vec<String> = Vec::with_capacity(header.len());
    for row in rows {
        fields.clear();
        row.cells(&mut |c| {
            let mut s = String::new();
            c.write_cell(&mut s, decimals.get(fields.len()).copied().unwrap_or(6));
            fields.push(s);
        });
        debug_assert_eq!(fields.len(), header.len(), "one cell per column");
        push_line(&mut out, &fields);
    }
    out
}

/// The CSV text of a table whose columns are known only at run time (e.g. one column per
/// swept key): `header`, then `rows` of as many cells.
pub fn table_bytes(header: &[String], rows: &[Vec<String>]) -> Vec<u8> {
    let mut out = Vec::new();
    push_line(&mut out, header);
    for row in rows {
        debug_assert_eq!(row.len(), header.len(), "one cell per column");
        push_line(&mut out, row);
    }
    out
}

/// Writes `rows` to `path` atomically.
pub fn write<R: Record>(path: &Path, rows: &[R]) -> Result<(), IoError> {
    write_atomic(path, &to_bytes(rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Row {
        name: &'static str,
        v: Option<f64>,
        n: usize,
    }
    crate::csv_record!(Row as r { "name" => r.name, "v_m" => r.v, "n" => r.n, "mm" => Fixed(r.v.unwrap_or(f64::NAN) * 1e3, 1) });

    #[test]
    fn header_and_cells_come_from_one_declaration() {
        let rows = [
            Row {
                name: "a,b",
                v: Some(0.1),
                n: 3,
            },
            Row {
                name: "c",
                v: None,
                n: 0,
            },
        ];
        assert_eq!(
            String::from_utf8(to_bytes(&rows)).unwrap(),
            "name,v_m,n,mm\n\"a,b\",0.100000,3,100.0\nc,,0,\n"
        );
        let empty: [Row; 0] = [];
        assert_eq!(to_bytes(&empty), b"name,v_m,n,mm\n");
    }

    #[test]
    fn a_columns_unit_sets_its_decimals_longest_suffix_first() {
        assert_eq!(decimals_for("error_m"), 6);
        assert_eq!(decimals_for("stiffness_n_per_m"), 1);
        assert_eq!(decimals_for("speed_m_per_s"), 4);
        assert_eq!(decimals_for("duration_s"), 3);
        assert_eq!(decimals_for("force_n"), 3);
        assert_eq!(decimals_for("torque_rate_max_nm_per_ms"), 4);
        assert_eq!(decimals_for("success_rate"), 6);
        struct Undefined(usize, f64);
        crate::csv_record!(Undefined as u { "i" => u.0, "x_m" => u.1 });
        let rows = [
            Undefined(0, f64::NAN),
            Undefined(1, f64::INFINITY),
            Undefined(2, -1e-9),
        ];
        assert_eq!(to_bytes(&rows), b"i,x_m\n0,\n1,\n2,0.000000\n");
    }
}
