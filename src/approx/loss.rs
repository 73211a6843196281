//! Training objectives over a class: log-loss, cost-sensitive loss and squared loss, with an
//! optional L2 term, and their exact gradients.

use super::class::{softmax, FunctionClass};
use crate::error::{ensure_finite, Error, Result};

/// What an example asks of the class at its observation.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A labelled action (classification: log-loss `−log π_θ(a | o)`).
    Action(usize),
    /// A cost per action (cost-sensitive classification, AggreVaTe: expected cost
    /// `Σ_a c_a π_θ(a | o)` under the softmax policy).
    Costs(Vec<f64>),
    /// A real target for a scalar head (regression: `(f_θ(o) − y)²/2`).
    Value(f64),
}

/// One weighted training example.
#[derive(Debug, Clone, PartialEq)]
pub struct Example {
    /// The observation.
    pub observation: usize,
    /// What is asked at it.
    pub target: Target,
    /// Its weight `w ≥ 0`.
    pub weight: f64,
}

impl Example {
    /// A labelled action of weight 1.
    pub fn action(observation: usize, action: usize) -> Example {
        Example {
            observation,
            target: Target::Action(action),
            weight: 1.0,
        }
    }
}

/// Checks examples against a class: observations and actions in range, cost vectors of the
/// class's width, weights finite and ≥ 0 with a positive sum, value targets only for a
/// width-1 class. Returns the total weight `W`.
pub fn check_examples(class: &dyn FunctionClass, examples: &[Example]) -> Result<f64> {
    let (n, w) = (class.n_observations(), class.width());
    let mut total = 0.0;
    for (i, e) in examples.iter().enumerate() {
        if e.observation >= n {
            return Err(Error::setting(
                "examples",
                format!("example {i}: observation {} of {n}", e.observation),
            ));
        }
        if !(e.weight.is_finite() && e.weight >= 0.0) {
            return Err(Error::setting(
                "examples",
                format!("example {i}: weight {} is not finite and ≥ 0", e.weight),
            ));
        }
        match &e.target {
            Target::Action(a) if *a >= w => {
                return Err(Error::setting(
                    "examples",
                    format!("example {i}: action {a} of {w}"),
                ));
            }
            Target::Costs(c) if c.len() != w => {
                return Err(Error::setting(
                    "examples",
                    format!("example {i}: {} costs for {w} actions", c.len()),
                ));
            }
            Target::Costs(c) => ensure_finite(c, "example costs")?,
            Target::Value(y) if w != 1 || !y.is_finite() => {
                return Err(Error::setting(
                    "examples",
                    format!("example {i}: a value target needs a width-1 class and a finite value"),
                ));
            }
            _ => {}
        }
        total += e.weight;
    }
    if total.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Err(Error::setting(
            "examples",
            "the examples' total weight is 0",
        ));
    }
    Ok(total)
}

/// `L(θ) = (1/W) Σᵢ wᵢ ℓᵢ(θ) + (λ/2)‖θ‖²`, with `W = Σ wᵢ` and `ℓᵢ` the loss of example `i`'s
/// target; writes `∇L(θ)` into `grad` (overwritten). The caller checks the examples once with
/// [`check_examples`] (which returns `W`) and the parameters with
/// [`FunctionClass::check_params`].
///
/// Gradients with respect to the outputs `z = f_θ(o)`, pulled back through
/// [`FunctionClass::backward`]: log-loss `p − e_a` (`p = softmax z`), cost-sensitive
/// `p ⊙ (c − ⟨p, c⟩)`, squared `z − y`.
pub fn objective(
    class: &dyn FunctionClass,
    theta: &[f64],
    examples: &[Example],
    total_weight: f64,
    l2: f64,
    grad: &mut [f64],
) -> f64 {
    let w = class.width();
    grad.iter_mut().for_each(|g| *g = 0.0);
    let (mut z, mut p, mut dz) = (vec![0.0; w], vec![0.0; w], vec![0.0; w]);
    let mut value = 0.0;
    for e in examples {
        if e.weight == 0.0 {
            continue;
        }
        let scale = e.weight / total_weight;
        class.forward(theta, e.observation, &mut z);
        let loss = match &e.target {
            Target::Action(a) => {
                let lse = softmax(&z, &mut p);
                for (k, d) in dz.iter_mut().enumerate() {
                    *d = scale * (p[k] - if k == *a { 1.0 } else { 0.0 });
                }
                lse - z[*a]
            }
            Target::Costs(c) => {
                softmax(&z, &mut p);
                let mean: f64 = p.iter().zip(c).map(|(x, y)| x * y).sum();
                for (k, d) in dz.iter_mut().enumerate() {
                    *d = scale * p[k] * (c[k] - mean);
                }
                mean
            }
            Target::Value(y) => {
                let r = z[0] - y;
                dz[0] = scale * r;
                0.5 * r * r
            }
        };
        value += scale * loss;
        class.backward(theta, e.observation, &dz, grad);
    }
    if l2 > 0.0 {
        for (g, t) in grad.iter_mut().zip(theta) {
            *g += l2 * t;
        }
        value += 0.5 * l2 * theta.iter().map(|t| t * t).sum::<f64>();
    }
    value
}

/// `π_θ(· | o)`: the softmax of the class's outputs.
pub fn policy_probs(class: &dyn FunctionClass, theta: &[f64], o: usize) -> Vec<f64> {
    let mut z = vec![0.0; class.width()];
    class.forward(theta, o, &mut z);
    let mut p = vec![0.0; z.len()];
    softmax(&z, &mut p);
    p
}
