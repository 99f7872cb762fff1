"""Print one of README.md's marked commands, so that CI runs exactly what a reader pastes.

A command is marked by the HTML comment ``<!-- ci: NAME -->`` (invisible on the rendered
page) on the line just before its fenced ``bash`` block, and the block holds exactly that
one line. ``.ci/run`` runs ``python3 .ci/readme_command.py NAME`` and evaluates the output
verbatim; ``tests/test_ci_run.py`` holds the README and ``.ci/run`` to this. Standard library
only: it runs before any virtual environment exists.

Exit status: 0 with the command on stdout; 2 with a one-line ``error:`` on stderr when the
name is not marked, is marked twice, or a marker is not followed by a one-line block.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"

#: A marker, then a fenced bash block of exactly one line.
MARKED = re.compile(r"^<!-- ci: ([\w-]+) -->\n```bash\n([^\n`]+)\n```$", re.M)
MARKER = re.compile(r"^<!-- ci: ([\w-]+) -->$", re.M)


class ReadmeError(ValueError):
    """README.md's markers do not give one one-line command per name."""


def readme_commands(text: str | None = None) -> dict[str, str]:
    """``{name: command}`` of every marked command of ``text`` (default: README.md)."""
    text = README.read_text(encoding="utf-8") if text is None else text
    names = MARKER.findall(text)
    found = {m.group(1): m.group(2).strip() for m in MARKED.finditer(text)}
    for name in names:
        if names.count(name) > 1:
            raise ReadmeError(f"README.md marks {name!r} more than once")
        if name not in found:
            raise ReadmeError(f"the README.md marker {name!r} is not followed by a "
                              "one-line ```bash block")
    return found


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: readme_command.py NAME", file=sys.stderr)
        return 2
    try:
        commands = readme_commands()
    except ReadmeError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if argv[1] not in commands:
        print(f"error: README.md has no command marked <!-- ci: {argv[1]} -->", file=sys.stderr)
        return 2
    print(commands[argv[1]])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
