"""An offline math renderer: ``.. math::`` and ``:math:`` shown as their TeX source.

The site is built and read offline, so MathJax (fetched from a CDN) is not used; the topic
documents write their maths in Unicode, and the few TeX formulas in docstrings stay legible
as monospaced source (``<code class="math">`` inline, ``<pre class="math">`` for a block).
"""

from __future__ import annotations

from typing import Any

from docutils import nodes


def _visit_inline(self: Any, node: nodes.Element) -> None:
    self.body.append(f'<code class="math">{self.encode(node.astext())}</code>')
    raise nodes.SkipNode


def _visit_block(self: Any, node: nodes.Element) -> None:
    self.body.append(f'<pre class="math">{self.encode(node.astext())}</pre>\n')
    raise nodes.SkipNode


def setup(app: Any) -> dict[str, Any]:
    app.add_html_math_renderer("plain", (_visit_inline, None), (_visit_block, None))
    return {"parallel_read_safe": True, "parallel_write_safe": True}
