"""Shared helpers of the peer benchmark: reading apprentice's files, timing, JSON lines.

An `.npz` MDP (docs/formats.md) holds a scipy CSR matrix of shape (S*A, S) whose row s*A + a is
P(. | s, a), the per-row rewards r(s, a), the discount and optionally horizon/initial/features.
"""

import json
import os
import sys
import time

import numpy as np
import scipy.sparse as sp


class Mdp:
    """The arrays of an apprentice `.npz` file (uniform action count only)."""

    def __init__(self, path):
        z = np.load(path)
        self.S = int(z["n_states"])
        self.A = int(z["n_actions"])
        self.discount = float(z["discount"])
        self.horizon = int(z["horizon"]) if "horizon" in z.files else None
        rows = self.S * self.A
        self.P = sp.csr_matrix((z["data"], z["indices"], z["indptr"]), shape=(rows, self.S))
        if "rewards" in z.files:
            self.r = np.asarray(z["rewards"], dtype=float)
        else:
            self.r = np.repeat(np.asarray(z["state_rewards"], dtype=float), self.A)
        self.initial = (
            np.asarray(z["initial"], dtype=float)
            if "initial" in z.files
            else np.full(self.S, 1.0 / self.S)
        )

    def per_action(self):
        """P as A sparse (S, S) matrices, P[a][s, s'] = P(s' | s, a)."""
        return [self.P[a :: self.A].tocsr() for a in range(self.A)]

    def dense_sas(self):
        """P as a dense (S, A, S) array (what imitation's tabular environments hold)."""
        return self.P.toarray().reshape(self.S, self.A, self.S)


def read_demos(path):
    """apprentice.demos/1: list of (states, actions) integer arrays, header line skipped."""
    out = []
    with open(path) as f:
        for line in f:
            d = json.loads(line)
            if "states" in d:
                out.append((np.array(d["states"]), np.array(d["actions"])))
    return out


def best_time(fn, budget=20.0, max_repeats=3):
    """Minimum wall time of `fn()` over up to `max_repeats` runs (fewer when a run is long);
    returns (seconds, result of the fastest run, repeats done). `fn` returns (result, seconds)
    where seconds, when not None, is the part of the call to count (e.g. without setup)."""
    best, result, n, spent = float("inf"), None, 0, 0.0
    while n < max_repeats and (n == 0 or spent + best <= budget):
        t = time.perf_counter()
        res, inner = fn()
        dt = time.perf_counter() - t if inner is None else inner
        spent += time.perf_counter() - t
        n += 1
        if dt < best:
            best, result = dt, res
    return best, result, n


def emit(record):
    """Prints one JSON line (the schema shared with the Rust benches), with the 1-minute load
    average of the shared machine when it was written."""
    record.setdefault("load", round(os.getloadavg()[0], 1))
    print(json.dumps(record), flush=True)
    sys.stdout.flush()
