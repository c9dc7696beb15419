//! The authors' `.npz` recordings (their SIMPLe repository, `data/`): reading them under caps
//! checked before anything is allocated (header size, shape, dtype), and writing them in the
//! same layout.

use std::path::Path;

use super::demo::{DemoError, Demonstration, MAX_SAMPLES};
use super::recording::{format_err, io_err, ArmDemo, Recording};
use crate::robot::Side;

impl Recording {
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
        use std::io::Read;
        let file = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
        let size = file.metadata().map_err(|e| io_err(path, e))?.len();
        // zip finds its directory by reading the file backwards a few bytes at a time, and
        // each seek empties a `BufReader`: on a file that is not a zip, ~65 000 reads and
        // seeks (the 64 KiB its directory's comment may take). A file of a size every real
        // recording has is read whole first, and searched in memory.
        if size <= IN_MEMORY_BYTES {
            let mut bytes = Vec::with_capacity(size as usize);
            file.take(IN_MEMORY_BYTES + 1)
                .read_to_end(&mut bytes)
                .map_err(|e| io_err(path, e))?;
            if bytes.len() as u64 <= IN_MEMORY_BYTES {
                let reader = std::io::Cursor::new(bytes);
                return read_npz_arrays(reader, path, rate_hz, single_side);
            }
            // It grew meanwhile (or is no regular file): read as a stream, as a large one is.
        }
        let file = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
        read_npz_arrays(std::io::BufReader::new(file), path, rate_hz, single_side)
    }
}

/// Files up to this size are read whole before zip opens them, bytes: 64 MiB, over 8 minutes
/// of two arms at 1 kHz stored as float64 (16 rows, 128 kB/s); a larger file (up to the caps)
/// is read as a stream.
const IN_MEMORY_BYTES: u64 = 64 << 20;

/// [`Recording::read_npz`] on the file's bytes.
fn read_npz_arrays<R: std::io::Read + std::io::Seek>(
    reader: R,
    path: &Path,
    rate_hz: f64,
    single_side: Side,
) -> Result<Recording, DemoError> {
    let mut npz = zip::ZipArchive::new(reader).map_err(|e| {
        let e = std::io::Error::new(std::io::ErrorKind::InvalidData, e.to_string());
        io_err(path, e)
    })?;
    let dual = npz
        .file_names()
        .filter_map(npyz::npz::array_name_from_file_name)
        .any(|n| n == "recorded_traj_dual");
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

impl Recording {
    /// Writes the authors' `.npz` format: dual (right arm first) for two arms, single-arm for
    /// one. The commanded stiffness arrays are not written. The file is written atomically;
    /// its entries are deflated, as by numpy's `savez_compressed`, and dated 1980-01-01 (zip's
    /// first date), so that the same recording gives the same bytes.
    pub fn write_npz(&self, path: &Path) -> Result<(), DemoError> {
        use npyz::WriterBuilder;
        use std::io::Write;
        let mut order: Vec<&(Side, ArmDemo)> = self.arms.iter().collect();
        order.sort_by_key(|(s, _)| *s != Side::Right);
        let dual = order.len() == 2;
        let suffix = if dual { "_dual" } else { "" };
        let n = order.first().map_or(0, |(_, d)| d.len());
        let tmp = path.with_extension(format!("npz.tmp-{}", std::process::id()));
        let result = (|| -> std::io::Result<()> {
            let file = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
            let mut npz = zip::ZipWriter::new(file);
            let mut put = |name: &str, rows: Vec<Vec<f64>>| -> std::io::Result<()> {
                let options = zip::write::FileOptions::default()
                    .compression_method(zip::CompressionMethod::Deflated);
                npz.start_file(npyz::npz::file_name_from_array_name(name), options)?;
                let mut w = npyz::WriteOptions::<f64>::new()
                    .default_dtype()
                    .shape(&[rows.len() as u64, n as u64])
                    .writer(&mut npz)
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
            npz.finish()?.flush()?;
            std::fs::rename(&tmp, path)
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result.map_err(|e| io_err(path, e))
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
fn read_npz_array<R: std::io::Read + std::io::Seek>(
    npz: &mut zip::ZipArchive<R>,
    path: &Path,
    name: &str,
    rows: usize,
) -> Result<Vec<Vec<f64>>, DemoError> {
    use std::io::Read;
    let bad = |problem: String| format_err(path, format!("`{name}`: {problem}"));
    let file_name = npyz::npz::file_name_from_array_name(name);
    let mut entry = match npz.by_name(&file_name) {
        Ok(entry) => entry,
        Err(zip::result::ZipError::FileNotFound) => {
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
