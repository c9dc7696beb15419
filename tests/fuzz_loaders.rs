//! Inputs are never trusted: property tests feed every loader of a user file (MJCF through
//! MuJoCo, our demonstration and recording CSV, the authors' `.npz`, the waypoints of `simple
//! teach`, the letter of the 2-D studies) arbitrary bytes and mutated valid files. Each input
//! must load or be refused as bad input (exit code 2), without a panic and within the
//! harness's deadline (`tests/common/fuzz.rs`). A few refused inputs also go through `simple
//! execute`, which must exit with code 2 and write nothing.
//!
//! The runs are seeded (`SIMPLE_FUZZ_SEED=<u64>` explores other inputs; `SIMPLE_FUZZ_SCALE=<k>`
//! runs k times the cases) and print the number of inputs loaded and refused per loader.

mod common;

use std::cell::Cell;
use std::path::Path;

use common::fuzz::{self, zip_entries, zip_of, Loader, Npy, Verdict};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

/// One change to a file's bytes. Positions are taken modulo the file's length.
#[derive(Debug, Clone)]
enum Mutation {
    FlipBit {
        at: usize,
        bit: u8,
    },
    SetByte {
        at: usize,
        byte: u8,
    },
    Insert {
        at: usize,
        bytes: Vec<u8>,
    },
    InsertToken {
        at: usize,
        token: usize,
    },
    /// Inserts a dictionary token before the first `<` at or after `at` (between two XML
    /// elements, where an element token stays well-formed).
    InsertTokenAtTag {
        at: usize,
        token: usize,
    },
    /// Inserts a dictionary token just inside the root element `<mujoco ...>` (where the
    /// MJCF sections go), if there is one.
    InsertTokenAtRoot {
        token: usize,
    },
    Delete {
        at: usize,
        len: usize,
    },
    Truncate {
        at: usize,
    },
    DuplicateLine {
        at: usize,
    },
    DeleteLine {
        at: usize,
    },
    /// Replaces the `which`-th number of the file by a strange one.
    SwapNumber {
        which: usize,
        with: usize,
    },
    /// Repeats a span of the file many times (long lines, many rows).
    Repeat {
        at: usize,
        len: usize,
        times: usize,
    },
}

/// What a number may be replaced by.
const STRANGE_NUMBERS: [&str; 18] = [
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e309",
    "1e-320",
    "-0",
    "0",
    "18446744073709551616",
    "99999999999",
    "-99999999999",
    "",
    "-",
    "0x1F",
    "1,5",
    "1e",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(at, bit)| Mutation::FlipBit { at, bit }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Mutation::SetByte { at, byte }),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        (any::<usize>(), any::<usize>())
            .prop_map(|(at, token)| Mutation::InsertToken { at, token }),
        (any::<usize>(), any::<usize>())
            .prop_map(|(at, token)| Mutation::InsertTokenAtTag { at, token }),
        any::<usize>().prop_map(|token| Mutation::InsertTokenAtRoot { token }),
        (any::<usize>(), 1usize..64).prop_map(|(at, len)| Mutation::Delete { at, len }),
        any::<usize>().prop_map(|at| Mutation::Truncate { at }),
        any::<usize>().prop_map(|at| Mutation::DuplicateLine { at }),
        any::<usize>().prop_map(|at| Mutation::DeleteLine { at }),
        (any::<usize>(), 0..STRANGE_NUMBERS.len())
            .prop_map(|(which, with)| Mutation::SwapNumber { which, with }),
        (any::<usize>(), 1usize..64, 2usize..2000).prop_map(|(at, len, times)| Mutation::Repeat {
            at,
            len,
            times
        }),
    ]
}

/// The spans of the numbers in `bytes` (a digit, with the sign, dots and exponent around it).
fn number_spans(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() {
            let mut start = i;
            if start > 0 && (bytes[start - 1] == b'-' || bytes[start - 1] == b'.') {
                start -= 1;
            }
            let mut end = i;
            while end < bytes.len()
                && (bytes[end].is_ascii_digit() || b".eE-+".contains(&bytes[end]))
            {
                end += 1;
            }
            spans.push((start, end));
            i = end;
        } else {
            i += 1;
        }
    }
    spans
}

/// The line of `bytes` that holds position `at`, as a range.
fn line_at(bytes: &[u8], at: usize) -> std::ops::Range<usize> {
    let start = bytes[..at]
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let end = bytes[at..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |p| at + p + 1);
    start..end
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation, dictionary: &[Vec<u8>]) {
    let len = bytes.len();
    let pos = |at: usize| if len == 0 { 0 } else { at % len };
    match m {
        Mutation::FlipBit { at, bit } if len > 0 => bytes[pos(*at)] ^= 1 << bit,
        Mutation::SetByte { at, byte } if len > 0 => bytes[pos(*at)] = *byte,
        Mutation::Insert { at, bytes: b } => {
            let p = pos(*at);
            bytes.splice(p..p, b.iter().copied());
        }
        Mutation::InsertToken { at, token } if !dictionary.is_empty() => {
            let p = pos(*at);
            let t = &dictionary[token % dictionary.len()];
            bytes.splice(p..p, t.iter().copied());
        }
        Mutation::InsertTokenAtTag { at, token } if !dictionary.is_empty() => {
            let p = pos(*at);
            let p = bytes[p..]
                .iter()
                .position(|&b| b == b'<')
                .map_or(len, |q| p + q);
            let t = &dictionary[token % dictionary.len()];
            bytes.splice(p..p, t.iter().copied());
        }
        Mutation::InsertTokenAtRoot { token } if !dictionary.is_empty() => {
            let root = bytes.windows(7).position(|w| w == b"<mujoco");
            if let Some(p) = root.and_then(|r| {
                bytes[r..]
                    .iter()
                    .position(|&b| b == b'>')
                    .map(|q| r + q + 1)
            }) {
                let t = &dictionary[token % dictionary.len()];
                bytes.splice(p..p, t.iter().copied());
            }
        }
        Mutation::Delete { at, len: n } if len > 0 => {
            let p = pos(*at);
            bytes.drain(p..(p + n).min(len));
        }
        Mutation::Truncate { at } => bytes.truncate(pos(*at)),
        Mutation::DuplicateLine { at } if len > 0 => {
            let r = line_at(bytes, pos(*at));
            let line = bytes[r.clone()].to_vec();
            bytes.splice(r.start..r.start, line);
        }
        Mutation::DeleteLine { at } if len > 0 => {
            let r = line_at(bytes, pos(*at));
            bytes.drain(r);
        }
        Mutation::SwapNumber { which, with } => {
            let spans = number_spans(bytes);
            if !spans.is_empty() {
                let (s, e) = spans[which % spans.len()];
                bytes.splice(s..e, STRANGE_NUMBERS[*with].bytes());
            }
        }
        Mutation::Repeat { at, len: n, times } if len > 0 => {
            let p = pos(*at);
            let span = bytes[p..(p + n).min(len)].to_vec();
            let copies: Vec<u8> = std::iter::repeat_n(span, *times).flatten().collect();
            bytes.splice(p..p, copies);
        }
        _ => {}
    }
}

/// One structural change to an array inside an `.npz`: its header or its data.
#[derive(Debug, Clone)]
enum NpyMutation {
    Shape(Vec<u64>),
    /// Keeps the rows and claims this many samples.
    Columns(u64),
    Descr(&'static str),
    FortranOrder(bool),
    /// Keeps this fraction (in 1/256) of the data.
    TruncateData(u8),
    AppendData(usize),
    /// Declares this header length (format 2.0: four bytes) without changing the text.
    HeaderLength(u32),
    Version(u8, u8),
    /// Removes the array.
    Remove,
}

const DESCRS: [&str; 14] = [
    "'<f8'",
    "'<f4'",
    "'<i8'",
    "'<i4'",
    "'>f8'",
    "'<u8'",
    "'|b1'",
    "'<c16'",
    "'<U9'",
    "'|O'",
    "'<f2'",
    "[('a', '<f8')]",
    "[('a', '<f8', (1000000000,))]",
    "'<f8' junk",
];

fn npy_mutation() -> impl Strategy<Value = NpyMutation> {
    let dim = prop_oneof![
        0u64..10,
        0u64..2000,
        Just(1_000_000_000u64),
        Just(1u64 << 40),
        Just(1u64 << 62),
        Just(u64::MAX),
    ];
    prop_oneof![
        prop::collection::vec(dim, 0..4).prop_map(NpyMutation::Shape),
        prop_oneof![
            Just(0u64),
            Just(1),
            Just(3_600_001),
            Just(1_000_000_000),
            Just(1 << 61),
            Just(1 << 62),
            Just(1 << 63),
            Just(u64::MAX),
        ]
        .prop_map(NpyMutation::Columns),
        (0..DESCRS.len()).prop_map(|i| NpyMutation::Descr(DESCRS[i])),
        any::<bool>().prop_map(NpyMutation::FortranOrder),
        any::<u8>().prop_map(NpyMutation::TruncateData),
        (1usize..4096).prop_map(NpyMutation::AppendData),
        prop_oneof![Just(u32::MAX), Just(1u32 << 30), 0u32..300]
            .prop_map(NpyMutation::HeaderLength),
        (0u8..5, 0u8..2).prop_map(|(a, b)| NpyMutation::Version(a, b)),
        Just(NpyMutation::Remove),
    ]
}

/// Applies `mutations` to the arrays of the `.npz` in `bytes`: mutation k changes entry
/// `entry_k`.
fn mutate_npz(bytes: &[u8], mutations: &[(usize, NpyMutation)]) -> Vec<u8> {
    let Some(mut entries) = zip_entries(bytes) else {
        return bytes.to_vec();
    };
    for (which, m) in mutations {
        if entries.is_empty() {
            break;
        }
        let i = which % entries.len();
        if let NpyMutation::Remove = m {
            entries.remove(i);
            continue;
        }
        let Some(mut npy) = Npy::parse(&entries[i].1) else {
            continue;
        };
        match m {
            NpyMutation::Shape(s) => npy.shape = s.clone(),
            NpyMutation::Columns(n) => {
                npy.shape = vec![npy.shape.first().copied().unwrap_or(1), *n]
            }
            NpyMutation::Descr(d) => npy.descr = d.to_string(),
            NpyMutation::FortranOrder(f) => npy.fortran = *f,
            NpyMutation::TruncateData(k) => {
                let keep = npy.data.len() * *k as usize / 256;
                npy.data.truncate(keep);
            }
            NpyMutation::AppendData(n) => npy.data.extend(std::iter::repeat_n(0x7f, *n)),
            NpyMutation::HeaderLength(n) => {
                npy.version = (2, 0);
                npy.header_length = Some(*n);
            }
            NpyMutation::Version(a, b) => npy.version = (*a, *b),
            NpyMutation::Remove => unreachable!(),
        }
        entries[i].1 = npy.bytes();
    }
    zip_of(&entries)
}

/// A mutated seed: which seed, structural `.npz` changes (ignored for other files), then byte
/// changes.
type MutatedCase = (usize, Vec<(usize, NpyMutation)>, Vec<Mutation>);

fn mutated_case(npz: bool) -> impl Strategy<Value = MutatedCase> {
    let npy = if npz {
        prop::collection::vec((any::<usize>(), npy_mutation()), 0..4).boxed()
    } else {
        Just(Vec::new()).boxed()
    };
    (any::<usize>(), npy, prop::collection::vec(mutation(), 0..6))
}

fn build_mutated(loader: &Loader, (seed, npy, bytes_m): &MutatedCase) -> Vec<u8> {
    let seed = &loader.seeds[seed % loader.seeds.len()];
    let mut bytes = if npy.is_empty() {
        seed.clone()
    } else {
        mutate_npz(seed, npy)
    };
    for m in bytes_m {
        apply(&mut bytes, m, &loader.dictionary);
    }
    bytes
}

/// Arbitrary bytes: random, a valid first line then random, one byte repeated (empty files,
/// NUL runs, a line of up to 2 MiB), or random dictionary tokens.
fn arbitrary_bytes(loader: &Loader) -> BoxedStrategy<Vec<u8>> {
    let first_lines: Vec<Vec<u8>> = loader
        .seeds
        .iter()
        .map(|s| s[..line_at(s, 0).end].to_vec())
        .collect();
    let dictionary = loader.dictionary.clone();
    let n_first = first_lines.len();
    prop_oneof![
        3 => prop::collection::vec(any::<u8>(), 0..2048),
        2 => (0..n_first, prop::collection::vec(any::<u8>(), 0..2048)).prop_map(move |(i, tail)| {
            let mut b = first_lines[i].clone();
            b.extend(tail);
            b
        }),
        1 => (any::<u8>(), prop_oneof![0usize..4, 0usize..100_000, Just(2 << 20)])
            .prop_map(|(b, n)| vec![b; n]),
        1 => prop::collection::vec(any::<usize>(), 0..64).prop_map(move |picks| {
            if dictionary.is_empty() {
                return Vec::new();
            }
            picks.iter().flat_map(|p| dictionary[p % dictionary.len()].clone()).collect()
        }),
    ]
    .boxed()
}

/// The fuzz runs' seed: fixed, so that CI runs the same inputs every time.
fn runner(cases: u32, salt: u64) -> TestRunner {
    let seed: u64 = std::env::var("SIMPLE_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5eed_f00d);
    let scale: u32 = std::env::var("SIMPLE_FUZZ_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..16].copy_from_slice(&salt.to_le_bytes());
    let config = Config {
        cases: cases * scale,
        failure_persistence: None,
        max_shrink_iters: 200,
        max_shrink_time: 60_000,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes))
}

fn salt(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

/// Runs `cases` inputs from `strategy` through the loader; prints and returns how many were
/// loaded and refused.
fn fuzz<S: Strategy>(
    loader: &Loader,
    what: &str,
    cases: u32,
    strategy: S,
    bytes_of: impl Fn(&S::Value) -> Vec<u8>,
) -> (u32, u32) {
    let dir = fuzz::scratch(&format!("{}-{what}", loader.name));
    let loaded = Cell::new(0u32);
    let refused = Cell::new(0u32);
    let mut runner = runner(cases, salt(&format!("{}-{what}", loader.name)));
    let start = std::time::Instant::now();
    let result = runner.run(&strategy, |value| {
        let bytes = bytes_of(&value);
        match fuzz::run_one(loader, &dir, &bytes) {
            Ok(Verdict::Loaded) => loaded.set(loaded.get() + 1),
            Ok(Verdict::Refused(_)) => refused.set(refused.get() + 1),
            Err(e) => {
                return Err(TestCaseError::fail(format!(
                    "{e}\ninput: {}",
                    fuzz::preview(&bytes)
                )))
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{} ({what}): {e}", loader.name);
    }
    let _ = std::fs::remove_dir_all(&dir);
    let (l, r) = (loaded.get(), refused.get());
    eprintln!(
        "fuzz {} {what}: {} cases, {l} loaded, {r} refused, {:.1} s",
        loader.name,
        l + r,
        start.elapsed().as_secs_f64()
    );
    (l, r)
}

/// Arbitrary bytes then mutated seeds through one loader. Garbage must never load: of the
/// arbitrary inputs, at most the few that happen to be valid files may.
fn fuzz_loader(name: &str, random_cases: u32, mutated_cases: u32) {
    let loader = fuzz::loader(name);
    let (loaded, _) = fuzz(
        &loader,
        "bytes",
        random_cases,
        arbitrary_bytes(&loader),
        Vec::clone,
    );
    assert!(
        loaded <= random_cases / 20,
        "{name}: {loaded} of {random_cases} arbitrary inputs loaded"
    );
    let npz = loader.file_name.ends_with(".npz");
    let l = loader.clone();
    fuzz(
        &loader,
        "mutated",
        mutated_cases,
        mutated_case(npz),
        move |c| build_mutated(&l, c),
    );
}

// Case counts: about a minute for the whole file on 2 cores (`cargo test --release`). Most
// mutated scenes fail to parse at once and a loaded one compiles in ~20 ms; an `.npz` case
// (re-zipped, ~100 kB) costs a few ms, a CSV case well under one.

#[test]
fn fuzz_mjcf_file() {
    fuzz_loader("mjcf-file", 3000, 5000);
}

#[test]
fn fuzz_mjcf_string() {
    fuzz_loader("mjcf-string", 1000, 1000);
}

#[test]
fn fuzz_demo_csv() {
    fuzz_loader("demo-csv", 2000, 2000);
}

#[test]
fn fuzz_letters_demo_or_builtin_b() {
    fuzz_loader("letters-demo-or-b", 500, 500);
}

#[test]
fn fuzz_recording_csv() {
    fuzz_loader("recording-csv", 2000, 2000);
}

#[test]
fn fuzz_recording_npz() {
    fuzz_loader("recording-npz", 1000, 3000);
}

#[test]
fn fuzz_recording_read_by_extension() {
    fuzz_loader("recording-read-npz", 500, 500);
    fuzz_loader("recording-read-csv", 500, 500);
}

#[test]
fn fuzz_sweep_spec() {
    fuzz_loader("sweep-spec", 1000, 2000);
}

#[test]
fn fuzz_config_toml() {
    fuzz_loader("config-crate-sync", 1000, 2000);
    fuzz_loader("config-rollouts", 500, 1000);
}

#[test]
fn fuzz_safety_csv() {
    fuzz_loader("safety-csv", 1000, 1000);
}

#[test]
fn fuzz_waypoints_csv() {
    fuzz_loader("waypoints-csv", 2000, 2000);
}

/// Each loader of the harness has its `fuzz_loader` call in this file (a new loader is one
/// entry in `fuzz::loaders()` and one test here).
#[test]
fn every_loader_is_fuzzed() {
    let source = include_str!("fuzz_loaders.rs");
    for loader in fuzz::loaders() {
        let call = format!("fuzz_loader(\"{}\",", loader.name);
        assert!(source.contains(&call), "no {call} in tests/fuzz_loaders.rs");
    }
}

/// Each seed loads: the mutations start from valid files.
#[test]
fn every_seed_loads() {
    for loader in fuzz::loaders() {
        let dir = fuzz::scratch(&format!("seeds-{}", loader.name));
        for (i, seed) in loader.seeds.iter().enumerate() {
            assert_eq!(
                fuzz::run_one(&loader, &dir, seed),
                Ok(Verdict::Loaded),
                "{} seed {i}",
                loader.name
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The harness itself catches what it is for: a panic, a hang and an error of the wrong kind.
#[test]
fn the_harness_fails_a_panic_a_hang_and_a_wrong_exit_code() {
    use simple_bimanual::app::CliError;
    use std::time::Duration;
    let e = fuzz::within_deadline("panicking", Duration::from_secs(5), || -> () {
        panic!("boom")
    })
    .unwrap_err();
    assert!(e.contains("panicked: boom"), "{e}");
    let e = fuzz::within_deadline("sleeping", Duration::from_millis(50), || {
        std::thread::sleep(Duration::from_secs(2))
    })
    .unwrap_err();
    assert!(e.contains("did not return"), "{e}");
    let wrong = Loader::new(
        "wrong-kind",
        "x.txt",
        |_: &Path| -> Result<(), CliError> { Err(CliError::failure("internal")) },
        vec![Vec::new()],
    );
    let dir = fuzz::scratch("harness");
    let e = fuzz::run_one(&wrong, &dir, b"x").unwrap_err();
    assert!(e.contains("exit code 1"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `simple execute` on refused demonstrations (mutated recordings) and a mutated scene: exit
/// code 2, a message, and no output folder.
#[test]
fn simple_execute_exits_2_on_mutated_files() {
    let npz = fuzz::loader("recording-read-npz");
    let csv = fuzz::loader("recording-read-csv");
    let mjcf = fuzz::loader("mjcf-file");
    let dir = fuzz::scratch("cli");
    let mut refused = Vec::new();
    // The first refused inputs that the mutator makes, per loader.
    for (loader, want) in [(&npz, 3), (&csv, 3), (&mjcf, 2)] {
        let mut runner = runner(200, salt(&format!("cli-{}", loader.name)));
        let strategy = mutated_case(loader.file_name.ends_with(".npz"));
        let mut found = 0;
        while found < want {
            let case = strategy.new_tree(&mut runner).unwrap().current();
            let bytes = build_mutated(loader, &case);
            let probe = dir.join(format!("probe-{}", loader.name));
            if let Ok(Verdict::Refused(_)) = fuzz::run_one(loader, &probe, &bytes) {
                let path = dir.join(format!("{}-{found}-{}", loader.name, loader.file_name));
                std::fs::write(&path, &bytes).unwrap();
                refused.push((loader.name, path));
                found += 1;
            }
        }
    }
    let scene = common::repo_path("models/dual_panda.xml");
    let good_demo = common::recordings_dir().join("panda_right_last.npz");
    for (kind, path) in &refused {
        let out = dir.join("out");
        let (scene_arg, demo_arg) = if *kind == "mjcf-file" {
            (path.clone(), good_demo.clone())
        } else {
            (scene.clone(), path.clone())
        };
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_simple"))
            .arg("execute")
            .arg(&scene_arg)
            .arg("--demo")
            .arg(format!("right={}", demo_arg.display()))
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{kind} {}: status {:?}, stderr {stderr}",
            path.display(),
            o.status
        );
        assert!(stderr.starts_with("error: "), "{stderr}");
        assert!(!out.exists(), "{kind}: wrote {}", out.display());
    }
    eprintln!(
        "fuzz cli: {} mutated files, each exit code 2",
        refused.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
