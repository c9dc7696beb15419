//! Robot demonstrations on disk: our CSV, and the authors' `.npz` recordings.
//!
//! A recording holds, per arm, the end-effector position in that arm's base frame (m), its
//! orientation (w, x, y, z) and the gripper width (m), sampled at a fixed rate; timestamps are
//! explicit in our CSV and implied by `--rate` for the `.npz` files, which store none.
//!
//! Our CSV: `t_s`, then per arm `<arm>_x_m, <arm>_y_m, <arm>_z_m, <arm>_qw, <arm>_qx, <arm>_qy,
//! <arm>_qz, <arm>_gripper_m`, with `<arm>` = left or right. A single-arm file may leave the
//! prefix out.
//!
//! The authors' `.npz` formats (their SIMPLe repository, `data/`; described with the fixtures in
//! `tests/data/simple-recordings/PROVENANCE.md`): single arm `recorded_traj` (3, N),
//! `recorded_ori` (4, N), `recorded_gripper` (1, N) and optionally the commanded stiffness;
//! dual `recorded_traj_dual` (6, N) etc. with the right arm first.

use std::path::Path;

use super::demo::{open_csv, DemoError, Demonstration, CSV_LIMITS, MAX_SAMPLES};
use crate::robot::Side;

/// One arm's demonstration with orientation and gripper (all three always present).
pub type ArmDemo = Demonstration<3>;

/// Demonstrations of one or two arms, sampled together.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Recording {
    /// Each arm's demonstration in its own base frame, in column order.
    pub arms: Vec<(Side, ArmDemo)>,
}

fn format_err(path: &Path, message: impl Into<String>) -> DemoError {
    DemoError::format(path, None, message)
}

fn line_err(path: &Path, line: usize, message: impl Into<String>) -> DemoError {
    DemoError::format(path, Some(line), message)
}

fn io_err(path: &Path, source: std::io::Error) -> DemoError {
    DemoError::Io {
        path: path.to_owned(),
        source,
    }
}

impl Recording {
    /// The demonstration of the arm on `side`, if recorded.
    pub fn arm(&self, side: Side) -> Option<&ArmDemo> {
        self.arms.iter().find(|(s, _)| *s == side).map(|(_, d)| d)
    }

    /// Checks that every arm has orientations and grippers, the same length and times.
    pub fn validate(&self, path: &Path) -> Result<(), DemoError> {
        let Some((_, first)) = self.arms.first() else {
            return Err(format_err(path, "no arm in the recording"));
        };
        for (side, d) in &self.arms {
            let n = d.len();
            if n < 2 {
                return Err(format_err(
                    path,
                    format!("{} arm: fewer than two samples", side.name()),
                ));
            }
            if d.orientations.as_ref().map(Vec::len) != Some(n)
                || d.gripper.as_ref().map(Vec::len) != Some(n)
            {
                return Err(format_err(
                    path,
                    format!("{} arm: orientation or gripper missing", side.name()),
                ));
            }
            if d.times != first.times {
                return Err(format_err(path, "arms are not sampled at the same times"));
            }
            for (i, w) in d.times.windows(2).enumerate() {
                if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                    return Err(format_err(
                        path,
                        format!("time does not increase at sample {}", i + 1),
                    ));
                }
            }
            let bad = d
                .positions
                .iter()
                .flatten()
                .chain(d.orientations.iter().flatten().flatten())
                .chain(d.gripper.iter().flatten())
                .any(|v| !v.is_finite());
            if bad {
                return Err(format_err(
                    path,
                    format!("{} arm: a value is not finite", side.name()),
                ));
            }
        }
        Ok(())
    }

    /// Reads our CSV. Columns are looked up by name; a missing one is an error naming it. The
    /// file is read under [`CSV_LIMITS`]: at most [`MAX_SAMPLES`] samples.
    pub fn read_csv(path: &Path) -> Result<Recording, DemoError> {
        let mut reader = open_csv(path, CSV_LIMITS)?;
        let headers = reader
            .headers()
            .map_err(|e| format_err(path, e.to_string()))?
            .clone();
        let col = |name: &str| headers.iter().position(|h| h == name);
        let t_col = col("t_s")
            .or_else(|| col("t"))
            .ok_or_else(|| format_err(path, "no column `t_s`"))?;
        // Which arms are present: prefixed columns, or one unprefixed arm (reported as right
        // unless the caller re-labels it).
        let mut layouts: Vec<(Side, String)> = Side::BOTH
            .iter()
            .filter(|s| col(&format!("{}x_m", s.prefix())).is_some())
            .map(|s| (*s, s.prefix().to_owned()))
            .collect();
        if layouts.is_empty() {
            layouts.push((Side::Right, String::new()));
        }
        let mut cols = Vec::new();
        for (side, prefix) in &layouts {
            let mut c = Vec::new();
            for field in ["x_m", "y_m", "z_m", "qw", "qx", "qy", "qz", "gripper_m"] {
                let name = format!("{prefix}{field}");
                c.push(col(&name).ok_or_else(|| format_err(path, format!("no column `{name}`")))?);
            }
            cols.push((*side, c));
        }
        let mut times = Vec::new();
        let mut data: Vec<Vec<[f64; 8]>> = vec![Vec::new(); cols.len()];
        for (row, record) in reader.records().enumerate() {
            let line = row + 2;
            let record = record.map_err(|e| line_err(path, line, e.to_string()))?;
            let num = |c: usize| -> Result<f64, DemoError> {
                let s = record.get(c).unwrap_or("");
                match s.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(line_err(
                        path,
                        line,
                        format!("{s:?} is not a finite number"),
                    )),
                }
            };
            times.push(num(t_col)?);
            for (k, (_, c)) in cols.iter().enumerate() {
                let mut v = [0.0; 8];
                for (j, &ci) in c.iter().enumerate() {
                    v[j] = num(ci)?;
                }
                data[k].push(v);
            }
        }
        if times.is_empty() {
            return Err(format_err(path, "the file has no samples"));
        }
        let arms = cols
            .iter()
            .zip(data)
            .map(|((side, _), rows)| {
                let mut d = Demonstration::new(
                    times.clone(),
                    rows.iter().map(|v| [v[0], v[1], v[2]]).collect(),
                );
                d.orientations = Some(rows.iter().map(|v| [v[3], v[4], v[5], v[6]]).collect());
                d.gripper = Some(rows.iter().map(|v| v[7]).collect());
                (*side, d)
            })
            .collect();
        let rec = Recording { arms };
        rec.validate(path)?;
        Ok(rec)
    }

    /// Our CSV text (prefixed columns for every arm), every number in its shortest exact form.
    pub fn to_csv(&self) -> Vec<u8> {
        self.csv_with(|v| format!("{v}"))
    }

    /// Our CSV text with `decimals` fixed decimals (6: µm and 1e-6 of a quaternion), for
    /// result files; times keep their exact form.
    pub fn to_csv_fixed(&self, decimals: usize) -> Vec<u8> {
        self.csv_with(|v| crate::io::number::fixed(v, decimals))
    }

    fn csv_with(&self, num: impl Fn(f64) -> String) -> Vec<u8> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let mut header = vec!["t_s".to_owned()];
        for (side, _) in &self.arms {
            for field in ["x_m", "y_m", "z_m", "qw", "qx", "qy", "qz", "gripper_m"] {
                header.push(format!("{}{field}", side.prefix()));
            }
        }
        w.write_record(&header).expect("in-memory CSV");
        let n = self.arms.first().map_or(0, |(_, d)| d.len());
        for i in 0..n {
            let mut row = vec![format!("{}", self.arms[0].1.times[i])];
            for (_, d) in &self.arms {
                let p = d.positions[i];
                let q = d
                    .orientations
                    .as_ref()
                    .map_or([1.0, 0.0, 0.0, 0.0], |o| o[i]);
                let g = d.gripper.as_ref().map_or(0.0, |g| g[i]);
                for v in [p[0], p[1], p[2], q[0], q[1], q[2], q[3], g] {
                    row.push(num(v));
                }
            }
            w.write_record(&row).expect("in-memory CSV");
        }
        w.into_inner().expect("in-memory CSV")
    }

    /// Writes [`Self::to_csv`] to `path`, atomically.
    pub fn write_csv(&self, path: &Path) -> Result<(), crate::io::IoError> {
        crate::io::write_atomic(path, &self.to_csv())
    }

    /// Reads an authors' `.npz`: the dual format if it has `recorded_traj_dual`, else the
    /// single-arm format (labelled `single_side`). Samples are `1/rate` s apart from t = 0.
    ///
    /// Each array's header is read and checked before its data: a header of at most
    /// [`MAX_NPY_HEADER_BYTES`], a `(rows, N)` shape with N at most [`MAX_SAMPLES`], and a
    /// little-endian float64, float32, int64 or int32 dtype. A header that claims more is
    /// refused before anything is allocated for the data.
    pub fn read_npz(path: &Path, rate_hz: f64, single_side: Side) -> Result<Recording, DemoError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(format_err(
                path,
                format!("the rate {rate_hz} Hz is not positive"),
            ));
        }
        let mut npz = npyz::npz::NpzArchive::open(path).map_err(|e| io_err(path, e))?;
        let dual = npz.array_names().any(|n| n == "recorded_traj_dual");
        let mut read = |name: &str, rows: usize| read_npz_array(&mut npz, path, name, rows);
        let (suffix, sides): (&str, Vec<Side>) = if dual {
            ("_dual", vec![Side::Right, Side::Left])
        } else {
            ("", vec![single_side])
        };
        let k = sides.len();
        let traj = read(&format!("recorded_traj{suffix}"), 3 * k)?;
        let ori = read(&format!("recorded_ori{suffix}"), 4 * k)?;
        let grip = read(&format!("recorded_gripper{suffix}"), k)?;
        let n = traj[0].len();
        if ori[0].len() != n || grip[0].len() != n {
            return Err(format_err(path, "arrays have different numbers of samples"));
        }
        let times: Vec<f64> = (0..n).map(|i| i as f64 / rate_hz).collect();
        let mut arms = Vec::new();
        for (a, side) in sides.iter().enumerate() {
            let mut d = Demonstration::new(
                times.clone(),
                (0..n)
                    .map(|i| [traj[3 * a][i], traj[3 * a + 1][i], traj[3 * a + 2][i]])
                    .collect(),
            );
            d.orientations = Some(
                (0..n)
                    .map(|i| {
                        [
                            ori[4 * a][i],
                            ori[4 * a + 1][i],
                            ori[4 * a + 2][i],
                            ori[4 * a + 3][i],
                        ]
                    })
                    .collect(),
            );
            d.gripper = Some(grip[a].clone());
            arms.push((*side, d));
        }
        // Our convention lists the left arm first.
        arms.sort_by_key(|(s, _)| *s != Side::Left);
        let rec = Recording { arms };
        rec.validate(path)?;
        Ok(rec)
    }

    /// Writes the authors' `.npz` format: dual (right arm first) for two arms, single-arm for
    /// one. The commanded stiffness arrays are not written. The file is written atomically.
    pub fn write_npz(&self, path: &Path) -> Result<(), DemoError> {
        use npyz::WriterBuilder;
        let mut order: Vec<&(Side, ArmDemo)> = self.arms.iter().collect();
        order.sort_by_key(|(s, _)| *s != Side::Right);
        let dual = order.len() == 2;
        let suffix = if dual { "_dual" } else { "" };
        let n = order.first().map_or(0, |(_, d)| d.len());
        let tmp = path.with_extension(format!("npz.tmp-{}", std::process::id()));
        let result = (|| -> std::io::Result<()> {
            let mut npz = npyz::npz::NpzWriter::create(&tmp)?;
            let mut put = |name: &str, rows: Vec<Vec<f64>>| -> std::io::Result<()> {
                let mut w = npz
                    .array::<f64>(name, Default::default())?
                    .default_dtype()
                    .shape(&[rows.len() as u64, n as u64])
                    .begin_nd()?;
                for r in &rows {
                    w.extend(r.iter().copied())?;
                }
                w.finish()
            };
            let mut traj = Vec::new();
            let mut ori = Vec::new();
            let mut grip = Vec::new();
            for (_, d) in &order {
                for k in 0..3 {
                    traj.push(d.positions.iter().map(|p| p[k]).collect());
                }
                let o = d
                    .orientations
                    .clone()
                    .unwrap_or_else(|| vec![[1.0, 0.0, 0.0, 0.0]; n]);
                for k in 0..4 {
                    ori.push(o.iter().map(|q| q[k]).collect());
                }
                grip.push(d.gripper.clone().unwrap_or_else(|| vec![0.0; n]));
            }
            put(&format!("recorded_traj{suffix}"), traj)?;
            put(&format!("recorded_ori{suffix}"), ori)?;
            put(&format!("recorded_gripper{suffix}"), grip)?;
            drop(npz);
            std::fs::rename(&tmp, path)
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result.map_err(|e| io_err(path, e))
    }

    /// Reads a file by extension: `.npz` (authors') or our CSV, under the caps of
    /// [`Recording::read_npz`] and [`Recording::read_csv`].
    pub fn read(path: &Path, rate_hz: f64, single_side: Side) -> Result<Recording, DemoError> {
        let mut rec = if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("npz"))
        {
            Recording::read_npz(path, rate_hz, single_side)?
        } else {
            Recording::read_csv(path)?
        };
        // A single-arm file stands for the arm it was given for.
        if rec.arms.len() == 1 {
            rec.arms[0].0 = single_side;
        }
        Ok(rec)
    }
}

/// Longest `.npy` header read, bytes. numpy's own reader refuses longer ones by default
/// (`max_header_size`, 10 000) and writes 118 bytes for these arrays; the header is read into
/// memory, so its length, which the file states, must be checked first.
pub const MAX_NPY_HEADER_BYTES: usize = 10_000;

/// The dtypes the authors' files use (float64; the gripper sometimes as int64) and the two
/// narrower ones numpy writes for the same data.
const NPY_DTYPES: [&str; 4] = ["<f8", "<f4", "<i8", "<i4"];

/// Reads array `name` of an `.npz` as `rows` rows of N samples, checking its header first:
/// see [`Recording::read_npz`].
fn read_npz_array(
    npz: &mut npyz::npz::NpzArchive<std::io::BufReader<std::fs::File>>,
    path: &Path,
    name: &str,
    rows: usize,
) -> Result<Vec<Vec<f64>>, DemoError> {
    use std::io::Read;
    let bad = |problem: String| format_err(path, format!("`{name}`: {problem}"));
    let file_name = npyz::npz::file_name_from_array_name(name);
    let mut entry = match npz.zip_archive().by_name(&file_name) {
        Ok(entry) => entry,
        Err(npyz::zip::result::ZipError::FileNotFound) => {
            return Err(format_err(path, format!("no array `{name}`")))
        }
        Err(e) => return Err(bad(e.to_string())),
    };
    // The preamble: magic, version, header length (2 bytes in format 1.0, 4 after).
    let mut preamble = vec![0u8; 8];
    entry
        .read_exact(&mut preamble)
        .map_err(|e| bad(format!("not an .npy array ({e})")))?;
    if &preamble[..6] != b"\x93NUMPY" {
        return Err(bad("not an .npy array (no magic string)".to_owned()));
    }
    let length_bytes = match preamble[6] {
        1 => 2,
        2 | 3 => 4,
        v => return Err(bad(format!("unsupported .npy format version {v}"))),
    };
    let mut length = [0u8; 4];
    entry
        .read_exact(&mut length[..length_bytes])
        .map_err(|e| bad(format!("truncated header ({e})")))?;
    preamble.extend_from_slice(&length[..length_bytes]);
    let header_len = u32::from_le_bytes(length) as usize;
    if header_len > MAX_NPY_HEADER_BYTES {
        return Err(bad(format!(
            "the header claims {header_len} bytes, more than {MAX_NPY_HEADER_BYTES}"
        )));
    }
    let mut header = vec![0u8; header_len];
    entry
        .read_exact(&mut header)
        .map_err(|e| bad(format!("truncated header ({e})")))?;
    let n = check_npy_header(&header, rows).map_err(bad)?;
    preamble.extend_from_slice(&header);
    let parsed = npyz::NpyHeader::from_reader(preamble.as_slice())
        .map_err(|e| bad(format!("bad header ({e})")))?;
    let order = parsed.order();
    let descr = parsed.dtype().descr();
    let file = npyz::NpyFile::with_header(parsed, entry);
    let data = |e: std::io::Error| bad(e.to_string());
    let flat: Vec<f64> = match descr.trim_matches('\'') {
        "<i8" => file
            .into_vec::<i64>()
            .map_err(data)?
            .into_iter()
            .map(|v| v as f64)
            .collect(),
        "<i4" => file
            .into_vec::<i32>()
            .map_err(data)?
            .into_iter()
            .map(f64::from)
            .collect(),
        "<f4" => file
            .into_vec::<f32>()
            .map_err(data)?
            .into_iter()
            .map(f64::from)
            .collect(),
        _ => file.into_vec::<f64>().map_err(data)?,
    };
    if flat.len() != rows * n {
        return Err(bad(format!("{} values, expected {rows} × {n}", flat.len())));
    }
    Ok((0..rows)
        .map(|r| {
            (0..n)
                .map(|c| match order {
                    npyz::Order::C => flat[r * n + c],
                    npyz::Order::Fortran => flat[c * rows + r],
                })
                .collect()
        })
        .collect())
}

/// Checks an `.npy` header's text (a Python dict literal) before npyz reads it: a dtype of
/// [`NPY_DTYPES`], the order flag, and a `(rows, N)` shape with N ≤ [`MAX_SAMPLES`] (npyz
/// multiplies the dimensions unchecked). Returns N.
fn check_npy_header(header: &[u8], rows: usize) -> Result<usize, String> {
    use py_literal::Value;
    let text = std::str::from_utf8(header).map_err(|_| "the header is not text".to_owned())?;
    let value: Value = text
        .trim_end()
        .parse()
        .map_err(|_| "the header is not a Python dict literal".to_owned())?;
    let Value::Dict(entries) = value else {
        return Err("the header is not a Python dict literal".to_owned());
    };
    let get = |key: &str| {
        entries
            .iter()
            .find(|(k, _)| matches!(k, Value::String(s) if s == key))
            .map(|(_, v)| v)
            .ok_or_else(|| format!("the header has no `{key}`"))
    };
    match get("descr")? {
        Value::String(d) if NPY_DTYPES.contains(&d.as_str()) => {}
        other => {
            return Err(format!(
                "dtype {other} is not one of {}",
                NPY_DTYPES.join(", ")
            ))
        }
    }
    if !matches!(get("fortran_order")?, Value::Boolean(_)) {
        return Err("`fortran_order` is not True or False".to_owned());
    }
    let dims: Vec<u64> = match get("shape")? {
        Value::Tuple(dims) => dims
            .iter()
            .map(|d| match d {
                Value::Integer(i) => i.to_string().parse::<u64>().ok(),
                _ => None,
            })
            .collect::<Option<_>>()
            .ok_or_else(|| "the shape is not a tuple of sizes".to_owned())?,
        _ => return Err("the shape is not a tuple of sizes".to_owned()),
    };
    match dims.as_slice() {
        [r, n] if *r == rows as u64 && *n <= MAX_SAMPLES as u64 => Ok(*n as usize),
        [r, n] if *r == rows as u64 => Err(format!(
            "{n} samples, more than {MAX_SAMPLES} (an hour at 1 kHz)"
        )),
        _ => Err(format!("shape {dims:?}, expected ({rows}, N)")),
    }
}
