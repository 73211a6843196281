//! Demonstrations files (`apprentice.demos/1`, JSON Lines; docs/formats.md) by path: `-` is
//! standard input / output, any other path is read as a stream (line by line) or written
//! atomically. The format itself lives in [`crate::demos::jsonl`].

use std::fs::File;
use std::path::Path;

use crate::demos::{jsonl, Demonstrations};
use crate::error::Result;

/// Reads demonstrations from `path` (`-`: standard input).
pub fn read_demos(path: impl AsRef<Path>) -> Result<Demonstrations> {
    let path = path.as_ref();
    if super::is_stdio(path) {
        return jsonl::from_reader(std::io::stdin().lock());
    }
    let f = File::open(path).map_err(|source| crate::Error::Io {
        context: format!("cannot read {}", path.display()),
        source,
    })?;
    jsonl::from_reader(f).map_err(|e| match e {
        // Name the file (a read can fail after opening, e.g. on a directory).
        crate::Error::Io { source, .. } => crate::Error::Io {
            context: format!("cannot read {}", path.display()),
            source,
        },
        other => other,
    })
}

/// Writes demonstrations to `path` (`-`: standard output), atomically for files.
pub fn write_demos(path: impl AsRef<Path>, demos: &Demonstrations) -> Result<()> {
    super::write_output(path.as_ref(), |w| jsonl::to_writer(w, demos))
}
