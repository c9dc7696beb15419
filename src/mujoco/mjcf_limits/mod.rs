//! Caps on what an MJCF file may declare, checked before MuJoCo 2.2.2 sees it.
//!
//! MuJoCo's compiler allocates what a model declares and its cost grows faster than the file:
//! measured here, a 200-byte `<composite count="2000 2000 1">` took over a minute and 23 GB,
//! a `<size nkey="100000000">` aborted the process under a 4 GB memory limit (a C++
//! `std::bad_alloc` cannot unwind through Rust), a `<hfield nrow="100000" ncol="100000">` took 24 s and 5.5 GB before failing,
//! and 5 000 free bodies (a 290 kB file) took 10 s. So the text is scanned first (with
//! `roxmltree`, following `<include>`s) and a model that declares more than the caps below is
//! refused with a message naming the element and its line. Our scenes are far below every cap
//! (the largest, `handover`, has 24 bodies with the world, 24 degrees of freedom and 27 geoms).
//!
//! One job per file: this one holds the caps; `read` reads a model file within its byte
//! budget, `elements` lists a document's elements (strictly, or leniently for malformed XML),
//! `scan` counts what they declare against the caps, `assets` checks the files they name, and
//! `error` says what was refused and where ([`LimitError`]).

mod assets;
mod elements;
mod error;
mod read;
mod scan;

pub use error::{Declared, IoCause, LimitError, Place};
pub(crate) use read::read_model_file;
pub(crate) use scan::check;

/// Largest MJCF file, and largest sum of a file and its includes, bytes (our scenes are about
/// 15 kB; meshes and textures live in their own files).
pub const MAX_MODEL_BYTES: u64 = 16 << 20;
/// Deepest chain of `<include>`s.
pub const MAX_INCLUDE_DEPTH: usize = 8;
/// Most XML nodes in one file (elements, attributes' text and comments).
pub const MAX_XML_NODES: u32 = 1_000_000;
/// Most bodies, those a `<composite>` makes included.
pub const MAX_BODIES: u64 = 1_000;
/// Most degrees of freedom (free joint 6, ball 3, hinge and slide 1; a composite's body 6).
pub const MAX_DOFS: u64 = 3_000;
/// Most geoms, those a `<composite>` makes included.
pub const MAX_GEOMS: u64 = 5_000;
/// Most samples of a height field (`nrow × ncol`) or pixels of a texture (`width × height`,
/// also those of a PNG file): 4096 × 4096.
pub const MAX_GRID_SAMPLES: u64 = 1 << 24;
/// Largest mesh, skin, height-field or texture file, bytes.
pub const MAX_ASSET_BYTES: u64 = 64 << 20;
/// Caps on the attributes of `<size>` that set allocation sizes. `njmax` is squared in
/// MuJoCo 2.2.2's `mjData` (`efc_AR`), so it is the tightest.
pub const SIZE_CAPS: [(&str, u64); 5] = [
    ("nkey", 1_000),
    ("nuserdata", 1 << 24),
    ("nstack", 1 << 27),
    ("njmax", 10_000),
    ("nconmax", 10_000),
];
/// Cap on every `<size nuser_*>` attribute (user parameters per object).
pub const MAX_NUSER: u64 = 1_000;
