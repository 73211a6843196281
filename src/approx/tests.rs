//! Property tests of the function classes: exact gradients against central finite differences
//! on random classes, parameters and examples.

use std::sync::Arc;

use proptest::prelude::*;

use super::loss::{check_examples, objective, policy_probs, Example, Target};
use super::*;

/// Central differences `(L(θ + h eᵢ) − L(θ − h eᵢ))/2h` with `h = 1e-5`: truncation error
/// `h²/6 · |∂³L| ≲ 1e-10` for the smooth losses here and rounding error `≈ 2⁻⁵² |L|/h ≈ 2e-11 |L|`,
/// both far below the asserted `1e-6 · max(1, |∂ᵢL|)`.
fn assert_gradient(class: &dyn FunctionClass, theta: &[f64], examples: &[Example], l2: f64) {
    let total = check_examples(class, examples).unwrap();
    let mut grad = vec![0.0; theta.len()];
    objective(class, theta, examples, total, l2, &mut grad);
    let mut scratch = vec![0.0; theta.len()];
    let h = 1e-5;
    for i in 0..theta.len() {
        let mut t = theta.to_vec();
        t[i] += h;
        let up = objective(class, &t, examples, total, l2, &mut scratch);
        t[i] -= 2.0 * h;
        let down = objective(class, &t, examples, total, l2, &mut scratch);
        let fd = (up - down) / (2.0 * h);
        assert!(
            (fd - grad[i]).abs() <= 1e-6 * grad[i].abs().max(1.0),
            "{}: ∂L/∂θ[{i}] = {} but finite differences give {fd}",
            class.name(),
            grad[i]
        );
    }
}

fn features_strategy(n: usize, d: usize) -> impl Strategy<Value = Arc<ObservationFeatures>> {
    prop::collection::vec(-2.0..2.0f64, n * d)
        .prop_map(move |data| Arc::new(ObservationFeatures::from_matrix(n, d, data).unwrap()))
}

fn examples_strategy(n: usize, w: usize, count: usize) -> impl Strategy<Value = Vec<Example>> {
    prop::collection::vec(
        (
            0..n,
            0..w,
            prop::collection::vec(0.0..3.0f64, w),
            0.1..2.0f64,
            any::<bool>(),
        ),
        count,
    )
    .prop_map(|v| {
        v.into_iter()
            .map(|(o, a, c, weight, costs)| Example {
                observation: o,
                target: if costs {
                    Target::Costs(c)
                } else {
                    Target::Action(a)
                },
                weight,
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Tabular and linear (both layouts) log-loss/cost-sensitive gradients are exact.
    #[test]
    fn linear_and_tabular_gradients(
        phi in features_strategy(5, 3),
        per_action in features_strategy(15, 4),
        examples in examples_strategy(5, 3, 8),
        seed in any::<u64>(),
        l2 in prop_oneof![Just(0.0), 0.01..1.0f64],
    ) {
        let tab = Tabular::new(5, 3);
        let mut theta = tab.init(seed);
        theta.iter_mut().enumerate().for_each(|(i, t)| *t = ((i * 37 % 11) as f64 - 5.0) / 4.0);
        assert_gradient(&tab, &theta, &examples, l2);
        let lin = LinearSoftmax::new(phi, 3);
        let theta: Vec<f64> = lin.init(seed).iter().map(|t| t * 100.0).collect();
        assert_gradient(&lin, &theta, &examples, l2);
        let pa = LinearSoftmax::per_action(per_action, 3);
        let theta: Vec<f64> = pa.init(seed).iter().map(|t| t * 100.0).collect();
        assert_gradient(&pa, &theta, &examples, l2);
    }

    /// MLP gradients (one or two hidden layers, tanh and ReLU; softmax and scalar heads).
    #[test]
    fn mlp_gradients(
        phi in features_strategy(6, 3),
        examples in examples_strategy(6, 4, 6),
        values in prop::collection::vec((0..6usize, -3.0..3.0f64), 5),
        seed in any::<u64>(),
        shift in prop::collection::vec(-0.5..0.5f64, 80),
        two in any::<bool>(),
        relu in any::<bool>(),
        l2 in prop_oneof![Just(0.0), 0.01..1.0f64],
    ) {
        let act = if relu { Activation::Relu } else { Activation::Tanh };
        let hidden: &[usize] = if two { &[5, 4] } else { &[7] };
        let mlp = Mlp::new(phi.clone(), hidden, 4, act).unwrap();
        // The seeded start plus a random shift (biases included, so that they are not all 0);
        // ReLU cases within 1e-3 of a kink are skipped: there the loss is not differentiable
        // and a central difference of step 1e-5 straddles the kink.
        let theta: Vec<f64> = mlp.init(seed).iter().zip(shift.iter().cycle()).map(|(t, s)| t + s).collect();
        prop_assert_eq!(theta.len(), mlp.n_params());
        prop_assume!(!relu || mlp.kink_distance(&theta) > 1e-3);
        assert_gradient(&mlp, &theta, &examples, l2);
        let scalar = Mlp::new(phi, hidden, 1, act).unwrap();
        let values: Vec<Example> = values
            .into_iter()
            .map(|(o, y)| Example { observation: o, target: Target::Value(y), weight: 1.0 })
            .collect();
        let theta: Vec<f64> = scalar.init(seed).iter().zip(shift.iter().cycle()).map(|(t, s)| t + s).collect();
        prop_assume!(!relu || scalar.kink_distance(&theta) > 1e-3);
        assert_gradient(&scalar, &theta, &values, l2);
    }
}

/// By hand: a one-hot linear class is the tabular class (`θ_a·e_o = θ[a, o]`), and the policy
/// is the softmax of the row (`softmax(0, ln 3) = (1/4, 3/4)`).
#[test]
fn one_hot_linear_is_tabular() {
    let lin = LinearSoftmax::new(Arc::new(ObservationFeatures::one_hot(2).unwrap()), 2);
    // θ = [θ_0; θ_1] (per action, over 2 features): θ_0 = (0, 1), θ_1 = (ln 3, 2).
    let theta = [0.0, 1.0, 3f64.ln(), 2.0];
    let p = policy_probs(&lin, &theta, 0);
    assert!((p[0] - 0.25).abs() < 1e-15 && (p[1] - 0.75).abs() < 1e-15);
    let tab = Tabular::new(2, 2);
    let p = policy_probs(&tab, &[0.0, 3f64.ln(), 1.0, 2.0], 0);
    assert!((p[0] - 0.25).abs() < 1e-15 && (p[1] - 0.75).abs() < 1e-15);
}

/// Coordinates are scaled to [0, 1] per axis with a constant first feature (by hand).
#[test]
fn coordinates_are_scaled() {
    let f = ObservationFeatures::coordinates(&[vec![0.0, 5.0], vec![2.0, 5.0], vec![1.0, 5.0]])
        .unwrap();
    assert_eq!(f.dim(), 3);
    assert_eq!(f.row(1), &[1.0, 1.0, 0.0]);
    assert_eq!(f.row(2), &[1.0, 0.5, 0.0]);
}

/// Bad inputs are typed errors naming the problem.
#[test]
fn bad_inputs_are_refused() {
    assert!(ObservationFeatures::from_matrix(2, 2, vec![0.0; 3]).is_err());
    assert!(ObservationFeatures::from_matrix(1, 1, vec![f64::NAN]).is_err());
    let phi = Arc::new(ObservationFeatures::one_hot(3).unwrap());
    let e = Mlp::new(phi.clone(), &[0], 2, Activation::Tanh).unwrap_err();
    assert!(e.to_string().contains("hidden"), "{e}");
    let tab = Tabular::new(3, 2);
    assert!(check_examples(&tab, &[Example::action(3, 0)]).is_err());
    assert!(check_examples(&tab, &[Example::action(0, 2)]).is_err());
    assert!(check_examples(
        &tab,
        &[Example {
            observation: 0,
            target: Target::Value(1.0),
            weight: 1.0
        }]
    )
    .is_err());
    assert!(check_examples(&tab, &[]).is_err());
}

/// Mlp initialisation is a function of the seed only, and different seeds differ.
#[test]
fn mlp_init_is_seeded() {
    let phi = Arc::new(ObservationFeatures::one_hot(4).unwrap());
    let m = Mlp::new(phi, &[8, 8], 3, Activation::Relu).unwrap();
    assert_eq!(m.n_params(), 4 * 8 + 8 + 8 * 8 + 8 + 8 * 3 + 3);
    assert_eq!(m.init(7), m.init(7));
    assert_ne!(m.init(7), m.init(8));
}

/// Tabular without L2: the minimiser puts `softmax(θ_o)` at the empirical action frequencies
/// (closed form: `∂L/∂θ_o = (W_o/W)(p_o − f_o)`), so at the returned point
/// `‖p_o − f_o‖₂ ≤ (W/W_o)·‖∇L‖₂`, which the test asserts with the fit's own final gradient norm.
#[test]
fn tabular_fit_is_the_empirical_frequencies() {
    let tab = Tabular::new(2, 3);
    let counts = [[3usize, 1, 2], [1, 5, 1]];
    let mut ex = Vec::new();
    for (o, c) in counts.iter().enumerate() {
        for (a, &k) in c.iter().enumerate() {
            ex.extend(std::iter::repeat_n(Example::action(o, a), k));
        }
    }
    let fit = BatchFit::default()
        .with_gradient_tolerance(1e-10)
        .fit(&tab, &ex, None)
        .unwrap();
    assert!(fit.termination.converged(), "{:?}", fit.termination);
    let w = ex.len() as f64;
    for (o, c) in counts.iter().enumerate() {
        let wo: f64 = c.iter().sum::<usize>() as f64;
        let p = policy_probs(&tab, &fit.theta, o);
        let err: f64 = p
            .iter()
            .zip(c)
            .map(|(p, &k)| (p - k as f64 / wo).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            err <= w / wo * fit.gradient_norm + 1e-12,
            "observation {o}: {err}"
        );
    }
}

/// Dense Newton's method on the same objective, written independently: Hessian
/// `H = (1/W)Σ wᵢ (diag pᵢ − pᵢpᵢᵀ) ⊗ φᵢφᵢᵀ + λI` and gradient `(1/W)Σ wᵢ (pᵢ − e_{aᵢ}) ⊗ φᵢ + λθ`.
fn newton_linear(phi: &ObservationFeatures, w: usize, ex: &[Example], l2: f64) -> Vec<f64> {
    let d = phi.dim();
    let p_len = w * d;
    let total: f64 = ex.iter().map(|e| e.weight).sum();
    let mut theta = vec![0.0; p_len];
    for _ in 0..50 {
        let mut g: Vec<f64> = theta.iter().map(|t| l2 * t).collect();
        let mut h = vec![vec![0.0; p_len]; p_len];
        for (i, row) in h.iter_mut().enumerate() {
            row[i] = l2;
        }
        for e in ex {
            let x = phi.row(e.observation);
            let z: Vec<f64> = (0..w)
                .map(|a| (0..d).map(|j| theta[a * d + j] * x[j]).sum())
                .collect();
            let m = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let s: f64 = z.iter().map(|v| (v - m).exp()).sum();
            let p: Vec<f64> = z.iter().map(|v| (v - m).exp() / s).collect();
            let Target::Action(lab) = e.target else {
                unreachable!()
            };
            let c = e.weight / total;
            for a in 0..w {
                for j in 0..d {
                    g[a * d + j] += c * (p[a] - if a == lab { 1.0 } else { 0.0 }) * x[j];
                    for b in 0..w {
                        let q = if a == b { p[a] } else { 0.0 } - p[a] * p[b];
                        for k in 0..d {
                            h[a * d + j][b * d + k] += c * q * x[j] * x[k];
                        }
                    }
                }
            }
        }
        // Solve H δ = g by Gaussian elimination with partial pivoting.
        let mut aug: Vec<Vec<f64>> = h
            .into_iter()
            .zip(&g)
            .map(|(mut r, gi)| {
                r.push(*gi);
                r
            })
            .collect();
        for col in 0..p_len {
            let piv = (col..p_len)
                .max_by(|&i, &j| aug[i][col].abs().total_cmp(&aug[j][col].abs()))
                .unwrap();
            aug.swap(col, piv);
            for r in 0..p_len {
                if r != col {
                    let f = aug[r][col] / aug[col][col];
                    let pivot_row = aug[col].clone();
                    for (x, y) in aug[r][col..].iter_mut().zip(&pivot_row[col..]) {
                        *x -= f * y;
                    }
                }
            }
        }
        for i in 0..p_len {
            theta[i] -= aug[i][p_len] / aug[i][i];
        }
    }
    theta
}

/// Linear class with L2 (strictly convex, `λ`-strongly): L-BFGS and the independent Newton
/// solve agree within `‖θ − θ*‖₂ ≤ ‖∇L(θ)‖₂/λ` (strong convexity), evaluated at L-BFGS's point.
#[test]
fn linear_fit_matches_newton() {
    let phi = ObservationFeatures::from_matrix(
        6,
        3,
        vec![
            1.0, 0.2, -0.5, 1.0, -1.0, 0.3, 1.0, 0.7, 0.9, 1.0, -0.4, -1.2, 1.0, 1.5, 0.1, 1.0,
            0.0, 0.0,
        ],
    )
    .unwrap();
    let labels = [0, 2, 1, 0, 1, 2, 2, 0, 1, 1, 0, 2];
    let ex: Vec<Example> = labels
        .iter()
        .enumerate()
        .map(|(i, &a)| Example::action(i % 6, a))
        .collect();
    let l2 = 0.05;
    let newton = newton_linear(&phi, 3, &ex, l2);
    let lin = LinearSoftmax::new(Arc::new(phi), 3);
    let fit = BatchFit::default()
        .with_l2(l2)
        .with_gradient_tolerance(1e-9)
        .fit(&lin, &ex, None)
        .unwrap();
    assert!(fit.termination.converged());
    let dist: f64 = fit
        .theta
        .iter()
        .zip(&newton)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(
        dist <= fit.gradient_norm / l2 + 1e-12,
        "distance {dist}, bound {}",
        fit.gradient_norm / l2
    );
}

/// XOR over coordinates: no linear softmax separates it (its best log-loss is `ln 2` by the
/// symmetry of the four points), while a tanh MLP trained by seeded Adam labels all four
/// correctly; training is deterministic for a seed.
#[test]
fn mlp_learns_xor_and_is_deterministic() {
    let pts = vec![
        vec![0.0, 0.0],
        vec![0.0, 1.0],
        vec![1.0, 0.0],
        vec![1.0, 1.0],
    ];
    let phi = Arc::new(ObservationFeatures::coordinates(&pts).unwrap());
    let ex: Vec<Example> = [0, 1, 1, 0]
        .iter()
        .enumerate()
        .map(|(o, &a)| Example::action(o, a))
        .collect();
    let lin = LinearSoftmax::new(phi.clone(), 2);
    let best = BatchFit::default().fit(&lin, &ex, None).unwrap();
    assert!((best.loss - 2f64.ln()).abs() < 1e-6, "{}", best.loss);
    let mlp = Mlp::new(phi, &[8], 2, Activation::Tanh).unwrap();
    let sgd = Minibatch::default()
        .with_batch_size(4)
        .with_max_iterations(500)
        .with_step_size(0.05)
        .with_seed(3);
    let fit = sgd.fit(&mlp, &ex, None).unwrap();
    assert_eq!(fit, sgd.fit(&mlp, &ex, None).unwrap());
    for e in &ex {
        let p = policy_probs(&mlp, &fit.theta, e.observation);
        let Target::Action(a) = e.target else {
            unreachable!()
        };
        assert!(p[a] > 0.9, "observation {}: {p:?}", e.observation);
    }
}

/// OGD over the linear class on a stream of rounds (each a few labelled examples of a fixed
/// noisy labelling): the measured regret against the batch minimiser `u*` (inside the ball,
/// checked) is at most Zinkevich's `(3/2)·G·D·√T`, with `G = √2·max‖φ‖` (log-loss gradient
/// `(p − e_a)⊗φ`, `‖p − e_a‖₂ ≤ √2`) and `D = 2·radius`; the average regret shrinks with T.
#[test]
fn online_gradient_descent_has_no_regret() {
    use super::online::{OnlineRule, OnlineTrainer};
    let phi = ObservationFeatures::from_matrix(4, 2, vec![1.0, 0.0, 1.0, 0.5, 1.0, -0.5, 1.0, 1.0])
        .unwrap();
    let g = 2f64.sqrt()
        * (0..4)
            .map(|o| phi.row(o).iter().map(|x| x * x).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
    let lin = LinearSoftmax::new(Arc::new(phi), 2);
    let radius = 5.0;
    let mut tr = OnlineTrainer::new(
        &lin,
        OnlineRule::GradientDescent {
            radius,
            gradient_bound: g,
        },
        BatchFit::default(),
    )
    .unwrap();
    let mut averages = Vec::new();
    for t in 0..400usize {
        // Observation t mod 4, label 1 for observations 1 and 3 except every fifth round.
        let o = t % 4;
        let a = usize::from((o % 2 == 1) != (t % 5 == 0));
        tr.observe(vec![Example::action(o, a)]).unwrap();
        if t + 1 == 40 || t + 1 == 400 {
            let (regret, u) = tr.regret().unwrap();
            let norm = u.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!(norm <= radius, "comparator outside the ball: {norm}");
            assert!(
                regret <= tr.regret_bound().unwrap(),
                "{regret} > {:?}",
                tr.regret_bound()
            );
            averages.push(regret / (t + 1) as f64);
        }
    }
    assert!(averages[1] < averages[0], "{averages:?}");
}

/// Follow the Leader over the tabular class is "refit on all data": after the rounds, its
/// parameters give the empirical frequencies of everything seen (closed form, as in
/// `tabular_fit_is_the_empirical_frequencies`).
#[test]
fn follow_the_leader_refits_the_aggregate() {
    use super::online::{OnlineRule, OnlineTrainer};
    let tab = Tabular::new(1, 2);
    let fit = BatchFit::default().with_gradient_tolerance(1e-10);
    let mut tr = OnlineTrainer::new(&tab, OnlineRule::RegularisedLeader { l2: 0.0 }, fit).unwrap();
    for a in [0, 0, 1, 0] {
        tr.observe(vec![Example::action(0, a)]).unwrap();
    }
    let p = policy_probs(&tab, tr.play(), 0);
    assert!((p[0] - 0.75).abs() < 1e-8, "{p:?}");
}
