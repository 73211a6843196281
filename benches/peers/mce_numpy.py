"""Exact finite-horizon maximum-causal-entropy IRL gradient in sparse NumPy/SciPy (written for
this benchmark as the "clean sparse NumPy" baseline), and the EVD evaluation used for every peer.

Model: horizon T, undiscounted, state reward r_theta(s) = theta[s] (one-hot state features).
Backward soft Bellman pass, t = T-1 .. 0, with V_T = 0:
    Q_t(s, a) = theta[s] + sum_s' P(s' | s, a) V_{t+1}(s'),   V_t = logsumexp_a Q_t,
    pi_t(a | s) = exp(Q_t(s, a) - V_t(s)).
Forward pass: d_0 = initial, d_{t+1}(s') = sum_{s,a} d_t(s) pi_t(a | s) P(s' | s, a);
    mu = sum_{t<T} d_t.
Dual (log-likelihood of the demonstrations): L(theta) = theta . f - initial . V_0, gradient
f - mu, where f = mean over trajectories of the state counts of s_0 .. s_{T-1}.
"""

import time

import numpy as np
import scipy.optimize


class MceGradient:
    """Precomputes P and P^T (CSR) once; `gradient(theta)` does one backward and one forward pass."""

    def __init__(self, mdp, horizon, demos):
        self.mdp, self.T = mdp, horizon
        self.P = mdp.P.tocsr()
        self.PT = mdp.P.T.tocsr()
        f = np.zeros(mdp.S)
        for states, _ in demos:
            np.add.at(f, states[:horizon], 1.0)
        self.f = f / len(demos)

    def gradient(self, theta):
        """Returns (L(theta), f - mu)."""
        S, A, T = self.mdp.S, self.mdp.A, self.T
        V = np.zeros(S)
        pis = np.empty((T, S, A))
        for t in range(T - 1, -1, -1):
            Q = (self.P @ V).reshape(S, A)
            Q += theta[:, None]
            m = Q.max(axis=1)
            np.subtract(Q, m[:, None], out=Q)
            np.exp(Q, out=Q)
            z = Q.sum(axis=1)
            Q /= z[:, None]
            pis[t] = Q
            V = m + np.log(z)
        d = self.mdp.initial.copy()
        mu = np.zeros(S)
        for t in range(T):
            mu += d
            d = self.PT @ (pis[t] * d[:, None]).ravel()
        return theta @ self.f - self.mdp.initial @ V, self.f - mu

    def fit(self, gtol=1e-4, bound=30.0, budget=float("inf")):
        """L-BFGS-B on -L from theta = 0 until max |projected gradient| <= gtol or the time
        budget runs out. With one-hot features the unregularised maximiser is at infinity
        (states the demonstrations never visit drive theta to -inf, states they over-visit to
        +inf), so theta is boxed in [-bound, bound]; the reported norm is that of f - mu."""
        calls, start = [0], time.perf_counter()

        def neg(theta):
            calls[0] += 1
            value, grad = self.gradient(theta)
            if not (np.isfinite(value) and np.all(np.isfinite(grad))):
                raise FloatingPointError("non-finite MCE objective")
            return -value, -grad

        def stop(_):
            if time.perf_counter() - start > budget:
                raise StopIteration

        res = scipy.optimize.minimize(
            neg, np.zeros(self.mdp.S), jac=True, method="L-BFGS-B", callback=stop,
            bounds=[(-bound, bound)] * self.mdp.S,
            options={"gtol": gtol, "ftol": 1e-15, "maxiter": 100_000, "maxcor": 20},
        )
        grad = self.gradient(res.x)[1]
        return res.x, res.nit, calls[0], float(np.linalg.norm(grad)), bool(res.success)


def finite_difference_check(g, samples=5, h=1e-5, seed=0):
    """Largest relative error of `gradient` against central differences of the dual L at a
    random theta, over a few random coordinates (a check that runs before every timing)."""
    rng = np.random.default_rng(seed)
    theta = rng.normal(scale=0.5, size=g.mdp.S)
    grad = g.gradient(theta)[1]
    worst = 0.0
    for i in rng.choice(g.mdp.S, size=samples, replace=False):
        e = np.zeros(g.mdp.S)
        e[i] = h
        fd = (g.gradient(theta + e)[0] - g.gradient(theta - e)[0]) / (2 * h)
        worst = max(worst, abs(fd - grad[i]) / max(1e-3, abs(grad[i])))
    return worst


def backward_optimal(mdp, row_rewards, T):
    """Finite-horizon (undiscounted) optimal values V_0 and greedy policies pi_t (ties -> lowest)."""
    S, A = mdp.S, mdp.A
    V = np.zeros(S)
    policy = np.empty((T, S), dtype=np.int64)
    for t in range(T - 1, -1, -1):
        Q = (row_rewards + mdp.P @ V).reshape(S, A)
        policy[t] = Q.argmax(axis=1)
        V = Q[np.arange(S), policy[t]]
    return V, policy


def evaluate(mdp, row_rewards, policy):
    """V_0 of a non-stationary deterministic policy (T, S) under per-row rewards."""
    S, A = mdp.S, mdp.A
    V = np.zeros(S)
    for t in range(policy.shape[0] - 1, -1, -1):
        Q = (row_rewards + mdp.P @ V).reshape(S, A)
        V = Q[np.arange(S), policy[t]]
    return V


def evd(mdp, state_reward, T):
    """Expected value difference under the true reward, horizon T, start distribution `initial`:
    initial . (V*_true - V^pi_hat_true), pi_hat optimal for the learned state reward."""
    v_star, _ = backward_optimal(mdp, mdp.r, T)
    _, pi_hat = backward_optimal(mdp, np.repeat(np.asarray(state_reward, float), mdp.A), T)
    return float(mdp.initial @ (v_star - evaluate(mdp, mdp.r, pi_hat)))
