"""The generated API reference covers every public name, each documented exactly once.

A class, exception or function has a page of its own (``api/<home>.<name>``), a constant is
documented on its home package's page, and every package page lists what it exports.

Oracle: the ``__all__`` lists themselves, collected here by an independent walk of the
package (``pkgutil`` over the source tree, public packages only), compared with the pages
that ``docs/_ext/api_reference.py`` writes. No Sphinx build is needed for these; the slow
test at the end runs one (topics and API, gallery off) with warnings as errors.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import re
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

import adaptive_hinf

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"_docs_ext_{name}", DOCS / "_ext" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


api_reference = _load("api_reference")


def _public_exports() -> dict[str, list[str]]:
    """``{package: __all__}`` for every public package of adaptive_hinf that has one."""
    out = {"adaptive_hinf": list(adaptive_hinf.__all__)}
    for info in pkgutil.walk_packages(adaptive_hinf.__path__, prefix="adaptive_hinf."):
        if info.ispkg and not any(p.startswith("_") for p in info.name.split(".")):
            module = importlib.import_module(info.name)
            if hasattr(module, "__all__"):
                out[info.name] = list(module.__all__)
    return out


EXPORTS = _public_exports()
ENTRIES = api_reference.api_entries()
PUBLIC_NAMES = [(pkg, name) for pkg, names in EXPORTS.items() for name in names]


@pytest.fixture(scope="module")
def pages(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    outdir = tmp_path_factory.mktemp("api")
    paths = api_reference.write_api_pages(outdir)
    return {p.stem: p.read_text(encoding="utf-8") for p in paths}


def _documented_targets(text: str) -> list[str]:
    auto = re.findall(r"^\.\. (?:autoclass|autofunction):: (\S+)$", text, re.M)
    data = re.findall(r"^\.\. py:data:: (\S+)\n   :module: (\S+)$", text, re.M)
    return auto + [f"{module}.{name}" for name, module in data]


def _page_of(entry: object) -> str:
    """The page that documents ``entry``: its own for a class, exception or function, its
    home package's for a constant."""
    return entry.target if entry.kind != "data" else entry.home  # type: ignore[attr-defined]


OWN_PAGES = sorted({e.target for e in ENTRIES if e.documented_here and e.kind != "data"})


def test_the_generator_sees_exactly_the_public_exports() -> None:
    assert sorted((e.package, e.name) for e in ENTRIES) == sorted(PUBLIC_NAMES)


def test_there_is_a_page_per_package_and_per_class_and_function(pages: dict[str, str]) -> None:
    assert set(pages) == set(EXPORTS) | set(OWN_PAGES) | {"index"}
    for package in EXPORTS:
        assert f"   {package}\n" in pages["index"] + "\n"
    # an object page is in no toctree (the package page's table links to it)
    for target in OWN_PAGES:
        assert pages[target].startswith(":orphan:\n")


@pytest.mark.parametrize(("package", "name"), PUBLIC_NAMES,
                         ids=[f"{p}.{n}" for p, n in PUBLIC_NAMES])
def test_every_public_name_is_in_the_reference(pages: dict[str, str], package: str,
                                               name: str) -> None:
    entry = next(e for e in ENTRIES if (e.package, e.name) == (package, name))
    # the home package exports the very same object, so the entry there describes it
    home = importlib.import_module(entry.home)
    assert name in home.__all__
    assert getattr(home, name) is getattr(importlib.import_module(package), name)
    assert _documented_targets(pages[_page_of(entry)]).count(entry.target) == 1
    # and the package that exports it lists it (the summary table, or a link for constants)
    if entry.kind != "data":
        exported_by = next(line for line in pages[entry.target].splitlines()
                           if line.startswith("Exported by "))
        assert f":mod:`{package}`" in exported_by
        assert re.search(rf"^\.\. autosummary::\n   :nosignatures:\n\n(?:   \S+\n)*   {name}$",
                         pages[package], re.M)
    elif not entry.documented_here:
        assert f":py:data:`{name} <{entry.target}>`" in pages[package]


def test_an_object_page_is_titled_by_its_name(pages: dict[str, str]) -> None:
    for target in OWN_PAGES:
        name = target.rsplit(".", 1)[1]
        lines = pages[target].splitlines()
        title = lines.index(f"``{name}``")
        assert set(lines[title + 1]) == {"="} and len(lines[title + 1]) == len(name) + 4


def test_no_object_is_documented_twice(pages: dict[str, str]) -> None:
    targets = [t for text in pages.values() for t in _documented_targets(text)]
    assert len(targets) == len(set(targets))
    assert sorted(targets) == sorted({e.target for e in ENTRIES})


def test_an_object_lives_where_it_is_defined() -> None:
    # adaptive_hinf re-exports simulate; its home is the package whose module defines it
    entry = next(e for e in ENTRIES if (e.package, e.name) == ("adaptive_hinf", "simulate"))
    assert adaptive_hinf.simulate.__module__.startswith(entry.home + ".")
    assert not entry.documented_here
    # exceptions are defined in a private module and exported only at the top level
    entry = next(e for e in ENTRIES if e.name == "DimensionError")
    assert (entry.home, entry.kind) == ("adaptive_hinf", "exception")


def test_offline_check_flags_remote_scripts_only(tmp_path: Path) -> None:
    offline = _load("offline_check")
    (tmp_path / "a.html").write_text(
        '<a href="https://example.org/">a link is fine</a>'
        '<script src="_static/local.js"></script>', encoding="utf-8")
    (tmp_path / "b.html").write_text(
        '<link rel="stylesheet" href="https://cdn.example.org/x.css">'
        '<script src="//cdn.example.org/x.js"></script>', encoding="utf-8")
    found = offline.remote_resources(tmp_path)
    assert list(found) == ["b.html"]
    assert len(found["b.html"]) == 2


@pytest.mark.slow
def test_sphinx_build_without_warnings(tmp_path: Path) -> None:
    """Topics and API reference build with ``-W`` (the gallery is run by the CI docs step)."""
    pytest.importorskip("sphinx", reason="the docs extra is not installed")
    pytest.importorskip("numpydoc", reason="the docs extra is not installed")
    pytest.importorskip("myst_parser", reason="the docs extra is not installed")
    pytest.importorskip("sphinx_gallery", reason="the docs extra is not installed")
    pytest.importorskip("furo", reason="the docs extra is not installed")
    # a copy, so the build's generated pages (api/, gallery/) stay out of the work tree
    src = tmp_path / "docs"
    shutil.copytree(DOCS, src, ignore=shutil.ignore_patterns("_build", "api", "gallery"))
    shutil.copytree(DOCS.parent / "examples" / "gallery", tmp_path / "examples" / "gallery")
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
           "-D", "plot_gallery=0", "-d", str(tmp_path / "doctrees"), str(src),
           str(tmp_path / "html")]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-6000:]
    assert (tmp_path / "html" / "gallery" / "index.html").is_file()
    # every public name has its anchor in the built page that documents it
    html = tmp_path / "html" / "api"
    built = {page: (html / f"{page}.html").read_text(encoding="utf-8")
             for page in {_page_of(e) for e in ENTRIES}}
    missing = [e.target for e in ENTRIES if f'id="{e.target}"' not in built[_page_of(e)]]
    assert missing == []
    # on an object page the examples come before the notes (docs/_templates): the rubrics
    text = built["adaptive_hinf.synthesis.variable_gain_synthesis"]
    assert 0 < text.index(">Examples</p>") < text.index(">Notes</p>")
    # and a package page's table links a re-exported name to the page that documents it
    top = (html / "adaptive_hinf.html").read_text(encoding="utf-8")
    assert 'href="adaptive_hinf.simulation.simulate.html#adaptive_hinf.simulation.simulate"' in top
