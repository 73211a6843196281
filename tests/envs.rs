//! Checks of the benchmark worlds (docs/environments.md §1–§3, §5, §7) against facts derived by hand
//! from the specification: exact transition probabilities at corners, edges and interior cells,
//! feature dimensions and values, rewards at specific cells, seeded reproducibility, maze
//! connectivity and the shortest-path expert, and typed errors for bad parameters. Expected
//! values are derived in each test's doc comment (or recomputed by an independent
//! re-implementation of the documented procedure), never copied from the implementation.

use std::collections::VecDeque;

use apprentice::envs::diagnostic::{
    Branching, CliffFeatures, CliffWorld, EarlyTerm, InitShift, RiskyPath, TerminalState,
};
use apprentice::envs::gridworld::{Grid, Noise};
use apprentice::envs::navigation::{Maze, Navigation, BACKWARD, FORWARD, TURN_LEFT};
use apprentice::envs::{
    LevineFeatures, LevineGridworld, MacroGridworld, Object, ObjectFeatures, Objectworld,
    SlipperyFeatures, SlipperyGridworld,
};
use apprentice::{Error, Mdp};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------------------------
// Helpers.

/// `P(t | s, a)` read from the successor list of row `(s, a)` (0 if `t` is not listed).
fn p(mdp: &Mdp, s: usize, a: usize, t: usize) -> f64 {
    let (ns, ps) = mdp.successors(mdp.row(s, a));
    ns.iter()
        .position(|&j| j as usize == t)
        .map_or(0.0, |k| ps[k])
}

/// Number of listed successors of row `(s, a)`.
fn n_succ(mdp: &Mdp, s: usize, a: usize) -> usize {
    mdp.successors(mdp.row(s, a)).0.len()
}

/// Asserts every row is a distribution: entries in (0, 1], sum 1 within 1e-12.
fn assert_stochastic(mdp: &Mdp) {
    for row in 0..mdp.n_rows() {
        let (_, ps) = mdp.successors(row);
        assert!(ps.iter().all(|&q| q > 0.0 && q <= 1.0), "row {row}");
        let sum: f64 = ps.iter().sum();
        assert!((sum - 1.0).abs() < 1e-12, "row {row} sums to {sum}");
    }
}

/// The name of the setting a result's error blames.
fn setting<T: std::fmt::Debug>(r: apprentice::Result<T>) -> &'static str {
    match r {
        Err(Error::Setting { name, .. }) => name,
        other => panic!("expected a setting error, got {other:?}"),
    }
}

/// Asserts a state feature map row is one-hot at `k`.
fn assert_one_hot(row: &[f64], k: usize) {
    for (j, &v) in row.iter().enumerate() {
        assert_eq!(v, if j == k { 1.0 } else { 0.0 }, "feature {j}");
    }
}

const TOL: f64 = 1e-12;

/// `(state, action, [(next state, probability)])`: a row's full successor list.
type Case = (usize, usize, &'static [(usize, f64)]);

// ---------------------------------------------------------------------------------------------
// Noise conventions.

/// "slip w" (docs/environments.md §3) on a 3 × 3 grid with w = 0.3, actions {+x, +y, −x, −y}; states
/// `s = 3y + x`. By hand: the intended neighbour gets 1 − w + w/4 = 0.775, each other compass
/// neighbour w/4 = 0.075, off-grid mass stays.
/// * corner 0, +x: 1 ← 0.775, 3 ← 0.075, stay ← −x and −y off-grid = 0.15;
/// * corner 0, −x (aimed off-grid): stay ← 0.775 + 0.075 (−y) = 0.85, 1 and 3 ← 0.075;
/// * edge 1 = (1,0), −y (off-grid): stay 0.775, and 2, 4, 0 get 0.075 each;
/// * centre 4, +y: 7 ← 0.775; 5, 3, 1 ← 0.075; no mass stays (4 successors);
/// * corner 8 = (2,2), +x: stay ← 0.775 + 0.075 (+y) = 0.85, 7 and 5 ← 0.075.
#[test]
fn slip_probabilities_at_corners_edges_and_centre() {
    let m = SlipperyGridworld::new(3).build().unwrap();
    assert_eq!(m.uniform_actions(), Some(4));
    assert_stochastic(&m);
    let cases: &[Case] = &[
        (0, 0, &[(1, 0.775), (3, 0.075), (0, 0.15)]),
        (0, 2, &[(0, 0.85), (1, 0.075), (3, 0.075)]),
        (1, 3, &[(1, 0.775), (2, 0.075), (4, 0.075), (0, 0.075)]),
        (4, 1, &[(7, 0.775), (5, 0.075), (3, 0.075), (1, 0.075)]),
        (8, 0, &[(8, 0.85), (7, 0.075), (5, 0.075)]),
    ];
    for &(s, a, want) in cases {
        assert_eq!(n_succ(&m, s, a), want.len(), "state {s} action {a}");
        for &(t, q) in want {
            assert!((p(&m, s, a, t) - q).abs() < TOL, "P({t}|{s},{a})");
        }
    }
}

/// "determinism p" (docs/environments.md §2) on a 4 × 4 Levine gridworld with p = 0.7, actions
/// {stay, +y, +x, −y, −x}; `s = 4y + x`. By hand, the intended move gets 0.7 and each of the
/// other four moves 0.3/4 = 0.075; off-grid targets are the current cell, masses summed:
/// * corner 0, stay: 0 ← 0.7 + 0.075 (−y) + 0.075 (−x) = 0.85; 4 (+y) and 1 (+x) ← 0.075;
/// * corner 0, +x: 1 ← 0.7; 0 ← stay, −y, −x = 0.225; 4 ← 0.075;
/// * edge 1 = (1,0), −y (off-grid): 1 ← 0.7 + 0.075 (stay) = 0.775; 5, 2, 0 ← 0.075;
/// * interior 5 = (1,1), stay: 5 ← 0.7; 9, 6, 1, 4 ← 0.075 each (5 successors).
#[test]
fn determinism_probabilities_at_corners_edges_and_interior() {
    let w = LevineGridworld::new().size(4).block(2).build().unwrap();
    let m = &w.mdp;
    assert_eq!(m.uniform_actions(), Some(5));
    assert_stochastic(m);
    let cases: &[Case] = &[
        (0, 0, &[(0, 0.85), (4, 0.075), (1, 0.075)]),
        (0, 2, &[(1, 0.7), (0, 0.225), (4, 0.075)]),
        (1, 3, &[(1, 0.775), (5, 0.075), (2, 0.075), (0, 0.075)]),
        (
            5,
            0,
            &[(5, 0.7), (9, 0.075), (6, 0.075), (1, 0.075), (4, 0.075)],
        ),
    ];
    for &(s, a, want) in cases {
        assert_eq!(n_succ(m, s, a), want.len(), "state {s} action {a}");
        for &(t, q) in want {
            assert!((p(m, s, a, t) - q).abs() < TOL, "P({t}|{s},{a})");
        }
    }
}

/// The Abbeel–Ng "fail f" convention: with probability f a uniformly random one of the 4
/// directions, the intended one included, so intended 1 − f + f/4 and others f/4: exactly the
/// "slip w = f" kernel. Checked as identical CSR arrays on a 5 × 4 grid, and on the 16 × 16
/// macro gridworld (f = 0.3) by hand: corner 0, +x: 1 ← 0.775, 16 ← 0.075, stay ← 0.15;
/// interior 85 = (5,5), +y: 101 ← 0.775; 86, 84, 69 ← 0.075.
#[test]
fn fail_convention_is_uniform_over_all_four_directions() {
    let g = Grid::new(5, 4).unwrap();
    assert_eq!(
        g.csr(Noise::Fail { f: 0.3 }).unwrap(),
        g.csr(Noise::Slip { w: 0.3 }).unwrap()
    );
    let w = MacroGridworld::new().build().unwrap();
    let m = &w.mdp;
    assert_stochastic(m);
    for &(s, a, t, q) in &[
        (0, 0, 1, 0.775),
        (0, 0, 16, 0.075),
        (0, 0, 0, 0.15),
        (85, 1, 101, 0.775),
        (85, 1, 86, 0.075),
        (85, 1, 84, 0.075),
        (85, 1, 69, 0.075),
    ] {
        assert!((p(m, s, a, t) - q).abs() < TOL, "P({t}|{s},{a})");
    }
    assert_eq!(n_succ(m, 85, 1), 4);
}

/// Grid geometry: `s = y·width + x` on a 5 × 4 grid, so (3, 2) is 13; moves off the grid stay;
/// diagonal offsets clamp each coordinate (from (0, 0), (−1, −2) clamps to (0, 0), and
/// (+1, −1) to (1, 0) = 1).
#[test]
fn grid_indexing_and_clamping() {
    let g = Grid::new(5, 4).unwrap();
    assert_eq!(g.index(3, 2), 13);
    assert_eq!(g.coords(13), (3, 2));
    assert_eq!(g.step(4, apprentice::envs::Move::PlusX), 4);
    assert_eq!(g.step(4, apprentice::envs::Move::MinusX), 3);
    assert_eq!(g.offset_clamped(0, -1, -2), 0);
    assert_eq!(g.offset_clamped(0, 1, -1), 1);
    assert_eq!(g.offset(0, 0, -1), None);
}

// ---------------------------------------------------------------------------------------------
// docs/environments.md §1 Macro-cell gridworld.

/// Macro gridworld defaults (docs/environments.md §1): 256 states, 4 actions, 64 one-hot macro-cell
/// features with `m(s) = (y/2)·8 + x/2` (so (3, 5) = state 83 is in macro-cell 2·8 + 1 = 17),
/// `R*(s) = w*_{m(s)}`, uniform initial 1/256, horizon 20, γ = 0.99. The weights are recomputed
/// from the documented draw (u_i = ChaCha8 `random::<f64>()`, w_i = u_i^8, normalised), so
/// ‖w*‖₁ = 1 and all w_i ≥ 0.
#[test]
fn macro_gridworld_features_rewards_and_weights() {
    let w = MacroGridworld::new().seed(11).build().unwrap();
    let m = &w.mdp;
    assert_eq!((m.n_states(), m.n_rows()), (256, 1024));
    assert_eq!((m.horizon(), m.discount()), (Some(20), 0.99));
    assert!(m.initial().iter().all(|&q| (q - 1.0 / 256.0).abs() < TOL));
    let f = m.features().unwrap();
    assert_eq!(f.dim(), 64);
    for s in 0..256 {
        let (x, y) = (s % 16, s / 16);
        assert_one_hot(f.row(s), (y / 2) * 8 + x / 2);
    }
    assert_one_hot(f.row(83), 17);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let raw: Vec<f64> = (0..64).map(|_| rng.random::<f64>().powi(8)).collect();
    let total: f64 = raw.iter().sum();
    for (i, &r) in raw.iter().enumerate() {
        assert!((w.true_weights[i] - r / total).abs() < 1e-12, "w*[{i}]");
    }
    assert!((w.true_weights.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    for s in 0..256 {
        let want = w.true_weights[(s / 16 / 2) * 8 + (s % 16) / 2];
        for a in 0..4 {
            assert_eq!(m.rewards()[m.row(s, a)], want);
        }
    }
}

/// Seeded reproducibility: the same seed gives identical weights, different seeds different
/// ones (64 continuous draws colliding has probability 0).
#[test]
fn macro_gridworld_reproducible_by_seed() {
    let a = MacroGridworld::new().seed(5).build().unwrap();
    let b = MacroGridworld::new().seed(5).build().unwrap();
    let c = MacroGridworld::new().seed(6).build().unwrap();
    assert_eq!(a.true_weights, b.true_weights);
    assert_eq!(a.mdp.rewards(), b.mdp.rewards());
    assert_ne!(a.true_weights, c.true_weights);
}

// ---------------------------------------------------------------------------------------------
// docs/environments.md §2 Levine gridworld and objectworld.

/// Threshold features (n = 32): 2(n − 1) = 62 features, `[x + 1 ≤ j]` then `[y + 1 ≤ j]`,
/// j = 1..31. At (0, 0) all 62 are 1; at (31, 31) all are 0; at (4, 0): x-feature j − 1 is
/// `[5 ≤ j]`, so indices 0..=3 are 0 and 4..=30 are 1, and all 31 y-features are 1.
/// Macro rewards are recomputed from the seed: 100·u_i^8 for the 64 macro-cells of side 4, the
/// same in all 16 cells of a block and all 5 actions. The "true" features are 64 one-hot.
#[test]
fn levine_gridworld_features_and_rewards() {
    let w = LevineGridworld::new().seed(2).build().unwrap();
    let m = &w.mdp;
    assert_eq!((m.n_states(), m.n_rows(), m.discount()), (1024, 5120, 0.9));
    let f = m.features().unwrap();
    assert_eq!(f.dim(), 62);
    assert!(f.row(0).iter().all(|&v| v == 1.0));
    assert!(f.row(1023).iter().all(|&v| v == 0.0));
    let r = f.row(4); // (4, 0)
    for j in 0..31 {
        assert_eq!(r[j], if j >= 4 { 1.0 } else { 0.0 }, "x-feature {j}");
        assert_eq!(r[31 + j], 1.0, "y-feature {j}");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let macros: Vec<f64> = (0..64)
        .map(|_| rng.random::<f64>().powi(8) * 100.0)
        .collect();
    for s in 0..1024 {
        let (x, y) = (s % 32, s / 32);
        let want = macros[(y / 4) * 8 + x / 4];
        for a in 0..5 {
            assert!((m.rewards()[m.row(s, a)] - want).abs() < 1e-12);
        }
    }
    assert_eq!(w.macro_features.dim(), 64);
    assert_one_hot(w.macro_features.row(4 * 32 + 9), 8 + 2);
    let t = LevineGridworld::new()
        .features(LevineFeatures::MacroCells)
        .build()
        .unwrap();
    assert_eq!(t.mdp.features().unwrap().dim(), 64);
}

/// The objectworld reward rule on a hand-placed 8 × 8 configuration: A at (2, 2) with outer 0 /
/// inner 0, B at (5, 2) with outer 1 / inner 1. By hand (d0 = distance to A, d1 = to B):
/// * (2,2): d0 = 0 < 3, d1 = 3 ≮ 2 → −10;   (3,2): d0 = 1, d1 = 2 ≮ 2 → −10;
/// * (4,2): d0 = 2, d1 = 1 → +5;            (4,3): d0 = √5 ≈ 2.24, d1 = √2 ≈ 1.41 → +5;
/// * (5,2): d0 = 3 ≮ 3 → 0;                 (0,0): d0 = √8 ≈ 2.83, d1 = √29 → −10;
/// * (7,7): d0 = √50 → 0.
///
/// Discrete features: (n − 1)(C1 + C2) = 7·4 = 28, colour-major; at (4,2) colour 0 (d = 2):
/// `[2 < d]`, d = 1..7 → 0,0,1,1,1,1,1; inner colour 1 (colour index 3, d = 1) → 0,1,1,1,1,1,1.
/// Continuous at (4,3): [√5, √2, √5, √2].
#[test]
fn objectworld_reward_rule_on_hand_placed_objects() {
    let objects = vec![
        Object {
            x: 2,
            y: 2,
            outer: 0,
            inner: 0,
        },
        Object {
            x: 5,
            y: 2,
            outer: 1,
            inner: 1,
        },
    ];
    let ow = Objectworld::new().size(8);
    let w = ow.build_with_objects(objects.clone()).unwrap();
    let m = &w.mdp;
    let s = |x: usize, y: usize| y * 8 + x;
    for &((x, y), want) in &[
        ((2, 2), -10.0),
        ((3, 2), -10.0),
        ((4, 2), 5.0),
        ((4, 3), 5.0),
        ((5, 2), 0.0),
        ((0, 0), -10.0),
        ((7, 7), 0.0),
    ] {
        for a in 0..5 {
            assert_eq!(m.rewards()[m.row(s(x, y), a)], want, "cell ({x}, {y})");
        }
    }
    let f = m.features().unwrap();
    assert_eq!(f.dim(), 28);
    let r = f.row(s(4, 2));
    assert_eq!(&r[0..7], &[0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
    assert_eq!(&r[21..28], &[0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
    let c = ow
        .features(ObjectFeatures::Continuous)
        .build_with_objects(objects)
        .unwrap();
    let fc = c.mdp.features().unwrap();
    assert_eq!(fc.dim(), 4);
    let (r5, r2) = (5f64.sqrt(), 2f64.sqrt());
    for (got, want) in fc.row(s(4, 3)).iter().zip([r5, r2, r5, r2]) {
        assert!((got - want).abs() < TOL);
    }
}

/// A colour without objects has d_c = n√2 (docs/environments.md §2): with only an outer-0 object on an
/// 8 × 8 grid, outer colour 1 is at 8√2 everywhere, so no `[d < d']` feature (d' ≤ 7) of that
/// colour is set, and the +5 case never occurs.
#[test]
fn objectworld_missing_colour_is_far() {
    let w = Objectworld::new()
        .size(8)
        .build_with_objects(vec![Object {
            x: 0,
            y: 0,
            outer: 0,
            inner: 1,
        }])
        .unwrap();
    for s in 0..64 {
        assert!((w.distance(s, 1) - 8.0 * 2f64.sqrt()).abs() < TOL);
        assert!(w.mdp.features().unwrap().row(s)[7..14]
            .iter()
            .all(|&v| v == 0.0));
        assert_ne!(w.state_rewards[s], 5.0);
    }
    assert_eq!(w.state_rewards[0], -10.0);
}

/// Seeded placement (n = 32, q = 0.05, C1 = C2 = 2) matches an independent re-implementation of
/// the documented scan (one round: every empty cell in index order draws `random::<f64>()`; on
/// `< q` the outer colour is `random_range(0..2)`, then the inner `random_range(0..2)`), and
/// every state's reward follows the rule with distances recomputed here. The count is within
/// 5σ of its mean q·n² = 51.2 (σ = √(1024·0.05·0.95) ≈ 7.0): in [16, 87]. Same seed → same
/// objects; another seed → different objects.
#[test]
fn objectworld_placement_and_rule_on_generated_worlds() {
    let ow = Objectworld::new().seed(9);
    let w = ow.build().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut mine = Vec::new();
    for s in 0..1024 {
        if rng.random::<f64>() < 0.05 {
            let outer = rng.random_range(0..2usize);
            let inner = rng.random_range(0..2usize);
            mine.push((s % 32, s / 32, outer, inner));
        }
    }
    let got: Vec<_> = w
        .objects
        .iter()
        .map(|o| (o.x, o.y, o.outer, o.inner))
        .collect();
    assert_eq!(got, mine);
    assert!((16..=87).contains(&got.len()), "{} objects", got.len());
    for s in 0..1024 {
        let (x, y) = ((s % 32) as f64, (s / 32) as f64);
        let near = |c: usize| {
            mine.iter()
                .filter(|o| o.2 == c)
                .map(|o| ((o.0 as f64 - x).powi(2) + (o.1 as f64 - y).powi(2)).sqrt())
                .fold(32.0 * 2f64.sqrt(), f64::min)
        };
        let (d0, d1) = (near(0), near(1));
        let want = if d0 < 3.0 && d1 < 2.0 {
            5.0
        } else if d0 < 3.0 {
            -10.0
        } else {
            0.0
        };
        assert_eq!(w.state_rewards[s], want, "state {s}");
        assert_eq!(w.mdp.rewards()[w.mdp.row(s, 0)], want);
    }
    assert_eq!(ow.build().unwrap().objects, w.objects);
    assert_ne!(
        Objectworld::new().seed(10).build().unwrap().objects,
        w.objects
    );
    assert_eq!(w.mdp.features().unwrap().dim(), 31 * 4);
}

// ---------------------------------------------------------------------------------------------
// docs/environments.md §3 Slippery gridworld.

/// Slippery gridworld (n = 16): reward 1 only at (15, 15) = 255, all initial mass on 0, γ = 0.9,
/// `finite_horizon` sets 3n = 48, one-hot features (k = 256).
#[test]
fn slippery_rewards_initial_and_horizon() {
    let m = SlipperyGridworld::new(16).finite_horizon().build().unwrap();
    assert_eq!((m.horizon(), m.discount()), (Some(48), 0.9));
    for s in 0..256 {
        for a in 0..4 {
            assert_eq!(m.rewards()[m.row(s, a)], if s == 255 { 1.0 } else { 0.0 });
        }
        assert_eq!(m.initial()[s], if s == 0 { 1.0 } else { 0.0 });
    }
    let f = m.features().unwrap();
    assert_eq!(f.dim(), 256);
    assert_one_hot(f.row(37), 37);
}

/// n = 128 (16 384 states) builds directly in CSR form. Entry count by hand, for 0 < w < 1:
/// an interior cell has 4 distinct successors (no mass stays), an edge cell 3 neighbours + itself
/// = 4, a corner 2 neighbours + itself = 3; so nnz = 4·(4(n² − 4) + 3·4) = 16n² − 16 = 262 128.
/// One-hot features (16 384² entries) are refused with an error naming `features`.
#[test]
fn slippery_128_builds_csr_direct() {
    let m = SlipperyGridworld::new(128)
        .features(SlipperyFeatures::None)
        .build()
        .unwrap();
    assert_eq!((m.n_states(), m.n_rows()), (16_384, 65_536));
    assert_eq!(m.nnz(), 16 * 128 * 128 - 16);
    assert_stochastic(&m);
    assert_eq!(setting(SlipperyGridworld::new(128).build()), "features");
    let c = SlipperyGridworld::new(4)
        .features(SlipperyFeatures::Coordinates)
        .build()
        .unwrap();
    // (1, 2) = state 9: one-hot x at 1, one-hot y at 4 + 2.
    assert_eq!(
        c.features().unwrap().row(9),
        &[0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    );
}

// ---------------------------------------------------------------------------------------------
// docs/environments.md §7 Diagnostic MDPs.

/// Finite-horizon optimal value `V_0` by plain backward induction (independent of the library's
/// planners): `V_T = 0`, `V_t(s) = max_a [r(s,a) + γ Σ P V_{t+1}]`.
fn optimal_finite(mdp: &Mdp) -> Vec<f64> {
    let t = mdp.horizon().unwrap();
    let mut v = vec![0.0; mdp.n_states()];
    for _ in 0..t {
        v = (0..mdp.n_states())
            .map(|s| {
                mdp.rows_of(s)
                    .map(|row| {
                        let (ns, ps) = mdp.successors(row);
                        mdp.rewards()[row]
                            + mdp.discount()
                                * ns.iter()
                                    .zip(ps)
                                    .map(|(&j, &q)| q * v[j as usize])
                                    .sum::<f64>()
                    })
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
    }
    v
}

/// RiskyPath (seals): 0 →a0 1 →a0 2, 0 →a1 {2, 3} ½/½, 1 →a1 1, 2 and 3 absorbing;
/// R = [0, 0, 1, −100], horizon 5, start 0. By hand (γ = 1, reward of the state a step starts
/// in): safe path 0, 1, 2, 2, 2 earns 3; risky earns ½·4 − ½·400 = −198; so V*(0) = 3.
#[test]
fn risky_path_dynamics_and_value() {
    let m = RiskyPath::new().build().unwrap();
    assert_stochastic(&m);
    assert_eq!(p(&m, 0, 0, 1), 1.0);
    assert_eq!((p(&m, 0, 1, 2), p(&m, 0, 1, 3)), (0.5, 0.5));
    assert_eq!((p(&m, 1, 0, 2), p(&m, 1, 1, 1)), (1.0, 1.0));
    for a in 0..2 {
        assert_eq!((p(&m, 2, a, 2), p(&m, 3, a, 3)), (1.0, 1.0));
    }
    assert_eq!(m.horizon(), Some(5));
    assert_eq!(m.initial(), &[1.0, 0.0, 0.0, 0.0]);
    assert_eq!(m.rewards()[m.row(3, 0)], -100.0);
    assert!((optimal_finite(&m)[0] - 3.0).abs() < TOL);
}

/// EarlyTerm± (seals): 0 → 1 (both actions), 1 →a0 0, 1 →a1 2 (terminal, absorbing),
/// horizon 10. By hand with the default termination convention (reward 0 after entering 2):
/// EarlyTerm+ alternates 0 ↔ 1 for 10 steps → V*(0) = 10; EarlyTerm− ends at once
/// (0, 1, then 2) → V*(0) = −1 − 1 = −2. Without termination (`Continue`) state 2 also pays +1,
/// so every policy of EarlyTerm+ earns 10.
#[test]
fn early_term_dynamics_and_values() {
    let pos = EarlyTerm::positive().build().unwrap();
    let neg = EarlyTerm::negative().build().unwrap();
    for m in [&pos, &neg] {
        assert_eq!((p(m, 0, 0, 1), p(m, 0, 1, 1)), (1.0, 1.0));
        assert_eq!((p(m, 1, 0, 0), p(m, 1, 1, 2)), (1.0, 1.0));
        assert_eq!((p(m, 2, 0, 2), p(m, 2, 1, 2)), (1.0, 1.0));
        assert_eq!(m.horizon(), Some(10));
    }
    assert_eq!(pos.rewards()[pos.row(1, 0)], 1.0);
    assert_eq!(neg.rewards()[neg.row(0, 1)], -1.0);
    assert!((optimal_finite(&pos)[0] - 10.0).abs() < TOL);
    assert!((optimal_finite(&neg)[0] + 2.0).abs() < TOL);
    let cont = EarlyTerm::positive()
        .termination(TerminalState::Continue)
        .build()
        .unwrap();
    assert_eq!(cont.rewards()[cont.row(2, 0)], 1.0);
}

/// InitShift (seals): non-leaf s →a 2s + 1 + a, leaves 3..6 absorbing, leaf rewards
/// [1, −1, −1, 2], horizon 3. By hand: the expert from 0 goes 0 → 2 → 6 and collects 2 once
/// (steps at 0, 2, 6) → V*(0) = 2; from the learner's start 1 the best leaf is 3, entered after
/// one step and then occupied for the remaining step (steps at 1, 3, 3) → V*(1) = 1 + 1 = 2.
#[test]
fn init_shift_tree_and_starts() {
    let e = InitShift::expert().build().unwrap();
    let l = InitShift::learner().build().unwrap();
    for s in 0..3 {
        for a in 0..2 {
            assert_eq!(p(&e, s, a, 2 * s + 1 + a), 1.0);
        }
    }
    for s in 3..7 {
        assert_eq!(p(&e, s, 1, s), 1.0);
    }
    assert_eq!(e.initial()[0], 1.0);
    assert_eq!(l.initial()[1], 1.0);
    let v = optimal_finite(&e);
    assert!((v[0] - 2.0).abs() < TOL && (v[1] - 2.0).abs() < TOL);
    assert_eq!(e.rewards()[e.row(6, 0)], 2.0);
}

/// Branching(B = 2, L = 10) (seals): 21 states; from an even state below 20 action a goes to
/// s + a + 1, so action 1 stays on the path (s + 2) and action 0 enters the dead end s + 1
/// (absorbing); 20 is absorbing with reward 1; horizon 11. By hand: only the all-action-1 path
/// reaches 20 (at step 10) and collects 1 → V*(0) = 1; V*(1) = 0.
#[test]
fn branching_path_and_dead_ends() {
    let m = Branching::new().build().unwrap();
    assert_eq!(
        (m.n_states(), m.uniform_actions(), m.horizon()),
        (21, Some(2), Some(11))
    );
    assert_eq!((p(&m, 0, 1, 2), p(&m, 0, 0, 1)), (1.0, 1.0));
    assert_eq!((p(&m, 1, 0, 1), p(&m, 1, 1, 1)), (1.0, 1.0));
    assert_eq!((p(&m, 18, 1, 20), p(&m, 20, 1, 20)), (1.0, 1.0));
    let v = optimal_finite(&m);
    assert!((v[0] - 1.0).abs() < TOL && v[1].abs() < TOL);
}

/// CliffWorld (seals layout, W = 7, H = 4, f = 0.3): row y = 0 holds S = 0, cliff 1..=5 and
/// G = 6. By hand: R(0) = −1, R(3) = −10, R(6) = +10, R(7) = −1. Action 3 = (+1, +1) from
/// (3, 2) = 17: (4, 3) = 25 w.p. 0.7, wind one row up to (4, 2) = 18 w.p. 0.3. Action 1 =
/// (+1, −1) from (3, 1) = 10: target (4, 0) = 4 and wind (4, −1) clamped to (4, 0): 1 in total.
/// Action 0 = (−1, −1) from the corner 0: everything clamps to 0. Xy features at (3, 2):
/// (3/6, 2/3).
#[test]
fn cliff_world_layout_and_wind() {
    let m = CliffWorld::new().build().unwrap();
    assert_eq!((m.n_states(), m.horizon()), (28, Some(9)));
    assert_stochastic(&m);
    for &(s, r) in &[(0, -1.0), (3, -10.0), (6, 10.0), (7, -1.0)] {
        assert_eq!(m.rewards()[m.row(s, 0)], r, "state {s}");
    }
    assert!((p(&m, 17, 3, 25) - 0.7).abs() < TOL && (p(&m, 17, 3, 18) - 0.3).abs() < TOL);
    assert!((p(&m, 10, 1, 4) - 1.0).abs() < TOL);
    assert!((p(&m, 0, 0, 0) - 1.0).abs() < TOL);
    assert_eq!(m.initial()[0], 1.0);
    let xy = CliffWorld::new()
        .features(CliffFeatures::Xy)
        .build()
        .unwrap();
    let r = xy.features().unwrap().row(17);
    assert!((r[0] - 0.5).abs() < TOL && (r[1] - 2.0 / 3.0).abs() < TOL);
}

// ---------------------------------------------------------------------------------------------
// docs/environments.md §5 Navigation.

/// Generated mazes (several seeds, sizes and opening rates) are connected: a BFS over open walls
/// written here reaches every cell. A perfect maze (no extra openings) is a spanning tree of the
/// n² cells, so it has exactly n² − 1 passages; extra openings only add passages.
#[test]
fn mazes_are_connected() {
    for seed in 0..6 {
        for &(n, q) in &[(2, 0.0), (5, 0.0), (8, 0.0), (8, 0.3), (13, 0.1)] {
            let (maze, _) = Navigation::new()
                .size(n)
                .extra_openings(q)
                .seed(seed)
                .maze()
                .unwrap();
            let mut seen = vec![false; n * n];
            let mut queue = VecDeque::from([0usize]);
            seen[0] = true;
            while let Some(c) = queue.pop_front() {
                for d in 0..4 {
                    if maze.is_open(c, d) {
                        let t = maze.neighbour(c, d).unwrap();
                        if !seen[t] {
                            seen[t] = true;
                            queue.push_back(t);
                        }
                    }
                }
            }
            assert!(seen.iter().all(|&b| b), "seed {seed}, n {n}");
            if q == 0.0 {
                assert_eq!(maze.passages(), n * n - 1);
            } else {
                assert!(maze.passages() >= n * n - 1);
            }
        }
    }
}

/// The BFS expert on generated tasks: following `expert` through the model's own transition
/// rows reaches the goal cell in exactly `distance[s]` steps from every state; `distance`
/// satisfies the shortest-path equations `d = 0` at the goal and `d(s) = 1 + min_a d(s')`
/// elsewhere (which characterise shortest-path lengths); and the expert takes the lowest
/// minimising action. Cost is 1 off the goal and 0 on it, rewards are −cost, the goal is
/// absorbing, and the initial distribution is uniform 1/(4n² − 4) off the goal.
#[test]
fn bfs_expert_reaches_goal_in_shortest_steps() {
    for seed in 0..4 {
        let task = Navigation::new()
            .size(7)
            .extra_openings(if seed % 2 == 0 { 0.0 } else { 0.2 })
            .seed(seed)
            .build()
            .unwrap();
        let m = &task.mdp;
        let n = m.n_states();
        assert_eq!(n, 4 * 49);
        assert_stochastic(m);
        let next = |s: usize, a: usize| {
            let (ns, ps) = m.successors(m.row(s, a));
            assert_eq!((ns.len(), ps[0]), (1, 1.0), "deterministic");
            ns[0] as usize
        };
        for s in 0..n {
            let at_goal = s / 4 == task.goal;
            for a in 0..4 {
                let c = if at_goal { 0.0 } else { 1.0 };
                assert_eq!(task.cost[m.row(s, a)], c);
                assert_eq!(m.rewards()[m.row(s, a)], -c);
                if at_goal {
                    assert_eq!(next(s, a), s);
                }
            }
            let rho = if at_goal { 0.0 } else { 1.0 / (n - 4) as f64 };
            assert!((m.initial()[s] - rho).abs() < TOL);
            if at_goal {
                assert_eq!(task.distance[s], 0);
                continue;
            }
            let best = (0..4).map(|a| task.distance[next(s, a)]).min().unwrap();
            assert_eq!(task.distance[s], best + 1, "state {s}");
            let lowest = (0..4).find(|&a| task.distance[next(s, a)] == best).unwrap();
            assert_eq!(task.expert[s] as usize, lowest);
            let (mut t, mut steps) = (s, 0);
            while t / 4 != task.goal {
                t = next(t, task.expert[t] as usize);
                steps += 1;
                assert!(steps <= n, "expert loops");
            }
            assert_eq!(steps, task.distance[s]);
        }
        task.expert_policy().unwrap();
    }
}

/// The cost convention makes the model's finite-horizon value the (cut) trajectory length:
/// with reward −1 per step off the goal, 0 on it, γ = 1 and horizon T, the optimal value is
/// `V*_0(s) = −min(d(s), T)` (each step before arrival costs 1, the goal is absorbing and free),
/// and at T = 1000 ≫ d the step-0 optimal action (ties → lowest index) is the lowest action that
/// decreases d, i.e. the BFS expert. Checked with the library's backward induction, at T = 1000
/// and at T = 3 (where the cut binds).
#[test]
fn navigation_value_is_minus_cut_trajectory_length() {
    use apprentice::plan::finite_horizon::BackwardInduction;
    let task = Navigation::new().size(6).seed(12).build().unwrap();
    let sol = BackwardInduction::default().solve(&task.mdp).unwrap();
    for s in 0..task.mdp.n_states() {
        assert!((sol.values[0][s] + task.distance[s] as f64).abs() < 1e-9);
        assert_eq!(sol.actions[0][s], task.expert[s], "state {s}");
    }
    let short = BackwardInduction::default()
        .with_horizon(3)
        .solve(&task.mdp)
        .unwrap();
    for s in 0..task.mdp.n_states() {
        assert!((short.values[0][s] + task.distance[s].min(3) as f64).abs() < 1e-9);
    }
}

/// Hand-derived distances in an open 3 × 3 room with the goal at the centre (1, 1) = cell 4;
/// headings 0 = +x, 1 = +y, 2 = −x, 3 = −y. From cell (0, 1) = 3: facing +x the goal is one
/// FORWARD away (d = 1, expert FORWARD); facing −x it is one BACKWARD away (d = 1, expert
/// BACKWARD); facing +y two actions are needed (turn to ±x, then move), and the lowest such
/// action is TURN_LEFT (to −x, then BACKWARD): d = 2, expert TURN_LEFT. From the corner (0, 0)
/// facing +x: forward to (1, 0), turn, move → d = 3.
#[test]
fn navigation_hand_derived_distances() {
    let nav = Navigation::new().size(3);
    let task = nav.task(Maze::open_plan(3).unwrap(), 4).unwrap();
    let st = |c: usize, h: usize| 4 * c + h;
    assert_eq!(
        (task.distance[st(3, 0)], task.expert[st(3, 0)] as usize),
        (1, FORWARD)
    );
    assert_eq!(
        (task.distance[st(3, 2)], task.expert[st(3, 2)] as usize),
        (1, BACKWARD)
    );
    assert_eq!(
        (task.distance[st(3, 1)], task.expert[st(3, 1)] as usize),
        (2, TURN_LEFT)
    );
    assert_eq!(task.distance[st(0, 0)], 3);
    assert_eq!(task.next_state(st(3, 1), FORWARD), st(6, 1));
}

/// A wall blocks: in a 2 × 2 maze with only the walls 0–1 (+x) and 1–3 (+y) open, cell 2 cannot
/// reach the goal 3, an error naming `maze`. Opening 0–2 connects it; then from cell 0 facing +x
/// the path is FORWARD to 1, turn, move to 3: d = 3, and a FORWARD from cell 2 facing +x hits
/// the closed wall 2–3 and leaves the state unchanged.
#[test]
fn navigation_walls_block_and_disconnection_is_an_error() {
    let nav = Navigation::new().size(2);
    let mut maze = Maze::closed(2).unwrap();
    maze.open_wall(0, 0).unwrap();
    maze.open_wall(1, 1).unwrap();
    assert_eq!(setting(nav.task(maze.clone(), 3)), "maze");
    maze.open_wall(0, 1).unwrap();
    let task = nav.task(maze, 3).unwrap();
    assert_eq!(task.distance[0], 3);
    assert_eq!(task.next_state(4 * 2, FORWARD), 4 * 2);
}

/// Same seed → same maze and goal; another seed → a different maze (an 8 × 8 grid has about
/// 10^25 spanning trees, so a collision is impossible in practice).
#[test]
fn navigation_reproducible_by_seed() {
    let a = Navigation::new().seed(3).maze().unwrap();
    let b = Navigation::new().seed(3).maze().unwrap();
    let c = Navigation::new().seed(4).maze().unwrap();
    assert_eq!(a, b);
    assert_ne!(a.0, c.0);
}

// ---------------------------------------------------------------------------------------------
// Invalid parameters.

/// Bad parameters are typed `Error::Setting`s naming the parameter, never panics: size 0,
/// probabilities outside [0, 1] or NaN, a macro size not dividing n, γ = 1 without a horizon,
/// horizon 0, too few colours, objects off the grid or sharing a cell, degenerate CliffWorld,
/// Branching and InitShift parameters, a goal off the maze, opening a border wall.
#[test]
fn invalid_parameters_are_typed_errors() {
    assert_eq!(setting(MacroGridworld::new().size(0).build()), "size");
    assert_eq!(setting(MacroGridworld::new().block(3).build()), "block");
    assert_eq!(setting(MacroGridworld::new().block(0).build()), "block");
    assert_eq!(setting(MacroGridworld::new().fail(1.5).build()), "fail");
    assert_eq!(
        setting(MacroGridworld::new().fail(f64::NAN).build()),
        "fail"
    );
    assert_eq!(
        setting(MacroGridworld::new().discount(1.0).horizon(None).build()),
        "discount"
    );
    assert_eq!(
        setting(MacroGridworld::new().horizon(Some(0)).build()),
        "horizon"
    );
    assert_eq!(
        setting(LevineGridworld::new().determinism(-0.1).build()),
        "determinism"
    );
    assert_eq!(setting(LevineGridworld::new().size(1).build()), "size");
    assert_eq!(setting(LevineGridworld::new().block(5).build()), "block");
    assert_eq!(
        setting(Objectworld::new().placement(2.0).build()),
        "placement"
    );
    assert_eq!(
        setting(Objectworld::new().colours(1, 2).build()),
        "outer_colours"
    );
    assert_eq!(
        setting(Objectworld::new().colours(2, 0).build()),
        "inner_colours"
    );
    let o = |x, y, outer| Object {
        x,
        y,
        outer,
        inner: 0,
    };
    let ow = Objectworld::new().size(4);
    assert_eq!(setting(ow.build_with_objects(vec![o(4, 0, 0)])), "objects");
    assert_eq!(setting(ow.build_with_objects(vec![o(1, 1, 2)])), "objects");
    assert_eq!(
        setting(ow.build_with_objects(vec![o(1, 1, 0), o(1, 1, 1)])),
        "objects"
    );
    assert_eq!(setting(SlipperyGridworld::new(0).build()), "size");
    assert_eq!(setting(SlipperyGridworld::new(4).slip(1.1).build()), "slip");
    assert_eq!(
        setting(Grid::square(3).unwrap().csr(Noise::Determinism { p: 2.0 })),
        "determinism"
    );
    assert_eq!(setting(Grid::new(0, 3)), "width");
    assert_eq!(setting(CliffWorld::new().size(2, 4).build()), "width");
    assert_eq!(setting(CliffWorld::new().size(5, 1).build()), "height");
    assert_eq!(setting(CliffWorld::new().fail(-1.0).build()), "fail");
    assert_eq!(setting(Branching::new().shape(0, 3).build()), "branching");
    assert_eq!(setting(Branching::new().shape(2, 0).build()), "length");
    let mut bad_start = InitShift::expert();
    bad_start.start = 7;
    assert_eq!(setting(bad_start.build()), "start");
    assert_eq!(setting(Navigation::new().size(1).build()), "size");
    assert_eq!(
        setting(Navigation::new().size(8).goal(8, 0).build()),
        "goal"
    );
    assert_eq!(
        setting(Navigation::new().extra_openings(2.0).build()),
        "extra_openings"
    );
    assert_eq!(setting(Maze::closed(3).unwrap().open_wall(2, 0)), "wall");
}

/// The observation maps of the imitation families (docs/theory.md §2, docs/environments.md §6),
/// which `apprentice env` writes as the model's `observations`: the identity for IL1–IL3′ and
/// FlipChain; IL4 Oscillator's two states share observation 0; IL5 AliasedCliffEdge's A and B
/// share observation 0 and the crashed X is observation 1. Every map is one the imitation
/// problem accepts (shared observations have equal action counts). IL5 at its worked example
/// (T = 20, p = 0.05, c_A = 0.1), from its definition: the start and every draw is
/// {A: 0.95, B: 0.05}; from B action 0 crashes into X; C(A, 1) = 0.1 is the model's reward
/// −0.1; the closed forms J(1) = T − (1 − 0.95^T)/0.05 and J(0) = T·0.95·0.1 = 1.9.
#[test]
fn imitation_families_observation_maps() {
    use apprentice::envs::imitation::{
        absorbing_cliff, aliased_cliff_edge, flip_chain, oscillator, recovery_chain, start_cliff,
        uniform_cliff,
    };
    use apprentice::imitate::ImitationProblem;
    let identity = [
        start_cliff(10, 1e-4).unwrap().family,
        uniform_cliff(10, 1e-4).unwrap().family,
        recovery_chain(10, 1e-4).unwrap().family,
        absorbing_cliff(10, 1e-4).unwrap().family,
        flip_chain(10, 1e-4).unwrap().family,
    ];
    for f in &identity {
        let n = f.mdp.n_states();
        assert_eq!(
            f.observation,
            (0..n as u32).collect::<Vec<_>>(),
            "{}",
            f.name
        );
        assert_eq!(f.n_observations, n);
    }
    let il4 = oscillator(20).unwrap().family;
    assert_eq!(
        (il4.observation.clone(), il4.n_observations),
        (vec![0, 0], 1)
    );
    let il5 = aliased_cliff_edge(20, 0.05, 0.1).unwrap();
    let f = &il5.family;
    assert_eq!(
        (f.observation.clone(), f.n_observations),
        (vec![0, 0, 1], 2)
    );
    assert_eq!(f.mdp.initial(), &[0.95, 0.05, 0.0]);
    for (s, a) in [(0, 0), (0, 1), (1, 1)] {
        assert_eq!((p(&f.mdp, s, a, 0), p(&f.mdp, s, a, 1)), (0.95, 0.05));
    }
    assert_eq!(p(&f.mdp, 1, 0, 2), 1.0);
    assert_eq!(f.mdp.rewards()[f.mdp.row(0, 1)], -0.1);
    assert_eq!(f.mdp.horizon(), Some(20));
    let j1 = 20.0 - (1.0 - 0.95f64.powi(20)) / 0.05;
    assert!((il5.dagger_cost - j1).abs() < 1e-12 && (j1 - 7.1697).abs() < 5e-5);
    assert!((il5.aggrevate_cost - 1.9).abs() < 1e-12);
    for fam in identity.iter().chain([&il4, f]) {
        ImitationProblem::new(&fam.mdp, None)
            .unwrap()
            .with_observation_map(fam.observation.clone())
            .unwrap();
    }
}
