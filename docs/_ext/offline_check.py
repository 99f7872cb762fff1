"""Fail the build (a warning, an error under ``-W``) if a page loads anything remote.

The site must read offline: a ``<script src>``, stylesheet ``<link href>``, ``<img src>``
or ``<iframe src>`` pointing to ``http(s)://`` or ``//`` is reported with its page. Plain
``<a href>`` links to web pages are fine (nothing is fetched until a reader clicks).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from sphinx.util import logging

logger = logging.getLogger(__name__)

_REMOTE = re.compile(
    r"<(?:script|img|iframe|source|video|audio)\b[^>]*\bsrc=[\"'](?:https?:)?//[^\"']+[\"']"
    r"|<link\b[^>]*\bhref=[\"'](?:https?:)?//[^\"']+[\"'][^>]*>",
    re.IGNORECASE)


def remote_resources(outdir: str | Path) -> dict[str, list[str]]:
    """``{page: [tag, ...]}`` of every remote resource in the HTML files under ``outdir``."""
    found: dict[str, list[str]] = {}
    for page in sorted(Path(outdir).rglob("*.html")):
        hits = _REMOTE.findall(page.read_text(encoding="utf-8", errors="replace"))
        # <link rel="canonical"/"alternate"> is metadata, not a resource the browser loads
        hits = [h for h in hits if not re.search(r"rel=[\"'](?:canonical|alternate)", h)]
        if hits:
            found[str(page.relative_to(outdir))] = hits
    return found


def _on_build_finished(app: Any, exception: BaseException | None) -> None:
    if exception is not None or app.builder.format != "html":
        return
    for page, hits in remote_resources(app.outdir).items():
        logger.warning("%s loads a remote resource (the site must read offline): %s",
                       page, "; ".join(h[:120] for h in hits))


def setup(app: Any) -> dict[str, Any]:
    app.connect("build-finished", _on_build_finished)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
