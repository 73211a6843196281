"""Merges the JSON lines of one run (apprentice's benches and the Python peers) into Markdown.

    python report.py RAW.jsonl [--meta META.json] > LATEST.md

Ratios are peer time / apprentice time from the same run (> 1: apprentice is faster). "load"
is the machine's 1-minute load average when the row was written (2 cores, shared).
"""

import argparse
import json


def fmt(x, digits=3):
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if x == 0:
        return "0"
    if abs(x) >= 1e4 or abs(x) < 1e-3:
        return f"{x:.1e}"
    return f"{x:.{digits}g}"


def pct(x):
    return "—" if x is None else f"{100 * x:.2f} %"


def ratio(peer, ref):
    return f"{peer / ref:.3g}×" if peer and ref else "—"


def planning(recs):
    rows = [r for r in recs if r.get("problem") == "garnet"]
    ref = {(r["states"], r["discount"], r["method"]): r for r in rows if r["impl"] == "apprentice"}
    out = ["| S | γ | method | implementation | solve s | iterations | peer / apprentice | "
           "‖V − V_apprentice‖∞ | policy agreement | load | note |", "|" + "---|" * 11]
    order = {"apprentice": 0, "mdpsolver": 1, "quantecon": 2, "pymdptoolbox": 3}
    rows.sort(key=lambda r: (r["states"], r["discount"], "vi pi mpi".index(r["method"]),
                             order.get(r["impl"], 9)))
    for r in rows:
        a = ref.get((r["states"], r["discount"], r["method"]))
        if r["impl"] == "apprentice":
            note = f"certified bound {fmt(r['bound'])}"
        else:
            note = r.get("skipped", "")
        out.append("| " + " | ".join([
            f"{r['states']:,}".replace(",", " "), fmt(r["discount"]), r["method"], r["impl"],
            fmt(r.get("seconds")), fmt(r.get("iterations")),
            "" if r["impl"] == "apprentice" else ratio(r.get("seconds"), a and a["seconds"]),
            fmt(r.get("value_diff")), pct(r.get("policy_agreement")), fmt(r.get("load")), note]) + " |")
    return "\n".join(out)


def mce(recs):
    rows = [r for r in recs if "n" in r and "horizon" in r]
    ref = {r["n"]: r for r in rows if r["impl"] == "apprentice"}
    out = ["| n | S | T | implementation | s per gradient | peer / apprentice | fit s | "
           "iterations | converged | ‖f − μ‖₂ | EVD | load | note |", "|" + "---|" * 13]
    order = {"apprentice": 0, "numpy": 1, "imitation": 2, "irl-maxent": 3}
    rows.sort(key=lambda r: (r["n"], order.get(r["impl"], 9)))
    for r in rows:
        a = ref.get(r["n"])
        note = (r.get("skipped") or r.get("fit_skipped") or r.get("optimizer", "")).replace("|", "\\|")
        out.append("| " + " | ".join([
            str(r["n"]), str(r["states"]), str(r["horizon"]), r["impl"],
            fmt(r.get("gradient_seconds")),
            "" if r["impl"] == "apprentice" else ratio(r.get("gradient_seconds"), a and a.get("gradient_seconds")),
            fmt(r.get("fit_seconds")), fmt(r.get("iterations")), fmt(r.get("converged")),
            fmt(r.get("gradient_norm")), fmt(r.get("evd")), fmt(r.get("load")), note]) + " |")
    if not ref:
        out.append("\napprentice's MCE bench (`benches/mce_gradient.rs`) did not run: "
                   "ratios to apprentice are pending.")
    else:
        for n, a in sorted(ref.items()):
            peers = {r["impl"]: r for r in rows if r["n"] == n and r.get("gradient_seconds")}
            bits = [f"{k} {ratio(v['gradient_seconds'], a['gradient_seconds'])}"
                    for k, v in peers.items() if k != "apprentice"]
            out.append(f"\nn = {n}: apprentice's gradient {fmt(a['gradient_seconds'])} s; "
                       "peer / apprentice per gradient: " + ", ".join(bits))
    return "\n".join(out)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("raw")
    p.add_argument("--meta")
    args = p.parse_args()
    recs = [json.loads(l) for l in open(args.raw) if l.startswith("{")]
    print("# Side-by-side benchmark: apprentice and the Python peers\n")
    if args.meta:
        meta = json.load(open(args.meta))
        print(" · ".join(f"{k}: {v}" for k, v in meta.items()) + "\n")
    print("## Planning: Garnet(S, 4, 5), solve time only (minimum over repeats)\n")
    print(planning(recs))
    print("\n## MCE IRL on slippery gridworlds (horizon T = 3n, one-hot state features)\n")
    print(mce(recs))


if __name__ == "__main__":
    main()
