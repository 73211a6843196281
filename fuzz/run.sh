#!/bin/sh
# Runs every fuzz target of the readers for N inputs each (default 10^6) under the memory
# limits stated in README.md, niced. Usage: fuzz/run.sh [N] [target ...]
# Needs the nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`).
set -eu
cd "$(dirname "$0")"
N=${1:-1000000}
[ $# -gt 0 ] && shift
TARGETS=${*:-"mdp_json mdp_npz demos solution"}
MAX_LEN=16384
MALLOC_LIMIT_MB=512
RSS_LIMIT_MB=2048
for t in $TARGETS; do
    mkdir -p "work/$t" "artifacts/$t"
    echo "== $t: $N inputs (max_len $MAX_LEN, malloc_limit_mb $MALLOC_LIMIT_MB, rss_limit_mb $RSS_LIMIT_MB)"
    # work/$t collects new inputs; seeds/$t (committed) is only read.
    nice -n 19 cargo +nightly fuzz run "$t" "work/$t" "seeds/$t" -- \
        -runs="$N" \
        -max_len="$MAX_LEN" \
        -malloc_limit_mb="$MALLOC_LIMIT_MB" \
        -rss_limit_mb="$RSS_LIMIT_MB" \
        -timeout=10 \
        -artifact_prefix="artifacts/$t/" \
        -print_final_stats=1
done
