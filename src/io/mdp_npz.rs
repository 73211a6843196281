//! MDPs as NumPy `.npz` archives (FORMATS.md), e.g. written by
//! `numpy.savez(path, indptr=..., indices=..., data=..., rewards=..., discount=...,
//! n_states=..., n_actions=...)` from a `scipy.sparse.csr_matrix` of shape `(rows, S)`.
//!
//! | array | dtype | shape | |
//! |---|---|---|---|
//! | `indptr` | integer | rows + 1 | required |
//! | `indices` | integer | nnz | required |
//! | `data` | float64 | nnz | required |
//! | `rewards` / `state_rewards` | float64 | rows / S | exactly one |
//! | `n_states` | integer | scalar | required |
//! | `n_actions` / `actions_per_state` | integer | scalar / S | exactly one |
//! | `discount` | float64 | scalar | required unless `horizon` (then default 1) |
//! | `horizon` | integer | scalar | optional |
//! | `initial` | float64 | S | optional |
//! | `features` | float64 | S × k | optional |
//! | `state_names` | str | S | optional |
//! | `action_names` | str | max A (shared) or rows | optional |
//! | `format` | str | scalar | optional; if present `"apprentice.mdp/1"` |
//!
//! "integer" is any signed or unsigned integer dtype (numpy's `int32`/`int64` in practice);
//! negative values are rejected. Floating-point arrays must be `float64` (a `float32` array is
//! rejected rather than widened). Both stored (`numpy.savez`) and deflated
//! (`numpy.savez_compressed`) members are read; Fortran-ordered `features` are transposed. Any
//! other member is rejected. Scalars must be 0-d arrays.
//!
//! The writer stores (uncompressed) `format`, `n_states`, `n_actions` or `actions_per_state`,
//! `indptr` and `indices` (int32 when the values fit, else int64), `data`, per-row `rewards`,
//! `discount`, `horizon` (if any), `initial`, and `features` / names when present.

use std::io::{Read, Seek, Write};

use zip::ZipArchive;

use super::npy::{self, NpzWriter};
use super::{ActionNames, MdpFile, MDP_FORMAT};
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
    "discount",
    "horizon",
    "initial",
    "features",
    "state_names",
    "action_names",
];

struct Archive<R: Read + Seek> {
    zip: ZipArchive<R>,
    present: Vec<&'static str>,
}

fn missing(name: &str) -> Error {
    Error::Format(format!("missing array `{name}`"))
}

impl<R: Read + Seek> Archive<R> {
    fn has(&self, name: &str) -> bool {
        self.present.contains(&name)
    }

    fn f64s(
        &mut self,
        name: &'static str,
        ndim: usize,
        what: &str,
    ) -> Result<Option<(Vec<f64>, Vec<u64>)>> {
        if !self.has(name) {
            return Ok(None);
        }
        let a = npy::open(&mut self.zip, name)?;
        a.expect_ndim(ndim, what)?;
        let shape = a.shape.clone();
        Ok(Some((a.f64s()?, shape)))
    }

    fn vector(&mut self, name: &'static str) -> Result<Option<Vec<f64>>> {
        Ok(self.f64s(name, 1, "1-D")?.map(|(v, _)| v))
    }

    fn uints(
        &mut self,
        name: &'static str,
        ndim: usize,
        what: &str,
        negative: impl Fn(usize, i64) -> Error,
    ) -> Result<Option<Vec<u64>>> {
        if !self.has(name) {
            return Ok(None);
        }
        let a = npy::open(&mut self.zip, name)?;
        a.expect_ndim(ndim, what)?;
        Ok(Some(a.uints(negative)?))
    }

    fn uint_vector(&mut self, name: &'static str) -> Result<Option<Vec<u64>>> {
        self.uints(name, 1, "1-D", |k, v| {
            Error::Format(format!("`{name}`[{k}] is {v}, which is negative"))
        })
    }

    fn scalar_uint(&mut self, name: &'static str) -> Result<Option<usize>> {
        let v = self.uints(name, 0, "a scalar (a 0-d array)", |_, v| {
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
        match self.f64s(name, 0, "a scalar (a 0-d array)")? {
            None => Ok(None),
            Some((v, _)) => v
                .first()
                .copied()
                .map(Some)
                .ok_or_else(|| Error::Format(format!("`{name}` is empty"))),
        }
    }

    fn strings(
        &mut self,
        name: &'static str,
        ndim: usize,
        what: &str,
    ) -> Result<Option<Vec<String>>> {
        if !self.has(name) {
            return Ok(None);
        }
        let a = npy::open(&mut self.zip, name)?;
        a.expect_ndim(ndim, what)?;
        Ok(Some(a.strings()?))
    }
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

enum Actions {
    Uniform(usize),
    PerState(Vec<usize>),
}

impl Actions {
    fn state_action(&self, row: usize) -> Option<(usize, usize)> {
        match self {
            Actions::Uniform(0) => None,
            Actions::Uniform(a) => Some((row / a, row % a)),
            Actions::PerState(counts) => {
                let mut start = 0usize;
                for (s, &c) in counts.iter().enumerate() {
                    if row < start.checked_add(c)? {
                        return Some((s, row - start));
                    }
                    start += c;
                }
                None
            }
        }
    }
}

/// Reads an MDP from an `.npz` archive.
pub fn read<R: Read + Seek>(reader: R) -> Result<MdpFile> {
    read_with(reader, false).map(|(file, _)| file)
}

/// Reads an MDP from an `.npz` archive that may lack `rewards` / `state_rewards` (see
/// [`crate::io::read_mdp_rewards_optional`]): rewards 0 and the flag `false` when absent.
pub fn read_rewards_optional<R: Read + Seek>(reader: R) -> Result<(MdpFile, bool)> {
    read_with(reader, true)
}

fn read_with<R: Read + Seek>(reader: R, rewards_optional: bool) -> Result<(MdpFile, bool)> {
    let zip = ZipArchive::new(reader)
        .map_err(|e| Error::Format(format!("not a readable .npz (zip) archive: {e}")))?;
    let mut present = Vec::new();
    for member in zip.file_names() {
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

    if let Some(tags) = ar.strings("format", 0, "a scalar string")? {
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
        (None, true) => match ar.uint_vector("actions_per_state")? {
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
    let indptr = ar.uint_vector("indptr")?.ok_or_else(|| missing("indptr"))?;
    let indptr = to_usizes(indptr, "indptr")?;
    let indices = ar
        .uints("indices", 1, "1-D", |k, v| {
            Error::Format(format!(
                "`indices`[{k}] is {v}: next states must be non-negative{}",
                locate(k, &indptr, &actions)
            ))
        })?
        .ok_or_else(|| missing("indices"))?;
    let data = ar.vector("data")?.ok_or_else(|| missing("data"))?;
    let rewards = match (ar.has("rewards"), ar.has("state_rewards")) {
        (true, false) => Rewards::PerRow(ar.vector("rewards")?.ok_or_else(|| missing("rewards"))?),
        (false, true) => Rewards::PerState(
            ar.vector("state_rewards")?
                .ok_or_else(|| missing("state_rewards"))?,
        ),
        (true, true) => {
            return Err(Error::Format(
                "give either `rewards` (per row) or `state_rewards` (per state), not both".into(),
            ))
        }
        // One zero per row present in `indptr`.
        (false, false) if rewards_optional => {
            Rewards::PerRow(vec![0.0; indptr.len().saturating_sub(1)])
        }
        (false, false) => {
            return Err(Error::Format(
                "missing array `rewards` (or `state_rewards`)".into(),
            ))
        }
    };
    let rewards_given = ar.has("rewards") || ar.has("state_rewards");
    let discount = ar.scalar_f64("discount")?;
    let horizon = ar.scalar_uint("horizon")?;
    let initial = ar.vector("initial")?;
    let features = match ar.f64s("features", 2, "2-D (states × features)")? {
        None => None,
        Some((v, shape)) => {
            let (rows, k) = (shape[0] as usize, shape[1] as usize);
            Some(FeatureMap::states(rows, k, v)?)
        }
    };
    let state_names = ar.strings("state_names", 1, "1-D")?;
    let action_names = ar.strings("action_names", 1, "1-D")?;

    // Checked before the builder allocates per-state arrays of the claimed size: every state
    // has at least one row, so more states than `indptr` holds rows cannot be right.
    let rows_found = indptr.len().saturating_sub(1);
    let builder = match actions {
        Actions::Uniform(a) => {
            // Also keeps the builder's row offsets from overflowing.
            let expected = n
                .checked_mul(a)
                .and_then(|r| r.checked_add(1))
                .ok_or_else(|| {
                    Error::Format(format!("`n_states` × `n_actions` = {n} × {a} overflows"))
                })?;
            if n > rows_found && a > 0 {
                return Err(ModelError::Length {
                    field: "indptr",
                    expected,
                    found: indptr.len(),
                }
                .into());
            }
            if n > rows_found {
                return Err(ModelError::NoActions { state: 0 }.into());
            }
            Mdp::builder(n, a)
        }
        Actions::PerState(counts) => {
            if counts.len() != n {
                return Err(ModelError::Length {
                    field: "actions_per_state",
                    expected: n,
                    found: counts.len(),
                }
                .into());
            }
            if counts
                .iter()
                .try_fold(0usize, |acc, &c| acc.checked_add(c))
                .is_none()
            {
                return Err(Error::Format(
                    "`actions_per_state`: the action counts sum to more than the largest index"
                        .into(),
                ));
            }
            Mdp::builder_per_state(counts)
        }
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
    };
    file.check_names()?;
    Ok((file, rewards_given))
}

/// Writes `file` as an `.npz` archive (uncompressed, readable by `numpy.load`).
pub fn write<W: Write + Seek>(w: W, file: &MdpFile) -> Result<()> {
    file.check_names()?;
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
    z.array("rewards", "<f8", &[rows], mdp.rewards().iter().copied())?;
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
    let mut w = z.finish()?;
    w.flush().map_err(|source| Error::Io {
        context: "cannot write the archive".into(),
        source,
    })
}
