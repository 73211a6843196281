#!/usr/bin/env bash
# Side-by-side benchmark of apprentice against the Python peers, on identical instances.
#
#   bash benches/peers/run.sh            # full run (Garnet S = 1e3 .. 1e6, slippery n = 16 .. 128)
#   QUICK=1 bash benches/peers/run.sh    # S <= 1e4, n <= 32 (a few minutes once the venv exists)
#
# 1. Creates a Python virtual environment (python3 -m venv; default target/peers-venv) and
#    pip-installs the peers from PyPI: pymdptoolbox, quantecon, mdpsolver, imitation (pulls
#    torch with its CUDA wheels: about 3 GB to download, 6.4 GB installed) and irl-maxent,
#    pinned by requirements.txt and constraints.txt. Skipped when the venv is up to date.
# 2. Builds the release CLI and writes the shared instances with it into target/peers-instances:
#    garnet-S-γ.npz (Garnet(S, 4, 5), seed 1, γ ∈ {0.9, 0.99}); slippery-n.npz (slip 0.3,
#    horizon 3n, one-hot features; none at n = 128, which the CLI refuses to write densely),
#    slippery-n.solution.json (its optimal policy) and slippery-n.demos.jsonl (64 episodes
#    of 3n steps from state 0, seed 1).
# 3. Runs apprentice (cargo bench --bench side_by_side; --bench mce_gradient when it exists)
#    and the peers (peers.py) on the same files, appending JSON lines to results/LATEST.jsonl.
# 4. Writes results/LATEST.md with report.py.
#
# Environment: PEERS_VENV, PEERS_INSTANCES (paths); PEERS_SIZES (Garnet S list), PEERS_GRIDS
# (slippery n list); PEERS_TIMEOUT (seconds per peer run, default 600); PEERS_FIT_BUDGET
# (seconds per MCE fit, default 240). Timings are wall clock on a shared machine: minimum of
# up to 3 repeats (fewer for long runs); nothing here is asserted anywhere.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
VENV="${PEERS_VENV:-$ROOT/target/peers-venv}"
DIR="${PEERS_INSTANCES:-$ROOT/target/peers-instances}"
OUT="$HERE/results"
if [ -n "${QUICK:-}" ]; then
  SIZES="${PEERS_SIZES:-1000 10000}"; GRIDS="${PEERS_GRIDS:-16 32}"
else
  SIZES="${PEERS_SIZES:-1000 10000 100000 1000000}"; GRIDS="${PEERS_GRIDS:-16 32 64 128}"
fi
TIMEOUT="${PEERS_TIMEOUT:-600}"
export PEERS_FIT_BUDGET="${PEERS_FIT_BUDGET:-240}"
log() { echo "[peers] $*" >&2; }

# 1. Python environment.
STAMP="$VENV/.peers-requirements"
if ! cmp -s <(cat "$HERE/requirements.txt" "$HERE/constraints.txt") "$STAMP" 2>/dev/null; then
  log "creating $VENV and installing the peers from PyPI (several minutes: torch is large)"
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install --quiet -r "$HERE/requirements.txt" -c "$HERE/constraints.txt"
  cat "$HERE/requirements.txt" "$HERE/constraints.txt" > "$STAMP"
fi
PY="$VENV/bin/python"

# 2. Instances, written by apprentice's CLI.
cd "$ROOT"
cargo build --release --quiet --bin apprentice
APP="$ROOT/target/release/apprentice"
mkdir -p "$DIR" "$OUT"
for S in $SIZES; do
  for G in 0.9 0.99; do
    F="$DIR/garnet-$S-$G.npz"
    [ -f "$F" ] || { log "writing $F"; "$APP" env garnet --states "$S" --actions 4 --branching 5 \
      --discount "$G" --seed 1 --quiet --out "$F"; }
  done
done
for N in $GRIDS; do
  F="$DIR/slippery-$N.npz"
  FEAT=one-hot; [ "$N" -ge 128 ] && FEAT=none
  if [ ! -f "$DIR/slippery-$N.demos.jsonl" ]; then
    log "writing $F and its demonstrations"
    "$APP" env slippery-gridworld --size "$N" --slip 0.3 --horizon $((3 * N)) --features "$FEAT" \
      --quiet --out "$F"
    "$APP" solve "$F" --quiet --out "$DIR/slippery-$N.solution.json"
    "$APP" sample "$F" --policy "$DIR/slippery-$N.solution.json" --episodes 64 \
      --length $((3 * N)) --seed 1 --quiet --out "$DIR/slippery-$N.demos.jsonl"
  fi
done
# Only the requested sizes take part in this run.
RUN="$DIR/run"
rm -rf "$RUN" && mkdir -p "$RUN"
for S in $SIZES; do ln -s "$DIR"/garnet-"$S"-*.npz "$RUN"/; done
for N in $GRIDS; do ln -s "$DIR"/slippery-"$N".* "$RUN"/; done

# 3. The runs.
RAW="$OUT/LATEST.jsonl"
: > "$RAW"
"$PY" - "$OUT/meta.json" <<'EOF'
import json, os, platform, subprocess, sys, time
meta = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                 text=True).stdout.strip(),
        "cpus": os.cpu_count(), "load average at start": " ".join(f"{x:.1f}" for x in os.getloadavg()),
        "python": platform.python_version()}
json.dump(meta, open(sys.argv[1], "w"))
EOF
log "apprentice: planning"
cargo bench --quiet --bench side_by_side -- --instances "$RUN" >> "$RAW"
log "peers: planning (each run limited to $TIMEOUT s and 8 GB)"
"$PY" "$HERE/peers.py" plan --instances "$RUN" --timeout "$TIMEOUT" >> "$RAW"
if [ -f "$ROOT/benches/mce_gradient.rs" ]; then
  log "apprentice: MCE gradient"
  cargo bench --quiet --bench mce_gradient -- --instances "$RUN" >> "$RAW"
else
  log "benches/mce_gradient.rs is not in this tree: skipping apprentice's MCE rows"
fi
log "peers: MCE IRL"
"$PY" "$HERE/peers.py" mce --instances "$RUN" --sizes "${GRIDS// /,}" --timeout "$TIMEOUT" >> "$RAW"

# 4. The report.
"$PY" "$HERE/report.py" "$RAW" --meta "$OUT/meta.json" > "$OUT/LATEST.md"
log "wrote $OUT/LATEST.md and $RAW"
