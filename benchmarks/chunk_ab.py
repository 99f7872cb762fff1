"""Two source trees' campaign chunks side by side: kernel and chunk CPU, and the bits.

    python -m benchmarks.chunk_ab TREE_A TREE_B [--campaign FILE] [--pairs 3] [--chunks 3]

``TREE_A`` and ``TREE_B`` are ``src`` directories (e.g. ``git worktree add /tmp/old REV``
then ``/tmp/old/src``, and ``src``). Each pair runs one fresh process per tree *at the same
time*, one per core (``NUMBA_NUM_THREADS=1``), so both see the same phase of the host,
whose speed drifts by up to 1.6x within an hour here: the ratio of a pair is the figure.
Each process computes one warm-up chunk (numba's cache load, or compile on a cold cache:
run the command twice then), then ``--chunks`` more, timing the chunks' process CPU and
the kernel's calls (``_numba_backend._on_threads``), and hashes every column of every
chunk's metrics: equal digests mean bit-identical results.

Printed, not written into the docs: docs/performance.md quotes the figures by hand.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

CHILD = r'''
import hashlib, json, sys, time
from adaptive_hinf.campaign.spec import load_campaign
from adaptive_hinf.campaign.chunk import compute_chunk
from adaptive_hinf.campaign.runner import _build_design
import adaptive_hinf.simulation._numba_backend as nb

spec = load_campaign(sys.argv[1])
design = _build_design(spec)
chunks = int(sys.argv[2])
results = [compute_chunk(spec, design, 0)]
kernel = [0.0]
inner = nb._on_threads
def timed(*args, **kwargs):
    t = time.process_time()
    inner(*args, **kwargs)
    kernel[0] += time.process_time() - t
nb._on_threads = timed
t0 = time.process_time()
results += [compute_chunk(spec, design, c) for c in range(1, 1 + chunks)]
cpu = time.process_time() - t0
digest = hashlib.sha256()
for r in results:
    for name in sorted(r.columns):
        col = r.columns[name]
        digest.update(repr(col.tolist()).encode() if col.dtype == object else col.tobytes())
print(json.dumps({"file": nb.__file__, "chunk_cpu": cpu / chunks,
                  "kernel_cpu": kernel[0] / chunks, "digest": digest.hexdigest()[:16]}))
'''


def _start(tree: str, campaign: str, chunks: int) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": tree, "NUMBA_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-c", CHILD, campaign, str(chunks)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _result(proc: subprocess.Popen[str], tree: str) -> dict[str, object]:
    out, err = proc.communicate()
    if proc.returncode != 0:
        raise SystemExit(f"{tree}: the child failed:\n{err[-2000:]}")
    res = json.loads(out.strip().splitlines()[-1])
    if not str(res["file"]).startswith(str(Path(tree).resolve())):
        raise SystemExit(f"{tree}: the child imported {res['file']}, not this tree")
    return res


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.chunk_ab",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("tree_a")
    parser.add_argument("tree_b")
    parser.add_argument("--campaign", default="examples/campaigns/paper_10k.toml")
    parser.add_argument("--pairs", type=int, default=3)
    parser.add_argument("--chunks", type=int, default=3)
    args = parser.parse_args(argv)
    trees = [str(Path(t).resolve()) for t in (args.tree_a, args.tree_b)]
    rows = []
    print(f"{args.campaign}: CPU s per chunk, one process per tree at once")
    print("| pair | chunk A | chunk B | B/A | kernel A | kernel B | B/A | same bits |")
    print("|---|---|---|---|---|---|---|---|")
    for i in range(args.pairs):
        procs = [_start(t, args.campaign, args.chunks) for t in trees]
        a, b = (_result(p, t) for p, t in zip(procs, trees, strict=True))
        rows.append((a, b))
        print(f"| {i + 1} | {a['chunk_cpu']:.3f} | {b['chunk_cpu']:.3f} | "
              f"{b['chunk_cpu'] / a['chunk_cpu']:.2f} | {a['kernel_cpu']:.3f} | "
              f"{b['kernel_cpu']:.3f} | {b['kernel_cpu'] / a['kernel_cpu']:.2f} | "
              f"{'yes' if a['digest'] == b['digest'] else 'NO'} |")
    chunk = statistics.median(b["chunk_cpu"] / a["chunk_cpu"] for a, b in rows)
    kern = statistics.median(b["kernel_cpu"] / a["kernel_cpu"] for a, b in rows)
    print(f"median B/A: chunk {chunk:.2f}, kernel {kern:.2f}")
    return 0 if all(a["digest"] == b["digest"] for a, b in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
