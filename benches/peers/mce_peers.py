"""MCE IRL on one slippery gridworld with one implementation; each yields JSON-line fields.

All three learn a state reward (one-hot state features) from the same demonstrations and are
scored by the same EVD (mce_numpy.evd: horizon T = 3n, undiscounted, from the file's start
distribution, i.e. state 0). Model building is excluded from every timing.
"""

import os
import time

import numpy as np

from common import best_time
from mce_numpy import MceGradient, evd, finite_difference_check

# Wall-clock budget for one fit (seconds); a fit still running then is reported unconverged.
FIT_BUDGET = float(os.environ.get("PEERS_FIT_BUDGET", "240"))


def numpy_sparse(mdp, demos, T):
    g = MceGradient(mdp, T, demos)
    fd_error = finite_difference_check(g)
    # Central differences with h = 1e-5: rounding of L (|L| <= T) contributes ~1e-16 T / h.
    if not fd_error < 1e-4:
        raise AssertionError(f"NumPy MCE gradient disagrees with finite differences: {fd_error}")
    theta0 = np.zeros(mdp.S)
    secs, _, reps = best_time(lambda: (g.gradient(theta0), None), budget=10, max_repeats=5)
    t = time.perf_counter()
    theta, nit, nfev, gnorm, ok = g.fit(budget=FIT_BUDGET)
    fit = time.perf_counter() - t
    yield {"gradient_seconds": secs, "gradient_repeats": reps, "fd_relative_error": fd_error,
           "fit_seconds": fit, "iterations": nit, "gradient_evaluations": nfev, "gradient_norm": gnorm,
           "converged": ok, "evd": evd(mdp, theta, T), "optimizer": "scipy L-BFGS-B, |theta| <= 30, gtol 1e-4"}


def imitation(mdp, demos, T):
    import torch as th
    from imitation.algorithms.mce_irl import MCEIRL
    from imitation.data import types
    from imitation.rewards.reward_nets import BasicRewardNet
    from seals.base_envs import TabularModelPOMDP

    th.set_num_threads(2)
    S, A = mdp.S, mdp.A
    env = TabularModelPOMDP(
        transition_matrix=mdp.dense_sas(),
        observation_matrix=np.eye(S, dtype=np.float32),
        reward_matrix=mdp.r.reshape(S, A)[:, 0].copy(),
        horizon=T,
        initial_state_dist=mdp.initial,
    )
    trajs = [types.Trajectory(obs=s[: T + 1], acts=a[:T], infos=None, terminal=True) for s, a in demos]

    def learner(**kw):
        net = BasicRewardNet(env.observation_space, env.action_space, hid_sizes=[],
                             use_action=False, use_next_state=False, use_done=False)
        return MCEIRL(trajs, env, net, rng=np.random.default_rng(0), log_interval=None, **kw), net

    # Per iteration: train() with the stopping tests disabled, divided by its iterations.
    k = 10 if S <= 256 else 3
    mce, _ = learner(linf_eps=0.0, grad_l2_eps=0.0)
    secs, _, reps = best_time(lambda: (mce.train(max_iter=k), None), budget=30)
    # Chunks of about 10 s, so that the budget is kept.
    chunk = max(1, min(50, int(10 * k / secs)))
    # To convergence with imitation's defaults (Adam, lr 1e-2, linf_eps 1e-3, grad_l2_eps 1e-4),
    # in chunks of iterations until converged or out of budget.
    mce, net = learner()
    obs = th.as_tensor(env.observation_matrix)
    iters, converged = 0, False
    t = time.perf_counter()
    while not converged and time.perf_counter() - t < FIT_BUDGET:
        visits = mce.train(max_iter=chunk)
        iters += chunk
        converged = np.max(np.abs(mce.demo_state_om - visits)) <= mce.linf_eps
    fit = time.perf_counter() - t
    with th.no_grad():
        reward = net(obs, None, None, None).numpy().ravel().astype(float)
    yield {"gradient_seconds": secs / k, "gradient_repeats": reps, "fit_seconds": fit,
           "iterations": iters, "converged": bool(converged),
           "linf_delta": float(np.max(np.abs(mce.demo_state_om - visits))),
           "evd": evd(mdp, reward, T), "optimizer": "Adam lr 1e-2 (imitation's default)"}


def irl_maxent(mdp, demos, T):
    # irl-maxent 0.1.0 still calls np.float, removed in NumPy 1.24; alias it to the builtin.
    np.float = float
    from irl_maxent import maxent, optimizer
    from irl_maxent.trajectory import Trajectory

    S, A = mdp.S, mdp.A
    p = np.ascontiguousarray(mdp.dense_sas().transpose(0, 2, 1))  # [from, to, action]
    features = np.eye(S)
    # irl-maxent's model: the goal is terminal (absorbing, its trajectories end there) and the
    # backward pass is discounted; we use the world's gamma = 0.9.
    terminal = list(np.flatnonzero(mdp.r.reshape(S, A)[:, 0] > 0))
    trajs = []
    for states, actions in demos:
        steps = [(int(states[i]), int(actions[i]), int(states[i + 1])) for i in range(len(actions))]
        end = next((i for i, (_, _, s2) in enumerate(steps) if s2 in terminal), len(steps) - 1)
        trajs.append(Trajectory(steps[: end + 1]))
    e_features = maxent.feature_expectation_from_trajectories(features, trajs)
    p_initial = maxent.initial_probabilities_from_trajectories(S, trajs)

    def gradient(theta):
        svf = maxent.compute_expected_causal_svf(p, p_initial, terminal, features @ theta, 0.9)
        return e_features - features.T @ svf

    theta1 = np.ones(S)
    secs, _, reps = best_time(lambda: (gradient(theta1), None), budget=30)
    rec = {"gradient_seconds": secs, "gradient_repeats": reps}
    if 10 * secs > FIT_BUDGET:
        yield {**rec, "fit_skipped": f"10 gradients exceed the {FIT_BUDGET:.0f} s fit budget"}
        return
    # Fit: irl_causal's loop (the package's example optimiser and initialiser), run here so
    # that the budget can stop it; stops as irl_causal does, when max |delta theta| < 1e-4.
    optim = optimizer.ExpSga(lr=optimizer.linear_decay(lr0=0.2))
    theta = optimizer.Constant(1.0)(S)
    optim.reset(theta)
    iters, delta = 0, np.inf
    t = time.perf_counter()
    while delta > 1e-4 and time.perf_counter() - t < FIT_BUDGET:
        old = theta.copy()
        grad = gradient(theta)
        optim.step(grad)
        delta = np.max(np.abs(theta - old))
        iters += 1
    fit = time.perf_counter() - t
    yield {**rec, "fit_seconds": fit, "iterations": iters, "converged": bool(delta <= 1e-4),
           "gradient_norm": float(np.linalg.norm(grad)), "evd": evd(mdp, features @ theta, T),
           "optimizer": "ExpSga, linear_decay(lr0=0.2) (the package's example)"}


IMPLS = {"numpy": numpy_sparse, "imitation": imitation, "irl-maxent": irl_maxent}
