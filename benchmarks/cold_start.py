"""Cold start: the first minute of a user, on an empty numba cache (issue 16, item 3).

    python -m benchmarks.cold_start                        # this interpreter, src on PYTHONPATH
    python -m benchmarks.cold_start --python VENV/bin/python --label "fresh venv"

Each measurement is a fresh child process: ``import adaptive_hinf``; the README's library
example (the python block of README.md, as tests/interop/test_readme.py runs it); and
``adaptive-hinf reproduce --out DIR``. The kernel cache is emptied by pointing
``NUMBA_CACHE_DIR`` at a new empty directory (numba's first cache locator: nothing in
``__pycache__`` or the user-wide cache is read), checked empty before the cold run; the
warm run then reuses it. As baseline, the README example is also run cold with
``simulate(..., backend="numba")``: the default back-end before this policy, which
compiled the kernel on first use whatever the work.

Wall seconds and the child's CPU seconds are given: the figures are single-threaded
(numba's compile, the NumPy core), so the CPU seconds are close to the wall time on an
idle machine, while the wall time grows with the load (the 1-minute load average is
recorded). The section between ``<!-- BEGIN COLD START -->`` and ``<!-- END COLD START -->``
of docs/performance.md is regenerated; a run with ``--label`` adds its own rows beside the
others of the same day instead of replacing them.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "performance.md"
DATA = ROOT / "benchmarks" / "baselines" / "cold_start.json"
BEGIN, END = "<!-- BEGIN COLD START -->", "<!-- END COLD START -->"
IMPORT_CODE = ("import time; t0 = time.perf_counter(); import adaptive_hinf; "
               "print(time.perf_counter() - t0)")


def readme_example(backend: str | None = None) -> str:
    """The README's python block(s); with ``backend``, its ``simulate`` call forced to it."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    code = "\n".join(re.findall(r"```python\n(.*?)```", text, flags=re.S))
    if backend is not None:
        call = "ah.simulate(ah.LinearUncertainPlant(plant), law, scenario, dt=1e-3"
        if call not in code:
            raise SystemExit("README example changed: update benchmarks/cold_start.py")
        code = code.replace(call, f"{call}, backend={backend!r}")
    return code


def timed_child(cmd: list[str], env: dict[str, str], cwd: Path) -> dict[str, Any]:
    """Wall and CPU seconds of one child process (and its exit status and output)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        print(proc.stderr[-3000:], file=sys.stderr, flush=True)
    return {"wall": wall, "cpu": cpu, "rc": proc.returncode, "stdout": proc.stdout,
            "stderr": proc.stderr, "load": os.getloadavg()[0]}


def cache_files(folder: Path) -> int:
    return sum(1 for p in folder.rglob("*") if p.suffix in (".nbi", ".nbc"))


def bench(python: str, cli: list[str], env_base: dict[str, str], repeat_import: int,
          with_reproduce: bool) -> dict[str, Any]:
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="ah-cold-") as tmp_s:
        tmp = Path(tmp_s)
        imports = [timed_child([python, "-c", IMPORT_CODE], env_base, tmp)
                   for _ in range(repeat_import)]
        out["import"] = {"inner": statistics.median(float(r["stdout"].split()[-1])
                                                     for r in imports),
                         "wall": statistics.median(r["wall"] for r in imports),
                         "cpu": statistics.median(r["cpu"] for r in imports),
                         "load": imports[-1]["load"], "rc": max(r["rc"] for r in imports)}
        for name, backend in (("readme", None), ("readme_numba", "numba")):
            script = tmp / f"{name}.py"
            script.write_text(readme_example(backend), encoding="utf-8")
            cache = tmp / f"cache-{name}"
            cache.mkdir()
            if any(cache.iterdir()):  # pragma: no cover - a new directory
                raise SystemExit(f"{cache} is not empty")
            env = {**env_base, "NUMBA_CACHE_DIR": str(cache)}
            cold = timed_child([python, str(script)], env, tmp)
            cold["cache_files"] = cache_files(cache)
            warm = timed_child([python, str(script)], env, tmp)
            warm["cache_files"] = cache_files(cache)
            out[name] = {"cold": cold, "warm": warm}
            print(f"  {name}: cold {cold['wall']:.1f} s ({cold['cpu']:.1f} s CPU), "
                  f"warm {warm['wall']:.1f} s ({warm['cpu']:.1f} s CPU)", flush=True)
        if with_reproduce:
            cache = tmp / "cache-reproduce"
            cache.mkdir()
            env = {**env_base, "NUMBA_CACHE_DIR": str(cache)}
            runs = {}
            for which in ("cold", "warm"):
                res = timed_child([*cli, "reproduce", "--out", str(tmp / f"results-{which}")],
                                  env, tmp)
                res["cache_files"] = cache_files(cache)
                runs[which] = res
                print(f"  reproduce {which}: {res['wall']:.1f} s ({res['cpu']:.1f} s CPU)",
                      flush=True)
            out["reproduce"] = runs
    for key in ("readme", "readme_numba", "reproduce"):
        for run in out.get(key, {}).values():
            run["notices"] = [line for line in run.pop("stderr").splitlines()
                              if "numba is compiling" in line]
            run.pop("stdout")
    return out


def _row(label: str, what: str, cold: dict[str, Any], warm: dict[str, Any] | None,
         target: str) -> list[str]:
    def fmt(r: dict[str, Any]) -> str:
        bad = "" if r["rc"] == 0 else f" (exit {r['rc']})"
        return f"{r['wall']:.1f} s ({r['cpu']:.1f} s CPU, load {r['load']:.1f}){bad}"
    return [label, what, fmt(cold), fmt(warm) if warm else "–",
            f"{cold['cpu'] / warm['cpu']:.1f}" if warm and warm["cpu"] > 0 else "–", target]


def section(records: list[dict[str, Any]]) -> str:
    rows = []
    for rec in records:
        r, lab = rec["results"], rec["label"]
        imp = r["import"]
        rows.append([lab, "`import adaptive_hinf`",
                     f"{imp['inner']:.2f} s in the interpreter ({imp['wall']:.2f} s for the "
                     f"process, load {imp['load']:.1f})", "–", "–", "≤ 0.5 s"])
        rows.append(_row(lab, "README library example", r["readme"]["cold"],
                         r["readme"]["warm"], "≤ 15 s"))
        rows.append(_row(lab, "README example, `backend=\"numba\"` (the previous default)",
                         r["readme_numba"]["cold"], r["readme_numba"]["warm"], "–"))
        if "reproduce" in r:
            rows.append(_row(lab, "`adaptive-hinf reproduce --out DIR`",
                             r["reproduce"]["cold"], r["reproduce"]["warm"], "≤ 30 s"))
    head = "| run | what | cold: empty cache | warm | CPU cold/warm | target |"
    lines = [head, "|" + "---|" * 6] + ["| " + " | ".join(row) + " |" for row in rows]
    notes = []
    for rec in records:
        r = rec["results"]
        cold_saved = r["readme_numba"]["cold"]["cpu"] / max(r["readme"]["cold"]["cpu"], 1e-9)
        notices = sorted({n[n.index("numba is compiling"):].split(" (")[0]
                          for k in ("readme", "readme_numba", "reproduce")
                          for run in r.get(k, {}).values() for n in run["notices"]})
        notes.append(f"- {rec['label']} ({rec['when']} UTC; {rec['machine']}): the README "
                     f"example on an empty cache takes {cold_saved:.1f}x less CPU with the "
                     "default back-end than with the compile the previous default did. "
                     "Cache files (.nbi, .nbc) after the cold runs: "
                     f"README {r['readme']['cold']['cache_files']}, forced numba "
                     f"{r['readme_numba']['cold']['cache_files']}"
                     + (f", reproduce {r['reproduce']['cold']['cache_files']}"
                        if "reproduce" in r else "") + ". Compile notices printed (any run): "
                     + ("; ".join(f"“{n}”" for n in notices) if notices else "none") + ".")
    return "\n".join([
        "_Generated by `python -m benchmarks.cold_start` (see its docstring); do not edit by "
        "hand._", "", *lines, "", *notes])


def write_doc(body: str) -> None:
    text = DOC.read_text(encoding="utf-8")
    if BEGIN not in text:
        text = text.rstrip() + "\n\n" + BEGIN + "\n" + END + "\n"
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    DOC.write_text(head + BEGIN + "\n" + body.strip() + "\n" + END + tail, encoding="utf-8")


def machine() -> str:
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh
                       if line.startswith("model name"))
    except (OSError, StopIteration):  # pragma: no cover
        pass
    return f"{cpu}, {os.cpu_count()} cores"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--python", default=sys.executable,
                    help="interpreter to measure (e.g. a fresh venv's; PYTHONPATH is then "
                    "cleared so that its installed package is measured)")
    ap.add_argument("--label", default="", help="name of this run's rows (kept beside others)")
    ap.add_argument("--no-reproduce", action="store_true", help="skip `reproduce`")
    ap.add_argument("--no-write", action="store_true", help="print, do not touch the docs")
    ap.add_argument("--render", action="store_true",
                    help="measure nothing: rewrite the section from the saved records")
    args = ap.parse_args(argv)
    if args.render:
        write_doc(section(json.loads(DATA.read_text(encoding="utf-8"))))
        return 0
    env = {**os.environ, "MPLBACKEND": "Agg"}
    env.pop("NUMBA_CACHE_DIR", None)
    if args.python != sys.executable:
        env.pop("PYTHONPATH", None)
        cli_exe = Path(args.python).with_name("adaptive-hinf")
        cli = [str(cli_exe)] if cli_exe.exists() else [args.python, "-m", "adaptive_hinf"]
    else:
        env["PYTHONPATH"] = os.pathsep.join(
            [str(ROOT / "src"), *filter(None, [os.environ.get("PYTHONPATH")])])
        cli = [args.python, "-m", "adaptive_hinf"]
    label = args.label or ("source tree" if args.python == sys.executable else args.python)
    started = _dt.datetime.now(_dt.UTC)
    print(f"cold start ({label}) ...", flush=True)
    results = bench(args.python, cli, env, repeat_import=5,
                    with_reproduce=not args.no_reproduce)
    record = {"label": label, "when": f"{started:%Y-%m-%d %H:%M}", "machine": machine(),
              "python": args.python, "results": results}
    records = [record]
    if DATA.exists():
        old = json.loads(DATA.read_text(encoding="utf-8"))
        records = [r for r in old if r["label"] != label
                   and r["when"][:10] == record["when"][:10]] + records
    body = section(records)
    if args.no_write:
        print(body)
        return 0
    DATA.parent.mkdir(parents=True, exist_ok=True)
    tmp = DATA.with_suffix(".tmp")
    tmp.write_text(json.dumps(records, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, DATA)
    write_doc(body)
    print(f"wrote {DOC.relative_to(ROOT)} and {DATA.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
