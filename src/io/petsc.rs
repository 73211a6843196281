//! PETSc's binary `Mat` and `Vec` files (what `MatView`/`VecView` write to a binary viewer and
//! `MatLoad`/`VecLoad` read), and models stored as a pair of them in madupite's layout
//! (docs/formats.md, "PETSc binary files").
//!
//! The layout, all numbers **big-endian**, integers `PetscInt` (32-bit in a default PETSc build,
//! 64-bit in one configured `--with-64-bit-indices`), values `float64`:
//!
//! - a sparse (AIJ) matrix: `[MAT_FILE_CLASSID = 1211216, rows, cols, nnz]`, then `rows` row
//!   lengths, then `nnz` column indices (0-based, row by row), then `nnz` values;
//! - a vector: `[VEC_FILE_CLASSID = 1211214, n]`, then `n` values.
//!
//! The readers tell 32- from 64-bit integers by the file's first bytes (the class id is the
//! first integer, so a 64-bit file starts with four zero bytes), check every size from the
//! header against the memory budget ([`check_budget`]) before allocating, read the arrays in
//! chunks (a truncated file is reported, never trusted), and refuse with [`Error::Format`],
//! naming the field: a wrong class id (a `Vec` where a `Mat` is expected, little-endian
//! bytes, ...), negative sizes, a dense "native" matrix (`nnz = -1`), truncated data, row
//! lengths that do not sum to `nnz`, a column index out of range, a non-finite value, and data
//! after the object (one object per file). The writers write 32-bit integers unless told
//! otherwise ([`IndexWidth`]) and refuse sizes that do not fit.
//!
//! A model is two files, as madupite stores it: the transitions, a `(S·A) × S` matrix whose row
//! `s·A + a` is `P(· | s, a)` (our row `offset(s) + a` when every state has `A` actions), and
//! the stage rewards, an `S × A` matrix (or a vector of length `S·A` in the same row order).
//! PETSc files carry no discount: it is an argument of [`read_model`]. madupite minimises costs
//! or maximises rewards (`-mode MINCOST` / `MAXREWARD`); [`Objective`] says which the stage
//! matrix holds (costs are negated into rewards on reading, rewards into costs on writing).
//!
//! ```
//! use apprentice::io::petsc::{self, Csr, IndexWidth};
//! // The 2 × 3 matrix [[0, 0.5, 0], [0.25, 0, 1]] written as PETSc writes it.
//! let m = Csr { rows: 2, cols: 3, row_ptr: &[0u32, 1, 3], col_indices: &[1, 0, 2], values: &[0.5, 0.25, 1.0] };
//! let mut bytes = Vec::new();
//! petsc::write_mat(&mut bytes, m, IndexWidth::I32)?;
//! assert_eq!(&bytes[..16], &[0, 0x12, 0x7b, 0x50, 0, 0, 0, 2, 0, 0, 0, 3, 0, 0, 0, 3]);
//! let back = petsc::read_mat(&bytes[..])?;
//! assert_eq!((back.rows, back.cols, back.row_ptr.as_slice()), (2, 3, &[0u64, 1, 3][..]));
//! assert_eq!(back.values, [0.5, 0.25, 1.0]);
//! # Ok::<(), apprentice::Error>(())
//! ```

use std::fs::File;
use std::io::{BufReader, Read, Write};
use std::path::Path;

use super::budget::check_budget;
use super::write_output;
use crate::error::{Error, Num, Result};
use crate::mdp::{Mdp, Rewards};

/// The class id that starts a PETSc binary matrix (`petscmat.h`).
pub const MAT_FILE_CLASSID: i64 = 1_211_216;
/// The class id that starts a PETSc binary vector (`petscvec.h`).
pub const VEC_FILE_CLASSID: i64 = 1_211_214;

/// Elements read or written per chunk.
const CHUNK: usize = 1 << 16;

/// The width of the integers (`PetscInt`) of a file: 32 bits in a default PETSc build, 64 bits
/// in one configured `--with-64-bit-indices` (which reads only 64-bit files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IndexWidth {
    /// 32-bit integers (the default build of PETSc, Debian's `petsc-dev`, madupite's writer).
    #[default]
    I32,
    /// 64-bit integers (`--with-64-bit-indices`).
    I64,
}

impl IndexWidth {
    fn bytes(self) -> usize {
        match self {
            IndexWidth::I32 => 4,
            IndexWidth::I64 => 8,
        }
    }

    fn max(self) -> u64 {
        match self {
            IndexWidth::I32 => i32::MAX as u64,
            IndexWidth::I64 => i64::MAX as u64,
        }
    }
}

/// What a model's stage matrix holds (madupite's `-mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Objective {
    /// Rewards to maximise (`-mode MAXREWARD`): the model's rewards as they are.
    #[default]
    MaximiseRewards,
    /// Costs to minimise (`-mode MINCOST`): the model's rewards are the negated costs.
    MinimiseCosts,
}

impl Objective {
    fn sign(self) -> f64 {
        match self {
            Objective::MaximiseRewards => 1.0,
            Objective::MinimiseCosts => -1.0,
        }
    }
}

/// A sparse matrix read from a PETSc file, in CSR form: row `i` holds the entries
/// `row_ptr[i]..row_ptr[i + 1]` of `col_indices` and `values`, in the file's order.
#[derive(Debug, Clone, PartialEq)]
pub struct PetscMat {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Row pointers, length `rows + 1`, starting at 0.
    pub row_ptr: Vec<u64>,
    /// Column index of each entry (0-based).
    pub col_indices: Vec<u32>,
    /// Value of each entry.
    pub values: Vec<f64>,
}

impl PetscMat {
    /// A borrowed view, for [`write_mat`].
    pub fn view(&self) -> Csr<'_, u64> {
        Csr {
            rows: self.rows,
            cols: self.cols,
            row_ptr: &self.row_ptr,
            col_indices: &self.col_indices,
            values: &self.values,
        }
    }
}

/// A borrowed CSR matrix to write ([`write_mat`]); `row_ptr` may be `u32` (a model's
/// [`Mdp::csr`]) or `u64`.
#[derive(Debug, Clone, Copy)]
pub struct Csr<'a, P> {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Row pointers, length `rows + 1`, starting at 0, non-decreasing.
    pub row_ptr: &'a [P],
    /// Column index of each entry.
    pub col_indices: &'a [u32],
    /// Value of each entry.
    pub values: &'a [f64],
}

/// One object of a PETSc binary file.
#[derive(Debug, Clone, PartialEq)]
pub enum PetscObject {
    /// A matrix.
    Mat(PetscMat),
    /// A vector.
    Vec(Vec<f64>),
}

fn bad(msg: impl Into<String>) -> Error {
    Error::Format(msg.into())
}

fn io_err(context: &str, source: std::io::Error) -> Error {
    Error::Io {
        context: context.to_string(),
        source,
    }
}

/// Reads into `buf` until it is full or the input ends; returns the bytes read.
fn fill(r: &mut impl Read, buf: &mut [u8]) -> Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(io_err("cannot read the PETSc file", e)),
        }
    }
    Ok(n)
}

/// The class id and integer width of a file starting with `head` (at least its first 8 bytes
/// when there are that many), or `None` when it starts with neither class id.
pub fn sniff(head: &[u8]) -> Option<(i64, IndexWidth)> {
    let be32 = |b: &[u8]| i32::from_be_bytes([b[0], b[1], b[2], b[3]]) as i64;
    if head.len() >= 4 {
        let first = be32(head);
        if first == MAT_FILE_CLASSID || first == VEC_FILE_CLASSID {
            return Some((first, IndexWidth::I32));
        }
        if first == 0 && head.len() >= 8 {
            let second = be32(&head[4..]);
            if second == MAT_FILE_CLASSID || second == VEC_FILE_CLASSID {
                return Some((second, IndexWidth::I64));
            }
        }
    }
    None
}

fn describe_head(head: &[u8]) -> String {
    if head.len() < 4 {
        return format!(
            "the file has {} bytes, too few for a PETSc header",
            head.len()
        );
    }
    let le = i32::from_le_bytes([head[0], head[1], head[2], head[3]]) as i64;
    if le == MAT_FILE_CLASSID || le == VEC_FILE_CLASSID {
        return "the class id is written little-endian; PETSc binary files are big-endian".into();
    }
    format!(
        "the class id is {} (a PETSc Mat starts with {MAT_FILE_CLASSID}, a Vec with \
         {VEC_FILE_CLASSID}, as big-endian integers)",
        i32::from_be_bytes([head[0], head[1], head[2], head[3]])
    )
}

/// A reader positioned after the class id.
struct Input<R> {
    r: R,
    width: IndexWidth,
    what: &'static str,
    buf: Vec<u8>,
}

impl<R: Read> Input<R> {
    fn int(&mut self, field: &str) -> Result<i64> {
        let w = self.width.bytes();
        let mut b = [0u8; 8];
        let n = fill(&mut self.r, &mut b[..w])?;
        if n < w {
            return Err(bad(format!(
                "PETSc {}: truncated: the file ends inside the header field `{field}`",
                self.what
            )));
        }
        Ok(match self.width {
            IndexWidth::I32 => i32::from_be_bytes([b[0], b[1], b[2], b[3]]) as i64,
            IndexWidth::I64 => i64::from_be_bytes(b),
        })
    }

    fn size(&mut self, field: &str) -> Result<usize> {
        let v = self.int(field)?;
        usize::try_from(v).map_err(|_| {
            bad(format!(
                "PETSc {}: header field `{field}` is {v}, which is negative",
                self.what
            ))
        })
    }

    /// Reads `n` items of `item` bytes, calling `each(k, bytes)` for item `k`.
    fn items(
        &mut self,
        n: usize,
        item: usize,
        field: &str,
        mut each: impl FnMut(usize, &[u8]) -> Result<()>,
    ) -> Result<()> {
        let mut done = 0usize;
        while done < n {
            let k = (n - done).min(CHUNK);
            self.buf.resize(k * item, 0);
            let got = fill(&mut self.r, &mut self.buf)?;
            let whole = got / item;
            for (i, b) in self.buf[..whole * item].chunks_exact(item).enumerate() {
                each(done + i, b)?;
            }
            if got < k * item {
                return Err(bad(format!(
                    "PETSc {}: truncated: the header declares {n} {field}, the file ends after {}",
                    self.what,
                    done + whole
                )));
            }
            done += k;
        }
        Ok(())
    }

    fn ints(
        &mut self,
        n: usize,
        field: &str,
        mut each: impl FnMut(usize, i64) -> Result<()>,
    ) -> Result<()> {
        let width = self.width;
        self.items(n, width.bytes(), field, |k, b| {
            let v = match width {
                IndexWidth::I32 => i32::from_be_bytes([b[0], b[1], b[2], b[3]]) as i64,
                IndexWidth::I64 => {
                    i64::from_be_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
                }
            };
            each(k, v)
        })
    }

    fn floats(
        &mut self,
        n: usize,
        field: &str,
        mut each: impl FnMut(usize, f64) -> Result<()>,
    ) -> Result<()> {
        self.items(n, 8, field, |k, b| {
            each(
                k,
                f64::from_be_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
            )
        })
    }

    /// Refuses anything after the object.
    fn end(&mut self) -> Result<()> {
        let mut b = [0u8; 1];
        if fill(&mut self.r, &mut b)? > 0 {
            return Err(bad(format!(
                "PETSc {}: unexpected data after the {} (this reader takes one object per file)",
                self.what, self.what
            )));
        }
        Ok(())
    }
}

/// Reads the header's class id; `head` holds the first bytes already read.
fn open<R: Read>(mut r: R, want: Option<i64>) -> Result<(i64, Input<R>)> {
    let mut head = [0u8; 8];
    let n = fill(&mut r, &mut head[..4])?;
    let mut len = n;
    if n == 4 && head[..4] == [0, 0, 0, 0] {
        len += fill(&mut r, &mut head[4..8])?;
    }
    let what = match want {
        Some(MAT_FILE_CLASSID) => "Mat",
        Some(_) => "Vec",
        None => "file",
    };
    let (id, width) = sniff(&head[..len]).ok_or_else(|| {
        bad(format!(
            "not a PETSc binary {what}: {}",
            describe_head(&head[..len])
        ))
    })?;
    if let Some(w) = want {
        if w != id {
            let (found, wanted) = if id == MAT_FILE_CLASSID {
                ("Mat", "Vec")
            } else {
                ("Vec", "Mat")
            };
            return Err(bad(format!(
                "the file holds a PETSc {found} (class id {id}), not a {wanted} (class id {w})"
            )));
        }
    }
    let what = if id == MAT_FILE_CLASSID { "Mat" } else { "Vec" };
    Ok((
        id,
        Input {
            r,
            width,
            what,
            buf: Vec::new(),
        },
    ))
}

fn read_mat_body<R: Read>(inp: &mut Input<R>) -> Result<PetscMat> {
    let rows = inp.size("rows")?;
    let cols = inp.size("columns")?;
    let nnz_raw = inp.int("nonzeros")?;
    if nnz_raw == -1 {
        return Err(bad(
            "PETSc Mat: the header's `nonzeros` is -1: a dense matrix in PETSc's native format \
             (MATDENSE with PETSC_VIEWER_NATIVE), which this reader does not take; write it \
             as AIJ (the default format)",
        ));
    }
    let nnz = usize::try_from(nnz_raw).map_err(|_| {
        bad(format!(
            "PETSc Mat: header field `nonzeros` is {nnz_raw}, which is negative"
        ))
    })?;
    if cols > u32::MAX as usize {
        return Err(bad(format!(
            "PETSc Mat: {cols} columns: more than 2^32 - 1, the most this reader takes"
        )));
    }
    check_budget(
        &format!("the PETSc Mat ({rows} rows and {nnz} nonzeros, from the header)"),
        (rows as u64)
            .saturating_add(1)
            .saturating_mul(8)
            .saturating_add((nnz as u64).saturating_mul(12)),
    )?;
    let mut row_ptr = Vec::with_capacity(rows.min(CHUNK) + 1);
    row_ptr.push(0u64);
    let mut sum = 0u64;
    inp.ints(rows, "row lengths", |i, len| {
        if len < 0 || len as u64 > cols as u64 {
            return Err(bad(format!(
                "PETSc Mat: the length of row {i} is {len}, outside 0..={cols} (the number of columns)"
            )));
        }
        sum += len as u64;
        row_ptr.push(sum);
        Ok(())
    })?;
    if sum != nnz as u64 {
        return Err(bad(format!(
            "PETSc Mat: the row lengths sum to {sum}, but the header declares {nnz} nonzeros"
        )));
    }
    let mut col_indices = Vec::with_capacity(nnz.min(CHUNK));
    let mut row = 0usize;
    inp.ints(nnz, "column indices", |k, c| {
        while row_ptr[row + 1] as usize <= k {
            row += 1;
        }
        if c < 0 || c as u64 >= cols as u64 {
            return Err(bad(format!(
                "PETSc Mat: column index {c} of entry {k} (row {row}) is out of range: the matrix \
                 has {cols} columns"
            )));
        }
        col_indices.push(c as u32);
        Ok(())
    })?;
    let mut values = Vec::with_capacity(nnz.min(CHUNK));
    let mut row = 0usize;
    inp.floats(nnz, "values", |k, v| {
        while row_ptr[row + 1] as usize <= k {
            row += 1;
        }
        if !v.is_finite() {
            return Err(bad(format!(
                "PETSc Mat: the value of entry {k} (row {row}, column {}) is {}",
                col_indices[k],
                Num(v)
            )));
        }
        values.push(v);
        Ok(())
    })?;
    Ok(PetscMat {
        rows,
        cols,
        row_ptr,
        col_indices,
        values,
    })
}

fn read_vec_body<R: Read>(inp: &mut Input<R>) -> Result<Vec<f64>> {
    let n = inp.size("length")?;
    check_budget(
        &format!("the PETSc Vec ({n} values, from the header)"),
        (n as u64).saturating_mul(8),
    )?;
    let mut values = Vec::with_capacity(n.min(CHUNK));
    inp.floats(n, "values", |k, v| {
        if !v.is_finite() {
            return Err(bad(format!("PETSc Vec: value {k} is {}", Num(v))));
        }
        values.push(v);
        Ok(())
    })?;
    Ok(values)
}

/// Reads one PETSc sparse matrix (the whole input; see the module docs).
pub fn read_mat(r: impl Read) -> Result<PetscMat> {
    let (_, mut inp) = open(r, Some(MAT_FILE_CLASSID))?;
    let m = read_mat_body(&mut inp)?;
    inp.end()?;
    Ok(m)
}

/// Reads one PETSc vector (the whole input; see the module docs).
pub fn read_vec(r: impl Read) -> Result<Vec<f64>> {
    let (_, mut inp) = open(r, Some(VEC_FILE_CLASSID))?;
    let v = read_vec_body(&mut inp)?;
    inp.end()?;
    Ok(v)
}

/// Reads one PETSc object, a matrix or a vector, whichever the file holds.
pub fn read_object(r: impl Read) -> Result<PetscObject> {
    let (id, mut inp) = open(r, None)?;
    let obj = if id == MAT_FILE_CLASSID {
        PetscObject::Mat(read_mat_body(&mut inp)?)
    } else {
        PetscObject::Vec(read_vec_body(&mut inp)?)
    };
    inp.end()?;
    Ok(obj)
}

fn open_file(path: &Path) -> Result<BufReader<File>> {
    let f = File::open(path).map_err(|source| Error::Io {
        context: format!("cannot read {}", path.display()),
        source,
    })?;
    Ok(BufReader::with_capacity(1 << 20, f))
}

/// Big-endian integers of one width, written in chunks.
struct Output<'w, W: Write + ?Sized> {
    w: &'w mut W,
    width: IndexWidth,
    buf: Vec<u8>,
}

impl<W: Write + ?Sized> Output<'_, W> {
    fn int(&mut self, v: u64) -> Result<()> {
        match self.width {
            IndexWidth::I32 => self.buf.extend_from_slice(&(v as i32).to_be_bytes()),
            IndexWidth::I64 => self.buf.extend_from_slice(&(v as i64).to_be_bytes()),
        }
        self.spill()
    }

    fn float(&mut self, v: f64) -> Result<()> {
        self.buf.extend_from_slice(&v.to_be_bytes());
        self.spill()
    }

    fn spill(&mut self) -> Result<()> {
        if self.buf.len() >= CHUNK * 8 {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<()> {
        self.w
            .write_all(&self.buf)
            .map_err(|e| io_err("cannot write the PETSc file", e))?;
        self.buf.clear();
        Ok(())
    }
}

fn fits(width: IndexWidth, field: &str, v: u64) -> Result<()> {
    if v > width.max() {
        return Err(bad(format!(
            "PETSc file: {field} = {v} does not fit {}-bit PETSc integers; write 64-bit \
             integers (for a PETSc configured --with-64-bit-indices)",
            width.bytes() * 8
        )));
    }
    Ok(())
}

/// Writes one PETSc sparse (AIJ) matrix, as `MatView` does to a binary viewer. The matrix is
/// checked first: `row_ptr` of length `rows + 1` from 0, non-decreasing, ending at the number
/// of entries; column indices below `cols`; finite values; sizes that fit `width`.
pub fn write_mat<P: Copy + Into<u64>>(
    w: &mut (impl Write + ?Sized),
    m: Csr<'_, P>,
    width: IndexWidth,
) -> Result<()> {
    let nnz = m.col_indices.len();
    if m.row_ptr.len() != m.rows + 1 || m.values.len() != nnz {
        return Err(bad(format!(
            "PETSc Mat to write: {} row pointers for {} rows, {} column indices and {} values",
            m.row_ptr.len(),
            m.rows,
            nnz,
            m.values.len()
        )));
    }
    let ptr = |i: usize| -> u64 { m.row_ptr[i].into() };
    if ptr(0) != 0 || ptr(m.rows) != nnz as u64 || (0..m.rows).any(|i| ptr(i + 1) < ptr(i)) {
        return Err(bad(
            "PETSc Mat to write: the row pointers must start at 0, not decrease and end at the \
             number of entries",
        ));
    }
    if let Some(k) = m.col_indices.iter().position(|&c| c as usize >= m.cols) {
        return Err(bad(format!(
            "PETSc Mat to write: column index {} of entry {k} is out of range ({} columns)",
            m.col_indices[k], m.cols
        )));
    }
    if let Some(k) = m.values.iter().position(|v| !v.is_finite()) {
        return Err(bad(format!(
            "PETSc Mat to write: the value of entry {k} is {}",
            Num(m.values[k])
        )));
    }
    fits(width, "rows", m.rows as u64)?;
    fits(width, "columns", m.cols as u64)?;
    fits(width, "nonzeros", nnz as u64)?;
    let mut out = Output {
        w,
        width,
        buf: Vec::with_capacity(CHUNK * 8 + 16),
    };
    for v in [
        MAT_FILE_CLASSID as u64,
        m.rows as u64,
        m.cols as u64,
        nnz as u64,
    ] {
        out.int(v)?;
    }
    for i in 0..m.rows {
        out.int(ptr(i + 1) - ptr(i))?;
    }
    for &c in m.col_indices {
        out.int(c as u64)?;
    }
    for &v in m.values {
        out.float(v)?;
    }
    out.flush()
}

/// Writes one PETSc vector, as `VecView` does to a binary viewer (values must be finite).
pub fn write_vec(w: &mut (impl Write + ?Sized), values: &[f64], width: IndexWidth) -> Result<()> {
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(bad(format!(
            "PETSc Vec to write: value {k} is {}",
            Num(values[k])
        )));
    }
    fits(width, "length", values.len() as u64)?;
    let mut out = Output {
        w,
        width,
        buf: Vec::with_capacity(CHUNK * 8 + 16),
    };
    out.int(VEC_FILE_CLASSID as u64)?;
    out.int(values.len() as u64)?;
    for &v in values {
        out.float(v)?;
    }
    out.flush()
}

/// Reads a PETSc matrix from `path`.
pub fn read_mat_file(path: &Path) -> Result<PetscMat> {
    read_mat(open_file(path)?)
}

/// Reads a PETSc vector from `path`.
pub fn read_vec_file(path: &Path) -> Result<Vec<f64>> {
    read_vec(open_file(path)?)
}

/// Writes a PETSc vector to `path` (`-`: standard output; a file is replaced atomically).
pub fn write_vec_file(path: &Path, values: &[f64], width: IndexWidth) -> Result<()> {
    write_output(path, |w| write_vec(w, values, width))
}

/// Builds a model from a transition matrix in madupite's layout and its stage rewards (see the
/// module docs): `transitions` is `(S·A) × S` (`A` = rows / columns, which must divide), the
/// stage matrix `S × A` (absent entries are 0) or a vector of length `S·A`; `objective` says
/// whether it holds rewards or costs (negated). Every model check is the builder's, naming
/// row, state and action.
pub fn model_from_petsc(
    transitions: PetscMat,
    stage: PetscObject,
    discount: f64,
    objective: Objective,
) -> Result<Mdp> {
    let (rows, s) = (transitions.rows, transitions.cols);
    if s == 0 || rows == 0 || rows % s != 0 {
        return Err(bad(format!(
            "transitions: a {rows} × {s} matrix; madupite's layout is (S·A) × S (row s·A + a \
             is P(· | s, a)), so the rows must be a positive multiple of the columns"
        )));
    }
    let a = rows / s;
    let sign = objective.sign();
    let rewards = match stage {
        PetscObject::Vec(v) => {
            if v.len() != rows {
                return Err(bad(format!(
                    "rewards: a Vec of length {}, but the transitions have S·A = {s}·{a} = {rows} rows",
                    v.len()
                )));
            }
            v.into_iter().map(|x| sign * x).collect::<Vec<_>>()
        }
        PetscObject::Mat(g) => {
            if (g.rows, g.cols) != (s, a) {
                return Err(bad(format!(
                    "rewards: a {} × {} Mat, but the transitions have S = {s} states and A = {a} \
                     actions (an S × A Mat is expected)",
                    g.rows, g.cols
                )));
            }
            let mut r = vec![0.0; rows];
            let mut seen = vec![false; rows];
            for st in 0..s {
                for k in g.row_ptr[st] as usize..g.row_ptr[st + 1] as usize {
                    let row = st * a + g.col_indices[k] as usize;
                    if std::mem::replace(&mut seen[row], true) {
                        return Err(bad(format!(
                            "rewards: row {st} lists column {} twice",
                            g.col_indices[k]
                        )));
                    }
                    r[row] = sign * g.values[k];
                }
            }
            r
        }
    };
    let row_ptr = transitions
        .row_ptr
        .iter()
        .map(|&p| p as usize)
        .collect::<Vec<_>>();
    Ok(Mdp::builder(s, a)
        .transitions_csr_u32(row_ptr, transitions.col_indices, transitions.values)
        .rewards(Rewards::PerRow(rewards))
        .discount(discount)
        .build()?)
}

/// Reads a model from a transition file (a PETSc `Mat`) and a stage-reward file (a `Mat` or a
/// `Vec`), with the discount given (PETSc files carry none); see [`model_from_petsc`].
pub fn read_model(
    transitions: &Path,
    rewards: &Path,
    discount: f64,
    objective: Objective,
) -> Result<Mdp> {
    let name = |p: &Path, e: Error| match e {
        Error::Format(m) => Error::Format(format!("{}: {m}", p.display())),
        other => other,
    };
    let p = read_mat_file(transitions).map_err(|e| name(transitions, e))?;
    let g = read_object(open_file(rewards)?).map_err(|e| name(rewards, e))?;
    model_from_petsc(p, g, discount, objective).map_err(|e| match e {
        Error::Format(m) => Error::Format(format!(
            "{m} (transitions {}, rewards {})",
            transitions.display(),
            rewards.display()
        )),
        other => other,
    })
}

/// Checks that `mdp` can be written in madupite's layout: the same action count in every state
/// and no horizon. Returns the action count.
pub fn check_writable(mdp: &Mdp) -> Result<usize> {
    if mdp.horizon().is_some() {
        return Err(Error::Unsupported(
            "the model declares a horizon; PETSc/madupite files hold a discounted model".into(),
        ));
    }
    mdp.uniform_actions().ok_or_else(|| {
        let s = (0..mdp.n_states())
            .find(|&s| mdp.n_actions(s) != mdp.n_actions(0))
            .unwrap_or(0);
        Error::Unsupported(format!(
            "madupite's (S·A) × S layout needs the same number of actions in every state: \
             state 0 has {}, state {s} has {}",
            mdp.n_actions(0),
            mdp.n_actions(s)
        ))
    })
}

/// Writes `mdp`'s transitions as a `(S·A) × S` PETSc `Mat` and its stage rewards as a dense
/// `S × A` `Mat` (negated for [`Objective::MinimiseCosts`]), madupite's layout; the discount,
/// initial distribution, features and names are not stored. Needs the same action count in
/// every state and no horizon ([`check_writable`]). Files are replaced atomically.
pub fn write_model(
    mdp: &Mdp,
    transitions: &Path,
    rewards: &Path,
    objective: Objective,
    width: IndexWidth,
) -> Result<()> {
    let a = check_writable(mdp)?;
    let s = mdp.n_states();
    let (row_ptr, next, prob) = mdp.csr();
    write_output(transitions, |w| {
        write_mat(
            w,
            Csr {
                rows: mdp.n_rows(),
                cols: s,
                row_ptr,
                col_indices: next,
                values: prob,
            },
            width,
        )
    })?;
    let sign = objective.sign();
    let g: Vec<f64> = mdp.rewards().iter().map(|&r| sign * r).collect();
    let g_ptr: Vec<u64> = (0..=s as u64).map(|i| i * a as u64).collect();
    let g_cols: Vec<u32> = (0..s).flat_map(|_| 0..a as u32).collect();
    write_output(rewards, |w| {
        write_mat(
            w,
            Csr {
                rows: s,
                cols: a,
                row_ptr: &g_ptr,
                col_indices: &g_cols,
                values: &g,
            },
            width,
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn be32(v: &[i32]) -> Vec<u8> {
        v.iter().flat_map(|x| x.to_be_bytes()).collect()
    }
    fn be64(v: &[i64]) -> Vec<u8> {
        v.iter().flat_map(|x| x.to_be_bytes()).collect()
    }
    fn bef(v: &[f64]) -> Vec<u8> {
        v.iter().flat_map(|x| x.to_be_bytes()).collect()
    }

    /// The 2 × 2 matrix [[0.5, 0.5], [0, 1]] by hand from the documented layout (MatLoad's
    /// notes): header [1211216, 2, 2, 3], row lengths [2, 1], columns [0, 1, 1], values.
    fn hand_2x2() -> Vec<u8> {
        let mut b = be32(&[1_211_216, 2, 2, 3, 2, 1, 0, 1, 1]);
        b.extend(bef(&[0.5, 0.5, 1.0]));
        b
    }

    #[test]
    fn reads_a_hand_written_matrix_in_both_widths() {
        let want = PetscMat {
            rows: 2,
            cols: 2,
            row_ptr: vec![0, 2, 3],
            col_indices: vec![0, 1, 1],
            values: vec![0.5, 0.5, 1.0],
        };
        assert_eq!(read_mat(&hand_2x2()[..]).unwrap(), want);
        let mut b = be64(&[1_211_216, 2, 2, 3, 2, 1, 0, 1, 1]);
        b.extend(bef(&[0.5, 0.5, 1.0]));
        assert_eq!(read_mat(&b[..]).unwrap(), want);
        // Writing gives the same bytes back, in both widths.
        let mut out = Vec::new();
        write_mat(&mut out, want.view(), IndexWidth::I32).unwrap();
        assert_eq!(out, hand_2x2());
        let mut out64 = Vec::new();
        write_mat(&mut out64, want.view(), IndexWidth::I64).unwrap();
        assert_eq!(out64, b);
    }

    #[test]
    fn reads_a_hand_written_vector() {
        let mut b = be32(&[1_211_214, 3]);
        b.extend(bef(&[1.5, -2.0, 0.0]));
        assert_eq!(read_vec(&b[..]).unwrap(), [1.5, -2.0, 0.0]);
        let mut out = Vec::new();
        write_vec(&mut out, &[1.5, -2.0, 0.0], IndexWidth::I32).unwrap();
        assert_eq!(out, b);
        let mut b64 = be64(&[1_211_214, 3]);
        b64.extend(bef(&[1.5, -2.0, 0.0]));
        assert_eq!(read_vec(&b64[..]).unwrap(), [1.5, -2.0, 0.0]);
        assert!(matches!(
            read_object(&b[..]).unwrap(),
            PetscObject::Vec(v) if v == [1.5, -2.0, 0.0]
        ));
    }

    fn err(bytes: &[u8]) -> String {
        read_mat(bytes).unwrap_err().to_string()
    }

    #[test]
    fn bad_matrices_are_refused_naming_the_problem() {
        let good = hand_2x2();
        // Wrong class id: a Vec, little-endian bytes, garbage.
        let mut v = good.clone();
        v[..4].copy_from_slice(&1_211_214i32.to_be_bytes());
        assert!(err(&v).contains("holds a PETSc Vec"), "{}", err(&v));
        let mut le = good.clone();
        le[..4].copy_from_slice(&1_211_216i32.to_le_bytes());
        assert!(err(&le).contains("little-endian"), "{}", err(&le));
        let mut g = good.clone();
        g[..4].copy_from_slice(&7i32.to_be_bytes());
        assert!(err(&g).contains("class id is 7"), "{}", err(&g));
        // Truncated in the header, the column indices and the values.
        assert!(
            err(&good[..10]).contains("`columns`"),
            "{}",
            err(&good[..10])
        );
        assert!(
            err(&good[..28]).contains("declares 3 column indices, the file ends after 1"),
            "{}",
            err(&good[..28])
        );
        let n = good.len();
        assert!(
            err(&good[..n - 1]).contains("declares 3 values, the file ends after 2"),
            "{}",
            err(&good[..n - 1])
        );
        // Row lengths that do not sum to nnz.
        let mut m = be32(&[1_211_216, 2, 2, 3, 1, 1, 0, 1, 1]);
        m.extend(bef(&[0.5, 0.5, 1.0]));
        assert!(
            err(&m).contains("row lengths sum to 2, but the header declares 3 nonzeros"),
            "{}",
            err(&m)
        );
        // A column index out of range (row 1's entry 2 has column 2 of 2).
        let mut c = be32(&[1_211_216, 2, 2, 3, 2, 1, 0, 1, 2]);
        c.extend(bef(&[0.5, 0.5, 1.0]));
        assert!(
            err(&c).contains("column index 2 of entry 2 (row 1) is out of range"),
            "{}",
            err(&c)
        );
        // A NaN value.
        let mut nan = be32(&[1_211_216, 2, 2, 3, 2, 1, 0, 1, 1]);
        nan.extend(bef(&[0.5, f64::NAN, 1.0]));
        assert!(
            err(&nan).contains("value of entry 1 (row 0, column 1) is NaN"),
            "{}",
            err(&nan)
        );
        // Negative sizes, the dense native format, trailing data.
        let neg = be32(&[1_211_216, -2, 2, 0]);
        assert!(err(&neg).contains("`rows` is -2"), "{}", err(&neg));
        let dense = be32(&[1_211_216, 2, 2, -1]);
        assert!(err(&dense).contains("dense matrix"), "{}", err(&dense));
        let mut extra = good.clone();
        extra.push(0);
        assert!(
            err(&extra).contains("unexpected data after"),
            "{}",
            err(&extra)
        );
    }

    #[test]
    fn sizes_beyond_the_budget_are_refused_before_allocating() {
        // 2^31 - 1 rows and nonzeros (about 32 GiB) from a 16-byte header.
        let b = be32(&[1_211_216, i32::MAX, 3, i32::MAX]);
        let e = read_mat(&b[..]).unwrap_err().to_string();
        assert!(e.contains("memory budget"), "{e}");
    }

    /// A 3-state, 2-action model written and read back: the same CSR arrays and rewards bit
    /// for bit (rewards include -0.0 and a subnormal), with costs negated both ways.
    #[test]
    fn models_round_trip_bit_for_bit() {
        let mdp = Mdp::builder(3, 2)
            .transitions_rows(vec![
                vec![(1, 0.5), (2, 0.5)],
                vec![(0, 1.0)],
                vec![(1, 0.1), (2, 0.9)],
                vec![(2, 1.0)],
                vec![(0, 1.0 / 3.0), (1, 2.0 / 3.0)],
                vec![(0, 0.25), (2, 0.75)],
            ])
            .rewards(Rewards::PerRow(vec![0.0, 1.0, -0.0, 5e-324, 0.1, -2.5]))
            .discount(0.9)
            .build()
            .unwrap();
        let dir = std::env::temp_dir().join(format!("apprentice-petsc-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (p, g) = (dir.join("P.bin"), dir.join("g.bin"));
        for objective in [Objective::MaximiseRewards, Objective::MinimiseCosts] {
            for width in [IndexWidth::I32, IndexWidth::I64] {
                write_model(&mdp, &p, &g, objective, width).unwrap();
                let back = read_model(&p, &g, 0.9, objective).unwrap();
                assert_eq!(back.csr(), mdp.csr());
                let bits = |m: &Mdp| m.rewards().iter().map(|r| r.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&back), bits(&mdp));
            }
        }
        // Costs: the stage file holds the negated rewards.
        write_model(&mdp, &p, &g, Objective::MinimiseCosts, IndexWidth::I32).unwrap();
        let stage = read_mat_file(&g).unwrap();
        assert_eq!(stage.values[5], 2.5);
        assert_eq!(stage.values[1], -1.0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// madupite's stage matrix written through scipy drops zeros: absent entries are 0; a Vec
    /// of length S·A is accepted too; shapes that do not fit are refused.
    #[test]
    fn stage_rewards_as_sparse_matrix_or_vector() {
        let p = PetscMat {
            rows: 4,
            cols: 2,
            row_ptr: vec![0, 1, 2, 3, 4],
            col_indices: vec![0, 1, 1, 0],
            values: vec![1.0; 4],
        };
        let g = PetscMat {
            rows: 2,
            cols: 2,
            row_ptr: vec![0, 1, 1],
            col_indices: vec![1],
            values: vec![3.0],
        };
        let m = model_from_petsc(
            p.clone(),
            PetscObject::Mat(g),
            0.5,
            Objective::MinimiseCosts,
        )
        .unwrap();
        assert_eq!(m.rewards(), [0.0, -3.0, 0.0, 0.0]);
        assert_eq!((m.n_states(), m.uniform_actions()), (2, Some(2)));
        let m = model_from_petsc(
            p.clone(),
            PetscObject::Vec(vec![1.0, 2.0, 3.0, 4.0]),
            0.5,
            Objective::MaximiseRewards,
        )
        .unwrap();
        assert_eq!(m.rewards(), [1.0, 2.0, 3.0, 4.0]);
        let e = model_from_petsc(
            p.clone(),
            PetscObject::Vec(vec![1.0; 3]),
            0.5,
            Objective::MaximiseRewards,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("Vec of length 3"), "{e}");
        let mut odd = p;
        odd.cols = 3;
        let e = model_from_petsc(
            odd,
            PetscObject::Vec(vec![0.0; 4]),
            0.5,
            Objective::MaximiseRewards,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("a 4 × 3 matrix"), "{e}");
    }

    #[test]
    fn non_uniform_models_are_refused_for_writing() {
        let mdp = Mdp::builder_per_state(vec![1, 2])
            .transitions_rows(vec![vec![(0, 1.0)], vec![(1, 1.0)], vec![(0, 1.0)]])
            .rewards(Rewards::PerRow(vec![0.0; 3]))
            .discount(0.9)
            .build()
            .unwrap();
        let e = check_writable(&mdp).unwrap_err().to_string();
        assert!(e.contains("state 0 has 1, state 1 has 2"), "{e}");
    }
}
