//! NumPy `.npy` arrays inside a zip archive: typed reading with clear dtype/shape messages,
//! and numpy-compatible writing.
//!
//! Reading trusts nothing the file declares before the data back it:
//!
//! - the header length is capped at [`MAX_HEADER`] bytes (numpy writes a few hundred) before
//!   anything is allocated for it, and the header (a Python dict literal) is parsed here: it
//!   must have exactly the keys `descr`, `fortran_order` and `shape`, each once (a duplicate or
//!   unknown key is an error naming it, never "the last one wins");
//! - the length the shape declares is checked by the caller against what the model needs
//!   (`mdp_npz`) and here against the memory budget ([`crate::io::budget`]) before any
//!   data are read;
//! - the data are read in 64 KiB chunks into a vector that grows with what was actually read,
//!   so memory follows the bytes that really are in the member; inflation stops at the length
//!   the shape declares (one more byte is read to detect a member holding more than its shape
//!   says), whatever sizes the zip headers declare.

use std::cell::Cell;
use std::io::{self, Read, Seek, Write};
use std::rc::Rc;

use npyz::{DType, Endianness, Order, TypeChar, TypeStr, WriteOptions, WriterBuilder};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipArchive, ZipWriter};

use super::budget::check_budget;
use crate::error::{Error, Result};

const CHUNK: usize = 1 << 16;

/// The largest `.npy` header accepted, in bytes (numpy's own loader refuses headers above
/// 10 000 bytes by default; 64 KiB leaves room for long shapes).
pub(crate) const MAX_HEADER: usize = 1 << 16;

/// An array member opened for reading: its header and a reader positioned at the data.
pub(crate) struct Array<'a, R: Read> {
    pub name: &'a str,
    pub ty: TypeStr,
    pub shape: Vec<u64>,
    pub order: Order,
    pub len: usize,
    reader: R,
}

fn fmt_shape(shape: &[u64]) -> String {
    match shape {
        [] => "()".into(),
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(u64::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A readable name for a numpy type string, e.g. `float32 ('<f4')`.
fn dtype_name(ty: &TypeStr) -> String {
    let bits = ty.size_field().saturating_mul(8);
    let kind = match ty.type_char() {
        TypeChar::Int => format!("int{bits}"),
        TypeChar::Uint => format!("uint{bits}"),
        TypeChar::Float => format!("float{bits}"),
        TypeChar::Complex => format!("complex{bits}"),
        TypeChar::Bool => "bool".into(),
        TypeChar::UnicodeStr => "str".into(),
        TypeChar::ByteStr => "bytes".into(),
        _ => "an unsupported type".into(),
    };
    format!("{kind} ('{ty}')")
}

/// A value of the header's Python literal (only what `.npy` headers use).
#[derive(Debug, Clone, PartialEq)]
enum Literal {
    Str(String),
    Int(u64),
    Bool(bool),
    /// A tuple (`(...)`) or list (`[...]`): `true` for a list.
    Seq(Vec<Literal>, bool),
    None,
}

/// The parsed header of an `.npy` array.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Header {
    pub descr: String,
    pub fortran_order: bool,
    pub shape: Vec<u64>,
}

struct LiteralParser<'t> {
    text: &'t [u8],
    pos: usize,
}

/// Nesting allowed in a header literal (structured dtypes nest a few levels).
const MAX_DEPTH: usize = 16;

impl LiteralParser<'_> {
    fn skip_ws(&mut self) {
        while self.pos < self.text.len() && self.text[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.text.get(self.pos).copied()
    }

    fn expect(&mut self, c: u8) -> std::result::Result<(), String> {
        match self.peek() {
            Some(x) if x == c => {
                self.pos += 1;
                Ok(())
            }
            Some(x) => Err(format!(
                "expected `{}` at byte {}, found `{}`",
                c as char, self.pos, x as char
            )),
            None => Err(format!("expected `{}`, the header ends", c as char)),
        }
    }

    fn string(&mut self) -> std::result::Result<String, String> {
        let quote = self.text[self.pos];
        self.pos += 1;
        let start = self.pos;
        while self.pos < self.text.len() && self.text[self.pos] != quote {
            if self.text[self.pos] == b'\\' {
                return Err("escape sequences are not supported in header strings".into());
            }
            self.pos += 1;
        }
        if self.pos >= self.text.len() {
            return Err("unterminated string".into());
        }
        let s = String::from_utf8_lossy(&self.text[start..self.pos]).into_owned();
        self.pos += 1;
        Ok(s)
    }

    fn value(&mut self, depth: usize) -> std::result::Result<Literal, String> {
        if depth > MAX_DEPTH {
            return Err("nested too deeply".into());
        }
        match self.peek() {
            Some(b'\'' | b'"') => self.string().map(Literal::Str),
            Some(open @ (b'(' | b'[')) => {
                let close = if open == b'(' { b')' } else { b']' };
                self.pos += 1;
                let mut items = Vec::new();
                loop {
                    if self.peek() == Some(close) {
                        self.pos += 1;
                        break;
                    }
                    items.push(self.value(depth + 1)?);
                    match self.peek() {
                        Some(b',') => self.pos += 1,
                        Some(c) if c == close => {}
                        _ => return Err(format!("expected `,` or `{}`", close as char)),
                    }
                }
                Ok(Literal::Seq(items, open == b'['))
            }
            Some(c) if c.is_ascii_digit() => {
                let start = self.pos;
                while self.pos < self.text.len() && self.text[self.pos].is_ascii_digit() {
                    self.pos += 1;
                }
                let digits = std::str::from_utf8(&self.text[start..self.pos]).unwrap_or("");
                let v = digits
                    .parse::<u64>()
                    .map_err(|_| format!("the integer {digits} is too large"))?;
                if self.text.get(self.pos) == Some(&b'L') {
                    self.pos += 1;
                }
                Ok(Literal::Int(v))
            }
            Some(c) if c.is_ascii_alphabetic() => {
                let start = self.pos;
                while self.pos < self.text.len() && self.text[self.pos].is_ascii_alphanumeric() {
                    self.pos += 1;
                }
                match &self.text[start..self.pos] {
                    b"True" => Ok(Literal::Bool(true)),
                    b"False" => Ok(Literal::Bool(false)),
                    b"None" => Ok(Literal::None),
                    other => Err(format!(
                        "unexpected word `{}`",
                        String::from_utf8_lossy(other)
                    )),
                }
            }
            Some(c) => Err(format!(
                "unexpected character `{}` at byte {}",
                c as char, self.pos
            )),
            None => Err("the header ends early".into()),
        }
    }
}

/// Parses an `.npy` header dict: exactly `descr`, `fortran_order`, `shape`, each once.
pub(crate) fn parse_header(text: &[u8]) -> std::result::Result<Header, String> {
    let mut p = LiteralParser { text, pos: 0 };
    p.expect(b'{')?;
    let (mut descr, mut fortran, mut shape) = (None, None, None);
    loop {
        match p.peek() {
            Some(b'}') => {
                p.pos += 1;
                break;
            }
            Some(b'\'' | b'"') => {}
            Some(c) => return Err(format!("expected a quoted key, found `{}`", c as char)),
            None => return Err("the header ends inside the dict".into()),
        }
        let key = p.string()?;
        p.expect(b':')?;
        let value = p.value(0)?;
        let slot: &mut Option<Literal> = match key.as_str() {
            "descr" => &mut descr,
            "fortran_order" => &mut fortran,
            "shape" => &mut shape,
            other => {
                return Err(format!(
                    "unknown key `{other}` (an .npy header has descr, fortran_order, shape)"
                ))
            }
        };
        if slot.is_some() {
            return Err(format!("the key `{key}` appears twice"));
        }
        *slot = Some(value);
        match p.peek() {
            Some(b',') => p.pos += 1,
            Some(b'}') => {}
            _ => return Err("expected `,` or `}` after a value".into()),
        }
    }
    if let Some(c) = p.peek() {
        return Err(format!("unexpected `{}` after the dict", c as char));
    }
    let descr = match descr {
        Some(Literal::Str(s)) => s,
        Some(Literal::Seq(..)) => {
            return Err(
                "a structured dtype (a list `descr`); expected a plain numeric array".into(),
            )
        }
        Some(_) => return Err("`descr` must be a string".into()),
        None => return Err("the key `descr` is missing".into()),
    };
    let fortran_order = match fortran {
        Some(Literal::Bool(b)) => b,
        Some(_) => return Err("`fortran_order` must be True or False".into()),
        None => return Err("the key `fortran_order` is missing".into()),
    };
    let shape = match shape {
        Some(Literal::Seq(items, false)) => items
            .into_iter()
            .map(|x| match x {
                Literal::Int(v) => Ok(v),
                _ => Err("`shape` must be a tuple of non-negative integers".to_string()),
            })
            .collect::<std::result::Result<Vec<u64>, String>>()?,
        Some(_) => return Err("`shape` must be a tuple of non-negative integers".into()),
        None => return Err("the key `shape` is missing".into()),
    };
    Ok(Header {
        descr,
        fortran_order,
        shape,
    })
}

/// Reads and parses the `.npy` preamble and header from `r` (bounded by [`MAX_HEADER`]).
pub(crate) fn read_header(r: &mut impl Read) -> std::result::Result<Header, String> {
    let mut pre = [0u8; 8];
    let got = read_full(r, &mut pre).map_err(|e| e.to_string())?;
    if got < 8 || &pre[..6] != b"\x93NUMPY" {
        return Err("not an .npy array (no \\x93NUMPY magic)".into());
    }
    let major = pre[6];
    let len = match major {
        1 => {
            let mut b = [0u8; 2];
            if read_full(r, &mut b).map_err(|e| e.to_string())? < 2 {
                return Err("the header is truncated".into());
            }
            u64::from(u16::from_le_bytes(b))
        }
        2 | 3 => {
            let mut b = [0u8; 4];
            if read_full(r, &mut b).map_err(|e| e.to_string())? < 4 {
                return Err("the header is truncated".into());
            }
            u64::from(u32::from_le_bytes(b))
        }
        v => return Err(format!("unsupported .npy format version {v}.{}", pre[7])),
    };
    if len > MAX_HEADER as u64 {
        return Err(format!(
            "the header declares {len} bytes, more than the limit of {MAX_HEADER}"
        ));
    }
    let mut text = vec![0u8; len as usize];
    if read_full(r, &mut text).map_err(|e| e.to_string())? < text.len() {
        return Err(format!("the header is truncated (declared {len} bytes)"));
    }
    if major < 3 {
        // Latin-1: only ASCII can occur in a valid header; anything else fails to parse below.
        if let Some(i) = text.iter().position(|b| !b.is_ascii()) {
            return Err(format!("the header has a non-ASCII byte at {i}"));
        }
    } else if std::str::from_utf8(&text).is_err() {
        return Err("the header is not valid UTF-8".into());
    }
    parse_header(&text)
}

/// Opens member `NAME.npy` and parses its header.
pub(crate) fn open<'a, 'z, R: Read + Seek>(
    zip: &'z mut ZipArchive<R>,
    name: &'a str,
) -> Result<Array<'a, zip::read::ZipFile<'z, R>>> {
    let reader = zip
        .by_name(&npyz::npz::file_name_from_array_name(name))
        .map_err(|e| Error::Format(format!("`{name}`: cannot open the archive member: {e}")))?;
    open_reader(reader, name)
}

/// Parses the `.npy` header at the start of `reader` (a member of an archive, or a whole
/// `.npy` file); `name` names the array in errors.
pub(crate) fn open_reader<R: Read>(mut reader: R, name: &str) -> Result<Array<'_, R>> {
    let header = read_header(&mut reader)
        .map_err(|e| Error::Format(format!("`{name}`: not a readable .npy array: {e}")))?;
    let ty: TypeStr = header.descr.parse().map_err(|e| {
        Error::Format(format!(
            "`{name}`: not a readable .npy array: dtype '{}': {e}",
            header.descr
        ))
    })?;
    let shape = header.shape;
    let len = shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(usize::try_from(d).ok()?))
        .ok_or_else(|| {
            Error::Format(format!(
                "`{name}`: shape {} is too large",
                fmt_shape(&shape)
            ))
        })?;
    Ok(Array {
        name,
        ty,
        shape,
        order: if header.fortran_order {
            Order::Fortran
        } else {
            Order::C
        },
        len,
        reader,
    })
}

/// Fills `buf` from `r`; returns the number of bytes read (less than `buf.len()` only at EOF).
fn read_full(r: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut done = 0;
    while done < buf.len() {
        match r.read(&mut buf[done..]) {
            Ok(0) => break,
            Ok(k) => done += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(done)
}

impl<R: Read> Array<'_, R> {
    fn read_error(&self, e: io::Error) -> Error {
        Error::Format(format!("`{}`: cannot read the array data: {e}", self.name))
    }

    /// Requires the given number of dimensions.
    pub(crate) fn expect_ndim(&self, ndim: usize, what: &str) -> Result<()> {
        if self.shape.len() != ndim {
            return Err(Error::Format(format!(
                "`{}` must be {what}, got shape {}",
                self.name,
                fmt_shape(&self.shape)
            )));
        }
        Ok(())
    }

    fn wrong_dtype(&self, expected: &str) -> Error {
        Error::Format(format!(
            "`{}` has dtype {}, expected {expected}",
            self.name,
            dtype_name(&self.ty)
        ))
    }

    fn little_endian(&self) -> bool {
        !matches!(self.ty.endianness(), Endianness::Big)
    }

    /// Errors unless the member ends here (it must not hold more than its shape says).
    fn expect_end(&mut self) -> Result<()> {
        let mut extra = [0u8; 1];
        if read_full(&mut self.reader, &mut extra).map_err(|e| self.read_error(e))? > 0 {
            return Err(Error::Format(format!(
                "`{}`: the member holds more data than its shape {} says",
                self.name,
                fmt_shape(&self.shape)
            )));
        }
        Ok(())
    }

    /// Converts the data in chunks of `N`-byte items; `conv(index, bytes)` makes one value.
    fn convert<T, const N: usize>(
        mut self,
        mut conv: impl FnMut(usize, [u8; N]) -> Result<T>,
    ) -> Result<Vec<T>> {
        let len = self.len;
        check_budget(
            &format!("the array `{}` ({len} entries)", self.name),
            (len as u64).saturating_mul(std::mem::size_of::<T>().max(N) as u64),
        )?;
        // Grows with the data actually read: a header declaring more than the member holds
        // costs no more than what is there.
        let mut out = Vec::new();
        out.try_reserve_exact(len.min(CHUNK)).map_err(|_| {
            Error::Format(format!(
                "`{}`: {len} elements do not fit in memory",
                self.name
            ))
        })?;
        let mut buf = vec![0u8; (CHUNK / N).max(1) * N];
        let mut done = 0usize;
        while done < len {
            let want = (len - done).min(buf.len() / N) * N;
            let got =
                read_full(&mut self.reader, &mut buf[..want]).map_err(|e| self.read_error(e))?;
            if got < want {
                return Err(Error::Format(format!(
                    "`{}`: the data end after {} of {len} elements (truncated archive?)",
                    self.name,
                    done + got / N
                )));
            }
            for chunk in buf[..want].chunks_exact(N) {
                let mut item = [0u8; N];
                item.copy_from_slice(chunk);
                out.push(conv(done, item)?);
                done += 1;
            }
        }
        self.expect_end()?;
        Ok(out)
    }

    /// The data as `float64`, in C order (Fortran-ordered 2-D arrays are transposed).
    pub(crate) fn f64s(self) -> Result<Vec<f64>> {
        if self.ty.type_char() != TypeChar::Float || self.ty.size_field() != 8 {
            return Err(self.wrong_dtype("float64"));
        }
        let le = self.little_endian();
        let (shape, order) = (self.shape.clone(), self.order);
        let v = self.convert::<f64, 8>(|_, b| {
            Ok(if le {
                f64::from_le_bytes(b)
            } else {
                f64::from_be_bytes(b)
            })
        })?;
        Ok(to_c_order(v, &shape, order))
    }

    /// The data as non-negative integers (any signed or unsigned integer dtype); a negative
    /// entry is reported by `negative(index, value)`.
    pub(crate) fn uints(self, negative: impl Fn(usize, i64) -> Error) -> Result<Vec<u64>> {
        let signed = match self.ty.type_char() {
            TypeChar::Int => true,
            TypeChar::Uint => false,
            _ => return Err(self.wrong_dtype("an integer dtype (int32 or int64)")),
        };
        let le = self.little_endian();
        macro_rules! ints {
            ($n:literal, $s:ty, $u:ty) => {
                self.convert::<u64, $n>(|k, b| {
                    if signed {
                        let v = if le {
                            <$s>::from_le_bytes(b)
                        } else {
                            <$s>::from_be_bytes(b)
                        };
                        u64::try_from(v).map_err(|_| negative(k, v as i64))
                    } else {
                        let v = if le {
                            <$u>::from_le_bytes(b)
                        } else {
                            <$u>::from_be_bytes(b)
                        };
                        Ok(v as u64)
                    }
                })
            };
        }
        match self.ty.size_field() {
            1 => ints!(1, i8, u8),
            2 => ints!(2, i16, u16),
            4 => ints!(4, i32, u32),
            8 => ints!(8, i64, u64),
            _ => Err(self.wrong_dtype("an integer dtype (int32 or int64)")),
        }
    }

    /// The data as strings (`str` / `U` or `bytes` / `S` dtypes, trailing NULs removed).
    pub(crate) fn strings(mut self) -> Result<Vec<String>> {
        let (unit, utf32) = match self.ty.type_char() {
            TypeChar::UnicodeStr => (4u64, true),
            TypeChar::ByteStr => (1u64, false),
            _ => return Err(self.wrong_dtype("a string dtype")),
        };
        let item = self.ty.size_field().saturating_mul(unit);
        check_budget(
            &format!(
                "the string array `{}` ({} entries of {item} bytes)",
                self.name, self.len
            ),
            item.saturating_mul(self.len as u64),
        )?;
        let item = usize::try_from(item).map_err(|_| {
            Error::Format(format!("`{}`: the string width is too large", self.name))
        })?;
        let le = self.little_endian();
        let mut out = Vec::with_capacity(self.len.min(CHUNK));
        let mut bytes = Vec::new();
        let mut chunk = vec![0u8; CHUNK.min(item.max(1))];
        for i in 0..self.len {
            // One item, read in chunks: its buffer grows only with data that are present.
            bytes.clear();
            while bytes.len() < item {
                let want = (item - bytes.len()).min(chunk.len());
                let got = read_full(&mut self.reader, &mut chunk[..want])
                    .map_err(|e| self.read_error(e))?;
                bytes.extend_from_slice(&chunk[..got]);
                if got < want {
                    return Err(Error::Format(format!(
                        "`{}`: the data end inside entry {i} (truncated archive?)",
                        self.name
                    )));
                }
            }
            let s = if utf32 {
                let mut s = String::new();
                for c in bytes.chunks_exact(4) {
                    let b = [c[0], c[1], c[2], c[3]];
                    let u = if le {
                        u32::from_le_bytes(b)
                    } else {
                        u32::from_be_bytes(b)
                    };
                    s.push(char::from_u32(u).ok_or_else(|| {
                        Error::Format(format!(
                            "`{}`[{i}]: invalid character code {u:#x}",
                            self.name
                        ))
                    })?);
                }
                s
            } else {
                String::from_utf8(bytes.clone())
                    .map_err(|_| Error::Format(format!("`{}`[{i}]: not valid UTF-8", self.name)))?
            };
            out.push(s.trim_end_matches('\0').to_owned());
        }
        self.expect_end()?;
        Ok(out)
    }
}

/// Reorders a Fortran-ordered 2-D array into C order.
fn to_c_order(v: Vec<f64>, shape: &[u64], order: Order) -> Vec<f64> {
    if order != Order::Fortran || shape.len() != 2 {
        return v;
    }
    let (rows, cols) = (shape[0] as usize, shape[1] as usize);
    let mut out = vec![0.0; v.len()];
    for i in 0..rows {
        for j in 0..cols {
            out[i * cols + j] = v[j * rows + i];
        }
    }
    out
}

/// The archive's sink: passes everything to `inner` until the writer failed, then discards
/// (so that the zip writer's own clean-up on drop, which would try to finish the archive on a
/// failed device and print its debug text on stderr, does nothing; the output is discarded
/// anyway).
struct Guard<W> {
    inner: W,
    dead: Rc<Cell<bool>>,
}

impl<W: Write> Write for Guard<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.dead.get() {
            return Ok(buf.len());
        }
        self.inner.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        if self.dead.get() {
            return Ok(());
        }
        self.inner.flush()
    }
}

impl<W: Seek> Seek for Guard<W> {
    fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
        if self.dead.get() {
            return Ok(0);
        }
        self.inner.seek(pos)
    }
}

/// Writes `.npy` members into a zip archive, uncompressed (like `numpy.savez`).
pub(crate) struct NpzWriter<W: Write + Seek> {
    zip: ZipWriter<Guard<W>>,
    dead: Rc<Cell<bool>>,
}

fn zip_error(name: &str, e: zip::result::ZipError) -> Error {
    match e {
        zip::result::ZipError::Io(source) => Error::Io {
            context: format!("cannot write the archive member `{name}`"),
            source,
        },
        other => Error::Format(format!("cannot write the archive member `{name}`: {other}")),
    }
}

fn io_error(name: &str) -> impl Fn(io::Error) -> Error + '_ {
    move |source| Error::Io {
        context: format!("cannot write the archive member `{name}`"),
        source,
    }
}

impl<W: Write + Seek> NpzWriter<W> {
    pub(crate) fn new(w: W) -> Self {
        let dead = Rc::new(Cell::new(false));
        NpzWriter {
            zip: ZipWriter::new(Guard {
                inner: w,
                dead: dead.clone(),
            }),
            dead,
        }
    }

    /// Marks the writer failed when `r` is an error (see [`Guard`]).
    fn guard<T>(&self, r: Result<T>) -> Result<T> {
        if r.is_err() {
            self.dead.set(true);
        }
        r
    }

    /// Writes one array of `T` values (`dtype` e.g. `"<f8"`) with the given shape.
    pub(crate) fn array<T: npyz::Serialize>(
        &mut self,
        name: &str,
        dtype: &str,
        shape: &[u64],
        items: impl IntoIterator<Item = T>,
    ) -> Result<()> {
        let r = self.write_with(name, dtype, shape, |w| w.extend(items));
        self.guard(r)
    }

    /// Writes a 1-D or 0-d array of strings as numpy `str` (`<U`), sized to the longest.
    pub(crate) fn strings(&mut self, name: &str, shape: &[u64], items: &[String]) -> Result<()> {
        let width = items
            .iter()
            .map(|s| s.chars().count())
            .max()
            .unwrap_or(0)
            .max(1);
        let dtype = format!("<U{width}");
        let r = self.write_with::<str>(name, &dtype, shape, |w| {
            for s in items {
                w.push(s.as_str())?;
            }
            Ok(())
        });
        self.guard(r)
    }

    fn write_with<T: npyz::Serialize + ?Sized>(
        &mut self,
        name: &str,
        dtype: &str,
        shape: &[u64],
        body: impl FnOnce(
            &mut npyz::NpyWriter<T, io::BufWriter<&mut ZipWriter<Guard<W>>>>,
        ) -> io::Result<()>,
    ) -> Result<()> {
        let ty: TypeStr = dtype
            .parse()
            .map_err(|e| Error::Format(format!("`{name}`: bad dtype {dtype}: {e}")))?;
        let item = ty.num_bytes().unwrap_or(8) as u64;
        let bytes = shape.iter().product::<u64>().saturating_mul(item);
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Stored)
            .large_file(bytes > u64::from(u32::MAX) - 4096);
        self.zip
            .start_file(npyz::npz::file_name_from_array_name(name), options)
            .map_err(|e| zip_error(name, e))?;
        let sink = io::BufWriter::with_capacity(1 << 16, &mut self.zip);
        let mut w = WriteOptions::<T>::new()
            .dtype(DType::Plain(ty))
            .shape(shape)
            .writer(sink)
            .begin_nd()
            .map_err(io_error(name))?;
        body(&mut w).map_err(io_error(name))?;
        w.finish().map_err(io_error(name))?;
        Ok(())
    }

    /// Finishes the archive (writes the central directory).
    pub(crate) fn finish(self) -> Result<W> {
        let dead = self.dead.clone();
        match self.zip.finish() {
            Ok(g) => Ok(g.inner),
            Err(e) => {
                dead.set(true);
                Err(zip_error("(central directory)", e))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    /// A one-member archive holding `bytes` as `x.npy`.
    fn archive(bytes: &[u8]) -> ZipArchive<Cursor<Vec<u8>>> {
        let mut z = ZipWriter::new(Cursor::new(Vec::new()));
        z.start_file("x.npy", SimpleFileOptions::default()).unwrap();
        z.write_all(bytes).unwrap();
        ZipArchive::new(Cursor::new(z.finish().unwrap().into_inner())).unwrap()
    }

    /// An .npy file with a hand-written header (format version 1.0) and raw data bytes.
    fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
        let mut h = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        while (10 + h.len() + 1) % 16 != 0 {
            h.push(' ');
        }
        h.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(h.len() as u16).to_le_bytes());
        out.extend_from_slice(h.as_bytes());
        out.extend_from_slice(data);
        out
    }

    fn negative(k: usize, v: i64) -> Error {
        Error::Format(format!("negative {v} at {k}"))
    }

    /// Big-endian floats and integers convert to the values whose bytes were written.
    #[test]
    fn big_endian_values() {
        let data: Vec<u8> = [0.25f64, -3.5]
            .iter()
            .flat_map(|x| x.to_be_bytes())
            .collect();
        let mut z = archive(&npy(">f8", "(2,)", &data));
        assert_eq!(open(&mut z, "x").unwrap().f64s().unwrap(), vec![0.25, -3.5]);
        let data: Vec<u8> = [7i32, 65536].iter().flat_map(|x| x.to_be_bytes()).collect();
        let mut z = archive(&npy(">i4", "(2,)", &data));
        assert_eq!(
            open(&mut z, "x").unwrap().uints(negative).unwrap(),
            vec![7, 65536]
        );
    }

    /// Small signed and unsigned integer dtypes are accepted; a negative entry is reported
    /// with its index and value.
    #[test]
    fn integer_widths_and_negatives() {
        let mut z = archive(&npy("|u1", "(3,)", &[0, 200, 255]));
        assert_eq!(
            open(&mut z, "x").unwrap().uints(negative).unwrap(),
            vec![0, 200, 255]
        );
        let mut z = archive(&npy("<i2", "(2,)", &[5, 0, 0xff, 0xff]));
        let e = open(&mut z, "x").unwrap().uints(negative).unwrap_err();
        assert_eq!(e.to_string(), "negative -1 at 1");
    }

    /// Strings: numpy `<U` (UTF-32) and `|S` (bytes), trailing NULs removed.
    #[test]
    fn string_arrays() {
        let mut data = Vec::new();
        for s in ["ab", "é"] {
            let mut cs: Vec<u32> = s.chars().map(|c| c as u32).collect();
            cs.resize(3, 0);
            data.extend(cs.iter().flat_map(|c| c.to_le_bytes()));
        }
        let mut z = archive(&npy("<U3", "(2,)", &data));
        assert_eq!(
            open(&mut z, "x").unwrap().strings().unwrap(),
            vec!["ab", "é"]
        );
        let mut z = archive(&npy("|S4", "()", b"csr\0"));
        assert_eq!(open(&mut z, "x").unwrap().strings().unwrap(), vec!["csr"]);
    }

    /// An .npy preamble (version `major`) with a raw header text, unpadded.
    fn raw_npy(major: u8, header: &[u8], declared: Option<u32>) -> Vec<u8> {
        let mut out = vec![0x93, b'N', b'U', b'M', b'P', b'Y', major, 0];
        let len = declared.unwrap_or(header.len() as u32);
        if major == 1 {
            out.extend_from_slice(&(len as u16).to_le_bytes());
        } else {
            out.extend_from_slice(&len.to_le_bytes());
        }
        out.extend_from_slice(header);
        out
    }

    /// The header dict must have exactly descr, fortran_order and shape, each once: a
    /// duplicate or unknown key is named, never resolved by "last one wins".
    #[test]
    fn header_keys_are_exact() {
        let ok =
            parse_header(b"{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }").unwrap();
        assert_eq!(
            ok,
            Header {
                descr: "<f8".into(),
                fortran_order: false,
                shape: vec![2, 3]
            }
        );
        assert_eq!(
            parse_header(b"{\"descr\": \"|u1\", \"shape\": (), \"fortran_order\": True}  \n")
                .unwrap()
                .shape,
            Vec::<u64>::new()
        );
        let dup = parse_header(
            b"{'descr': '<f8', 'fortran_order': False, 'shape': (6,), 'shape': (1000,)}",
        )
        .unwrap_err();
        assert_eq!(dup, "the key `shape` appears twice");
        let unknown =
            parse_header(b"{'descr': '<f8', 'fortran_order': False, 'shape': (6,), 'x': 1}")
                .unwrap_err();
        assert!(unknown.starts_with("unknown key `x`"), "{unknown}");
        let missing = parse_header(b"{'descr': '<f8', 'shape': (6,)}").unwrap_err();
        assert_eq!(missing, "the key `fortran_order` is missing");
        let structured =
            parse_header(b"{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (6,)}")
                .unwrap_err();
        assert!(structured.contains("structured dtype"), "{structured}");
        let deep = format!(
            "{{'descr': {}'<f8'{}, 'fortran_order': False, 'shape': (1,)}}",
            "[".repeat(1000),
            "]".repeat(1000)
        );
        assert_eq!(
            parse_header(deep.as_bytes()).unwrap_err(),
            "nested too deeply"
        );
        let huge = parse_header(
            b"{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999999999,)}",
        )
        .unwrap_err();
        assert!(huge.contains("too large"), "{huge}");
    }

    /// A header length above MAX_HEADER is refused from the 4-byte length field alone (the
    /// archive holds 12 bytes, so nothing of the declared 4 GB could be read); an archive
    /// member with a duplicated key is refused with the key named.
    #[test]
    fn header_length_is_capped() {
        let mut z = archive(&raw_npy(2, b"", Some(u32::MAX)));
        let e = open(&mut z, "x").err().unwrap().to_string();
        assert!(
            e.contains("the header declares 4294967295 bytes, more than the limit of 65536"),
            "{e}"
        );
        let mut z = archive(&raw_npy(3, b"{'descr': '<f8'", Some(100)));
        let e = open(&mut z, "x").err().unwrap().to_string();
        assert!(
            e.contains("the header is truncated (declared 100 bytes)"),
            "{e}"
        );
        let h = b"{'descr': '<f8', 'descr': '<i8', 'fortran_order': False, 'shape': (0,)}";
        let mut z = archive(&raw_npy(1, h, None));
        let e = open(&mut z, "x").err().unwrap().to_string();
        assert!(e.contains("the key `descr` appears twice"), "{e}");
    }

    /// A string array declaring 10 GB of entries (`<U1000000000` × 10, within no budget the
    /// test sets) is refused before reading; one declaring more than it holds reads only what
    /// is there and reports where the data end.
    #[test]
    fn string_arrays_are_bounded() {
        let mut z = archive(&npy("<U1000000000", "(10,)", b"abcd"));
        let e = open(&mut z, "x")
            .unwrap()
            .strings()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("needs about 37.3 GiB, more than the memory budget"),
            "{e}"
        );
        let mut z = archive(&npy("|S100000", "(2,)", b"abcd"));
        let e = open(&mut z, "x")
            .unwrap()
            .strings()
            .unwrap_err()
            .to_string();
        assert!(e.contains("the data end inside entry 0"), "{e}");
    }

    /// Data longer or shorter than the shape claims, and non-numeric headers, are errors.
    #[test]
    fn size_mismatches_and_bad_headers() {
        let data: Vec<u8> = [1.0f64, 2.0, 3.0]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let mut z = archive(&npy("<f8", "(2,)", &data));
        let e = open(&mut z, "x").unwrap().f64s().unwrap_err();
        assert!(
            e.to_string().contains("more data than its shape (2,)"),
            "{e}"
        );
        let mut z = archive(&npy("<f8", "(4,)", &data));
        let e = open(&mut z, "x").unwrap().f64s().unwrap_err();
        assert!(e.to_string().contains("end after 3 of 4 elements"), "{e}");
        let mut z = archive(b"not an npy file at all");
        let e = open(&mut z, "x").err().unwrap();
        assert!(
            e.to_string().starts_with("`x`: not a readable .npy array"),
            "{e}"
        );
        let mut z = archive(&npy("<f8", "(9000000000000000000, 4)", &[]));
        let e = open(&mut z, "x").err().unwrap();
        assert!(e.to_string().contains("too large"), "{e}");
    }
}
