"""Executed instructions of the batched kernel by kind, per trajectory-step: the callgrind
count of every instruction (`--dump-instr=yes`) joined with its mnemonic from objdump.

Usage: fp_count.py CALLGRIND_OUT BINARY TRAJECTORY_STEPS [LANES]
Prints, for the step's own code (the kernel inlined into its instruction set's copy,
`rsmc_sim::batch::run_avx2` and its siblings) and for the per-lane bookkeeping (the functions
it calls), the executed instructions by class and the floating-point lane-operations they
carry: a ymm instruction is 4 lane-operations on f64 (`pd`) and 8 on f32 (`ps`), an xmm 2 or
4, a scalar form (`sd`, `ss`) 1. Exits non-zero when the step's code is not found (a renamed
kernel must not pass as zero instructions). Last, the step's hot code: the instructions of
the step executed at least once in every step of a batch of LANES lanes (default 32, the
batched engine's wide batch), and their bytes — what the core's front end fetches and decodes
each batch-step (docs/performance.md, "The step's code and the front end").
"""
import collections
import re
import subprocess
import sys

out, binary, steps = sys.argv[1], sys.argv[2], float(sys.argv[3])
lanes_per_batch = int(sys.argv[4]) if len(sys.argv) > 4 else 32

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
    "add": r"^v?(add|sub)(p|s)[sd]$",
    "mul": r"^v?mul(p|s)[sd]$",
    "div": r"^v?div(p|s)[sd]$",
    "sqrt": r"^v?sqrt(p|s)[sd]$",
    "fma": r"^vf(n)?m(add|sub)",
    "min/max": r"^v?(min|max)(p|s)[sd]$",
    "compare": r"^v?(cmp\w*|u?comi)(p|s)[sd]$",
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
    m = re.search(r"(p|s)([sd])$", mn)
    if m is None:
        return 0
    if m.group(1) == "s" and not mn.endswith(("psd", "pss")):
        return 1
    per_xmm = 2 if m.group(2) == "d" else 4
    if "zmm" in ops:
        return 4 * per_xmm
    if "ymm" in ops:
        return 2 * per_xmm
    return per_xmm


ARITH = ("add", "mul", "div", "sqrt", "fma", "min/max", "compare")
STEP = re.compile(r"rsmc_sim::batch::run_(avx512|avx2|portable)\b")


def is_step(f):
    return STEP.search(f) is not None


if not any(is_step(f or "") for f, _ in cost):
    sys.exit("fp_count.py: no executed code of rsmc_sim::batch::run_{avx512,avx2,portable} "
             "in the profile: has the kernel's instruction-set copy been renamed?")
groups = {"step (batch::run_<isa>, everything inlined)": lambda f: is_step(f),
          "per-lane bookkeeping": lambda f: not is_step(f)}
for title, keep in groups.items():
    by = collections.Counter()
    lane_ops = collections.Counter()
    unknown = 0
    other = collections.Counter()
    scalar = 0
    # the memory pipes: instructions that read or write memory (a load may be an arithmetic
    # instruction's operand), vector or not; a store's memory operand comes first in Intel syntax
    reads = writes = masked = 0
    for (f, a), ir in cost.items():
        if not keep(f or ""):
            continue
        if a not in dis:
            unknown += ir
            continue
        mn, ops = dis[a]
        k = kind(mn)
        by[k] += ir
        if "PTR [" in ops and not mn.startswith(("lea", "nop", "prefetch")):
            first = ops.split(",")[0]
            if "PTR [" in first and mn.startswith(("mov", "vmov", "vmaskmov", "vextract",
                                                   "vpextr", "vscatter", "vpscatter")):
                writes += ir
                # AVX2's masked store, slow on AMD's cores (docs/performance.md)
                masked += ir if mn.startswith(("vmaskmov", "vpmaskmov")) else 0
            else:
                reads += ir
        if k in ARITH:
            lane_ops[k] += ir * lanes(mn, ops)
            if k != "compare" and lanes(mn, ops) == 1:
                scalar += ir
        if k == "other vector":
            other[mn] += ir
    total = sum(by.values())
    print(f"{title}: {total / steps:.0f} instructions per trajectory-step")
    for k, n in by.most_common():
        lo = lane_ops[k] / steps
        ops = f"  {lo:7.1f} lane-operations" if k in ARITH else ""
        print(f"  {k:16s} {n / steps:7.1f} instructions{ops}")
    top = ", ".join(f"{m} {c / steps:.0f}" for m, c in other.most_common(6))
    print(f"  other vector, the most executed: {top}")
    fp = sum(lane_ops[k] for k in ("add", "mul", "div", "sqrt", "fma", "min/max"))
    print(f"  arithmetic lane-operations (add, mul, div, sqrt, fma, min/max): {fp / steps:.0f}")
    # in the step, scalar arithmetic is a lane loop the compiler left scalar (a branch in its
    # body, a call): a few per trajectory-step are the batch's setup, tens are a loop
    print(f"  scalar arithmetic instructions (the sd/ss forms): {scalar / steps:.1f}")
    print(f"  memory: {reads / steps:.0f} instructions that load, {writes / steps:.0f} that store"
          f" ({masked / steps:.2f} of them masked stores)")
    if unknown:
        print(f"  ({unknown / steps:.1f} per step at addresses objdump did not list)")

# the step's hot code: executed at least once a batch-step (a tolerance of 5 % for the last,
# partly filled batch); an instruction's bytes are the distance to the next one objdump lists
batch_steps = steps / lanes_per_batch
starts = sorted(dis)
size = {a: b - a for a, b in zip(starts, starts[1:])}
hot = [a for (f, a), ir in cost.items() if is_step(f or "") and ir >= 0.95 * batch_steps]
hot_bytes = sum(size.get(a, 0) for a in hot)
print(f"hot code of the step: {len(hot)} instructions executed in every step of a batch of "
      f"{lanes_per_batch} lanes, {hot_bytes} bytes ({hot_bytes / 1024:.1f} KB)")
