//! Inputs are never trusted: property tests feed every loader of a user file (MJCF through
//! MuJoCo, our demonstration and recording CSV, the authors' `.npz`, the waypoints of `simple
//! teach`, the letter of the 2-D studies) arbitrary bytes and mutated valid files. Each input
//! must load or be refused as bad input (exit code 2), without a panic and within the
//! harness's deadline (`tests/common/fuzz.rs`). A few refused inputs also go through `simple
//! execute`, which must exit with code 2 and write nothing.
//!
//! The runs are seeded (`SIMPLE_FUZZ_SEED=<u64>` explores other inputs; `SIMPLE_FUZZ_SCALE=<k>`
//! runs k times the cases) and print the number of inputs loaded and refused per loader. Case k
//! of a run draws from its own stream of the library's generator (`Rng::for_unit`), so a
//! failure names its case and `SIMPLE_FUZZ_CASE=<k>` replays it alone; a failing input is
//! shrunk (spans deleted while it still fails) and written under the test's scratch folder.
//! The generators are ours (`Gen`), not a property-testing crate's: proptest's build was the
//! second largest of the dev-dependencies, and its shrinking of strategies is replaced by
//! the shrinking of the failing bytes.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::fuzz::{self, zip_entries, zip_of, Loader, Npy, Verdict};
use simple_bimanual::rng::Rng;

/// The draws of one case.
struct Gen(Rng);

impl Gen {
    /// Case `k` of the run named `what` under the run's seed.
    fn case(what: &str, k: u64) -> Gen {
        Gen(Rng::for_unit(run_seed(), what, k))
    }
    /// Any value (uniform over the type).
    fn any(&mut self) -> usize {
        self.0.next_u64() as usize
    }
    fn byte(&mut self) -> u8 {
        (self.0.next_u64() >> 56) as u8
    }
    fn coin(&mut self) -> bool {
        self.0.next_u64() >> 63 == 1
    }
    /// Uniform in lo..hi (hi > lo).
    fn range(&mut self, lo: u64, hi: u64) -> u64 {
        // The modulo bias is below 2⁻⁴⁰ for every range here.
        lo + self.0.next_u64() % (hi - lo)
    }
    fn below(&mut self, n: usize) -> usize {
        self.range(0, n as u64) as usize
    }
    /// Which of the weighted choices.
    fn weighted(&mut self, weights: &[u64]) -> usize {
        let mut x = self.range(0, weights.iter().sum());
        for (i, w) in weights.iter().enumerate() {
            if x < *w {
                return i;
            }
            x -= w;
        }
        unreachable!("x < the sum of the weights")
    }
    fn bytes(&mut self, lo: usize, hi: usize) -> Vec<u8> {
        let n = self.range(lo as u64, hi as u64);
        (0..n).map(|_| self.byte()).collect()
    }
    fn vec<T>(&mut self, lo: usize, hi: usize, mut f: impl FnMut(&mut Gen) -> T) -> Vec<T> {
        let n = self.range(lo as u64, hi as u64);
        (0..n).map(|_| f(self)).collect()
    }
}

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

fn mutation(g: &mut Gen) -> Mutation {
    match g.below(12) {
        0 => Mutation::FlipBit {
            at: g.any(),
            bit: g.range(0, 8) as u8,
        },
        1 => Mutation::SetByte {
            at: g.any(),
            byte: g.byte(),
        },
        2 => Mutation::Insert {
            at: g.any(),
            bytes: g.bytes(1, 16),
        },
        3 => Mutation::InsertToken {
            at: g.any(),
            token: g.any(),
        },
        4 => Mutation::InsertTokenAtTag {
            at: g.any(),
            token: g.any(),
        },
        5 => Mutation::InsertTokenAtRoot { token: g.any() },
        6 => Mutation::Delete {
            at: g.any(),
            len: g.range(1, 64) as usize,
        },
        7 => Mutation::Truncate { at: g.any() },
        8 => Mutation::DuplicateLine { at: g.any() },
        9 => Mutation::DeleteLine { at: g.any() },
        10 => Mutation::SwapNumber {
            which: g.any(),
            with: g.below(STRANGE_NUMBERS.len()),
        },
        _ => Mutation::Repeat {
            at: g.any(),
            len: g.range(1, 64) as usize,
            times: g.range(2, 2000) as usize,
        },
    }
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

fn npy_mutation(g: &mut Gen) -> NpyMutation {
    const DIMS: [u64; 4] = [1_000_000_000, 1 << 40, 1 << 62, u64::MAX];
    const COLUMNS: [u64; 8] = [
        0,
        1,
        3_600_001,
        1_000_000_000,
        1 << 61,
        1 << 62,
        1 << 63,
        u64::MAX,
    ];
    match g.below(9) {
        0 => NpyMutation::Shape(g.vec(0, 4, |g| match g.below(6) {
            0 => g.range(0, 10),
            1 => g.range(0, 2000),
            k => DIMS[k - 2],
        })),
        1 => NpyMutation::Columns(COLUMNS[g.below(COLUMNS.len())]),
        2 => NpyMutation::Descr(DESCRS[g.below(DESCRS.len())]),
        3 => NpyMutation::FortranOrder(g.coin()),
        4 => NpyMutation::TruncateData(g.byte()),
        5 => NpyMutation::AppendData(g.range(1, 4096) as usize),
        6 => NpyMutation::HeaderLength(match g.below(3) {
            0 => u32::MAX,
            1 => 1 << 30,
            _ => g.range(0, 300) as u32,
        }),
        7 => NpyMutation::Version(g.range(0, 5) as u8, g.range(0, 2) as u8),
        _ => NpyMutation::Remove,
    }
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

fn mutated_case(g: &mut Gen, npz: bool) -> MutatedCase {
    let seed = g.any();
    let npy = if npz {
        g.vec(0, 4, |g| (g.any(), npy_mutation(g)))
    } else {
        Vec::new()
    };
    (seed, npy, g.vec(0, 6, mutation))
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
fn arbitrary_bytes(g: &mut Gen, loader: &Loader) -> Vec<u8> {
    match g.weighted(&[3, 2, 1, 1]) {
        0 => g.bytes(0, 2048),
        1 => {
            let seed = &loader.seeds[g.below(loader.seeds.len())];
            let mut b = seed[..line_at(seed, 0).end].to_vec();
            b.extend(g.bytes(0, 2048));
            b
        }
        2 => {
            let byte = g.byte();
            let n = match g.below(3) {
                0 => g.below(4),
                1 => g.below(100_000),
                _ => 2 << 20,
            };
            vec![byte; n]
        }
        _ => {
            let picks = g.vec(0, 64, Gen::any);
            let d = &loader.dictionary;
            if d.is_empty() {
                return Vec::new();
            }
            picks.iter().flat_map(|p| d[p % d.len()].clone()).collect()
        }
    }
}

/// The fuzz runs' seed: fixed, so that CI runs the same inputs every time.
fn run_seed() -> u64 {
    env_number("SIMPLE_FUZZ_SEED").unwrap_or(0x5eed_f00d)
}

fn env_number(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|s| s.parse().ok())
}

/// The cases of a run of `cases`: all of them (times `SIMPLE_FUZZ_SCALE`), or the one
/// `SIMPLE_FUZZ_CASE` names.
fn case_range(cases: u32) -> std::ops::Range<u64> {
    match env_number("SIMPLE_FUZZ_CASE") {
        Some(k) => k..k + 1,
        None => 0..u64::from(cases) * env_number("SIMPLE_FUZZ_SCALE").unwrap_or(1),
    }
}

/// A smaller input that still fails: spans deleted, halves first, for at most a minute.
fn shrink(loader: &Loader, dir: &Path, bytes: &[u8]) -> Vec<u8> {
    let start = Instant::now();
    let mut best = bytes.to_vec();
    let mut span = best.len().div_ceil(2);
    while span > 0 && start.elapsed() < Duration::from_secs(60) {
        let mut at = 0;
        let mut smaller = false;
        while at < best.len() && start.elapsed() < Duration::from_secs(60) {
            let mut candidate = best.clone();
            candidate.drain(at..(at + span).min(best.len()));
            if fuzz::run_one(loader, dir, &candidate).is_err() {
                best = candidate;
                smaller = true;
            } else {
                at += span;
            }
        }
        if !smaller {
            span /= 2;
        }
    }
    best
}

/// Runs `cases` inputs made by `make` through the loader; prints and returns how many were
/// loaded and refused. A failure panics with its case, the shrunk input and where it is kept.
fn fuzz(loader: &Loader, what: &str, cases: u32, make: impl Fn(&mut Gen) -> Vec<u8>) -> (u32, u32) {
    let run = format!("{}-{what}", loader.name);
    let dir = fuzz::scratch(&run);
    let (mut loaded, mut refused) = (0u32, 0u32);
    let start = Instant::now();
    for k in case_range(cases) {
        let bytes = make(&mut Gen::case(&run, k));
        match fuzz::run_one(loader, &dir, &bytes) {
            Ok(Verdict::Loaded) => loaded += 1,
            Ok(Verdict::Refused(_)) => refused += 1,
            Err(e) => {
                let small = shrink(loader, &dir, &bytes);
                let kept = dir.join(format!("failing-case-{k}-{}", loader.file_name));
                let _ = std::fs::write(&kept, &small);
                panic!(
                    "{} ({what}), case {k} (replay: SIMPLE_FUZZ_SEED={} SIMPLE_FUZZ_CASE={k}): \
                     {e}\ninput ({} bytes, shrunk to {}, kept as {}): {}",
                    loader.name,
                    run_seed(),
                    bytes.len(),
                    small.len(),
                    kept.display(),
                    fuzz::preview(&small)
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "fuzz {} {what}: {} cases, {loaded} loaded, {refused} refused, {:.1} s",
        loader.name,
        loaded + refused,
        start.elapsed().as_secs_f64()
    );
    (loaded, refused)
}

/// Arbitrary bytes then mutated seeds through one loader. Garbage must never load: of the
/// arbitrary inputs, at most the few that happen to be valid files may.
fn fuzz_loader(name: &str, random_cases: u32, mutated_cases: u32) {
    let loader = fuzz::loader(name);
    let (loaded, _) = fuzz(&loader, "bytes", random_cases, |g| {
        arbitrary_bytes(g, &loader)
    });
    assert!(
        loaded <= random_cases / 20,
        "{name}: {loaded} of {random_cases} arbitrary inputs loaded"
    );
    let npz = loader.file_name.ends_with(".npz");
    fuzz(&loader, "mutated", mutated_cases, |g| {
        build_mutated(&loader, &mutated_case(g, npz))
    });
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

/// The generators reach every kind of change: in 3000 cases each kind of byte and array
/// mutation is drawn near its share (1/12, 1/9: binomial, within 5 standard deviations), and
/// the same case draws the same input twice.
#[test]
fn the_generators_draw_every_kind_at_its_share() {
    let n = 3000u32;
    let mut kinds = std::collections::HashMap::new();
    let mut npy_kinds = std::collections::HashMap::new();
    for k in 0..u64::from(n) {
        let mut g = Gen::case("generators", k);
        *kinds
            .entry(std::mem::discriminant(&mutation(&mut g)))
            .or_insert(0u32) += 1;
        *npy_kinds
            .entry(std::mem::discriminant(&npy_mutation(&mut g)))
            .or_insert(0u32) += 1;
    }
    for (counts, variants) in [
        (kinds.into_values().collect::<Vec<u32>>(), 12.0),
        (npy_kinds.into_values().collect(), 9.0),
    ] {
        assert_eq!(counts.len(), variants as usize, "kinds drawn: {counts:?}");
        let p = 1.0 / variants;
        let (mean, sd) = (f64::from(n) * p, (f64::from(n) * p * (1.0 - p)).sqrt());
        for c in &counts {
            assert!(
                (f64::from(*c) - mean).abs() < 5.0 * sd,
                "{c} against {mean:.0} ± {sd:.0}"
            );
        }
    }
    let loader = fuzz::loader("demo-csv");
    let draw = |k| arbitrary_bytes(&mut Gen::case("generators", k), &loader);
    assert_eq!(draw(7), draw(7));
    assert_ne!(draw(7), draw(8));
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
    // The shrinker keeps what makes an input fail and drops the rest: a loader that fails
    // (wrongly, exit code 1) on any file holding "boom".
    let picky = Loader::new(
        "picky",
        "x.txt",
        |p: &Path| -> Result<(), CliError> {
            let text = std::fs::read(p).map_err(|e| CliError::failure(e.to_string()))?;
            if text.windows(4).any(|w| w == b"boom") {
                Err(CliError::failure("internal"))
            } else {
                Ok(())
            }
        },
        vec![Vec::new()],
    );
    let input = b"a long line before it, boom, and a long line after it\n".repeat(3);
    assert_eq!(shrink(&picky, &dir, &input), b"boom");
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
        let npz = loader.file_name.ends_with(".npz");
        let mut found = 0;
        for k in 0.. {
            if found == want {
                break;
            }
            let case = mutated_case(&mut Gen::case(&format!("cli-{}", loader.name), k), npz);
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
