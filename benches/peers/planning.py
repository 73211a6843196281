"""One planning run of one Python peer on one Garnet `.npz` file (run in a child process by
peers.py so that a time or memory limit can stop it).

Each peer gets the model in its own input format; building that input (and the peer's model
object) is timed separately as `setup_seconds` and excluded from `seconds`, which times the
solve call only. Every peer is asked for its own stopping rule at epsilon = 1e-8.
"""

import time

import numpy as np

EPS = 1e-8


def pymdptoolbox(mdp, method):
    import mdptoolbox.mdp

    P = np.empty(mdp.A, dtype=object)
    P[:] = mdp.per_action()
    R = mdp.r.reshape(mdp.S, mdp.A)
    # Two workarounds, both in setup. The value-iteration constructor estimates an iteration
    # bound by extracting every column of every P[a] (quadratic in S: hours at S = 1e5); we
    # replace that with a fixed cap. The sweeps and the span stopping rule are the toolbox's.
    mdptoolbox.mdp.ValueIteration._boundIter = lambda self, eps: None
    # Its input check subtracts a length-S vector from the (S, 1) np.matrix of row sums, which
    # broadcasts to a dense S x S array (80 GB at S = 1e5); the files are checked by apprentice's
    # reader already, so the check is skipped. It is setup, outside the timing either way.
    mdptoolbox.mdp._util.check = lambda P, R: None

    def make():
        if method == "vi":
            return mdptoolbox.mdp.ValueIteration(P, R, mdp.discount, epsilon=EPS, max_iter=100_000)
        if method == "pi":
            return mdptoolbox.mdp.PolicyIteration(P, R, mdp.discount, max_iter=10_000, eval_type=0)
        # max_iter is the toolbox's partial-evaluation length here (default 10 sweeps).
        return mdptoolbox.mdp.PolicyIterationModified(P, R, mdp.discount, epsilon=EPS)

    def solve():
        # A solver object runs once, so each repeat builds a new one; only run() is timed.
        solver = make()
        t = time.perf_counter()
        solver.run()
        secs = time.perf_counter() - t
        return (np.asarray(solver.V, float), np.asarray(solver.policy), int(solver.iter)), secs

    return solve


def quantecon(mdp, method):
    from quantecon.markov import DiscreteDP

    s_idx = np.repeat(np.arange(mdp.S), mdp.A)
    a_idx = np.tile(np.arange(mdp.A), mdp.S)
    ddp = DiscreteDP(mdp.r, mdp.P, mdp.discount, s_idx, a_idx)
    name = {"vi": "value_iteration", "pi": "policy_iteration", "mpi": "modified_policy_iteration"}

    def solve():
        kw = {"max_iter": 1_000_000}
        if method != "pi":
            kw["epsilon"] = EPS
        res = ddp.solve(method=name[method], **kw)
        return (np.asarray(res.v, float), np.asarray(res.sigma), int(res.num_iter)), None

    return solve


def mdpsolver(mdp, method):
    import mdpsolver as ms

    P, S, A = mdp.P, mdp.S, mdp.A
    rows = [(P.indptr[i], P.indptr[i + 1]) for i in range(S * A)]
    probs = [[P.data[slice(*rows[s * A + a])].tolist() for a in range(A)] for s in range(S)]
    cols = [[P.indices[slice(*rows[s * A + a])].tolist() for a in range(A)] for s in range(S)]
    rewards = mdp.r.reshape(S, A).tolist()

    def solve():
        # A model that has been solved warm-starts the next solve from its answer, so each
        # repeat defines a new model; only solve() is timed.
        model = ms.model()
        model.mdp(discount=mdp.discount, rewards=rewards, tranMatProbs=probs, tranMatColumns=cols)
        t = time.perf_counter()
        model.solve(algorithm=method, tolerance=EPS)
        secs = time.perf_counter() - t
        v, pol = np.asarray(model.getValueVector(), float), np.asarray(model.getPolicy())
        return (v, pol, None), secs

    return solve


PEERS = {"pymdptoolbox": pymdptoolbox, "quantecon": quantecon, "mdpsolver": mdpsolver}
