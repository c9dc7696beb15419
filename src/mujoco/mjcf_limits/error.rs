//! [`LimitError`]: why a model was refused before MuJoCo saw it, as data (the file, the line
//! and the element, the attribute and its value, the cap); its text is made only when it is
//! printed.

use std::fmt;
use std::path::PathBuf;
use std::sync::Arc;

/// Where an element is: its file (an include), the line of its start tag and its tag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Place {
    /// The included file the element is in; `None` in the model's own text.
    pub file: Option<PathBuf>,
    /// The line of its start tag, from 1.
    pub line: usize,
    /// Its tag, e.g. `composite`.
    pub element: String,
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}: ", file.display())?;
        }
        write!(f, "line {}: <{}>", self.line, self.element)
    }
}

/// What a model declares too many of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Declared {
    /// Bodies, those a `<composite>` makes included.
    Bodies,
    /// Degrees of freedom.
    Dofs,
    /// Geoms, those a `<composite>` makes included.
    Geoms,
}

impl fmt::Display for Declared {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Declared::Bodies => "bodies",
            Declared::Dofs => "degrees of freedom",
            Declared::Geoms => "geoms",
        })
    }
}

/// An I/O error that can be cloned and compared (by its kind and OS code), as the errors that
/// carry it are.
#[derive(Debug, Clone)]
pub struct IoCause(Arc<std::io::Error>);

impl IoCause {
    /// The error's kind.
    pub fn kind(&self) -> std::io::ErrorKind {
        self.0.kind()
    }
}

impl From<std::io::Error> for IoCause {
    fn from(e: std::io::Error) -> IoCause {
        IoCause(Arc::new(e))
    }
}

impl PartialEq for IoCause {
    fn eq(&self, other: &IoCause) -> bool {
        self.0.kind() == other.0.kind() && self.0.raw_os_error() == other.0.raw_os_error()
    }
}

impl fmt::Display for IoCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for IoCause {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

/// Why a model is refused before MuJoCo compiles it: a file that cannot be read as a model,
/// or a declaration past one of the caps of [`mjcf_limits`](super).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    /// A model file cannot be read.
    #[error("{path}: {error}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        error: IoCause,
    },
    /// A model file is not a regular file (a folder, a device, a pipe).
    #[error("{path} is not a regular file")]
    NotAFile {
        /// The file.
        path: PathBuf,
    },
    /// A model file larger than what is left of the byte budget.
    #[error("{path} has {bytes} bytes, more than the {cap} a model (with its includes) may have")]
    FileTooLarge {
        /// The file.
        path: PathBuf,
        /// Its size, bytes.
        bytes: u64,
        /// The budget of a model with its includes, bytes.
        cap: u64,
    },
    /// A model file that grew past the budget between its size check and its reading.
    #[error("{path} grew while being read")]
    Grew {
        /// The file.
        path: PathBuf,
    },
    /// A model file that is not UTF-8.
    #[error("{path} is not UTF-8 text (byte {valid_up_to})")]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// The offset of its first byte that is not UTF-8.
        valid_up_to: usize,
    },
    /// XML text given as a string is longer than a model may be.
    #[error("{bytes} bytes, more than the {cap} a model may have")]
    TextTooLarge {
        /// Its length, bytes.
        bytes: u64,
        /// The most a model may have, bytes.
        cap: u64,
    },
    /// The model and its includes together are longer than a model may be.
    #[error("the model and its includes have more than {cap} bytes")]
    TotalTooLarge {
        /// The most a model with its includes may have, bytes.
        cap: u64,
    },
    /// A `<size>` attribute that sets an allocation size above its cap.
    #[error("{at}: {attribute}=\"{value}\" is more than {cap}")]
    SizeAttribute {
        /// The `<size>` element.
        at: Place,
        /// The attribute, e.g. `nkey`.
        attribute: String,
        /// Its value, as written.
        value: String,
        /// Its cap.
        cap: u64,
    },
    /// An attribute that should be a list of sizes is not a list of numbers.
    #[error("{at}: {attribute}=\"{value}\" is not a list of numbers")]
    NotNumbers {
        /// The element.
        at: Place,
        /// The attribute, e.g. `count`.
        attribute: String,
        /// Its value, as written.
        value: String,
    },
    /// A height field with more samples than the cap.
    #[error("{at}: nrow × ncol = {samples} samples, more than {cap}")]
    HfieldSamples {
        /// The `<hfield>` element.
        at: Place,
        /// `nrow × ncol`.
        samples: u64,
        /// The most samples a height field may have.
        cap: u64,
    },
    /// A texture with more pixels than the cap.
    #[error("{at}: width × height = {pixels} pixels, more than {cap}")]
    TexturePixels {
        /// The `<texture>` element.
        at: Place,
        /// `width × height`.
        pixels: u64,
        /// The most pixels a texture may have.
        cap: u64,
    },
    /// Includes nested deeper than the cap.
    #[error("{at}: includes nest deeper than {cap}")]
    IncludeDepth {
        /// The `<include>` element one level too deep.
        at: Place,
        /// The deepest chain of includes allowed.
        cap: usize,
    },
    /// An included file that cannot be read as a model file.
    #[error("{at}: {error}")]
    Include {
        /// The `<include>` element.
        at: Place,
        /// Why its file cannot be read.
        #[source]
        error: Box<LimitError>,
    },
    /// More bodies, degrees of freedom or geoms than the cap, counted up to the element `at`.
    #[error(
        "{at}: the model declares more than {cap} {what} (MuJoCo's compile time and memory \
         grow faster than that)"
    )]
    TooMany {
        /// The element at which the count passed the cap.
        at: Place,
        /// What was counted.
        what: Declared,
        /// How many were declared up to `at`.
        declared: u64,
        /// The cap.
        cap: u64,
    },
    /// An asset file that is not a regular file.
    #[error("{at}: {path}: not a regular file")]
    AssetNotAFile {
        /// The asset element naming it.
        at: Place,
        /// The file.
        path: PathBuf,
    },
    /// An asset file larger than the cap.
    #[error("{at}: {path}: {bytes} bytes, more than {cap}")]
    AssetTooLarge {
        /// The asset element naming it.
        at: Place,
        /// The file.
        path: PathBuf,
        /// Its size, bytes.
        bytes: u64,
        /// The largest asset file allowed, bytes.
        cap: u64,
    },
    /// A PNG whose header declares more pixels than the cap.
    #[error("{at}: {path}: a {width} × {height} image, more than {cap} pixels")]
    ImageTooLarge {
        /// The asset element naming it.
        at: Place,
        /// The file.
        path: PathBuf,
        /// Its width, pixels.
        width: u32,
        /// Its height, pixels.
        height: u32,
        /// The most pixels an image may have.
        cap: u64,
    },
}
