"""Sampled-data certificates: the direct Clarabel form against the cvxpy form (issue 20).

    python -m benchmarks.sampled            # prints the section (about 10 min, loaded machine)
    python -m benchmarks.sampled --quick    # certify_sampled only
    python -m benchmarks.sampled --blas-ab  # direct form only: one BLAS thread or not (2 min)
    python -m benchmarks.sampled --ab-tree /tmp/before/src   # this tree against another

Times, on the paper's published gains, :func:`certify_sampled` at 100 Hz, the bisection
:func:`certify_max_sample_time` and :func:`design_for_sample_time` at 5 ms, each with
``backend="clarabel"`` (the default) and ``backend="cvxpy"`` (the formulation of earlier
versions: cvxpy expressions, plain coordinates first) one after the other in one process,
and reports the ratios and the certified figures of both (each checked in NumPy).

``--blas-ab`` times the same three calls (direct form only) with and without the one-BLAS-
thread wrapper of the entry points (``synthesis/_blas_threads.py``; "without" replaces its
limiter by a no-op, so the BLAS libraries keep their threads), interleaved in one process,
and checks that both give the same figures to the last bit.

``--ab-tree SRC`` times the same three calls (direct form, defaults) with the package of
another source tree (``SRC`` holds its ``adaptive_hinf``, e.g. ``git archive REV src`` unpacked)
against this one, each run in a fresh process, the two trees alternated ``--repeat`` times
(the host's speed drifts, so only the ratios of interleaved runs count), and prints the
best of each with both trees' figures.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from functools import partial
from typing import Any

from benchmarks.run import fmt, table


def _timed(fn: Callable[[], Any]) -> tuple[float, float, Any]:
    """Wall and CPU seconds of one call, and its value."""
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w0, time.process_time() - c0, out


def _published_problem() -> tuple[Any, Any, Any, Any]:
    """``(aug, ell, w, design)`` of the paper's published gains, one certificate run first
    (imports, numba) so that no timed call pays for them."""
    from adaptive_hinf.models import augment_with_integrator
    from adaptive_hinf.plants import (
        paper_gains,
        paper_yaw_ellipsoid,
        paper_yaw_system,
        paper_yaw_weights,
    )
    from adaptive_hinf.synthesis import certify_sampled, evaluate_variable_gains

    aug = augment_with_integrator(paper_yaw_system())
    ell, w = paper_yaw_ellipsoid(), paper_yaw_weights()
    pub = evaluate_variable_gains(aug, ell, w, *paper_gains())
    certify_sampled(pub, 0.01)  # warm-up
    return aug, ell, w, pub


def _best_of(name: str, rounds: int, variants: dict[str, Callable[[], Any]]
             ) -> dict[str, tuple[float, float, Any]]:
    """Each variant run in turn ``rounds`` times (the load hits all alike): the fastest
    run of each as ``(wall, cpu, value)``; every run printed."""
    res: dict[str, tuple[float, float, Any]] = {}
    for _ in range(rounds):
        for tag, fn in variants.items():
            wall, cpu, out = _timed(fn)
            print(f"  {name} [{tag}]: {wall:.2f} s wall, {cpu:.2f} s CPU, {_figure(out)}",
                  file=sys.stderr, flush=True)
            if tag not in res or wall < res[tag][0]:
                res[tag] = (wall, cpu, out)
    return res


def bench_sampled(*, quick: bool = False, repeat: int = 1) -> dict[str, Any]:
    from adaptive_hinf.synthesis import (
        SampledDataOptions,
        SampledDesignOptions,
        certify_max_sample_time,
        certify_sampled,
        design_for_sample_time,
    )

    aug, ell, w, pub = _published_problem()
    opts = {b: SampledDataOptions(backend=b) for b in ("clarabel", "cvxpy")}
    jobs: dict[str, Callable[[str], Any]] = {
        "certify_sampled (100 Hz)": lambda b: certify_sampled(pub, 0.01, options=opts[b]),
    }
    if not quick:
        jobs["certify_max_sample_time"] = lambda b: certify_max_sample_time(
            pub, options=opts[b])
        jobs["design_for_sample_time (5 ms)"] = lambda b: design_for_sample_time(
            aug, ell, w, 0.005, options=SampledDesignOptions(backend=b,
                                                             certificate=opts[b]))
    return {name: _best_of(name, repeat, {b: partial(job, b) for b in ("clarabel", "cvxpy")})
            for name, job in jobs.items()}


@contextmanager
def _blas_wrapper_off() -> Iterator[None]:
    """The entry points' BLAS limiter replaced by a no-op (the code before issue 20's
    change): the libraries keep their thread counts."""
    from adaptive_hinf.synthesis import _blas_threads

    class _NoLimit:
        def limit(self, **_: Any) -> AbstractContextManager[None]:
            return nullcontext()

    real = _blas_threads._controller
    _blas_threads._controller = lambda: _NoLimit()  # type: ignore[assignment]
    try:
        yield
    finally:
        _blas_threads._controller = real


def bench_blas_threads(*, repeat: int = 2) -> dict[str, dict[str, Any]]:
    """The direct form's three calls with the BLAS libraries' own threads ("before") and
    with one thread ("after"), interleaved; the figures must agree exactly."""
    from adaptive_hinf.synthesis import (
        certify_max_sample_time,
        certify_sampled,
        design_for_sample_time,
    )

    aug, ell, w, pub = _published_problem()
    jobs: dict[str, tuple[Callable[[], Any], int]] = {
        "certify_sampled (100 Hz)": (lambda: certify_sampled(pub, 0.01), repeat + 1),
        "certify_max_sample_time": (lambda: certify_max_sample_time(pub), 1),
        "design_for_sample_time (5 ms)": (
            lambda: design_for_sample_time(aug, ell, w, 0.005), repeat),
    }
    return {name: _best_of(name, n, {"before": partial(_without_limit, job), "after": job})
            for name, (job, n) in jobs.items()}


def _without_limit(job: Callable[[], Any]) -> Any:
    """``job()`` with the BLAS limiter off (:func:`_blas_wrapper_off`)."""
    with _blas_wrapper_off():
        return job()


def _section(heading: str, header: list[str], body: list[list[Any]], note: str) -> str:
    """A generated section: its heading, the table, and the note under it."""
    return "\n".join([heading, "", table(header, body), "", note])


def blas_section(rows: dict[str, dict[str, Any]]) -> str:
    body = []
    for name, res in rows.items():
        (wb, cb, ob), (wa, ca, oa) = res["before"], res["after"]
        cb_, ca_ = (getattr(o, "certificate", o) for o in (ob, oa))
        same = (cb_.sample_time == ca_.sample_time
                and cb_.gamma_certified == ca_.gamma_certified)
        body.append([name, fmt(wb), fmt(wa), f"**{wb / wa:.2f}**", fmt(cb), fmt(ca),
                     _figure(oa), "yes" if same else f"NO: before {_figure(ob)}"])
    return _section(
        "### Sampled-data calls: BLAS libraries' own threads against one thread",
        ["call (paper's published gains)", "before s", "after s", "speed-up (wall)",
         "before CPU s", "after CPU s", "result", "same bit for bit"], body,
        "Best of the interleaved runs; before = the entry points' BLAS limiter off.")


_AB_CALLS = ("certify_sampled (100 Hz)", "certify_max_sample_time",
             "design_for_sample_time (5 ms)")


def _ab_child() -> int:
    """One process of ``--ab-tree``: the three calls once each, as JSON on stdout."""
    from adaptive_hinf.synthesis import (
        certify_max_sample_time,
        certify_sampled,
        design_for_sample_time,
    )

    aug, ell, w, pub = _published_problem()
    calls = dict(zip(_AB_CALLS, (lambda: certify_sampled(pub, 0.01),
                                 lambda: certify_max_sample_time(pub),
                                 lambda: design_for_sample_time(aug, ell, w, 0.005)),
                     strict=True))
    out = {}
    for name, fn in calls.items():
        wall, cpu, res = _timed(fn)
        cert = getattr(res, "certificate", res)
        out[name] = [wall, cpu, _figure(res), repr(cert.sample_time),
                     repr(cert.gamma_certified)]
    print(json.dumps(out))
    return 0


def bench_ab_tree(other_src: str, *, repeat: int = 2) -> dict[str, dict[str, Any]]:
    """``--ab-tree``: best of ``repeat`` alternated processes per tree (module docstring)."""
    here = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src")
    root = os.path.dirname(here)
    trees = {"before": os.path.abspath(other_src), "after": here}
    best: dict[str, dict[str, Any]] = {name: {} for name in _AB_CALLS}
    for _ in range(repeat):
        for tag, src in trees.items():
            env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, root])}
            proc = subprocess.run([sys.executable, "-m", "benchmarks.sampled", "--ab-child"],
                                  env=env, cwd=root, capture_output=True, text=True,
                                  check=True)
            res = json.loads(proc.stdout.strip().splitlines()[-1])
            for name, (wall, cpu, fig, h, g) in res.items():
                print(f"  {name} [{tag}]: {wall:.2f} s wall, {cpu:.2f} s CPU, {fig}",
                      file=sys.stderr, flush=True)
                if tag not in best[name] or wall < best[name][tag][0]:
                    best[name][tag] = (wall, cpu, fig, h, g)
    return best


def ab_tree_section(rows: dict[str, dict[str, Any]]) -> str:
    body = []
    for name, res in rows.items():
        (wb, cb, fb, hb, gb), (wa, ca, fa, ha, ga) = res["before"], res["after"]
        same = "yes" if (hb, gb) == (ha, ga) else "no"
        body.append([name, fmt(wb), fmt(wa), f"**{wb / wa:.2f}**", fmt(cb), fmt(ca), fb,
                     fa, same])
    return _section(
        "### Sampled-data calls: another tree (before) against this one (after)",
        ["call (paper's published gains)", "before s", "after s", "speed-up (wall)",
         "before CPU s", "after CPU s", "before result", "after result",
         "same bit for bit"], body,
        "Best of the alternated runs, each in a fresh process (direct form, defaults).")


def _figure(out: Any) -> str:
    cert = getattr(out, "certificate", out)
    if cert is None or not getattr(out, "success", False):
        return f"not certified ({getattr(out, 'status', '?')})"
    return f"h = {cert.sample_time:.5g} s, γ_h = {cert.gamma_certified:.6g}"


def sampled_section(rows: dict[str, dict[str, Any]]) -> str:
    body = []
    for name, res in rows.items():
        (wn, cn, on), (wo, co, oo) = res["clarabel"], res["cvxpy"]
        body.append([name, fmt(wo), fmt(wn), f"**{wo / wn:.1f}**", fmt(co), fmt(cn),
                     f"{co / cn:.1f}", _figure(oo), _figure(on)])
    return _section(
        "### Sampled-data certificates: direct Clarabel form against cvxpy",
        ["call (paper's published gains)", "cvxpy s", "direct s", "speed-up (wall)",
         "cvxpy CPU s", "direct CPU s", "speed-up (CPU)", "cvxpy result",
         "direct result"], body,
        "Both back-ends pass the same NumPy check; the certified γ_h are each an exact bound "
        "for their own solver's variables (they differ where the solvers' answers do).")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="certify_sampled only")
    ap.add_argument("--blas-ab", action="store_true",
                    help="direct form only: BLAS threads as they are against one thread")
    ap.add_argument("--ab-tree", metavar="SRC",
                    help="direct form only: the package under SRC against this tree")
    ap.add_argument("--ab-child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)
    if args.ab_child:
        return _ab_child()
    if args.ab_tree:
        print(ab_tree_section(bench_ab_tree(args.ab_tree, repeat=max(args.repeat, 2))))
        return 0
    if args.blas_ab:
        print(blas_section(bench_blas_threads(repeat=max(args.repeat, 2))))
        return 0
    print(sampled_section(bench_sampled(quick=args.quick, repeat=args.repeat)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
