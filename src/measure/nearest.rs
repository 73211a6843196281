//! The nearest-labelled-observation fallback: a learner that generalises across observations.
//!
//! The tabular classifiers of [`crate::imitate::learner`] answer at an observation without data
//! by a fixed rule ([`crate::imitate::Unlabelled`]: uniform, or one action). [`NearestLabelled`] instead
//! copies the prediction of the **nearest observation that has data**, under a metric the user
//! supplies: a one-nearest-neighbour classifier on top of the per-observation fit. Labelled
//! observations keep their own fit (the majority label for the 0-1 loss), so the fallback
//! changes only the unlabelled ones. Used by [`crate::imitate::TabularClassifier::with_nearest`]
//! (behaviour cloning, forward training) and [`crate::imitate::DataAggregation::with_nearest`] (DAgger,
//! AggreVaTe), so both sides of a comparison can use the same learner.
//!
//! **Rule.** With `L` the labelled observations (positive data weight), observation `o` gets
//! `nearest(o) = o` if `o ∈ L`, else `argmin_{l ∈ L, dist(o, l) < ∞} dist(o, l)`, **ties →
//! lowest index**; no answer (the caller's own fallback) when no labelled observation is at
//! finite distance. Deterministic: the same data always give the same policy, so with a
//! deterministic base fit (majority, Follow-the-Leader) the learned policy is deterministic and
//! stationary — in DAgger's rounds with `β_i = 0` the learner's episodes then end at their first
//! repeated state (a provable cycle of the label-budget accounting), exactly where the learner
//! fails to reach the goal.
//!
//! **Metrics** ([`ObservationMetric`]):
//! - [`NearestLabelled::euclidean`]: Euclidean distance between per-observation feature
//!   vectors, infinite between observations of different *groups* (e.g. a relative action
//!   is only copied between observations with the same heading). Distances are compared as
//!   exact squared sums in a fixed order, so equal distances tie exactly.
//! - [`NearestLabelled::graph`]: the hop (shortest-path) distance of an undirected graph on the
//!   observations, infinite between components (e.g. the maze's corridors).
//!
//! Observations at finite distance must have the same number of actions (checked against the
//! action counts by [`NearestLabelled::check`]): a copied row must fit. The metric lives in
//! `measure` because worlds define it on their states ([`crate::envs::navigation`]) and the
//! imitation learners use it: neither knows the other.
//!
//! **Cost** of one [`NearestLabelled::nearest`] call: Euclidean O(Σ_g |O_g|·|L_g|·dim) (brute
//! force within each group `g`); graph O(|O| + |E|) (one multi-source breadth-first search).
//! Memory O(|O|·dim) or O(|O| + |E|).
//!
//! ```
//! use apprentice::measure::NearestLabelled;
//! // Three observations on a line at 0, 1 and 3; only 0 and 2 are labelled.
//! let nn = NearestLabelled::euclidean(&[vec![0.0], vec![1.0], vec![3.0]], None)?;
//! assert_eq!(nn.nearest(&[true, false, true])?, vec![Some(0), Some(0), Some(2)]);
//! // A path graph 0 – 1 – 2 with observation 3 isolated: 1 ties (distance 1 to both) → 0.
//! let g = NearestLabelled::graph(4, &[(0, 1), (1, 2)])?;
//! assert_eq!(g.nearest(&[true, false, true, false])?, vec![Some(0), Some(0), Some(2), None]);
//! # Ok::<(), apprentice::Error>(())
//! ```

use crate::error::{Error, Result};

/// The metric on observations of a [`NearestLabelled`] fallback.
#[derive(Debug, Clone, PartialEq)]
pub enum ObservationMetric {
    /// Euclidean distance between feature vectors (`dim` per observation, observation-major),
    /// infinite between different groups.
    Euclidean {
        /// Features per observation.
        dim: usize,
        /// `features[o·dim..(o+1)·dim]`, all finite.
        features: Vec<f64>,
        /// Group of each observation.
        groups: Vec<u32>,
    },
    /// Hop distance in an undirected graph (compressed adjacency lists).
    Graph {
        /// `neighbours[offsets[o]..offsets[o+1]]` are the neighbours of `o`.
        offsets: Vec<usize>,
        /// Concatenated neighbour lists (both directions of every edge).
        neighbours: Vec<u32>,
    },
}

/// The nearest-labelled-observation fallback (module docs): where a classifier has no data at
/// an observation, it predicts what it predicts at the nearest observation that has data.
#[derive(Debug, Clone, PartialEq)]
pub struct NearestLabelled {
    n: usize,
    metric: ObservationMetric,
}

impl NearestLabelled {
    /// Euclidean distance between the feature vectors `features[o]` (one per observation, all
    /// of the same length `≥ 1` and finite), infinite between observations of different
    /// `groups` (`None`: one group). Errors: `features` empty or of unequal lengths
    /// (`Error::Setting` naming `features` and the observation), a non-finite entry
    /// (`Error::NonFinite` naming the observation), `groups` of the wrong length
    /// (`Error::Shape`).
    pub fn euclidean(features: &[Vec<f64>], groups: Option<Vec<u32>>) -> Result<NearestLabelled> {
        let n = features.len();
        let dim = features.first().map_or(0, Vec::len);
        if n == 0 || dim == 0 {
            return Err(Error::setting(
                "features",
                "need at least one observation with at least one feature",
            ));
        }
        let mut flat = Vec::with_capacity(n * dim);
        for (o, f) in features.iter().enumerate() {
            if f.len() != dim {
                return Err(Error::setting(
                    "features",
                    format!(
                        "observation {o} has {} features, observation 0 has {dim}",
                        f.len()
                    ),
                ));
            }
            if let Some(i) = f.iter().position(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    context: format!("features of observation {o} (entry {i}: {})", f[i]),
                });
            }
            flat.extend_from_slice(f);
        }
        let groups = groups.unwrap_or_else(|| vec![0; n]);
        if groups.len() != n {
            return Err(Error::Shape {
                what: "groups",
                expected: n,
                found: groups.len(),
            });
        }
        Ok(NearestLabelled {
            n,
            metric: ObservationMetric::Euclidean {
                dim,
                features: flat,
                groups,
            },
        })
    }

    /// The hop distance of the undirected graph on `n ≥ 1` observations with these `edges`
    /// (self-loops and repeated edges are harmless). Errors name `edges` (an endpoint outside
    /// `0..n`) or `nearest` (`n = 0`).
    pub fn graph(n: usize, edges: &[(usize, usize)]) -> Result<NearestLabelled> {
        if n == 0 || n > u32::MAX as usize {
            return Err(Error::setting(
                "nearest",
                format!("a graph needs 1..=2^32 − 1 observations, got {n}"),
            ));
        }
        let mut degree = vec![0usize; n + 1];
        for (i, &(a, b)) in edges.iter().enumerate() {
            if a >= n || b >= n {
                return Err(Error::setting(
                    "edges",
                    format!("edge {i} ({a}, {b}) has an endpoint outside 0..{n}"),
                ));
            }
            degree[a + 1] += 1;
            degree[b + 1] += 1;
        }
        for o in 0..n {
            degree[o + 1] += degree[o];
        }
        let offsets = degree;
        let mut fill = offsets.clone();
        let mut neighbours = vec![0u32; offsets[n]];
        for &(a, b) in edges {
            neighbours[fill[a]] = b as u32;
            fill[a] += 1;
            neighbours[fill[b]] = a as u32;
            fill[b] += 1;
        }
        Ok(NearestLabelled {
            n,
            metric: ObservationMetric::Graph {
                offsets,
                neighbours,
            },
        })
    }

    /// The number of observations.
    pub fn n_observations(&self) -> usize {
        self.n
    }

    /// The metric.
    pub fn metric(&self) -> &ObservationMetric {
        &self.metric
    }

    /// Checks the fallback against the action counts of the observations (`n_actions[o]`, e.g.
    /// [`ObservationMap::action_counts`](crate::imitate::ObservationMap::action_counts)): one
    /// entry per observation (`Error::Shape`, `what = "nearest"`), and the same number of actions
    /// at any two observations at finite distance (same group, or joined by an edge;
    /// `Error::Setting` naming `nearest`).
    pub fn check(&self, n_actions: &[usize]) -> Result<()> {
        if self.n != n_actions.len() {
            return Err(Error::Shape {
                what: "nearest",
                expected: n_actions.len(),
                found: self.n,
            });
        }
        struct Counts<'a>(&'a [usize]);
        impl Counts<'_> {
            fn n_actions(&self, o: usize) -> usize {
                self.0[o]
            }
        }
        let map = Counts(n_actions);
        let mismatch = |a: usize, b: usize| {
            Error::setting(
                "nearest",
                format!(
                    "observations {a} ({} actions) and {b} ({} actions) are at finite distance",
                    map.n_actions(a),
                    map.n_actions(b)
                ),
            )
        };
        match &self.metric {
            ObservationMetric::Euclidean { groups, .. } => {
                let mut first = std::collections::HashMap::new();
                for (o, g) in groups.iter().enumerate() {
                    let f = *first.entry(*g).or_insert(o);
                    if map.n_actions(f) != map.n_actions(o) {
                        return Err(mismatch(f, o));
                    }
                }
            }
            ObservationMetric::Graph {
                offsets,
                neighbours,
            } => {
                for o in 0..self.n {
                    for &p in &neighbours[offsets[o]..offsets[o + 1]] {
                        if map.n_actions(o) != map.n_actions(p as usize) {
                            return Err(mismatch(o, p as usize));
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// For every observation, the nearest labelled one (itself when labelled; ties → lowest
    /// index; `None` when none is at finite distance). Errors: `labelled` of the wrong length
    /// (`Error::Shape`). Cost: module docs.
    pub fn nearest(&self, labelled: &[bool]) -> Result<Vec<Option<usize>>> {
        if labelled.len() != self.n {
            return Err(Error::Shape {
                what: "labelled",
                expected: self.n,
                found: labelled.len(),
            });
        }
        Ok(match &self.metric {
            ObservationMetric::Euclidean {
                dim,
                features,
                groups,
            } => euclidean_nearest(*dim, features, groups, labelled),
            ObservationMetric::Graph {
                offsets,
                neighbours,
            } => graph_nearest(offsets, neighbours, labelled),
        })
    }
}

/// Brute force within each group; labelled candidates scanned in increasing index with a strict
/// comparison, so the lowest index wins a tie.
fn euclidean_nearest(
    dim: usize,
    features: &[f64],
    groups: &[u32],
    labelled: &[bool],
) -> Vec<Option<usize>> {
    let n = groups.len();
    let mut by_group: std::collections::HashMap<u32, Vec<usize>> = Default::default();
    for l in (0..n).filter(|&l| labelled[l]) {
        by_group.entry(groups[l]).or_default().push(l);
    }
    let at = |o: usize| &features[o * dim..(o + 1) * dim];
    (0..n)
        .map(|o| {
            if labelled[o] {
                return Some(o);
            }
            let mut best: Option<(f64, usize)> = None;
            for &l in by_group.get(&groups[o]).map_or(&[][..], Vec::as_slice) {
                let d: f64 = at(o)
                    .iter()
                    .zip(at(l))
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum();
                if best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, l));
                }
            }
            best.map(|(_, l)| l)
        })
        .collect()
}

/// Multi-source breadth-first search, layer by layer: an observation first reached at layer
/// `k + 1` takes the lowest source among its neighbours of layer `k`. By induction on `k` that
/// is the lowest-index labelled observation at the least distance (a nearest source of `v` at
/// distance `k + 1` is a nearest source of the next vertex on a shortest path, which is at layer
/// `k`, and conversely).
fn graph_nearest(offsets: &[usize], neighbours: &[u32], labelled: &[bool]) -> Vec<Option<usize>> {
    let n = labelled.len();
    let mut source: Vec<Option<usize>> = (0..n).map(|o| labelled[o].then_some(o)).collect();
    let mut layer: Vec<usize> = (0..n).filter(|&o| labelled[o]).collect();
    let mut next = Vec::new();
    let mut reached_now = vec![false; n];
    while !layer.is_empty() {
        for &u in &layer {
            let su = source[u];
            for &v in &neighbours[offsets[u]..offsets[u + 1]] {
                let v = v as usize;
                match source[v] {
                    None => {
                        source[v] = su;
                        reached_now[v] = true;
                        next.push(v);
                    }
                    Some(sv) if reached_now[v] && su < Some(sv) => source[v] = su,
                    _ => {}
                }
            }
        }
        for &v in &next {
            reached_now[v] = false;
        }
        layer = std::mem::take(&mut next);
    }
    source
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn graph_ties_take_the_lowest_source_at_the_least_distance() {
        // A cycle 0–1–2–3–4–5–0 labelled at 4 and 2: 3 is at distance 1 from both → 2;
        // 0 is at distance 2 from 2 (via 1) and from 4 (via 5) → 2; 1 → 2; 5 → 4.
        let edges: Vec<(usize, usize)> = (0..6).map(|i| (i, (i + 1) % 6)).collect();
        let g = NearestLabelled::graph(6, &edges).unwrap();
        let mut labelled = vec![false; 6];
        labelled[4] = true;
        labelled[2] = true;
        assert_eq!(
            g.nearest(&labelled).unwrap(),
            vec![Some(2), Some(2), Some(2), Some(2), Some(4), Some(4)]
        );
        assert!(g.nearest(&[true]).is_err());
        assert_eq!(g.nearest(&[false; 6]).unwrap(), vec![None; 6]);
    }
}
