//! Tidy CSV from typed records: a record type declares its columns once, with the unit in each
//! column name (`_m`, `_s`, `_n`, `_n_per_m`, ...), and the same declaration writes the header
//! and every row, so the two cannot drift apart. Text is made only here, at the writer.
//!
//! ```
//! use simple_bimanual::io::csv::{self, Fixed};
//! struct Sample { t: f64, x: f64, ok: bool }
//! simple_bimanual::csv_record!(Sample as s {
//!     "t_s" => Fixed(s.t, 3),
//!     "x_m" => s.x,
//!     "ok" => s.ok,
//! });
//! let rows = [Sample { t: 0.5, x: 0.25, ok: true }];
//! assert_eq!(csv::to_bytes(&rows), b"t_s,x_m,ok\n0.500,0.25,true\n");
//! ```

use std::path::Path;

use super::atomic::{write_atomic, IoError};
use super::number::{exact, fixed};

/// A value that can fill one CSV cell.
pub trait Cell {
    /// Appends the cell's text (without quoting: the writer quotes).
    fn write_cell(&self, out: &mut String);
}

/// A number written with a fixed count of decimals (see [`fixed`]); NaN writes an empty cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fixed(pub f64, pub usize);

impl Cell for Fixed {
    fn write_cell(&self, out: &mut String) {
        if !self.0.is_nan() {
            out.push_str(&fixed(self.0, self.1));
        }
    }
}

/// Floats are written in the shortest form that reads back exactly.
impl Cell for f64 {
    fn write_cell(&self, out: &mut String) {
        out.push_str(&exact(*self));
    }
}

macro_rules! display_cell {
    ($($t:ty),*) => {$(
        impl Cell for $t {
            fn write_cell(&self, out: &mut String) {
                use std::fmt::Write as _;
                let _ = write!(out, "{self}");
            }
        }
    )*};
}
display_cell!(usize, u64, u32, i64, i32, bool, str, String);

impl<T: Cell + ?Sized> Cell for &T {
    fn write_cell(&self, out: &mut String) {
        (**self).write_cell(out)
    }
}

/// A missing value is an empty cell (pandas and polars read it as null).
impl<T: Cell> Cell for Option<T> {
    fn write_cell(&self, out: &mut String) {
        if let Some(v) = self {
            v.write_cell(out);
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
    let mut out = Vec::new();
    push_line(&mut out, &header);
    let mut fields: Vec<String> = Vec::with_capacity(header.len());
    for row in rows {
        fields.clear();
        row.cells(&mut |c| {
            let mut s = String::new();
            c.write_cell(&mut s);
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
            "name,v_m,n,mm\n\"a,b\",0.1,3,100.0\nc,,0,\n"
        );
        let empty: [Row; 0] = [];
        assert_eq!(to_bytes(&empty), b"name,v_m,n,mm\n");
    }
}
