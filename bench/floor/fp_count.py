"""Executed instructions of the batched kernel by kind, per trajectory-step: the callgrind
count of every instruction (`--dump-instr=yes`) joined with its mnemonic from objdump.

Usage: fp_count.py CALLGRIND_OUT BINARY TRAJECTORY_STEPS
Prints, for the step's own code (the kernel's `run_*` with everything inlined into it) and for
the per-lane bookkeeping (the functions it calls), the executed instructions by class and the
floating-point lane-operations they carry (a ymm instruction on f64 is 4, an xmm 2 or, for the
scalar `sd` forms, 1).
"""
import collections
import re
import subprocess
import sys

out, binary, steps = sys.argv[1], sys.argv[2], float(sys.argv[3])

# self cost per (object, function, address); the line after `calls=` is a call's inclusive
# cost, attributed to the call instruction, and is skipped
cost = collections.Counter()
ob = fn = None
skip = False
names = {}
for line in open(out):
    if line.startswith("ob="):
        ob = line[3:].strip()
    elif line.startswith("fn="):
        fn = line[3:].strip()
    elif line.startswith("calls="):
        skip = True
    elif line.startswith("0x"):
        if skip:
            skip = False
            continue
        addr, _, ir = line.split()
        if ob and ob.endswith(binary.split("/")[-1]):
            cost[(fn, int(addr, 16))] += int(ir)

# mnemonic and operands of every instruction of the binary
dis = {}
for line in subprocess.run(["objdump", "-d", "--no-show-raw-insn", "-M", "intel", binary],
                           capture_output=True, text=True, check=True).stdout.splitlines():
    m = re.match(r"\s*([0-9a-f]+):\s+(\S+)\s*(.*)", line)
    if m:
        dis[int(m.group(1), 16)] = (m.group(2), m.group(3))

FP = {
    "add": r"^v?(add|sub)(p|s)d$",
    "mul": r"^v?mul(p|s)d$",
    "div": r"^v?div(p|s)d$",
    "sqrt": r"^v?sqrt(p|s)d$",
    "fma": r"^vf(n)?m(add|sub)",
    "min/max": r"^v?(min|max)(p|s)d$",
    "compare": r"^v?(cmp\w*|u?comi)(p|s)d$",
    "blend/and/or": r"^v?(blendv?|and|andn|or|xor)p[sd]$",
    "round/convert": r"^v?(round|cvt)",
}


def kind(mn):
    for k, pat in FP.items():
        if re.match(pat, mn):
            return k
    if mn.startswith("v") or mn.startswith("movap") or mn.startswith("movup"):
        return "other vector"
    return "integer/control"


def lanes(mn, ops):
    if re.search(r"(p|s)d$", mn) is None and not mn.startswith("vfm") and not mn.startswith("vfnm"):
        return 0
    if mn.endswith("sd") and not mn.endswith("psd"):
        return 1
    if "zmm" in ops:
        return 8
    if "ymm" in ops:
        return 4
    return 2


ARITH = ("add", "mul", "div", "sqrt", "fma", "min/max", "compare")
groups = {"step (run_*, inlined)": lambda f: "run_" in f and "Kernel" in f,
          "per-lane bookkeeping": lambda f: not ("run_" in f and "Kernel" in f)}
for title, keep in groups.items():
    by = collections.Counter()
    lane_ops = collections.Counter()
    unknown = 0
    other = collections.Counter()
    for (f, a), ir in cost.items():
        if not keep(f or ""):
            continue
        if a not in dis:
            unknown += ir
            continue
        mn, ops = dis[a]
        k = kind(mn)
        by[k] += ir
        if k in ARITH:
            lane_ops[k] += ir * lanes(mn, ops)
        if k == "other vector":
            other[mn] += ir
    total = sum(by.values())
    print(f"{title}: {total / steps:.0f} instructions per trajectory-step")
    for k, n in by.most_common():
        lo = lane_ops[k] / steps
        ops = f"  {lo:7.1f} f64 lane-operations" if k in ARITH else ""
        print(f"  {k:16s} {n / steps:7.1f} instructions{ops}")
    top = ", ".join(f"{m} {c / steps:.0f}" for m, c in other.most_common(6))
    print(f"  other vector, the most executed: {top}")
    fp = sum(lane_ops[k] for k in ("add", "mul", "div", "sqrt", "fma", "min/max"))
    print(f"  arithmetic lane-operations (add, mul, div, sqrt, fma, min/max): {fp / steps:.0f}")
    if unknown:
        print(f"  ({unknown / steps:.1f} per step at addresses objdump did not list)")
