"""Argument types shared by the subcommands (``argparse`` ``type=`` callables)."""

from __future__ import annotations

import argparse

__all__ = ["comma_floats"]


def comma_floats(text: str) -> list[float]:
    """``"1,2.5,-3"`` → ``[1.0, 2.5, -3.0]``; an ``ArgumentTypeError`` otherwise."""
    try:
        return [float(v) for v in text.split(",")]
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers; got {text!r}"
                                         ) from err
