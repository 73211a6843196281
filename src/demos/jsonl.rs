//! JSON Lines I/O of demonstrations (`apprentice.demos/1`, docs/formats.md).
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
//! A key appearing twice in a line (at any depth of the header's metadata) is an error naming
//! it, never "the last one wins"; a line longer than [`MAX_LINE`] (64 MiB) is an error. The
//! text is read as a stream, line by line, and `states` / `actions` are parsed straight into
//! 32-bit indices, so memory follows the trajectories, not the text.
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

use std::cell::RefCell;
use std::fmt;
use std::io::{BufRead, BufReader, Read, Write};

use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Value};

use super::trajectory::{Demonstrations, Metadata, Trajectory};
use crate::error::{Error, Result};

/// The `format` tag of demonstrations files.
pub const DEMOS_FORMAT: &str = "apprentice.demos/1";

/// The longest line accepted, in bytes (64 MiB: a trajectory of several million steps). A
/// longer line is an error naming it, found after reading at most this many bytes of it.
pub const MAX_LINE: usize = 64 << 20;

fn at_line(line: usize, message: impl std::fmt::Display) -> Error {
    Error::Format(format!("line {line}: {message}"))
}

/// The first precise problem found while parsing a line (serde's own error only aborts).
#[derive(Default)]
struct Pending(RefCell<Option<String>>);

impl Pending {
    fn fail<E: de::Error>(&self, message: impl fmt::Display) -> E {
        let mut p = self.0.borrow_mut();
        if p.is_none() {
            *p = Some(message.to_string());
        }
        E::custom("aborted")
    }
}

/// A JSON value (metadata) in which no object has a key twice, at any depth.
struct Strict<'p>(&'p Pending, usize);

const MAX_DEPTH: usize = 100;

impl<'de> DeserializeSeed<'de> for Strict<'_> {
    type Value = Value;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> std::result::Result<Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Strict<'_> {
    type Value = Value;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E: de::Error>(self, v: bool) -> std::result::Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<Value, E> {
        Ok(Value::String(v.to_owned()))
    }
    fn visit_string<E: de::Error>(self, v: String) -> std::result::Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E: de::Error>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E: de::Error>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Value, A::Error> {
        if self.1 > MAX_DEPTH {
            return Err(self.0.fail("the metadata are nested too deeply"));
        }
        let mut out = Vec::new();
        while let Some(v) = seq.next_element_seed(Strict(self.0, self.1 + 1))? {
            out.push(v);
        }
        Ok(Value::Array(out))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Value, A::Error> {
        if self.1 > MAX_DEPTH {
            return Err(self.0.fail("the metadata are nested too deeply"));
        }
        let mut out = Map::new();
        while let Some(k) = map.next_key::<String>()? {
            if out.contains_key(&k) {
                return Err(self.0.fail(format_args!(
                    "duplicate key `{k}` (each key may appear once)"
                )));
            }
            let v = map.next_value_seed(Strict(self.0, self.1 + 1))?;
            out.insert(k, v);
        }
        Ok(Value::Object(out))
    }
}

/// `states` or `actions`: a list of indices below 2³², parsed straight into `u32`s.
struct Indices<'p>(&'p Pending, &'static str);

impl<'de> DeserializeSeed<'de> for Indices<'_> {
    type Value = Vec<u32>;
    fn deserialize<D: de::Deserializer<'de>>(
        self,
        d: D,
    ) -> std::result::Result<Vec<u32>, D::Error> {
        d.deserialize_any(self)
    }
}

impl Indices<'_> {
    fn not_a_list<E: de::Error>(&self, v: impl fmt::Display) -> E {
        self.0.fail(format_args!(
            "`{}` must be a list of non-negative integers, got {v}",
            self.1
        ))
    }
}

impl<'de> Visitor<'de> for Indices<'_> {
    type Value = Vec<u32>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a list of non-negative integers")
    }
    fn visit_bool<E: de::Error>(self, v: bool) -> std::result::Result<Vec<u32>, E> {
        Err(self.not_a_list(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Vec<u32>, E> {
        Err(self.not_a_list(v))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Vec<u32>, E> {
        Err(self.not_a_list(v))
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Vec<u32>, E> {
        Err(self.not_a_list(Value::from(v)))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<Vec<u32>, E> {
        Err(self.not_a_list(Value::String(v.to_owned())))
    }
    fn visit_unit<E: de::Error>(self) -> std::result::Result<Vec<u32>, E> {
        Err(self.not_a_list("null"))
    }
    fn visit_map<A: MapAccess<'de>>(self, _map: A) -> std::result::Result<Vec<u32>, A::Error> {
        Err(self.not_a_list("an object"))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Vec<u32>, A::Error> {
        let mut out = Vec::new();
        while let Some(v) = seq.next_element_seed(Index(self.0, self.1, out.len()))? {
            out.push(v);
        }
        Ok(out)
    }
}

/// One entry of `states` / `actions` (field, index).
struct Index<'p>(&'p Pending, &'static str, usize);

impl<'de> DeserializeSeed<'de> for Index<'_> {
    type Value = u32;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> std::result::Result<u32, D::Error> {
        d.deserialize_any(self)
    }
}

impl Index<'_> {
    fn bad<E: de::Error>(&self, v: impl fmt::Display, why: &str) -> E {
        self.0
            .fail(format_args!("`{}`[{}]: {v} {why}", self.1, self.2))
    }
}

const NOT_INDEX: &str = "is not a non-negative integer";

impl<'de> Visitor<'de> for Index<'_> {
    type Value = u32;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a non-negative integer")
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<u32, E> {
        u32::try_from(v).map_err(|_| self.bad(v, "is too large (at most 2^32 − 1)"))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<u32, E> {
        match u64::try_from(v) {
            Ok(u) => self.visit_u64(u),
            Err(_) => Err(self.bad(v, NOT_INDEX)),
        }
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<u32, E> {
        Err(self.bad(Value::from(v), NOT_INDEX))
    }
    fn visit_bool<E: de::Error>(self, v: bool) -> std::result::Result<u32, E> {
        Err(self.bad(v, NOT_INDEX))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<u32, E> {
        Err(self.bad(Value::String(v.to_owned()), NOT_INDEX))
    }
    fn visit_unit<E: de::Error>(self) -> std::result::Result<u32, E> {
        Err(self.bad("null", NOT_INDEX))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, _seq: A) -> std::result::Result<u32, A::Error> {
        Err(self.bad("a list", NOT_INDEX))
    }
    fn visit_map<A: MapAccess<'de>>(self, _map: A) -> std::result::Result<u32, A::Error> {
        Err(self.bad("an object", NOT_INDEX))
    }
}

/// What one line holds.
#[derive(Default)]
struct Line {
    format: Option<Value>,
    states: Option<Vec<u32>>,
    actions: Option<Vec<u32>>,
    /// Other members (metadata of a header, or unknown fields of a trajectory), in order.
    others: Vec<(String, Value)>,
}

struct LineSeed<'p>(&'p Pending);

const NOT_OBJECT: &str = "expected a JSON object (a trajectory or the header)";

impl<'de> DeserializeSeed<'de> for LineSeed<'_> {
    type Value = Line;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> std::result::Result<Line, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for LineSeed<'_> {
    type Value = Line;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON object")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Line, A::Error> {
        let p = self.0;
        let mut line = Line::default();
        let mut seen: Vec<String> = Vec::new();
        while let Some(k) = map.next_key::<String>()? {
            if seen.contains(&k) {
                return Err(p.fail(format_args!(
                    "duplicate key `{k}` (each key may appear once in a line)"
                )));
            }
            match k.as_str() {
                "format" => line.format = Some(map.next_value_seed(Strict(p, 1))?),
                "states" => line.states = Some(map.next_value_seed(Indices(p, "states"))?),
                "actions" => line.actions = Some(map.next_value_seed(Indices(p, "actions"))?),
                _ => {
                    let v = map.next_value_seed(Strict(p, 1))?;
                    line.others.push((k.clone(), v));
                }
            }
            seen.push(k);
        }
        Ok(line)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, _seq: A) -> std::result::Result<Line, A::Error> {
        Err(self.0.fail(NOT_OBJECT))
    }
    fn visit_bool<E: de::Error>(self, _v: bool) -> std::result::Result<Line, E> {
        Err(self.0.fail(NOT_OBJECT))
    }
    fn visit_i64<E: de::Error>(self, _v: i64) -> std::result::Result<Line, E> {
        Err(self.0.fail(NOT_OBJECT))
    }
    fn visit_u64<E: de::Error>(self, _v: u64) -> std::result::Result<Line, E> {
        Err(self.0.fail(NOT_OBJECT))
    }
    fn visit_f64<E: de::Error>(self, _v: f64) -> std::result::Result<Line, E> {
        Err(self.0.fail(NOT_OBJECT))
    }
    fn visit_str<E: de::Error>(self, _v: &str) -> std::result::Result<Line, E> {
        Err(self.0.fail(NOT_OBJECT))
    }
    fn visit_unit<E: de::Error>(self) -> std::result::Result<Line, E> {
        Err(self.0.fail(NOT_OBJECT))
    }
}

/// Parses one non-blank line.
fn parse_line(line: usize, text: &str) -> Result<Line> {
    let pending = Pending::default();
    let mut de = serde_json::Deserializer::from_str(text);
    let parsed = LineSeed(&pending)
        .deserialize(&mut de)
        .and_then(|l| de.end().map(|()| l));
    parsed.map_err(|e| {
        if let Some(msg) = pending.0.borrow_mut().take() {
            return at_line(line, msg);
        }
        let what = if e.is_eof() {
            "truncated JSON"
        } else {
            "malformed JSON"
        };
        let full = e.to_string();
        let suffix = format!(" at line {} column {}", e.line(), e.column());
        let msg = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
        at_line(line, format_args!("{what}: {msg} (column {})", e.column()))
    })
}

/// Parses a whole `apprentice.demos/1` text.
pub fn from_slice(bytes: &[u8]) -> Result<Demonstrations> {
    from_reader(bytes)
}

/// Reads demonstrations from a stream, line by line (at most [`MAX_LINE`] bytes a line; the
/// text is never held whole).
pub fn from_reader(r: impl Read) -> Result<Demonstrations> {
    let mut r = BufReader::with_capacity(1 << 16, r);
    let mut metadata = Metadata::new();
    let mut trajectories = Vec::new();
    let mut first_content = true;
    let mut buf = Vec::new();
    for line in 1usize.. {
        buf.clear();
        let got = (&mut r)
            .take(MAX_LINE as u64 + 2)
            .read_until(b'\n', &mut buf)
            .map_err(|source| Error::Io {
                context: "cannot read the demonstrations".into(),
                source,
            })?;
        if got == 0 {
            break;
        }
        let raw = buf.strip_suffix(b"\n").unwrap_or(&buf);
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        if raw.len() > MAX_LINE {
            return Err(at_line(
                line,
                format_args!(
                    "the line is longer than {} MiB, the limit for one line",
                    MAX_LINE >> 20
                ),
            ));
        }
        let text = std::str::from_utf8(raw).map_err(|e| {
            at_line(
                line,
                format_args!("invalid UTF-8 at byte {}", e.valid_up_to()),
            )
        })?;
        if text.trim().is_empty() {
            continue;
        }
        let parsed = parse_line(line, text)?;
        if let Some(tag) = parsed.format {
            if !first_content {
                return Err(at_line(
                    line,
                    "a header (a line with `format`) is allowed only as the first line",
                ));
            }
            match &tag {
                Value::String(s) if s == DEMOS_FORMAT => {}
                other => {
                    return Err(at_line(
                        line,
                        format_args!("`format` is {other}, expected \"{DEMOS_FORMAT}\""),
                    ))
                }
            }
            if parsed.states.is_some() || parsed.actions.is_some() {
                return Err(at_line(
                    line,
                    "the header (the line with `format`) cannot hold `states` or `actions`",
                ));
            }
            metadata = parsed.others.into_iter().collect();
        } else {
            if let Some((k, _)) = parsed.others.first() {
                return Err(at_line(
                    line,
                    format_args!(
                        "unknown field `{k}` (a trajectory line has: states, actions; a header line has `format`)"
                    ),
                ));
            }
            let states = parsed
                .states
                .ok_or_else(|| at_line(line, "missing field `states`"))?;
            let actions = parsed
                .actions
                .ok_or_else(|| at_line(line, "missing field `actions`"))?;
            let index = trajectories.len();
            trajectories.push(
                Trajectory::new(states, actions)
                    .map_err(|e| at_line(line, e.in_trajectory(index)))?,
            );
        }
        first_content = false;
    }
    Ok(Demonstrations::new(trajectories)?.with_metadata(metadata))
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

    /// A key twice in a line is refused with the key named, in a trajectory and at any depth
    /// of the header's metadata (serde_json's own maps would keep the last value).
    #[test]
    fn duplicate_keys_are_refused() {
        assert_eq!(
            err(r#"{"states": [0], "actions": [0], "states": [1]}"#),
            "line 1: duplicate key `states` (each key may appear once in a line)"
        );
        assert_eq!(
            err("{\"format\": \"apprentice.demos/1\", \"seed\": 1, \"seed\": 2}\n{\"states\": [0], \"actions\": []}"),
            "line 1: duplicate key `seed` (each key may appear once in a line)"
        );
        assert_eq!(
            err("{\"format\": \"apprentice.demos/1\", \"m\": {\"a\": 1, \"a\": 2}}\n{\"states\": [0], \"actions\": []}"),
            "line 1: duplicate key `a` (each key may appear once)"
        );
        assert_eq!(
            err(r#"{"format": "apprentice.demos/1", "states": [0]}"#),
            "line 1: the header (the line with `format`) cannot hold `states` or `actions`"
        );
    }

    /// A line one byte longer than MAX_LINE is refused, naming the line and the limit; a line
    /// of exactly MAX_LINE bytes (padded with spaces, valid JSON) is read.
    #[test]
    fn line_length_is_bounded() {
        let t = b"{\"states\": [0], \"actions\": [0]}";
        let mut long = t.to_vec();
        long.resize(MAX_LINE + 1, b' ');
        let mut text = b"{\"states\": [1], \"actions\": [1]}\n".to_vec();
        text.extend_from_slice(&long);
        let e = from_slice(&text).unwrap_err().to_string();
        assert_eq!(
            e,
            "line 2: the line is longer than 64 MiB, the limit for one line"
        );
        long.truncate(MAX_LINE);
        long.push(b'\n');
        let d = from_slice(&long).unwrap();
        assert_eq!(d.n_trajectories(), 1);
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
