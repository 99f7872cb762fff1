"""The API reference, generated at build time from the ``__all__`` of every public package.

Every package of ``adaptive_hinf`` whose dotted name has no ``_``-prefixed part and that
defines ``__all__`` gets one page, ``docs/api/<package>.rst``. Each exported object is
documented once, on the page of its *home* package (the exporting package that is the longest
prefix of the module where the object is defined, else the deepest package exporting that very
object); the other packages that re-export it list it with a link to that entry. So the
reference follows the API as the export lists change, and no object is described twice
(which Sphinx would report as a duplicate under ``-W``).

:func:`api_entries` is the data (tests compare it with every ``__all__`` without running
Sphinx); :func:`write_api_pages` writes the pages; :func:`setup` hooks the writer into
``builder-inited``.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, Literal

ROOT = "adaptive_hinf"

Kind = Literal["class", "exception", "function", "data"]


@dataclass(frozen=True)
class ApiEntry:
    """One name of one package's ``__all__`` and where the reference documents it."""

    package: str
    name: str
    kind: Kind
    home: str

    @property
    def target(self) -> str:
        """Dotted name of the documented entry (``home.name``)."""
        return f"{self.home}.{self.name}"

    @property
    def documented_here(self) -> bool:
        return self.home == self.package


def public_packages(root: str = ROOT) -> list[ModuleType]:
    """Every public package under ``root`` (itself included) that defines ``__all__``."""
    top = importlib.import_module(root)
    found = [top]
    for info in pkgutil.walk_packages(top.__path__, prefix=f"{root}."):
        if not info.ispkg or any(part.startswith("_") for part in info.name.split(".")):
            continue
        module = importlib.import_module(info.name)
        if hasattr(module, "__all__"):
            found.append(module)
    return sorted(found, key=lambda m: m.__name__)


def _kind(obj: Any) -> Kind:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj):
        return "function"
    return "data"


def _home(obj: Any, exporters: list[str]) -> str:
    defined_in = getattr(obj, "__module__", None) if _kind(obj) != "data" else None
    if isinstance(defined_in, str):
        prefixes = [p for p in exporters if defined_in == p or defined_in.startswith(p + ".")]
        if prefixes:
            return max(prefixes, key=len)
    return max(exporters, key=lambda p: (p.count("."), p))


def api_entries(root: str = ROOT) -> list[ApiEntry]:
    """One :class:`ApiEntry` per (package, name) of every public ``__all__`` under ``root``."""
    packages = public_packages(root)
    exporters: dict[tuple[str, int], list[str]] = {}
    for module in packages:
        for name in module.__all__:
            key = (name, id(getattr(module, name)))
            exporters.setdefault(key, []).append(module.__name__)
    entries = []
    for module in packages:
        for name in module.__all__:
            obj = getattr(module, name)
            home = _home(obj, exporters[(name, id(obj))])
            entries.append(ApiEntry(module.__name__, name, _kind(obj), home))
    return entries


_TITLES = {"class": "Classes", "exception": "Exceptions", "function": "Functions",
           "data": "Constants and type aliases"}


def _directive(entry: ApiEntry, obj: Any) -> list[str]:
    if entry.kind in ("class", "exception"):
        lines = [f".. autoclass:: {entry.target}"]
        # exceptions: their docstring is the point, not BaseException's methods
        lines.append("   :no-members:" if entry.kind == "exception" else "   :members:")
        if obj.__bases__ != (object,):
            lines.append("   :show-inheritance:")
        return lines
    if entry.kind == "function":
        return [f".. autofunction:: {entry.target}"]
    # py:data (unlike the autodoc directives) prefixes the current module to its argument
    lines = [f".. py:data:: {entry.name}", f"   :module: {entry.home}"]
    value = repr(obj)
    if len(value) <= 70 and "\n" not in value:
        lines.append(f"   :value: {value}")
    elif type(obj).__module__ in ("builtins", "numpy"):
        lines.append(f"   :type: {type(obj).__name__}")
    doc = data_docstring(entry.home, entry.name)
    if doc:
        lines += ["", *(f"   {line}" if line else "" for line in doc.splitlines())]
    return lines


def data_docstring(package: str, name: str) -> str:
    """The ``#:`` comment (or the string after the assignment) of ``name`` in ``package``.

    Searched in the package's ``__init__`` and then its modules, where the constant is
    assigned; empty when it has none (an instance's ``__doc__`` is its type's, not its own).
    """
    from sphinx.errors import PycodeError
    from sphinx.pycode import ModuleAnalyzer

    top = importlib.import_module(package)
    modules = [package] + [info.name for info in
                           pkgutil.walk_packages(getattr(top, "__path__", []), f"{package}.")
                           if not info.name.endswith("__main__")]  # analysing imports it
    for modname in modules:
        try:
            docs = ModuleAnalyzer.for_module(modname).find_attr_docs()
        except PycodeError:
            continue
        found = docs.get(("", name))
        if found:
            return "\n".join(found).strip()
    return ""


def render_page(package: str, entries: list[ApiEntry]) -> str:
    """The reStructuredText of one package's page."""
    module = importlib.import_module(package)
    title = f"``{package}``"
    out = [".. This page is generated by docs/_ext/api_reference.py; do not edit.", "",
           title, "=" * len(title), "", f".. automodule:: {package}", "   :no-members:", "",
           f".. currentmodule:: {package}", ""]
    own = [e for e in entries if e.documented_here]
    reexported = [e for e in entries if not e.documented_here]
    for kind, heading in _TITLES.items():
        group = [e for e in own if e.kind == kind]
        if not group:
            continue
        out += [heading, "-" * len(heading), ""]
        if kind != "data":  # autosummary would show the docstring of the value's type
            out += [".. autosummary::", "", *(f"   {e.name}" for e in group), ""]
        for e in group:
            out += _directive(e, getattr(module, e.name))
            out.append("")
    if reexported:
        heading = "Re-exported here"
        out += [heading, "-" * len(heading), "",
                "Documented on the page of the package that defines them.", "",
                ".. list-table::", "   :header-rows: 0", ""]
        for e in reexported:
            out += [f"   * - :py:obj:`{e.name} <{e.target}>`", f"     - ``{e.home}``"]
        out.append("")
    return "\n".join(out)


def render_index(packages: list[str]) -> str:
    out = [".. This page is generated by docs/_ext/api_reference.py; do not edit.", "",
           "API reference", "=============", "",
           "Generated from the ``__all__`` of every public package at build time; each object "
           "is documented on the page of the package that defines it.", "",
           ".. toctree::", "   :maxdepth: 1", ""]
    out += [f"   {p}" for p in packages]
    return "\n".join(out) + "\n"


def write_api_pages(outdir: str | Path, root: str = ROOT) -> list[Path]:
    """Write ``index.rst`` and one page per public package into ``outdir``; return the paths.

    Files whose text is unchanged are not rewritten (so incremental builds stay incremental),
    and stale pages of packages that no longer exist are removed.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    entries = api_entries(root)
    packages = sorted({e.package for e in entries})
    pages = {"index.rst": render_index(packages)}
    for p in packages:
        pages[f"{p}.rst"] = render_page(p, [e for e in entries if e.package == p])
    written = []
    for filename, text in pages.items():
        path = outdir / filename
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
        written.append(path)
    for stale in outdir.glob("*.rst"):
        if stale.name not in pages:
            stale.unlink()
    return written


def _on_builder_inited(app: Any) -> None:
    write_api_pages(Path(app.srcdir) / "api")
    app.env.api_reexports = {f"{e.package}.{e.name}": e.target
                             for e in api_entries() if not e.documented_here}


def _resolve_reexport(app: Any, env: Any, node: Any, contnode: Any) -> Any:
    """Let ``:func:`adaptive_hinf.simulate``` link to where ``simulate`` is documented."""
    if node.get("refdomain") != "py":
        return None
    target = getattr(env, "api_reexports", {}).get(node.get("reftarget", ""))
    if target is None:
        return None
    return env.domains["py"].resolve_xref(env, node["refdoc"], app.builder,
                                          node["reftype"], target, node, contnode)


def setup(app: Any) -> dict[str, Any]:
    app.connect("builder-inited", _on_builder_inited)
    app.connect("missing-reference", _resolve_reexport)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
