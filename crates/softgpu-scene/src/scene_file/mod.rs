//! Scene files: TOML documents parsed, checked and loaded once, then built into a [`Scene`] per frame.
//!
//! Errors name the file, the line and column and the bad value ([`SceneFileError`]). Files a scene
//! refers to (images, models) are resolved relative to the scene file and named with the path that
//! was tried when they are missing. The format is documented in `docs/scene-format.md`.

mod build;
mod resources;
pub mod schema;

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::Scene;

pub use resources::Resources;

/// The largest number of frames one `--frames` run may ask for.
pub const MAX_FRAMES: u32 = 100_000;

/// An error in a scene file, with its position when it has one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneFileError {
    /// The scene file.
    pub path: PathBuf,
    /// 1-based line, or 0 when the error is about the whole file.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
    /// What is wrong, quoting the bad value.
    pub message: String,
}

impl fmt::Display for SceneFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.path.display(), self.message)
        } else {
            write!(f, "{}:{}:{}: {}", self.path.display(), self.line, self.column, self.message)
        }
    }
}

impl std::error::Error for SceneFileError {}

/// Source text and where it came from, for turning byte spans into lines and columns.
#[derive(Clone, Debug)]
pub(crate) struct Source {
    pub path: PathBuf,
    pub text: String,
}

impl Source {
    /// An error at `span` (an empty span at 0..0 means "no position": defaults have none).
    pub fn error(&self, span: Range<usize>, message: impl Into<String>) -> SceneFileError {
        let message = message.into();
        if span == (0..0) {
            return SceneFileError { path: self.path.clone(), line: 0, column: 0, message };
        }
        let start = span.start.min(self.text.len());
        let before = &self.text.as_bytes()[..start];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let line_start = before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let column = String::from_utf8_lossy(&before[line_start..]).chars().count() + 1;
        SceneFileError { path: self.path.clone(), line, column, message }
    }

    /// `span` widened to the whole word it starts when it covers at most one character (the
    /// parser points at the first character of an unexpected token).
    pub fn token(&self, span: Range<usize>) -> Range<usize> {
        let Some(rest) = self.text.get(span.start..).filter(|_| span.len() <= 1) else {
            return span;
        };
        let word = |c: char| c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | '+');
        let len = rest.char_indices().find(|&(_, c)| !word(c)).map_or(rest.len(), |(i, _)| i);
        span.start..span.start + len.max(span.len())
    }

    /// The text of `span`, for quoting a bad value.
    pub fn quote(&self, span: Range<usize>) -> &str {
        self.text.get(span).unwrap_or("").trim()
    }

    /// Resolves `file` relative to the scene file's directory.
    pub fn resolve(&self, file: &str) -> PathBuf {
        let p = Path::new(file);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.path.parent().unwrap_or(Path::new(".")).join(p)
        }
    }
}

/// A parsed and loaded scene file: build it into a [`Scene`] for any frame and size.
#[derive(Debug)]
pub struct SceneDocument {
    source: Source,
    file: schema::SceneFile,
    resources: Resources,
}

impl SceneDocument {
    /// Reads, parses, checks and loads `path` and everything it refers to.
    pub fn load(path: &Path) -> Result<Self, SceneFileError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneFileError {
            path: path.to_path_buf(),
            line: 0,
            column: 0,
            message: match e.kind() {
                std::io::ErrorKind::NotFound => "no such file".to_string(),
                _ => format!("cannot read: {e}"),
            },
        })?;
        Self::parse(&text, path)
    }

    /// Parses `text` as if it were the file `path` (relative files resolve beside `path`).
    pub fn parse(text: &str, path: &Path) -> Result<Self, SceneFileError> {
        let source = Source { path: path.to_path_buf(), text: text.to_string() };
        let file: schema::SceneFile = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            let message = e.message().trim_end().lines().map(str::trim).collect::<Vec<_>>().join(": ");
            let quoted = source.quote(source.token(span.clone()));
            let message = if !quoted.is_empty() && quoted.len() <= 80 && !message.contains(quoted) {
                format!("{message} (at `{quoted}`)")
            } else {
                message
            };
            source.error(span, message)
        })?;
        let resources = Resources::load(&source, &file)?;
        Ok(SceneDocument { source, file, resources })
    }

    /// The scene's name: its `name`, or the file stem.
    pub fn name(&self) -> String {
        self.file.name.clone().unwrap_or_else(|| {
            self.source.path.file_stem().map_or_else(|| "scene".to_string(), |s| s.to_string_lossy().into_owned())
        })
    }

    /// Builds frame `frame` (0-based; animations advance with it) at `size` (default: the file's).
    pub fn scene(&self, size: Option<(u32, u32)>, frame: u32) -> Result<Scene, SceneFileError> {
        build::build(&self.source, &self.file, &self.resources, self.name(), size, frame)
    }
}
