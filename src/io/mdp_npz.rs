//! MDPs as NumPy `.npz` archives (docs/formats.md), e.g. written by
//! `numpy.savez(path, indptr=..., indices=..., data=..., rewards=..., discount=...,
//! n_states=..., n_actions=...)` from a `scipy.sparse.csr_matrix` of shape `(rows, S)`.
//!
//! | array | dtype | shape | |
//! |---|---|---|---|
//! | `indptr` | integer | rows + 1 | required |
//! | `indices` | integer | nnz | required |
//! | `data` | float64 | nnz | required |
//! | `rewards` / `state_rewards` / `transition_rewards` | float64 | rows / S / nnz | exactly one |
//! | `n_states` | integer | scalar | required |
//! | `n_actions` / `actions_per_state` | integer | scalar / S | exactly one |
//! | `discount` | float64 | scalar | required unless `horizon` (then default 1) |
//! | `horizon` | integer | scalar | optional |
//! | `initial` | float64 | S | optional |
//! | `features` | float64 | S × k | optional |
//! | `state_names` | str | S | optional |
//! | `action_names` | str | max A (shared) or rows | optional |
//! | `observations` | integer | S | optional: one observation index per state ([`MdpFile::observations`]) |
//! | `format` | str | scalar | optional; if present `"apprentice.mdp/1"` |
//!
//! "integer" is any signed or unsigned integer dtype (numpy's `int32`/`int64` in practice);
//! negative values are rejected. Floating-point arrays must be `float64` (a `float32` array is
//! rejected rather than widened). Both stored (`numpy.savez`) and deflated
//! (`numpy.savez_compressed`) members are read; Fortran-ordered `features` are transposed. Any
//! other member is rejected. Scalars must be 0-d arrays.
//!
//! `transition_rewards[k]` is `r(s, a, s')` of the entry `k` of `indices`/`data` (its row gives
//! `s, a`, `indices[k]` gives `s'`); the model's reward of a row is `Σ_k data[k] ·
//! transition_rewards[k]` over the row, and a next state may appear only once in a row.
//!
//! Lengths are checked from each member's header before its data are read, sizes against the
//! memory budget ([`crate::io::budget`]), and two members of the same name are refused.
//!
//! The writer stores (uncompressed) `format`, `n_states`, `n_actions` or `actions_per_state`,
//! `indptr` and `indices` (int32 when the values fit, else int64), `data`, per-row `rewards`
//! (or `transition_rewards` when the file has them),
//! `discount`, `horizon` (if any), `initial`, and `features` / names / `observations` (int64)
//! when present.

use std::io::{Read, Seek, Write};

use zip::ZipArchive;

use super::budget::check_budget;
use super::npy::{self, NpzWriter};
use super::{ActionNames, Actions, MdpFile, TransitionRewardReducer, MDP_FORMAT};
use crate::error::{Error, ModelError, Result};
use crate::mdp::{FeatureMap, Mdp, Rewards};

const KNOWN: &[&str] = &[
    "format",
    "n_states",
    "n_actions",
    "actions_per_state",
    "indptr",
    "indices",
    "data",
    "rewards",
    "state_rewards",
    "transition_rewards",
    "discount",
    "horizon",
    "initial",
    "features",
    "state_names",
    "action_names",
    "observations",
];

struct Archive<R: Read + Seek> {
    zip: ZipArchive<R>,
    present: Vec<&'static str>,
}

fn missing(name: &str) -> Error {
    Error::Format(format!("missing array `{name}`"))
}

/// Requires `expected` entries in `a` (from its header, before any data are read).
fn check_len<R: Read>(a: &npy::Array<'_, R>, name: &'static str, expected: usize) -> Result<()> {
    if a.len != expected {
        return Err(ModelError::Length {
            field: name,
            expected,
            found: a.len,
        }
        .into());
    }
    Ok(())
}

impl<R: Read + Seek> Archive<R> {
    fn has(&self, name: &str) -> bool {
        self.present.contains(&name)
    }

    /// A float64 array of `ndim` dimensions; with `expected`, its length is checked from the
    /// header before the data are read.
    fn f64s(
        &mut self,
        name: &'static str,
        ndim: usize,
        what: &str,
        expected: Option<usize>,
    ) -> Result<Option<(Vec<f64>, Vec<u64>)>> {
        if !self.has(name) {
            return Ok(None);
        }
        let a = npy::open(&mut self.zip, name)?;
        a.expect_ndim(ndim, what)?;
        if let Some(e) = expected {
            check_len(&a, name, e)?;
        }
        let shape = a.shape.clone();
        Ok(Some((a.f64s()?, shape)))
    }

    fn vector(&mut self, name: &'static str, expected: usize) -> Result<Option<Vec<f64>>> {
        Ok(self.f64s(name, 1, "1-D", Some(expected))?.map(|(v, _)| v))
    }

    fn uints(
        &mut self,
        name: &'static str,
        ndim: usize,
        what: &str,
        expected: usize,
        negative: impl Fn(usize, i64) -> Error,
    ) -> Result<Option<Vec<u64>>> {
        if !self.has(name) {
            return Ok(None);
        }
        let a = npy::open(&mut self.zip, name)?;
        a.expect_ndim(ndim, what)?;
        check_len(&a, name, expected)?;
        Ok(Some(a.uints(negative)?))
    }

    fn uint_vector(&mut self, name: &'static str, expected: usize) -> Result<Option<Vec<u64>>> {
        self.uints(name, 1, "1-D", expected, |k, v| {
            Error::Format(format!("`{name}`[{k}] is {v}, which is negative"))
        })
    }

    fn scalar_uint(&mut self, name: &'static str) -> Result<Option<usize>> {
        let v = self.uints(name, 0, "a scalar (a 0-d array)", 1, |_, v| {
            Error::Format(format!("`{name}` is {v}, which is negative"))
        })?;
        match v {
            None => Ok(None),
            Some(v) => match v.first() {
                Some(&x) => usize::try_from(x)
                    .map(Some)
                    .map_err(|_| Error::Format(format!("`{name}` = {x} is too large"))),
                None => Err(Error::Format(format!("`{name}` is empty"))),
            },
        }
    }

    fn scalar_f64(&mut self, name: &'static str) -> Result<Option<f64>> {
        match self.f64s(name, 0, "a scalar (a 0-d array)", Some(1))? {
            None => Ok(None),
            Some((v, _)) => v
                .first()
                .copied()
                .map(Some)
                .ok_or_else(|| Error::Format(format!("`{name}` is empty"))),
        }
    }

    /// A string array whose length must be one of `allowed` (checked before reading).
    fn strings(
        &mut self,
        name: &'static str,
        ndim: usize,
        what: &str,
        allowed: &[usize],
    ) -> Result<Option<Vec<String>>> {
        if !self.has(name) {
            return Ok(None);
        }
        let a = npy::open(&mut self.zip, name)?;
        a.expect_ndim(ndim, what)?;
        if !allowed.contains(&a.len) {
            return Err(ModelError::Length {
                field: name,
                expected: allowed[0],
                found: a.len,
            }
            .into());
        }
        Ok(Some(a.strings()?))
    }
}

/// Opens the archive and lists its member names; two members of the same name are an error
/// (the zip reader keeps only the last one, silently). The names are checked on the central
/// directory itself, walked entry by entry.
fn open_archive<R: Read + Seek>(reader: R) -> Result<(ZipArchive<R>, Vec<String>)> {
    let unreadable = |e: &dyn std::fmt::Display| {
        Error::Format(format!("not a readable .npz (zip) archive: {e}"))
    };
    let mut reader = reader;
    check_member_count(&mut reader).map_err(|e| unreadable(&e))?;
    let zip = ZipArchive::new(reader).map_err(|e| unreadable(&e))?;
    let names: Vec<String> = zip.file_names().map(str::to_owned).collect();
    let start = zip.central_directory_start();
    let mut reader = zip.into_inner();
    let raw = central_directory_names(&mut reader, start, names.len())
        .map_err(|e| unreadable(&format_args!("cannot read the central directory: {e}")))?;
    let mut seen: Vec<&str> = Vec::with_capacity(raw.len());
    for n in &raw {
        if seen.contains(&n.as_str()) {
            let array = npyz::npz::array_name_from_file_name(n).unwrap_or(n);
            return Err(Error::Format(format!(
                "the archive has two members named `{n}`: which `{array}` is meant is ambiguous"
            )));
        }
        seen.push(n);
    }
    reader.rewind().map_err(|e| unreadable(&e))?;
    let zip = ZipArchive::new(reader).map_err(|e| unreadable(&e))?;
    Ok((zip, names))
}

/// The most members an MDP archive can have (one per known array) plus slack.
const MAX_MEMBERS: u64 = 64;

/// Refuses an archive whose end-of-central-directory record (or its zip64 form) declares more
/// than [`MAX_MEMBERS`] members, before the zip reader reserves memory for that many entries
/// (it would reserve up to a few hundred bytes per declared entry). Every record candidate in
/// the archive's last 64 KiB is checked, as the zip reader may try each of them.
fn check_member_count<R: Read + Seek>(r: &mut R) -> std::result::Result<(), String> {
    use std::io::SeekFrom;
    let len = r.seek(SeekFrom::End(0)).map_err(|e| e.to_string())?;
    let tail_len = len.min(65_535 + 22);
    r.seek(SeekFrom::Start(len - tail_len))
        .map_err(|e| e.to_string())?;
    let mut tail = vec![0u8; tail_len as usize];
    r.read_exact(&mut tail).map_err(|e| e.to_string())?;
    let base = len - tail_len;
    let too_many = |n: u64| {
        format!("the archive declares {n} members; an MDP archive has at most {MAX_MEMBERS}")
    };
    for i in (0..tail.len().saturating_sub(21)).rev() {
        if tail[i..i + 4] != [b'P', b'K', 5, 6] {
            continue;
        }
        let entries = u64::from(u16::from_le_bytes([tail[i + 10], tail[i + 11]]));
        if entries != 0xFFFF && entries > MAX_MEMBERS {
            return Err(too_many(entries));
        }
        // A zip64 locator just before the record points at the zip64 record.
        if i >= 20 && tail[i - 20..i - 16] == [b'P', b'K', 6, 7] {
            let mut off = [0u8; 8];
            off.copy_from_slice(&tail[i - 16..i - 8]);
            let at = u64::from_le_bytes(off);
            let mut rec = [0u8; 40];
            if at.checked_add(40).is_some_and(|end| end <= base + i as u64)
                && r.seek(SeekFrom::Start(at)).is_ok()
                && r.read_exact(&mut rec).is_ok()
                && rec[..4] == [b'P', b'K', 6, 6]
            {
                let mut n = [0u8; 8];
                n.copy_from_slice(&rec[32..40]);
                let entries = u64::from_le_bytes(n);
                if entries > MAX_MEMBERS {
                    return Err(too_many(entries));
                }
            }
        }
    }
    r.seek(SeekFrom::Start(0)).map_err(|e| e.to_string())?;
    Ok(())
}

/// Walks the central directory from `start` and returns the raw member names (lossy UTF-8),
/// stopping after `limit + 1` entries (the zip reader found `limit` distinct names; one more
/// proves a duplicate) or at the first record that is not a central directory header.
fn central_directory_names<R: Read + Seek>(
    r: &mut R,
    start: u64,
    limit: usize,
) -> std::io::Result<Vec<String>> {
    use std::io::SeekFrom;
    r.seek(SeekFrom::Start(start))?;
    let mut names = Vec::new();
    while names.len() <= limit {
        let mut fixed = [0u8; 46];
        if r.read_exact(&mut fixed).is_err() || fixed[..4] != [b'P', b'K', 1, 2] {
            break;
        }
        let name_len = usize::from(u16::from_le_bytes([fixed[28], fixed[29]]));
        let extra = i64::from(u16::from_le_bytes([fixed[30], fixed[31]]));
        let comment = i64::from(u16::from_le_bytes([fixed[32], fixed[33]]));
        let mut name = vec![0u8; name_len];
        r.read_exact(&mut name)?;
        r.seek(SeekFrom::Current(extra + comment))?;
        names.push(String::from_utf8_lossy(&name).into_owned());
    }
    Ok(names)
}

fn to_usizes(v: Vec<u64>, name: &str) -> Result<Vec<usize>> {
    v.into_iter()
        .map(|x| {
            usize::try_from(x).map_err(|_| Error::Format(format!("`{name}`: {x} is too large")))
        })
        .collect()
}

/// Names the row (and state, action) holding entry `k` of `indices`, when `indptr` is sane.
fn locate(k: usize, indptr: &[usize], actions: &Actions) -> String {
    let sane = indptr.first() == Some(&0) && indptr.windows(2).all(|w| w[0] <= w[1]);
    if !sane || indptr.last().is_none_or(|&e| k >= e) {
        return String::new();
    }
    let row = indptr.partition_point(|&p| p <= k) - 1;
    match actions.state_action(row) {
        Some((s, a)) => format!(" (row {row}: state {s}, action {a})"),
        None => format!(" (row {row})"),
    }
}

/// Reads an MDP from an `.npz` archive.
///
/// Every array's length is checked from its header against what the arrays read before it
/// imply (`indptr` against `n_states` and the action counts, `indices`, `data` and
/// `transition_rewards` against the last `indptr` entry, per-state arrays against `n_states`)
/// and its size against the memory budget before its data are read, so a header declaring
/// more than the archive or the model can hold is refused without inflating or allocating it.
pub fn read<R: Read + Seek>(reader: R) -> Result<MdpFile> {
    read_with(reader, false).map(|(file, _)| file)
}

/// Reads an MDP from an `.npz` archive that may lack `rewards` / `state_rewards` /
/// `transition_rewards` (see [`crate::io::read_mdp_rewards_optional`]): rewards 0 and the flag
/// `false` when absent.
pub fn read_rewards_optional<R: Read + Seek>(reader: R) -> Result<(MdpFile, bool)> {
    read_with(reader, true)
}

fn read_with<R: Read + Seek>(reader: R, rewards_optional: bool) -> Result<(MdpFile, bool)> {
    let (zip, names) = open_archive(reader)?;
    let mut present = Vec::new();
    for member in &names {
        match npyz::npz::array_name_from_file_name(member) {
            Some(name) => match KNOWN.iter().find(|k| **k == name) {
                Some(k) => present.push(*k),
                None => {
                    return Err(Error::Format(format!(
                        "unknown array `{name}` (an MDP archive has: {})",
                        KNOWN.join(", ")
                    )))
                }
            },
            None => {
                return Err(Error::Format(format!(
                    "unexpected archive member `{member}` (an .npz archive holds NAME.npy arrays)"
                )))
            }
        }
    }
    let mut ar = Archive { zip, present };

    if let Some(tags) = ar.strings("format", 0, "a scalar string", &[1])? {
        let tag = tags.first().map(String::as_str).unwrap_or("");
        if tag != MDP_FORMAT {
            return Err(Error::Format(format!(
                "`format` is \"{tag}\", expected \"{MDP_FORMAT}\""
            )));
        }
    }
    let n = ar
        .scalar_uint("n_states")?
        .ok_or_else(|| missing("n_states"))?;
    let actions = match (ar.scalar_uint("n_actions")?, ar.has("actions_per_state")) {
        (Some(a), false) => Actions::Uniform(a),
        (None, true) => match ar.uint_vector("actions_per_state", n)? {
            Some(v) => Actions::PerState(to_usizes(v, "actions_per_state")?),
            None => return Err(missing("actions_per_state")),
        },
        (Some(_), true) => {
            return Err(Error::Format(
                "give either `n_actions` or `actions_per_state`, not both".into(),
            ))
        }
        (None, false) => {
            return Err(Error::Format(
                "missing array `n_actions` (or `actions_per_state`)".into(),
            ))
        }
    };
    // The number of rows the action counts imply: `indptr` must have one more entry.
    let rows = match &actions {
        Actions::Uniform(a) => n.checked_mul(*a).ok_or_else(|| {
            Error::Format(format!("`n_states` × `n_actions` = {n} × {a} overflows"))
        })?,
        Actions::PerState(counts) => counts
            .iter()
            .try_fold(0usize, |acc, &c| acc.checked_add(c))
            .ok_or_else(|| {
                Error::Format(
                    "`actions_per_state`: the action counts sum to more than the largest index"
                        .into(),
                )
            })?,
    };
    if n == 0 {
        return Err(ModelError::NoStates.into());
    }
    if let Actions::Uniform(0) = actions {
        return Err(ModelError::NoActions { state: 0 }.into());
    }
    let expected_ptr = rows.checked_add(1).ok_or_else(|| {
        Error::Format(format!("`n_states` × `n_actions` = {rows} rows overflows"))
    })?;
    let indptr = ar
        .uint_vector("indptr", expected_ptr)?
        .ok_or_else(|| missing("indptr"))?;
    let indptr = to_usizes(indptr, "indptr")?;
    // The builder checks the pointers; the length of the entry arrays is the last one.
    let nnz = indptr.last().copied().unwrap_or(0);
    check_budget(
        &format!("the transitions ({nnz} entries, from the last `indptr` entry)"),
        (nnz as u64).saturating_mul(28),
    )?;
    let indices = ar
        .uints("indices", 1, "1-D", nnz, |k, v| {
            Error::Format(format!(
                "`indices`[{k}] is {v}: next states must be non-negative{}",
                locate(k, &indptr, &actions)
            ))
        })?
        .ok_or_else(|| missing("indices"))?;
    let data = ar.vector("data", nnz)?.ok_or_else(|| missing("data"))?;
    let given = [
        ar.has("rewards"),
        ar.has("state_rewards"),
        ar.has("transition_rewards"),
    ];
    let mut transition_rewards = None;
    let rewards = match given {
        [true, false, false] => Rewards::PerRow(
            ar.vector("rewards", rows)?
                .ok_or_else(|| missing("rewards"))?,
        ),
        [false, true, false] => Rewards::PerState(
            ar.vector("state_rewards", n)?
                .ok_or_else(|| missing("state_rewards"))?,
        ),
        [false, false, true] => {
            let tr = ar
                .vector("transition_rewards", nnz)?
                .ok_or_else(|| missing("transition_rewards"))?;
            let mut red = TransitionRewardReducer::default();
            for row in 0..rows {
                let (lo, hi) = (indptr[row], indptr[row + 1]);
                if lo > hi || hi > nnz {
                    // Bad pointers: the builder names the row.
                    red = TransitionRewardReducer::default();
                    break;
                }
                red.row(
                    row,
                    actions.state_action(row),
                    (lo..hi).map(|k| (indices[k], data[k], tr[k])),
                )?;
            }
            if red.expected.len() != rows {
                red.expected = vec![0.0; rows];
            }
            transition_rewards = Some(red.aligned);
            Rewards::PerRow(red.expected)
        }
        // One zero per row present in `indptr`.
        [false, false, false] if rewards_optional => {
            Rewards::PerRow(vec![0.0; indptr.len().saturating_sub(1)])
        }
        [false, false, false] => {
            return Err(Error::Format(
                "missing array `rewards` (or `state_rewards`), or `transition_rewards`".into(),
            ))
        }
        _ => {
            return Err(Error::Format(
                "give one of `rewards` (per row), `state_rewards` (per state) and \
                 `transition_rewards` (per transition), not both"
                    .into(),
            ))
        }
    };
    let rewards_given = given.iter().any(|&g| g);
    let discount = ar.scalar_f64("discount")?;
    let horizon = ar.scalar_uint("horizon")?;
    let initial = ar.vector("initial", n)?;
    let features = if ar.has("features") {
        let a = npy::open(&mut ar.zip, "features")?;
        a.expect_ndim(2, "2-D (states × features)")?;
        let (rows_f, k) = (a.shape[0], a.shape[1]);
        if rows_f != n as u64 {
            return Err(ModelError::BadFeatures {
                reason: format!("`features` has {rows_f} rows, expected {n} (one per state)"),
            }
            .into());
        }
        let v = a.f64s()?;
        Some(FeatureMap::states(n, k as usize, v)?)
    } else {
        None
    };
    let state_names = ar.strings("state_names", 1, "1-D", &[n])?;
    let max_actions = match &actions {
        Actions::Uniform(a) => *a,
        Actions::PerState(c) => c.iter().copied().max().unwrap_or(0),
    };
    let action_names = ar.strings("action_names", 1, "1-D", &[max_actions, rows])?;
    let observations = match ar.uint_vector("observations", n)? {
        None => None,
        Some(obs) => {
            super::check_observation_range(obs.iter().copied(), n)?;
            Some(obs.into_iter().map(|o| o as u32).collect::<Vec<u32>>())
        }
    };

    let builder = match actions {
        Actions::Uniform(a) => Mdp::builder(n, a),
        Actions::PerState(counts) => Mdp::builder_per_state(counts),
    };
    let mut builder = builder
        .transitions_csr(indptr, indices, data)
        .rewards(rewards)
        .horizon(horizon);
    if let Some(g) = discount {
        builder = builder.discount(g);
    }
    if let Some(init) = initial {
        builder = builder.initial(init);
    }
    if let Some(f) = features {
        builder = builder.features(f);
    }
    let mdp = builder.build()?;
    let action_names = match action_names {
        None => None,
        Some(names) if names.len() == mdp.max_actions() => Some(ActionNames::Shared(names)),
        Some(names) if names.len() == mdp.n_rows() => Some(ActionNames::PerState(
            (0..mdp.n_states())
                .map(|s| names[mdp.rows_of(s)].to_vec())
                .collect(),
        )),
        Some(names) => {
            return Err(Error::Format(format!(
            "`action_names` has {} names: expected {} (shared by all states) or {} (one per row)",
            names.len(),
            mdp.max_actions(),
            mdp.n_rows()
        )))
        }
    };
    let file = MdpFile {
        mdp,
        state_names,
        action_names,
        transition_rewards,
        observations,
    };
    file.check_names()?;
    file.check_transition_rewards()?;
    file.check_observations()?;
    Ok((file, rewards_given))
}

/// Writes `file` as an `.npz` archive (uncompressed, readable by `numpy.load`).
pub fn write<W: Write + Seek>(w: W, file: &MdpFile) -> Result<()> {
    file.check_names()?;
    file.check_transition_rewards()?;
    file.check_observations()?;
    let mdp = &file.mdp;
    let n = mdp.n_states();
    let rows = mdp.n_rows() as u64;
    let (row_ptr, next, prob) = mdp.csr();
    let mut z = NpzWriter::new(w);
    z.strings("format", &[], &[MDP_FORMAT.to_string()])?;
    z.array("n_states", "<i8", &[], [n as i64])?;
    match mdp.uniform_actions() {
        Some(a) => z.array("n_actions", "<i8", &[], [a as i64])?,
        None => z.array(
            "actions_per_state",
            "<i8",
            &[n as u64],
            (0..n).map(|s| mdp.n_actions(s) as i64),
        )?,
    }
    if prob.len() <= i32::MAX as usize {
        z.array(
            "indptr",
            "<i4",
            &[rows + 1],
            row_ptr.iter().map(|&x| x as i32),
        )?;
    } else {
        z.array(
            "indptr",
            "<i8",
            &[rows + 1],
            row_ptr.iter().map(|&x| i64::from(x)),
        )?;
    }
    if n <= i32::MAX as usize {
        z.array(
            "indices",
            "<i4",
            &[next.len() as u64],
            next.iter().map(|&x| x as i32),
        )?;
    } else {
        z.array(
            "indices",
            "<i8",
            &[next.len() as u64],
            next.iter().map(|&x| i64::from(x)),
        )?;
    }
    z.array("data", "<f8", &[prob.len() as u64], prob.iter().copied())?;
    match &file.transition_rewards {
        Some(tr) => z.array(
            "transition_rewards",
            "<f8",
            &[tr.len() as u64],
            tr.iter().copied(),
        )?,
        None => z.array("rewards", "<f8", &[rows], mdp.rewards().iter().copied())?,
    }
    z.array("discount", "<f8", &[], [mdp.discount()])?;
    if let Some(h) = mdp.horizon() {
        z.array("horizon", "<i8", &[], [h as i64])?;
    }
    z.array("initial", "<f8", &[n as u64], mdp.initial().iter().copied())?;
    if let Some(f) = mdp.features() {
        z.array(
            "features",
            "<f8",
            &[f.len() as u64, f.dim() as u64],
            f.data().iter().copied(),
        )?;
    }
    if let Some(names) = &file.state_names {
        z.strings("state_names", &[names.len() as u64], names)?;
    }
    match &file.action_names {
        None => {}
        Some(ActionNames::Shared(names)) => {
            z.strings("action_names", &[names.len() as u64], names)?
        }
        Some(ActionNames::PerState(lists)) => {
            let flat: Vec<String> = lists.iter().flatten().cloned().collect();
            z.strings("action_names", &[flat.len() as u64], &flat)?
        }
    }
    if let Some(obs) = &file.observations {
        z.array(
            "observations",
            "<i8",
            &[obs.len() as u64],
            obs.iter().map(|&o| i64::from(o)),
        )?;
    }
    let mut w = z.finish()?;
    w.flush().map_err(|source| Error::Io {
        context: "cannot write the archive".into(),
        source,
    })
}
