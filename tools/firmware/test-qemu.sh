#!/usr/bin/env bash
# The firmware on an emulated Cortex-M4F (QEMU's mps2-an386) against the same f32 loop on the
# host: builds both (firmware/), runs the target image under QEMU with semihosting, and
# requires every case line (an FNV-1a of the bits of every q and u over 5 s at 1 kHz; four
# cases for each of the paper's and the robust preset) to be identical. Also checks that no panic path is linked, and prints what docs/embedded.md
# reports: code size, stack high-water mark, instructions per controller update counted by
# QEMU (-icount shift=0: 1 ns of virtual time per instruction, SysTick at 25 MHz) beside
# callgrind's count of the same workload on the host, and the f32-against-f64 differences.
# Installs Debian's qemu-system-arm when it is missing (as root, idempotent).
set -euo pipefail
cd "$(dirname "$0")/../../firmware"
target=thumbv7em-none-eabihf
if ! command -v qemu-system-arm >/dev/null; then
  echo "installing qemu-system-arm (Debian)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm >/dev/null
fi
rustup target add "$target" >/dev/null 2>&1 || true
cargo fmt --check
cargo build --release -q --target "$target"
cargo build --release -q
elf=target/$target/release/rsmc-firmware
host=target/release/rsmc-firmware
qemu() {
  timeout 120 qemu-system-arm -M mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf"
}
on_target=$(qemu)
on_host=$("$host")
echo "$on_target"
fail=0
diff <(grep '^case ' <<<"$on_target") <(grep '^case ' <<<"$on_host") >/dev/null || {
  echo "FAIL: the Cortex-M4F and the host f32 loops differ:"
  diff <(grep '^case ' <<<"$on_target") <(grep '^case ' <<<"$on_host") || true
  fail=1
}
for preset in paper robust; do
  [ "$(grep -c "^case $preset " <<<"$on_target")" = 4 ] || { echo "FAIL: the firmware did not report the four cases of the $preset preset"; fail=1; }
done
diff <(grep '^arm ' <<<"$on_target") <(grep '^arm ' <<<"$on_host") >/dev/null || {
  echo "FAIL: the 6-joint arm loops differ between the Cortex-M4F and the host:"
  diff <(grep '^arm ' <<<"$on_target") <(grep '^arm ' <<<"$on_host") || true
  fail=1
}
[ "$(grep -c '^arm ' <<<"$on_target")" = 2 ] || { echo "FAIL: the firmware did not report the 6-joint arm for both presets"; fail=1; }
[ "$fail" = 0 ] && echo "ok: the Cortex-M4F under QEMU and the host give bit-identical f32 loops (2 presets x 4 cases x 5000 steps, and the 6-joint arm 2 x 1500 steps)"
if nm -C "$elf" | grep -q 'core::panicking'; then
  echo "FAIL: a panic path is linked into the firmware:"; nm -C "$elf" | grep 'core::panicking'; fail=1
else
  echo "ok: no panic path linked (no core::panicking symbol)"
fi
echo "== size (bytes)"
size "$elf" | tail -1 | awk '{printf "  whole firmware: text %d, data %d, bss %d\n", $1, $2, $3}'
ctl=0
while read -r _ sz _ name; do ctl=$(( ctl + 16#$sz )); done < <(nm -S -C "$elf" | grep -E ' t (rsmc_firmware::control_update|rsmc_core::controller::Controller::step|libm::math::expf::expf|libm::math::expm1f::expm1f)')
echo "  the controller (control_update, Controller::step, expf, expm1f): $ctl"
stack=$(grep -o 'stack_used=[0-9]*' <<<"$on_target" | cut -d= -f2)
echo "== stack high-water mark (painted stack): ${stack} bytes over the closed-loop cases with their reporting"
for preset in paper robust; do
  ctl_stack=$(sed -n "s/^control_stack $preset \([0-9]*\).*/\1/p" <<<"$on_target")
  echo "  $preset: ${ctl_stack} bytes over the timed update loop"
done
echo "== instructions per controller update (f32, forward Euler, the bench/instructions workload)"
for preset in paper robust; do
  read -r ticks empty updates < <(sed -n "s/^ticks $preset \([0-9]*\) empty=\([0-9]*\) updates=\([0-9]*\).*/\1 \2 \3/p" <<<"$on_target")
  if [ -z "${ticks:-}" ]; then echo "FAIL: no instruction count for the $preset preset"; fail=1; continue; fi
  echo "  $preset, Cortex-M4F (QEMU -icount): $(( (ticks - empty) * 40 / updates ))"
  if command -v valgrind >/dev/null; then
    count() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$host" workload "$preset" "$1" 2>&1 | awk '/Collected/ {print $4}'; }
    a=$(count 0); b=$(count "$updates")
    echo "  $preset, x86-64 host (callgrind):   $(( (b - a) / updates ))"
  fi
done
echo "== the 6-joint arm (UR5, RSMC-NQ on every joint, f32)"
for preset in paper robust; do
  read -r ticks empty updates < <(sed -n "s/^arm_ticks $preset \([0-9]*\) empty=\([0-9]*\) updates=\([0-9]*\).*/\1 \2 \3/p" <<<"$on_target")
  if [ -z "${ticks:-}" ]; then echo "FAIL: no 6-joint instruction count for the $preset preset"; fail=1; continue; fi
  ctl_stack=$(sed -n "s/^arm_control_stack $preset \([0-9]*\).*/\1/p" <<<"$on_target")
  echo "  $preset: $(( (ticks - empty) * 40 / updates )) instructions per 6-joint update (Cortex-M4F, QEMU -icount), stack ${ctl_stack} bytes"
  if command -v valgrind >/dev/null; then
    count() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$host" arm-workload "$preset" "$1" 2>&1 | awk '/Collected/ {print $4}'; }
    a=$(count 0); b=$(count "$updates")
    echo "  $preset, x86-64 host (callgrind): $(( (b - a) / updates ))"
  fi
done
echo "== tracking (the host's f32 loop)"
grep '^tracking' <<<"$on_host" | sed 's/^/  /'
echo "== f32 against f64 (the same loop on the host)"
grep '^f32-vs-f64' <<<"$on_host" | sed 's/^/  /'
exit "$fail"
