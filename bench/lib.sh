# Sourced by the bench scripts: Ctrl-C and SIGTERM end a script at once, with nothing left
# running and its scratch removed.
#
# bash runs a trap only after its foreground child has finished, so a long child (a build,
# valgrind, a study) would hold a SIGTERM for minutes and, if bash died of it, run on
# orphaned. `run CMD...` starts CMD in the background and waits for it, which a signal
# interrupts; on exit every process the script started (and theirs) is stopped, and the paths
# given to `scratch` are removed. Capture a long command's output with `run CMD > FILE`,
# not `$(CMD)` (a command substitution is waited for like a foreground child).

bench_scratch=()

# scratch PATH...: removed when the script exits, however it exits
scratch() {
  bench_scratch+=("$@")
}

# the processes below PID, deepest first
bench_descendants() {
  local c
  for c in $(pgrep -P "$1" 2>/dev/null); do
    bench_descendants "$c"
    echo "$c"
  done
}

bench_cleanup() {
  local pids p i
  pids=$(bench_descendants $$)
  if [ -n "$pids" ]; then
    # shellcheck disable=SC2086
    kill $pids 2>/dev/null || true
    # an `rsmc` stopped so finishes its result directory (nothing lost): let the children
    # end, for up to two seconds, before their scratch goes
    # (a process that has ended but waits to be reaped — a compiler whose cargo is gone, now
    # init's child — counts as ended)
    for i in $(seq 40); do
      for p in $pids; do
        kill -0 "$p" 2>/dev/null && [ "$(ps -o stat= -p "$p" 2>/dev/null | cut -c1)" != Z ] && break
        p=
      done
      [ -z "$p" ] && break
      sleep 0.05
    done
  fi
  [ ${#bench_scratch[@]} -eq 0 ] || rm -rf "${bench_scratch[@]}"
}
trap bench_cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# run CMD...: CMD as a child that a signal to the script interrupts; returns CMD's status
run() {
  "$@" &
  wait "$!"
}

# whole_count NAME VALUE: exits 2, naming NAME, unless VALUE is a whole number of at least 1
whole_count() {
  case "$2" in
  '' | *[!0-9]* | 0)
    echo "$(basename "$0"): $1 must be a whole number of at least 1, got '$2'" >&2
    exit 2
    ;;
  esac
}

# the widest copy of the batched kernel this CPU runs (`batch_speed`'s ISA argument)
widest_isa() {
  if grep -q -m1 avx512f /proc/cpuinfo; then echo avx512; else echo avx2; fi
}
