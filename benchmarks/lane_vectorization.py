"""Does numba vectorise the lane kernel's inner loops? (issue 20, item 1: what is left)

    python -m benchmarks.lane_vectorization

The kernel (``simulation/_kernels.py``) writes every scalar operation of a run as a loop
over the runs of a lane group, for SIMD across runs. This compiles three forms of one of
its patterns (``out[i, q] += f * y[j, q]``, the plant's ``F0 x``) in child processes, with
numba's SLP vectoriser off (its default, ``NUMBA_SLP_VECTORIZE=0``) and on, and counts the
packed (``vmulpd``) and scalar (``vmulsd``) multiplies in the machine code:

- ``memory``: the accumulator is the output array itself, over a constant 8 lanes (the
  kernel before issue 20's run-time lane count);
- ``registers``: eight local scalars accumulate, stored once at the end;
- ``runtime``: the ``memory`` form over ``y.shape[1]`` lanes, a run-time count (the kernel
  today, 64 lanes): LLVM's loop vectoriser, not SLP, packs it.

Printed, not written into the docs: docs/performance.md quotes the figures by hand.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

CHILD = r'''
import json, re
import numpy as np
from numba import njit

@njit
def memory(y, out, F0, n):
    for i in range(n):
        for q in range(8):
            out[i, q] = 0.0
        for j in range(n):
            f = F0[i, j]
            for q in range(8):
                out[i, q] += f * y[j, q]

@njit
def registers(y, out, F0, n):
    for i in range(n):
        a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = 0.0
        for j in range(n):
            f = F0[i, j]
            a0 += f * y[j, 0]; a1 += f * y[j, 1]; a2 += f * y[j, 2]; a3 += f * y[j, 3]
            a4 += f * y[j, 4]; a5 += f * y[j, 5]; a6 += f * y[j, 6]; a7 += f * y[j, 7]
        out[i, 0] = a0; out[i, 1] = a1; out[i, 2] = a2; out[i, 3] = a3
        out[i, 4] = a4; out[i, 5] = a5; out[i, 6] = a6; out[i, 7] = a7

@njit
def runtime(y, out, F0, n):
    for i in range(n):
        for q in range(y.shape[1]):
            out[i, q] = 0.0
        for j in range(n):
            f = F0[i, j]
            for q in range(y.shape[1]):
                out[i, q] += f * y[j, q]

rng = np.random.default_rng(0)
y, F0 = rng.random((3, 8)), rng.random((3, 3))
res = {}
outs = []
for fn in (memory, registers, runtime):
    out = np.zeros((3, 8))
    fn(y, out, F0, 3)
    outs.append(out)
    asm = fn.inspect_asm(fn.signatures[0])
    res[fn.__name__] = {"packed": len(re.findall(r"vmulpd", asm)),
                        "scalar": len(re.findall(r"vmulsd", asm))}
res["same_bits"] = outs[0].tobytes() == outs[1].tobytes() == outs[2].tobytes()
print(json.dumps(res))
'''


def main() -> int:
    print("| SLP vectoriser | accumulator | packed vmulpd | scalar vmulsd |")
    print("|---|---|---|---|")
    for slp in ("0", "1"):
        env = {**os.environ, "NUMBA_SLP_VECTORIZE": slp}
        proc = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True,
                              text=True, check=True)
        res = json.loads(proc.stdout.strip().splitlines()[-1])
        for form in ("memory", "registers", "runtime"):
            print(f"| {'on' if slp == '1' else 'off (default)'} | {form} | "
                  f"{res[form]['packed']} | {res[form]['scalar']} |")
        if not res["same_bits"]:
            print("the forms gave different bits", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
