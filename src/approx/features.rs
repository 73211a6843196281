//! Inputs of the function classes: a dense feature matrix with one row per observation.
//!
//! A learner sees an observation `o ∈ {0, …, n−1}` (a state of a fully observed model, or the
//! index of what the agent perceives in an aliased one) through its feature vector
//! `φ(o) ∈ ℝ^d`, row `o` of an [`ObservationFeatures`] matrix. Three constructions: one-hot
//! (`d = n`: every observation its own feature — the tabular case), coordinates (a point per
//! observation, scaled to `[0, 1]` per axis, plus a constant 1), or a user-supplied matrix.

use crate::error::{ensure_finite, Error, Result};

/// A dense `n × d` matrix of observation features, row-major, every entry finite.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationFeatures {
    n: usize,
    dim: usize,
    data: Vec<f64>,
}

impl ObservationFeatures {
    /// A user-supplied matrix: `data` holds `n` rows of `dim` entries.
    pub fn from_matrix(n: usize, dim: usize, data: Vec<f64>) -> Result<Self> {
        if n == 0 {
            return Err(Error::setting(
                "observations",
                "need at least one observation",
            ));
        }
        if dim == 0 {
            return Err(Error::setting("feature dimension", "must be at least 1"));
        }
        let expected = n.checked_mul(dim).ok_or_else(|| {
            Error::setting("feature matrix", format!("{n} × {dim} entries overflow"))
        })?;
        if data.len() != expected {
            return Err(Error::Shape {
                what: "observation features",
                expected,
                found: data.len(),
            });
        }
        ensure_finite(&data, "observation features")?;
        Ok(ObservationFeatures { n, dim, data })
    }

    /// One row per vector (all of the same, positive length).
    pub fn from_rows(rows: &[Vec<f64>]) -> Result<Self> {
        let dim = rows.first().map_or(0, Vec::len);
        for (o, r) in rows.iter().enumerate() {
            if r.len() != dim {
                return Err(Error::setting(
                    "observation features",
                    format!("row {o} has {} entries, row 0 has {dim}", r.len()),
                ));
            }
        }
        Self::from_matrix(rows.len(), dim, rows.concat())
    }

    /// `φ(o) = e_o` (`d = n`).
    pub fn one_hot(n: usize) -> Result<Self> {
        let mut data = vec![0.0; n.saturating_mul(n)];
        for o in 0..n {
            data[o * n + o] = 1.0;
        }
        Self::from_matrix(n, n, data)
    }

    /// `φ(o) = (1, x̃₁, …, x̃_k)` where `x̃ⱼ = (xⱼ − min xⱼ)/(max xⱼ − min xⱼ)` over the given
    /// points (an axis on which all points agree maps to 0): a point per observation, e.g. a
    /// grid cell's `(row, column)`.
    pub fn coordinates(points: &[Vec<f64>]) -> Result<Self> {
        let k = points.first().map_or(0, Vec::len);
        let mut lo = vec![f64::INFINITY; k];
        let mut hi = vec![f64::NEG_INFINITY; k];
        for (o, p) in points.iter().enumerate() {
            if p.len() != k {
                return Err(Error::setting(
                    "coordinates",
                    format!("point {o} has {} coordinates, point 0 has {k}", p.len()),
                ));
            }
            ensure_finite(p, "coordinates")?;
            for j in 0..k {
                lo[j] = lo[j].min(p[j]);
                hi[j] = hi[j].max(p[j]);
            }
        }
        let rows: Vec<Vec<f64>> = points
            .iter()
            .map(|p| {
                std::iter::once(1.0)
                    .chain((0..k).map(|j| {
                        let w = hi[j] - lo[j];
                        if w > 0.0 {
                            (p[j] - lo[j]) / w
                        } else {
                            0.0
                        }
                    }))
                    .collect()
            })
            .collect();
        Self::from_rows(&rows)
    }

    /// Number of observations `n`.
    pub fn n_observations(&self) -> usize {
        self.n
    }

    /// Feature dimension `d`.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// `φ(o)`.
    ///
    /// # Panics
    /// If `o ≥ n`.
    pub fn row(&self, o: usize) -> &[f64] {
        &self.data[o * self.dim..(o + 1) * self.dim]
    }

    /// The matrix, row-major.
    pub fn data(&self) -> &[f64] {
        &self.data
    }
}
