#!/usr/bin/env bash
# Long runs of `rsmc run` on the paper's step case: wall time, CPU time, peak memory (GNU
# time's maximum resident set), the largest figure and the trace's size, for growing
# durations. With BASELINE=/path/to/another/rsmc the same runs are made with that binary too,
# alternating the two, and the ratios printed (new / baseline).
#
#   bash bench/long-run.sh                    # 10, 100 and 1000 s, three repeats each
#   bash bench/long-run.sh 36000              # the 10-hour run at dt = 1e-4 (about 80 s and
#                                             # 8.7 GB of trace.csv, deleted afterwards)
#   BASELINE=/tmp/rsmc-old bash bench/long-run.sh 100 1000
#
# Environment: REPEATS (default 3; the median is printed), ARGS (extra arguments for every
# run, e.g. "--no-plots --trace-format npy"), OUT (scratch directory, default a temporary one).
set -euo pipefail
cd "$(dirname "$0")/.."

durations=("$@")
[ ${#durations[@]} -gt 0 ] || durations=(10 100 1000)
repeats=${REPEATS:-3}
extra=${ARGS:-}
[ -x /usr/bin/time ] || { echo "needs GNU time (/usr/bin/time; Debian package 'time')" >&2; exit 1; }

# Ctrl-C and SIGTERM end the run at once, its runs' directories removed (bench/lib.sh)
source bench/lib.sh
run cargo build --release -q -p rsmc-cli
new=target/release/rsmc
if [ -n "${OUT:-}" ]; then
    scratch=$OUT
    mkdir -p "$scratch"
    # shellcheck disable=SC2064
    trap "bench_cleanup; rm -rf '$scratch'/run-* '$scratch'/measured '$scratch'/time '$scratch'/stderr" EXIT
else
    scratch=$(mktemp -d)
    scratch "$scratch"
fi

# one run: prints "wall user peak_kB figure_kB trace_MB"
measure() {
    local bin=$1 d=$2 dir="$scratch/run-$RANDOM"
    # shellcheck disable=SC2086
    run /usr/bin/time -f "%e %U %M" -o "$scratch/time" \
        "$bin" run scenarios/paper-step.toml --set duration="$d" --out "$dir" $extra \
        >/dev/null 2>"$scratch/stderr" || { cat "$scratch/stderr" >&2; exit 1; }
    local fig trace
    fig=$(find "$dir" -name '*.svg' -o -name '*.png' | xargs -r stat -c %s | sort -n | tail -1)
    trace=$(find "$dir" -name 'trace.*' | xargs -r stat -c %s | awk '{s += $1} END {print s + 0}')
    echo "$(cat "$scratch/time") $(( ${fig:-0} / 1000 )) $(( trace / 1000000 ))"
    rm -rf "$dir"
}

median() { sort -n | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'; }

printf '%-9s %-9s %9s %9s %10s %10s %9s\n' duration binary "wall s" "user s" "peak MB" \
    "figure kB" "trace MB"
for d in "${durations[@]}"; do
    bins=("$new")
    [ -n "${BASELINE:-}" ] && bins+=("$BASELINE")
    declare -A wall=() user=() peak=() fig=() trace=()
    for ((k = 0; k < repeats; k++)); do
        for b in "${bins[@]}"; do
            measure "$b" "$d" > "$scratch/measured"
            read -r w u p f t < "$scratch/measured"
            wall[$b]+="$w "; user[$b]+="$u "; peak[$b]+="$p "; fig[$b]=$f; trace[$b]=$t
        done
    done
    for b in "${bins[@]}"; do
        name=new; [ "$b" = "$new" ] || name=baseline
        wm=$(tr ' ' '\n' <<<"${wall[$b]}" | grep . | median)
        um=$(tr ' ' '\n' <<<"${user[$b]}" | grep . | median)
        pm=$(tr ' ' '\n' <<<"${peak[$b]}" | grep . | median)
        printf '%-9s %-9s %9.2f %9.2f %10.1f %10s %9s\n' "$d" "$name" "$wm" "$um" \
            "$(awk -v p="$pm" 'BEGIN {print p / 1024}')" "${fig[$b]}" "${trace[$b]}"
        eval "w_$name=$wm; u_$name=$um; p_$name=$pm"
    done
    if [ -n "${BASELINE:-}" ]; then
        awk -v d="$d" -v a="$w_new" -v b="$w_baseline" -v c="$u_new" -v e="$u_baseline" \
            -v f="$p_new" -v g="$p_baseline" \
            'BEGIN {printf "%-9s new/base  wall %.2f  user %.2f  peak %.3f\n", d, a / b, c / e, f / g}'
    fi
    unset wall user peak fig trace
done
