#!/usr/bin/env bash
# Run every fluid and block benchmark with Debian's /usr/bin/python3; results in bench/results/.
#
#   bash bench/run_all.sh            # full sizes (throughput 128^3 ... ; several minutes)
#   bash bench/run_all.sh --quick    # smoke run (each benchmark < ~1 min)
#   bash bench/run_all.sh --peer     # first build/refresh the lbmpy venv (scripts/bench_env.sh),
#                                    # then include the lbmpy peer in throughput.py
#   bash bench/run_all.sh --no-peer  # skip the peer even if build/bench-venv exists
#   bash bench/run_all.sh --only throughput,specialisation
#
# Without --peer/--no-peer the peer runs iff build/bench-venv exists. A failing
# benchmark does not stop the others; the exit status is non-zero if any failed.
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
PY=/usr/bin/python3
QUICK=()
PEER=()
ONLY="throughput,time_vs_error,stability_map,specialisation,dem_contact_solvers,dem_contact_fuzz,dem_collider,dem_sliding,dem_pile,coupling_cost,coupling_drag,coupling_tau,coupling_stability"
command -v yade >/dev/null && ONLY="$ONLY,yade_mode"  # YADE mode vs standalone core: needs Debian's yade

while [ $# -gt 0 ]; do
    case "$1" in
        --quick) QUICK=(--quick) ;;
        --peer) PEER=(--peer) ;;
        --no-peer) PEER=(--no-peer) ;;
        --only) shift; ONLY="${1:?--only needs a comma list}" ;;
        --only=*) ONLY="${1#--only=}" ;;
        -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
        *) echo "run_all.sh: unknown argument $1" >&2; exit 2 ;;
    esac
    shift
done

if [ "${PEER[*]-}" = "--peer" ]; then
    bash scripts/bench_env.sh >/dev/null || { echo "scripts/bench_env.sh failed" >&2; exit 1; }
fi

failed=()
IFS=',' read -r -a names <<< "$ONLY"
for name in "${names[@]}"; do
    args=("${QUICK[@]}")
    [ "$name" = throughput ] && args+=("${PEER[@]}")
    echo "=================================================================="
    echo "== bench/$name.py ${args[*]}"
    echo "=================================================================="
    start=$(date +%s)
    if ! "$PY" "bench/$name.py" "${args[@]}"; then
        failed+=("$name")
    fi
    echo "== $name: $(( $(date +%s) - start )) s"
    echo
done

if [ ${#failed[@]} -gt 0 ]; then
    echo "FAILED: ${failed[*]}" >&2
    exit 1
fi
echo "all benchmarks done; results in bench/results/"
