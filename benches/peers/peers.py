"""Python side of the side-by-side benchmark. Prints JSON lines (one per run) on stdout.

    python peers.py plan --instances DIR [--peers pymdptoolbox,quantecon,mdpsolver] [--timeout 600]
    python peers.py mce  --instances DIR [--impls numpy,imitation,irl-maxent] [--timeout 600]

Every run is a child process (`plan-one`, `mce-one`) with a wall-clock timeout and an 8 GB
address-space limit, so a peer that would need more is stopped and reported as skipped; once a
peer/method is skipped at a size it is not tried again at that or larger sizes. Runs known to need more than
8 GB from the peer's data layout are skipped before starting (reason in the record).
"""

import argparse
import glob
import json
import os
import re
import resource
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from common import Mdp, best_time, emit, read_demos  # noqa: E402

GB = 1e9
MEM_LIMIT = 8 * GB


def planning_skip(peer, method, S):
    """Reason a run cannot fit in 8 GB, from the peer's data layout (None when it can)."""
    if peer == "pymdptoolbox" and method in ("pi", "mpi") and 8.0 * S * S > MEM_LIMIT:
        return f"needs a dense S x S policy matrix ({8 * S * S / GB:.0f} GB)"
    return None


def mce_skip(impl, S):
    if impl in ("imitation", "irl-maxent") and 8.0 * 4 * S * S > MEM_LIMIT:
        return f"needs a dense S x A x S transition array ({32 * S * S / GB:.1f} GB)"
    return None


def child(args, timeout):
    """Runs `peers.py ARGS` with the limits; returns (records, error or None)."""

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (int(MEM_LIMIT * 1.25), int(MEM_LIMIT * 1.25)))

    try:
        out = subprocess.run(
            [sys.executable, os.path.join(HERE, "peers.py"), *args],
            capture_output=True, text=True, timeout=timeout, preexec_fn=limit,
        )
    except subprocess.TimeoutExpired:
        return [], f"stopped after {timeout:.0f} s"
    recs = [json.loads(l) for l in out.stdout.splitlines() if l.startswith("{")]
    if out.returncode != 0:
        tail = (out.stderr.strip().splitlines() or ["?"])[-1]
        err = "out of memory (8 GB)" if "MemoryError" in out.stderr or "bad_alloc" in out.stderr else tail
        return recs, f"failed: {err[:200]}"
    return recs, None


def plan_one(path, peer, method):
    import planning

    mdp = Mdp(path)
    t = time.perf_counter()
    solve = planning.PEERS[peer](mdp, method)
    setup = time.perf_counter() - t
    secs, (v, pol, iters), reps = best_time(solve)
    rec = {"impl": peer, "problem": "garnet", "instance": os.path.basename(path)[:-4],
           "states": mdp.S, "discount": mdp.discount, "method": method, "seconds": secs,
           "setup_seconds": setup, "iterations": iters, "repeats": reps}
    ref = path[:-4] + ".apprentice-values.f64"
    if os.path.exists(ref):
        v_ref = np.fromfile(ref, "<f8")
        p_ref = np.fromfile(path[:-4] + ".apprentice-policy.u32", "<u4")
        rec["value_diff"] = float(np.max(np.abs(v - v_ref)))
        rec["policy_agreement"] = float(np.mean(pol.astype(np.int64) == p_ref))
    emit(rec)


def plan(args):
    files = glob.glob(os.path.join(args.instances, "garnet-*.npz"))
    key = lambda p: tuple(float(x) for x in re.findall(r"garnet-(\d+)-([\d.]+)\.npz", p)[0])
    skipped = {}
    for path in sorted(files, key=key):
        S, gamma = key(path)
        S = int(S)
        for peer in args.peers.split(","):
            for method in ("vi", "pi", "mpi"):
                base = {"impl": peer, "problem": "garnet", "states": S, "discount": gamma,
                        "method": method}
                why = planning_skip(peer, method, S) or skipped.get((peer, method))
                if why:
                    emit({**base, "skipped": why})
                    continue
                recs, err = child(["plan-one", path, peer, method], args.timeout)
                for r in recs:
                    emit(r)
                if err:
                    skipped[(peer, method)] = f"{err} at S = {S}, γ = {gamma}"
                    emit({**base, "skipped": err})


def mce_one(directory, n, impl):
    import mce_peers

    mdp = Mdp(os.path.join(directory, f"slippery-{n}.npz"))
    demos = read_demos(os.path.join(directory, f"slippery-{n}.demos.jsonl"))
    for rec in mce_peers.IMPLS[impl](mdp, demos, 3 * n):
        emit({"impl": impl, "n": n, "states": mdp.S, "horizon": 3 * n, **rec})


def mce(args):
    skipped = {}
    for n in [int(x) for x in args.sizes.split(",")]:
        if not os.path.exists(os.path.join(args.instances, f"slippery-{n}.npz")):
            continue
        for impl in args.impls.split(","):
            base = {"impl": impl, "n": n, "states": n * n, "horizon": 3 * n}
            why = mce_skip(impl, n * n) or skipped.get(impl)
            if why:
                emit({**base, "skipped": why})
                continue
            recs, err = child(["mce-one", args.instances, str(n), impl], args.timeout)
            for r in recs:
                emit(r)
            if err:
                skipped[impl] = f"{err} at n = {n}"
                emit({**base, "skipped": err})


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("plan")
    a.add_argument("--instances", required=True)
    a.add_argument("--peers", default="pymdptoolbox,quantecon,mdpsolver")
    a.add_argument("--timeout", type=float, default=600)
    a = sub.add_parser("mce")
    a.add_argument("--instances", required=True)
    a.add_argument("--impls", default="numpy,imitation,irl-maxent")
    a.add_argument("--sizes", default="16,32,64,128")
    a.add_argument("--timeout", type=float, default=600)
    a = sub.add_parser("plan-one")
    a.add_argument("path"), a.add_argument("peer"), a.add_argument("method")
    a = sub.add_parser("mce-one")
    a.add_argument("dir"), a.add_argument("n", type=int), a.add_argument("impl")
    args = p.parse_args()
    if args.cmd == "plan":
        plan(args)
    elif args.cmd == "mce":
        mce(args)
    elif args.cmd == "plan-one":
        plan_one(args.path, args.peer, args.method)
    else:
        mce_one(args.dir, args.n, args.impl)


if __name__ == "__main__":
    main()
