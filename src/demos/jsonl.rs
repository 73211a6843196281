//! JSON Lines I/O of demonstrations (`apprentice.demos/1`, FORMATS.md).
//!
//! One trajectory per line, `{"states": [s0, s1, ...], "actions": [a0, a1, ...]}`, with
//! `len(states) == len(actions)` or `len(actions) + 1`. The first line may be a header
//! `{"format": "apprentice.demos/1", ...metadata}`; its other members are kept as
//! [`Metadata`].
//!
//! Reading is strict, like the other readers of the crate: every problem is an
//! [`Error::Format`] naming the 1-based line number and the field (and the array index where
//! it applies) — malformed JSON, a line that is not an object, a wrong `format` tag, a header
//! that is not the first line, a missing `states` or `actions`, an unknown field (a field this
//! version does not know could change the meaning of a trajectory), an entry that is not a
//! non-negative integer below 2³², invalid UTF-8, and a trajectory whose lengths do not match.
//! Lines holding only whitespace are skipped (so a trailing newline, or several, is harmless);
//! `\r\n` line ends are accepted. A file without any trajectory line is
//! [`DemoError::Empty`](super::DemoError::Empty). Ranges against a model are checked
//! separately by [`Demonstrations::validate`].
//!
//! Writing emits the header (with the metadata) and one line per trajectory; reading what was
//! written gives the same [`Demonstrations`].
//!
//! ```
//! use apprentice::demos::{jsonl, Demonstrations};
//! let text = "{\"format\": \"apprentice.demos/1\", \"seed\": 7}\n\
//!             {\"states\": [0, 1, 2], \"actions\": [1, 1]}\n\
//!             {\"states\": [2], \"actions\": [0]}\n";
//! let demos = jsonl::from_slice(text.as_bytes())?;
//! assert_eq!(demos.n_trajectories(), 2);
//! assert_eq!(demos.metadata()["seed"], 7);
//! let mut out = Vec::new();
//! jsonl::to_writer(&mut out, &demos)?;
//! assert_eq!(jsonl::from_slice(&out)?, demos);
//! let bad = jsonl::from_slice(b"{\"states\": [0, -1], \"actions\": [0]}").unwrap_err();
//! assert_eq!(bad.to_string(), "line 1: `states`[1]: -1 is not a non-negative integer");
//! # Ok::<(), apprentice::Error>(())
//! ```

use std::io::{Read, Write};

use serde_json::Value;

use super::trajectory::{Demonstrations, Metadata, Trajectory};
use crate::error::{Error, Result};

/// The `format` tag of demonstrations files.
pub const DEMOS_FORMAT: &str = "apprentice.demos/1";

/// The fields of a trajectory line.
const TRAJECTORY_FIELDS: [&str; 2] = ["states", "actions"];

fn at_line(line: usize, message: impl std::fmt::Display) -> Error {
    Error::Format(format!("line {line}: {message}"))
}

/// Parses a whole `apprentice.demos/1` text.
pub fn from_slice(bytes: &[u8]) -> Result<Demonstrations> {
    let mut metadata = Metadata::new();
    let mut trajectories = Vec::new();
    let mut first_content = true;
    for (i, raw) in bytes.split(|b| *b == b'\n').enumerate() {
        let line = i + 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let text = std::str::from_utf8(raw).map_err(|e| {
            at_line(
                line,
                format_args!("invalid UTF-8 at byte {}", e.valid_up_to()),
            )
        })?;
        if text.trim().is_empty() {
            continue;
        }
        let value: Value = serde_json::from_str(text).map_err(|e| {
            let what = if e.is_eof() {
                "truncated JSON"
            } else {
                "malformed JSON"
            };
            let full = e.to_string();
            let suffix = format!(" at line {} column {}", e.line(), e.column());
            let msg = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
            at_line(line, format_args!("{what}: {msg} (column {})", e.column()))
        })?;
        let Value::Object(map) = value else {
            return Err(at_line(
                line,
                "expected a JSON object (a trajectory or the header)",
            ));
        };
        if let Some(tag) = map.get("format") {
            if !first_content {
                return Err(at_line(
                    line,
                    "a header (a line with `format`) is allowed only as the first line",
                ));
            }
            match tag {
                Value::String(s) if s == DEMOS_FORMAT => {}
                other => {
                    return Err(at_line(
                        line,
                        format_args!("`format` is {other}, expected \"{DEMOS_FORMAT}\""),
                    ))
                }
            }
            metadata = map.into_iter().filter(|(k, _)| k != "format").collect();
        } else {
            trajectories.push(trajectory(line, trajectories.len(), map)?);
        }
        first_content = false;
    }
    Ok(Demonstrations::new(trajectories)?.with_metadata(metadata))
}

fn trajectory(
    line: usize,
    index: usize,
    mut map: serde_json::Map<String, Value>,
) -> Result<Trajectory> {
    if let Some(k) = map
        .keys()
        .find(|k| !TRAJECTORY_FIELDS.contains(&k.as_str()))
    {
        return Err(at_line(
            line,
            format_args!(
                "unknown field `{k}` (a trajectory line has: states, actions; a header line has `format`)"
            ),
        ));
    }
    let mut take = |field: &'static str| -> Result<Vec<u32>> {
        let v = map
            .remove(field)
            .ok_or_else(|| at_line(line, format_args!("missing field `{field}`")))?;
        indices(line, field, v)
    };
    let states = take("states")?;
    let actions = take("actions")?;
    Trajectory::new(states, actions).map_err(|e| at_line(line, e.in_trajectory(index)))
}

fn indices(line: usize, field: &str, v: Value) -> Result<Vec<u32>> {
    let Value::Array(items) = v else {
        return Err(at_line(
            line,
            format_args!("`{field}` must be a list of non-negative integers, got {v}"),
        ));
    };
    items
        .iter()
        .enumerate()
        .map(|(k, x)| {
            let bad = |why: &str| at_line(line, format_args!("`{field}`[{k}]: {x} {why}"));
            match x.as_u64() {
                Some(u) => u32::try_from(u).map_err(|_| bad("is too large (at most 2^32 − 1)")),
                None => Err(bad("is not a non-negative integer")),
            }
        })
        .collect()
}

/// Reads demonstrations from a reader (the whole stream).
pub fn from_reader(mut r: impl Read) -> Result<Demonstrations> {
    let mut buf = Vec::new();
    r.read_to_end(&mut buf).map_err(|source| Error::Io {
        context: "cannot read the demonstrations".into(),
        source,
    })?;
    from_slice(&buf)
}

/// Writes the header (format tag plus metadata, keys in sorted order) and one line per
/// trajectory. A metadata key `format` is an error (it would be a second tag).
pub fn to_writer(mut w: impl Write, demos: &Demonstrations) -> Result<()> {
    write_header(&mut w, demos.metadata())?;
    for t in demos.trajectories() {
        write_trajectory(&mut w, t)?;
    }
    w.flush().map_err(io_error)
}

/// Writes the header line alone (for streaming a file trajectory by trajectory with
/// [`write_trajectory`]); a metadata key `format` is an error.
pub fn write_header(mut w: impl Write, metadata: &crate::demos::Metadata) -> Result<()> {
    if metadata.contains_key("format") {
        return Err(Error::Format(
            "metadata may not have a key `format` (the header's tag is written by the writer)"
                .into(),
        ));
    }
    header(&mut w, metadata).map_err(io_error)
}

/// Writes one trajectory line.
pub fn write_trajectory(mut w: impl Write, t: &crate::demos::Trajectory) -> Result<()> {
    trajectory_line(&mut w, t).map_err(io_error)
}

fn io_error(source: std::io::Error) -> Error {
    Error::Io {
        context: "cannot write the demonstrations".into(),
        source,
    }
}

fn header(w: &mut dyn Write, metadata: &crate::demos::Metadata) -> std::io::Result<()> {
    write!(w, "{{\"format\": \"{DEMOS_FORMAT}\"")?;
    for (k, v) in metadata {
        w.write_all(b", ")?;
        serde_json::to_writer(&mut *w, k).map_err(std::io::Error::other)?;
        w.write_all(b": ")?;
        serde_json::to_writer(&mut *w, v).map_err(std::io::Error::other)?;
    }
    w.write_all(b"}\n")
}

fn trajectory_line(w: &mut dyn Write, t: &crate::demos::Trajectory) -> std::io::Result<()> {
    w.write_all(b"{\"states\": ")?;
    list(w, t.states())?;
    w.write_all(b", \"actions\": ")?;
    list(w, t.actions())?;
    w.write_all(b"}\n")
}

fn list(w: &mut dyn Write, xs: &[u32]) -> std::io::Result<()> {
    w.write_all(b"[")?;
    for (i, x) in xs.iter().enumerate() {
        if i > 0 {
            w.write_all(b", ")?;
        }
        write!(w, "{x}")?;
    }
    w.write_all(b"]")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demos::DemoError;

    fn err(text: &str) -> String {
        from_slice(text.as_bytes()).unwrap_err().to_string()
    }

    #[test]
    fn every_malformed_line_is_named() {
        let t = r#"{"states": [0], "actions": [0]}"#;
        assert_eq!(
            err(&format!("{t}\n{{\"states\": [0, 1], \"actions\": [0]")),
            "line 2: truncated JSON: EOF while parsing an object (column 33)"
        );
        assert!(err(&format!("{t}\n{t}\n{{states: []}}")).starts_with("line 3: malformed JSON"));
        assert_eq!(
            err("[1, 2]"),
            "line 1: expected a JSON object (a trajectory or the header)"
        );
        assert_eq!(
            err(r#"{"format": "apprentice.demos/2"}"#),
            "line 1: `format` is \"apprentice.demos/2\", expected \"apprentice.demos/1\""
        );
        assert_eq!(
            err(&format!("{t}\n{{\"format\": \"apprentice.demos/1\"}}")),
            "line 2: a header (a line with `format`) is allowed only as the first line"
        );
        assert_eq!(err(r#"{"states": [0]}"#), "line 1: missing field `actions`");
        assert_eq!(err(r#"{"actions": [0]}"#), "line 1: missing field `states`");
        assert!(err(r#"{"states": [0], "actions": [0], "rewards": [1]}"#)
            .starts_with("line 1: unknown field `rewards`"));
        assert_eq!(
            err(r#"{"states": [0, 1.5], "actions": [0]}"#),
            "line 1: `states`[1]: 1.5 is not a non-negative integer"
        );
        assert_eq!(
            err(r#"{"states": [0], "actions": [4294967296]}"#),
            "line 1: `actions`[0]: 4294967296 is too large (at most 2^32 − 1)"
        );
        assert_eq!(
            err(r#"{"states": 3, "actions": [0]}"#),
            "line 1: `states` must be a list of non-negative integers, got 3"
        );
        assert_eq!(
            err(&format!("{t}\n\n{{\"states\": [0], \"actions\": [0, 1, 2]}}")),
            "line 3: trajectory 1 has 1 states and 3 actions (expected as many states as actions, or one more)"
        );
        assert_eq!(
            err(r#"{"states": [], "actions": []}"#),
            "line 1: trajectory 0 has no states"
        );
        assert_eq!(
            from_slice(b"{\"states\": [0], \"actions\": [\xff]}")
                .unwrap_err()
                .to_string(),
            "line 1: invalid UTF-8 at byte 28"
        );
        assert!(matches!(
            from_slice(b"{\"format\": \"apprentice.demos/1\"}\n\n"),
            Err(Error::Demos(DemoError::Empty))
        ));
        assert!(matches!(
            from_slice(b""),
            Err(Error::Demos(DemoError::Empty))
        ));
    }

    #[test]
    fn crlf_and_blank_lines_are_accepted() {
        let d = from_slice(b"\r\n{\"states\": [1, 2], \"actions\": [0, 0]}\r\n\r\n  \n").unwrap();
        assert_eq!(d.trajectories()[0].states(), &[1, 2]);
        assert!(d.metadata().is_empty());
    }

    #[test]
    fn writer_refuses_a_format_key_in_metadata() {
        let mut d = Demonstrations::from_parts(vec![(vec![0], vec![])]).unwrap();
        d.metadata_mut().insert("format".into(), "x".into());
        assert!(to_writer(Vec::new(), &d).is_err());
    }
}
