//! The fuzzing harness shared by `tests/fuzz_loaders.rs`: every loader of a user file, how one
//! input is run through it (in a thread, against a deadline), and what counts as passing.
//!
//! A loader passes an input when it returns within [`DEADLINE`] without panicking, and either
//! loads it or refuses it with an error that the command line reports as bad input (exit
//! code 2, [`simple_bimanual::app::EXIT_BAD_INPUT`]). Adding a loader is one more entry in
//! [`loaders`]: a name, the file name the input is written under (the extension chooses the
//! format where a loader dispatches on it), the load function (any `Fn(&Path) -> Result<_, E>`
//! with `E: Into<CliError>`) and its valid seed files, plus a `fuzz_loader` call with its case
//! counts in `tests/fuzz_loaders.rs` (a test there fails if it is missing).

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use simple_bimanual::app::{CliError, EXIT_BAD_INPUT};

/// How long one load may take before it counts as a hang. Generous on purpose: this is a hang
/// check on a loaded 2-core machine, not a timing test (a valid scene loads in about 50 ms).
pub const DEADLINE: Duration = Duration::from_secs(10);

/// A load function: reads the file at the path, keeps nothing.
pub type LoadFn = Arc<dyn Fn(&Path) -> Result<(), CliError> + Send + Sync>;

/// One loader of user files.
#[derive(Clone)]
pub struct Loader {
    /// Name in reports and failure messages.
    pub name: &'static str,
    /// The file name the input is written under.
    pub file_name: &'static str,
    /// The load.
    pub load: LoadFn,
    /// Valid files to mutate (their contents).
    pub seeds: Vec<Vec<u8>>,
    /// Tokens worth inserting (a fuzzer's dictionary): syntax and pathological values.
    pub dictionary: Vec<Vec<u8>>,
}

impl Loader {
    /// A loader from any function whose error the command line can report.
    pub fn new<T, E>(
        name: &'static str,
        file_name: &'static str,
        load: impl Fn(&Path) -> Result<T, E> + Send + Sync + 'static,
        seeds: Vec<Vec<u8>>,
    ) -> Loader
    where
        E: Into<CliError>,
    {
        Loader {
            name,
            file_name,
            load: Arc::new(move |p: &Path| load(p).map(drop).map_err(Into::into)),
            seeds,
            dictionary: Vec::new(),
        }
    }

    /// The same loader with a dictionary of tokens for the mutator.
    pub fn with_dictionary(mut self, tokens: &[&[u8]]) -> Loader {
        self.dictionary = tokens.iter().map(|t| t.to_vec()).collect();
        self
    }
}

/// What a loader did with one input that it handled correctly.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verdict {
    /// It loaded.
    Loaded,
    /// It refused with a bad-input error; the message.
    Refused(String),
}

/// Runs `f` on a new thread and waits for it at most `deadline`. `Err` says why it failed: it
/// panicked (with the panic's message) or did not return in time (the thread is then left
/// behind; the test fails anyway).
pub fn within_deadline<T: Send + 'static>(
    what: &str,
    deadline: Duration,
    f: impl FnOnce() -> T + Send + 'static,
) -> Result<T, String> {
    let (tx, rx) = std::sync::mpsc::channel();
    let handle = std::thread::Builder::new()
        .name(format!("fuzz {what}"))
        .spawn(move || {
            let out = f();
            let _ = tx.send(());
            out
        })
        .map_err(|e| format!("{what}: cannot spawn a thread: {e}"))?;
    match rx.recv_timeout(deadline) {
        // Sent just before returning, or dropped by a panic: join at once either way.
        Ok(()) | Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
            handle.join().map_err(|payload| {
                let text = payload
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "(no message)".to_owned());
                format!("{what} panicked: {text}")
            })
        }
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => Err(format!(
            "{what} did not return within {} s",
            deadline.as_secs()
        )),
    }
}

/// Writes `bytes` as the loader's file in `dir`, loads it and checks the outcome: no panic, no
/// hang, and an error (if any) of the bad-input kind.
pub fn run_one(loader: &Loader, dir: &Path, bytes: &[u8]) -> Result<Verdict, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join(loader.file_name);
    std::fs::write(&path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    run_path(loader, &path)
}

/// As [`run_one`], for a file that is already there (a device, a FIFO, a huge file).
pub fn run_path(loader: &Loader, path: &Path) -> Result<Verdict, String> {
    let load = loader.load.clone();
    let owned = path.to_owned();
    let result = within_deadline(loader.name, DEADLINE, move || load(&owned))?;
    match result {
        Ok(()) => Ok(Verdict::Loaded),
        Err(e) if e.code == EXIT_BAD_INPUT => Ok(Verdict::Refused(e.to_string())),
        Err(e) => Err(format!(
            "{}: refused with exit code {} instead of {EXIT_BAD_INPUT} (bad input): {e}",
            loader.name, e.code
        )),
    }
}

/// Asserts that the loader refuses `bytes` (garbage must not load) as bad input; returns the
/// message.
pub fn assert_refused(loader: &Loader, dir: &Path, bytes: &[u8]) -> String {
    match run_one(loader, dir, bytes) {
        Ok(Verdict::Refused(message)) => message,
        Ok(Verdict::Loaded) => panic!("{}: loaded garbage {:?}", loader.name, preview(bytes)),
        Err(e) => panic!("{e} (input {:?})", preview(bytes)),
    }
}

/// The start of an input, for failure messages.
pub fn preview(bytes: &[u8]) -> String {
    let head = &bytes[..bytes.len().min(200)];
    format!(
        "{}{} ({} bytes)",
        String::from_utf8_lossy(head),
        if bytes.len() > head.len() { "…" } else { "" },
        bytes.len()
    )
}

/// A scratch folder for one test, removed by the caller when it passes.
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("simple-fuzz-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// Every loader of a user file, with its valid seeds.
pub fn loaders() -> Vec<Loader> {
    use simple_bimanual::experiment::sweep::Sweep;
    use simple_bimanual::experiment::{registry, Plan};
    use simple_bimanual::io::layered::Layers;
    use simple_bimanual::mujoco::Model;
    use simple_bimanual::policy::{letters, Demonstration, Recording};
    use simple_bimanual::robot::Side;

    let models: Vec<Vec<u8>> = ["dual_panda", "crate", "crate_high", "handover"]
        .iter()
        .map(|m| std::fs::read(super::repo_path(&format!("models/{m}.xml"))).expect("model"))
        .collect();
    let npz: Vec<Vec<u8>> = ["dual_last", "panda_left_last", "panda_right_last"]
        .iter()
        .map(|f| std::fs::read(super::recordings_dir().join(format!("{f}.npz"))).expect("npz"))
        .collect();
    let recording_csv = recording_csv_seeds();
    let letter_csv = vec![letters::letter_b().to_csv()];
    let waypoints = vec![
        b"x_m,y_m,z_m\n0.5,0.0,0.4\n0.55,0.1,0.35\n0.6,-0.05,0.3\n".to_vec(),
        b"x_m,y_m,z_m,qw,qx,qy,qz\n0.5,0,0.4,0,1,0,0\n0.45,0.05,0.5,0,1,0,0\n".to_vec(),
    ];
    let xml_tokens: &[&[u8]] = &[
        b"<",
        b">",
        b"/>",
        b"</body>",
        b"<body>",
        b"</worldbody>",
        b"<!--",
        b"-->",
        b"<![CDATA[",
        b"&amp;",
        b"&#0;",
        b"\"",
        b"nan",
        b"inf",
        b"-inf",
        b"1e308",
        b"-1e308",
        b"1e-320",
        b"99999999999",
        b"<size nkey=\"100000000\"/>",
        b"<size njmax=\"2000000000\" nconmax=\"2000000000\"/>",
        b"<size nstack=\"2000000000\"/>",
        b"<size nuser_geom=\"100000000\"/>",
        b"<size nuserdata=\"2000000000\"/>",
        b"<composite type=\"particle\" count=\"200 200 200\" spacing=\"0.01\"><geom size=\"0.001\"/></composite>",
        b"<worldbody><composite type=\"particle\" count=\"200 200 200\" spacing=\"0.01\"><geom size=\"0.001\"/></composite></worldbody>",
        b"<worldbody><body><freejoint/><composite type=\"grid\" count=\"2000 2000 1\" spacing=\"0.01\"><geom size=\"0.001\"/></composite></body></worldbody>",
        b"<asset><hfield name=\"hf\" nrow=\"100000\" ncol=\"100000\" size=\"1 1 1 1\"/></asset>",
        b"<asset><texture name=\"tx\" builtin=\"checker\" width=\"100000\" height=\"100000\"/></asset>",
        b"<include file=\"/dev/zero\"/>",
        b"<include file=\"model.xml\"/>",
        b"<asset><mesh name=\"m\" file=\"/dev/zero\"/></asset>",
        b"<body><freejoint/><geom size=\"0.1\"/></body>",
    ];
    let csv_tokens: &[&[u8]] = &[
        b",",
        b"\n",
        b"\r\n",
        b"\"",
        b"\0",
        b"\xff\xfe",
        b"NaN",
        b"nan",
        b"inf",
        b"-inf",
        b"1e308",
        b"-1e308",
        b"1e309",
        b"1e-320",
        b"-0",
        b"18446744073709551616",
        b"t_s",
        b"right_x_m",
        b"left_x_m",
        b"x_m",
    ];
    let toml_tokens: &[&[u8]] = &[
        b"=",
        b"[",
        b"]",
        b"[[",
        b"\"",
        b"\n",
        b".",
        b"[grid]",
        b"[zip]",
        b"[base]",
        b"seeds = [",
        b"nan",
        b"inf",
        b"-inf",
        b"1e308",
        b"-1",
        b"1000000000",
        b"18446744073709551615",
        b"99999999999999999999",
        b"protocol.trials = 1000000000\n",
        b"execution.extra_time_s = 1e300\n",
        b"rollouts = 1000000000\n",
        b"study = \"crate_sync\"\n",
        b"true",
        b"{}",
        b"\xff",
    ];
    let plan = || Plan {
        quick: false,
        seed: 0,
        log_rate_hz: 10.0,
    };
    let sweeps: Vec<Vec<u8>> = std::fs::read_dir(super::repo_path("experiments/sweeps"))
        .expect("experiments/sweeps")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| std::fs::read(p).expect("sweep spec"))
        .collect();
    let config_of = |study: &str| -> Vec<Vec<u8>> {
        let s = registry::find(study).expect("a study of the registry");
        vec![s
            .config_toml(&plan(), &Layers::new())
            .expect("the defaults print")
            .into_bytes()]
    };
    let bind = |study: &'static str| {
        move |p: &Path| -> Result<(), CliError> {
            let mut layers = Layers::new();
            layers.file(p)?;
            let s = registry::find(study).expect("a study of the registry");
            s.bind_with(&plan(), &layers)?;
            Ok(())
        }
    };
    let safety_csv = vec![concat!(
        "trial,run,arm,cycles,pushed_cycles,saturation,spring_force_max_n,spring_force_max_t_s,",
        "spring_force_axis_max_n,f_max_n,spring_torque_max_nm,spring_torque_axis_max_nm,",
        "tau_max_nm,coupling_spring_max_n,coupling_f_max_n,ee_speed_max_m_per_s,",
        "ee_speed_max_t_s,v_max_m_per_s,static_contact_force_n,damping_force_max_n,",
        "total_force_max_n,total_force_max_t_s,total_force_damping_n,torque_ratio_max,",
        "torque_demand_ratio_max,torque_clamp_cycles,torque_rate_max_nm_per_ms,",
        "torque_demand_rate_max_nm_per_ms,rate_clamp_cycles,dt_s\n",
        ",speed_linear,left,3100,0,norm,0.000000,0.000,0.000000,30.000000,0.000000,0.000000,",
        "4.500000,0.000000,0.000000,0.000000,0.120,0.612372,,0.000000,0.000000,0.120,0.000000,",
        "0.233820,0.233820,0,0.000000,0.000000,0,0.001000\n",
        ",force_wall,right,3100,0,per_axis,30.000000,0.108,26.073880,30.000000,0.419903,",
        "0.419892,4.500000,0.000000,0.000000,0.409643,0.433,0.612372,30.5,20.068328,30.000000,",
        "0.100,0.000000,0.410135,0.410135,0,1.000000,11.145420,10,0.001000\n"
    )
    .as_bytes()
    .to_vec()];
    let npz_tokens: &[&[u8]] = &[
        b"\x93NUMPY\x01\x00",
        b"\x93NUMPY\x02\x00\xff\xff\xff\xff",
        b"'shape': (6, 4611686018427387904), ",
        b"'shape': (1099511627776, 1099511627776), ",
        b"'shape': (6, 1000000000), ",
        b"'shape': (), ",
        b"'descr': '|O', ",
        b"'descr': '<U9', ",
        b"'descr': [('a', '<f8', (1000000000,))], ",
        b"PK\x03\x04",
        b"PK\x05\x06",
        b"\xff\xff\xff\xff",
    ];
    vec![
        Loader::new(
            "mjcf-file",
            "model.xml",
            |p: &Path| Model::from_xml_file(p),
            models.clone(),
        )
        .with_dictionary(xml_tokens),
        Loader::new(
            "mjcf-string",
            "model.xml",
            |p: &Path| {
                let bytes = std::fs::read(p).expect("written by the harness");
                Model::from_xml_str(&String::from_utf8_lossy(&bytes))
            },
            models,
        )
        .with_dictionary(xml_tokens),
        Loader::new(
            "demo-csv",
            "demo.csv",
            Demonstration::<2>::read_csv,
            letter_csv.clone(),
        )
        .with_dictionary(csv_tokens),
        Loader::new(
            "letters-demo-or-b",
            "letter.csv",
            |p: &Path| letters::demo_or_builtin_b(Some(p)),
            letter_csv,
        )
        .with_dictionary(csv_tokens),
        Loader::new(
            "recording-csv",
            "recording.csv",
            Recording::read_csv,
            recording_csv.clone(),
        )
        .with_dictionary(csv_tokens),
        Loader::new(
            "recording-npz",
            "recording.npz",
            |p: &Path| Recording::read_npz(p, 30.0, Side::Right),
            npz.clone(),
        )
        .with_dictionary(npz_tokens),
        Loader::new(
            "recording-read-npz",
            "any.npz",
            |p: &Path| Recording::read(p, 30.0, Side::Left),
            npz,
        )
        .with_dictionary(npz_tokens),
        Loader::new(
            "recording-read-csv",
            "any.csv",
            |p: &Path| Recording::read(p, 30.0, Side::Left),
            recording_csv,
        )
        .with_dictionary(csv_tokens),
        Loader::new(
            "sweep-spec",
            "sweep.toml",
            |p: &Path| Sweep::read(p).and_then(|s| s.batch().map(drop)),
            sweeps,
        )
        .with_dictionary(toml_tokens),
        Loader::new(
            "config-crate-sync",
            "config.toml",
            bind("crate_sync"),
            config_of("crate_sync"),
        )
        .with_dictionary(toml_tokens),
        Loader::new(
            "config-rollouts",
            "config.toml",
            bind("rollouts"),
            config_of("rollouts"),
        )
        .with_dictionary(toml_tokens),
        Loader::new(
            "safety-csv",
            "safety.csv",
            |p: &Path| {
                let dir = p.parent().expect("in the scratch folder").to_owned();
                simple_bimanual::experiment::safety::check(&[dir])
                    .map(drop)
                    .map_err(CliError::bad_input)
            },
            safety_csv,
        )
        .with_dictionary(csv_tokens),
        Loader::new(
            "waypoints-csv",
            "waypoints.csv",
            simple_bimanual::app::session_args::read_waypoints,
            waypoints,
        )
        .with_dictionary(csv_tokens),
    ]
}

/// The loader called `name`.
pub fn loader(name: &str) -> Loader {
    loaders()
        .into_iter()
        .find(|l| l.name == name)
        .unwrap_or_else(|| panic!("no loader {name}"))
}

/// Our CSV of the authors' recordings, written by our code: a dual one and a single-arm one,
/// shortened to keep each case fast.
fn recording_csv_seeds() -> Vec<Vec<u8>> {
    use simple_bimanual::policy::Recording;
    use simple_bimanual::robot::Side;
    ["dual_last", "panda_right_last"]
        .iter()
        .map(|f| {
            let path = super::recordings_dir().join(format!("{f}.npz"));
            let mut rec = Recording::read_npz(&path, 30.0, Side::Right).expect("fixture loads");
            for (_, d) in &mut rec.arms {
                *d = d.window(0.0, 3.0);
            }
            rec.to_csv()
        })
        .collect()
}

/// An `.npy` taken apart: its header's fields and its data.
pub struct Npy {
    /// The dtype as written (`'<f8'`).
    pub descr: String,
    /// `fortran_order`.
    pub fortran: bool,
    /// The shape.
    pub shape: Vec<u64>,
    /// The bytes after the header.
    pub data: Vec<u8>,
    /// A header length to declare instead of the true one (format 2.0 and later: 4 bytes).
    pub header_length: Option<u32>,
    /// Format version.
    pub version: (u8, u8),
}

impl Npy {
    /// Takes an `.npy` (format 1.0) apart; `None` if it is not one.
    pub fn parse(bytes: &[u8]) -> Option<Npy> {
        if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
            return None;
        }
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        let text = std::str::from_utf8(bytes.get(10..10 + hlen)?).ok()?;
        let field = |key: &str| {
            let start = text.find(key)? + key.len();
            Some(text[start..].trim_start())
        };
        let descr = field("'descr':")?.split(',').next()?.trim().to_owned();
        let fortran = field("'fortran_order':")?.starts_with("True");
        let shape_text = field("'shape':")?;
        let shape = shape_text[1..shape_text.find(')')?]
            .split(',')
            .filter(|s| !s.trim().is_empty())
            .map(|s| s.trim().parse().ok())
            .collect::<Option<Vec<u64>>>()?;
        Some(Npy {
            descr,
            fortran,
            shape,
            data: bytes[10 + hlen..].to_vec(),
            header_length: None,
            version: (1, 0),
        })
    }

    /// The `.npy` bytes, header padded to 64 bytes as numpy writes it.
    pub fn bytes(&self) -> Vec<u8> {
        let shape: Vec<String> = self.shape.iter().map(u64::to_string).collect();
        let shape = match shape.len() {
            1 => format!("({},)", shape[0]),
            _ => format!("({})", shape.join(", ")),
        };
        let fortran = if self.fortran { "True" } else { "False" };
        let mut text = format!(
            "{{'descr': {}, 'fortran_order': {fortran}, 'shape': {shape}, }}",
            self.descr
        );
        while (text.len() + 13) % 64 != 0 {
            text.push(' ');
        }
        text.push('\n');
        let mut out = b"\x93NUMPY".to_vec();
        out.extend([self.version.0, self.version.1]);
        match self.header_length {
            Some(n) => out.extend(n.to_le_bytes()),
            None if self.version.0 >= 2 => out.extend((text.len() as u32).to_le_bytes()),
            None => out.extend((text.len() as u16).to_le_bytes()),
        }
        out.extend(text.bytes());
        out.extend(&self.data);
        out
    }
}

/// The entries of a zip, uncompressed; `None` if it does not open.
pub fn zip_entries(bytes: &[u8]) -> Option<Vec<(String, Vec<u8>)>> {
    use std::io::Read;
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).ok()?;
    (0..zip.len())
        .map(|i| {
            let mut f = zip.by_index(i).ok()?;
            let mut data = Vec::new();
            f.read_to_end(&mut data).ok()?;
            Some((f.name().to_owned(), data))
        })
        .collect()
}

/// A zip of `entries`, stored (uncompressed), as numpy's `savez` writes it.
pub fn zip_of(entries: &[(String, Vec<u8>)]) -> Vec<u8> {
    zip_with(entries, zip::CompressionMethod::Stored)
}

/// A zip of `entries`, deflated, as numpy's `savez_compressed` writes it.
pub fn zip_deflated(entries: &[(String, Vec<u8>)]) -> Vec<u8> {
    zip_with(entries, zip::CompressionMethod::Deflated)
}

fn zip_with(entries: &[(String, Vec<u8>)], method: zip::CompressionMethod) -> Vec<u8> {
    use std::io::Write;
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::FileOptions::default().compression_method(method);
    for (name, data) in entries {
        zip.start_file(name.as_str(), options).expect("in memory");
        zip.write_all(data).expect("in memory");
    }
    zip.finish().expect("in memory").into_inner()
}
