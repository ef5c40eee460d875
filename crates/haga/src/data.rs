//! Finding the shared data folder: a `--data` flag, then the `HAGA_DATA` environment variable,
//! then `../shared/data` relative to the repository root.

use std::path::{Path, PathBuf};

/// The environment variable that names the data folder.
pub const DATA_ENV: &str = "HAGA_DATA";

/// The data folder was not found.
#[derive(Debug, thiserror::Error)]
#[error(
    "no data folder: tried {tried}; pass --data DIR or set {DATA_ENV} to the folder that holds cmu/"
)]
pub struct DataNotFound {
    /// The places tried, joined for the message.
    pub tried: String,
}

/// The data folder: `explicit` if given, else `$HAGA_DATA`, else `../shared/data` beside the
/// repository this crate was built from (or beside the current directory).
///
/// An explicit folder or `$HAGA_DATA` is returned only if it exists.
pub fn locate_data(explicit: Option<&Path>) -> Result<PathBuf, DataNotFound> {
    let mut tried = Vec::new();
    let env = std::env::var_os(DATA_ENV).map(PathBuf::from);
    let candidates: Vec<PathBuf> = match (explicit, env) {
        (Some(p), _) => vec![p.to_path_buf()],
        (None, Some(e)) => vec![e],
        (None, None) => {
            let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
            vec![repo.join("../shared/data"), PathBuf::from("../shared/data")]
        }
    };
    for c in candidates {
        if c.is_dir() {
            return Ok(c.canonicalize().unwrap_or(c));
        }
        tried.push(c.display().to_string());
    }
    Err(DataNotFound {
        tried: tried.join(", "),
    })
}

/// Resolves a data file name: the path itself if it exists, else `DATA/path`, else
/// `DATA/cmu/path` (so `07.asf` finds the CMU skeleton). Returns the path unchanged when none
/// exists, so the caller's error names what the user typed.
pub fn resolve_file(path: &Path, data: Option<&Path>) -> PathBuf {
    if path.exists() || path.is_absolute() {
        return path.to_path_buf();
    }
    if let Some(d) = data {
        for c in [d.join(path), d.join("cmu").join(path)] {
            if c.exists() {
                return c;
            }
        }
    }
    path.to_path_buf()
}
