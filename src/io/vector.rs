//! One vector from a file: the values or the actions another program computed, for
//! `apprentice certify`.
//!
//! Accepted: a NumPy `.npy` array of shape `(S,)` (`float64` values; any integer dtype for
//! actions — what `numpy.save` writes for QuantEcon's `res.v`/`res.sigma`, pymdptoolbox's
//! `vi.V`/`vi.policy` or mdpsolver's values and policy); a JSON list of numbers; or a JSON
//! document with a `values` (or, for actions, `policy`) list — e.g. an `apprentice.solution/1`
//! file; or, for values, a PETSc binary `Vec` (`VecView`, recognised by its class id whatever
//! the extension, [`super::petsc`]). Lengths are checked by the caller against the model; non-finite values are errors.

use std::path::Path;

use serde_json::Value;

use super::npy;
use super::read_bytes;
use crate::error::{ensure_finite, Error, Result};

fn is_npy(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"))
}

fn npy_array<'a>(bytes: &'a [u8], path: &'a str) -> Result<npy::Array<'a, &'a [u8]>> {
    let arr = npy::open_reader(bytes, path)?;
    arr.expect_ndim(1, "a vector (shape (S,))")?;
    Ok(arr)
}

/// The JSON list under `key` (or the document itself when it is a list).
fn json_list(bytes: &[u8], path: &Path, key: &str) -> Result<Vec<Value>> {
    let doc: Value = serde_json::from_slice(bytes)
        .map_err(|e| Error::Format(format!("{}: not JSON: {e}", path.display())))?;
    match doc {
        Value::Array(items) => Ok(items),
        Value::Object(mut map) => match map.remove(key) {
            Some(Value::Array(items)) => Ok(items),
            Some(_) => Err(Error::Format(format!(
                "{}: `{key}` is not a list",
                path.display()
            ))),
            None => Err(Error::Format(format!(
                "{}: no `{key}` list (expected a JSON list or a document with `{key}`)",
                path.display()
            ))),
        },
        _ => Err(Error::Format(format!(
            "{}: expected a JSON list or a document with `{key}`",
            path.display()
        ))),
    }
}

/// Reads a value vector (see the module docs).
pub fn read_values(path: &Path) -> Result<Vec<f64>> {
    let bytes = read_bytes(path)?;
    let name = path.display().to_string();
    let values = if super::petsc::sniff(&bytes).is_some() {
        super::petsc::read_vec(&bytes[..])?
    } else if is_npy(path) {
        npy_array(&bytes, &name)?.f64s()?
    } else {
        json_list(&bytes, path, "values")?
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v.as_f64().ok_or_else(|| {
                    Error::Format(format!("{name}: `values[{i}]` is not a number: {v}"))
                })
            })
            .collect::<Result<_>>()?
    };
    ensure_finite(&values, &format!("{name}: values"))?;
    Ok(values)
}

/// Reads a deterministic policy as one action index per state (see the module docs).
pub fn read_actions(path: &Path) -> Result<Vec<u64>> {
    parse_actions(&read_bytes(path)?, path)
}

/// [`read_actions`] on contents already read from `path` (which names the file in errors and
/// whose extension tells `.npy` from JSON).
pub fn parse_actions(bytes: &[u8], path: &Path) -> Result<Vec<u64>> {
    let name = path.display().to_string();
    if is_npy(path) {
        npy_array(bytes, &name)?
            .uints(|i, v| Error::Format(format!("{name}: action {v} at state {i} is negative")))
    } else {
        json_list(bytes, path, "policy")?
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v.as_u64().ok_or_else(|| {
                    Error::Format(format!(
                        "{name}: `policy[{i}]` is not a non-negative integer: {v}"
                    ))
                })
            })
            .collect()
    }
}

/// Reads a dense matrix (rows × columns, row-major): a `.npy` `float64` array of shape `(n, d)`
/// (C or Fortran order), or a JSON list of `n` equally long lists of numbers. Every entry must be
/// finite; the error names the file and the first bad row or entry.
pub fn read_matrix(path: &Path) -> Result<(usize, usize, Vec<f64>)> {
    let bytes = read_bytes(path)?;
    let name = path.display().to_string();
    if is_npy(path) {
        let arr = npy::open_reader(bytes.as_slice(), &name)?;
        arr.expect_ndim(2, "a matrix (shape (n, d))")?;
        let (n, d) = (arr.shape[0] as usize, arr.shape[1] as usize);
        let data = arr.f64s()?;
        ensure_finite(&data, &format!("{name}: matrix"))?;
        return Ok((n, d, data));
    }
    let rows = json_list(&bytes, path, "rows")?;
    let mut data = Vec::new();
    let mut d = None;
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| Error::Format(format!("{name}: row {i} is not a list")))?;
        if *d.get_or_insert(row.len()) != row.len() {
            return Err(Error::Format(format!(
                "{name}: row {i} has {} entries, row 0 has {}",
                row.len(),
                d.unwrap_or(0)
            )));
        }
        for (j, v) in row.iter().enumerate() {
            data.push(v.as_f64().ok_or_else(|| {
                Error::Format(format!("{name}: entry ({i}, {j}) is not a number: {v}"))
            })?);
        }
    }
    ensure_finite(&data, &format!("{name}: matrix"))?;
    Ok((rows.len(), d.unwrap_or(0), data))
}
