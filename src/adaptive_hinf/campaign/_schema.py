"""Reading TOML tables with errors that name the offending key.

Every key of a campaign file is read through :class:`TableReader`, which records the keys
it consumed; :meth:`TableReader.finish` rejects the rest, suggesting the closest known
name. Messages have the form ``campaign 'demo.toml': key 'theta[1].rate': ...``.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from typing import Any

from .._exceptions import ParameterError

__all__ = ["REQUIRED", "TableReader", "spec_error"]


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: Marker of a key without a default.
REQUIRED: Any = _Required()


def spec_error(source: str, key: str, message: str) -> ParameterError:
    """A :class:`~adaptive_hinf.ParameterError` naming the file and the key."""
    return ParameterError(f"campaign {source!r}: key {key!r}: {message}")


class TableReader:
    """Typed access to one TOML table, remembering which keys were read.

    Parameters
    ----------
    table : mapping
        The parsed TOML table.
    path : str
        Dotted location of the table (``""`` for the top level, ``"theta[1]"``, ...).
    source : str
        Name of the campaign file, for messages.
    """

    def __init__(self, table: Any, path: str, source: str) -> None:
        if not isinstance(table, Mapping):
            raise spec_error(source, path or "<top level>",
                            f"must be a table; got {type(table).__name__} {table!r}")
        self._table = table
        self._path = path
        self.source = source
        self._used: set[str] = set()

    # ------------------------------------------------------------------ helpers
    def key(self, name: str) -> str:
        """Dotted name of ``name`` inside this table."""
        return f"{self._path}.{name}" if self._path else name

    def error(self, name: str, message: str) -> ParameterError:
        """An error about key ``name`` of this table."""
        return spec_error(self.source, self.key(name), message)

    def has(self, name: str) -> bool:
        """Whether the table has key ``name`` (does not mark it as read)."""
        return name in self._table

    def raw(self, name: str, default: Any = REQUIRED) -> Any:
        """The value of ``name`` as parsed, or ``default``."""
        self._used.add(name)
        if name not in self._table:
            if default is REQUIRED:
                raise self.error(name, "is required")
            return default
        return self._table[name]

    # ------------------------------------------------------------------ typed reads
    def string(self, name: str, default: Any = REQUIRED, *,
               choices: Sequence[str] | None = None) -> str:
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise self.error(name, f"must be a string; got {value!r}")
        if choices is not None and value not in choices:
            close = difflib.get_close_matches(value, list(choices), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise self.error(name, f"must be one of {list(choices)}; got {value!r}{hint}")
        return value

    def boolean(self, name: str, default: Any = REQUIRED) -> bool:
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise self.error(name, f"must be true or false; got {value!r}")
        return value

    def integer(self, name: str, default: Any = REQUIRED, *, minimum: int | None = None,
                maximum: int | None = None) -> int:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"must be an integer; got {value!r}")
        if minimum is not None and value < minimum:
            raise self.error(name, f"must be >= {minimum}; got {value}")
        if maximum is not None and value > maximum:
            raise self.error(name, f"must be <= {maximum:,}; got {value:,}")
        return int(value)

    def number(self, name: str, default: Any = REQUIRED, *, positive: bool = False,
               nonnegative: bool = False, maximum: float | None = None) -> float:
        value = self.raw(name, default)
        return self._check_number(name, value, positive=positive, nonnegative=nonnegative,
                                  maximum=maximum)

    def _check_number(self, name: str, value: Any, *, positive: bool = False,
                      nonnegative: bool = False, maximum: float | None = None) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(name, f"must be a number; got {value!r}")
        x = float(value)
        if not math.isfinite(x):
            raise self.error(name, f"must be finite; got {x}")
        if positive and not x > 0:
            raise self.error(name, f"must be > 0; got {x}")
        if nonnegative and x < 0:
            raise self.error(name, f"must be >= 0; got {x}")
        if maximum is not None and x > maximum:
            raise self.error(name, f"must be <= {maximum}; got {x}")
        return x

    def interval(self, name: str, default: Any = REQUIRED, *, positive: bool = False,
                 nonnegative: bool = False, maximum: float | None = None
                 ) -> tuple[float, float]:
        """A number (a fixed value) or ``[low, high]`` (drawn uniformly per run)."""
        value = self.raw(name, default)
        if isinstance(value, list | tuple):
            if len(value) != 2:
                raise self.error(name, f"must be a number or [low, high]; got {value!r}")
            lo = self._check_number(name, value[0], positive=positive,
                                    nonnegative=nonnegative, maximum=maximum)
            hi = self._check_number(name, value[1], positive=positive,
                                    nonnegative=nonnegative, maximum=maximum)
            if hi < lo:
                raise self.error(name, f"needs low <= high; got [{lo}, {hi}]")
            return lo, hi
        x = self._check_number(name, value, positive=positive, nonnegative=nonnegative,
                               maximum=maximum)
        return x, x

    def number_list(self, name: str, default: Any = REQUIRED) -> tuple[float, ...] | None:
        value = self.raw(name, default)
        if value is None:
            return None
        if not isinstance(value, list) or not value:
            raise self.error(name, f"must be a non-empty list of numbers; got {value!r}")
        return tuple(self._check_number(name, v) for v in value)

    def matrix(self, name: str, default: Any = REQUIRED) -> list[list[float]] | None:
        """A matrix as a list of rows (a flat list is one row)."""
        value = self.raw(name, default)
        if value is None:
            return None
        if not isinstance(value, list) or not value:
            raise self.error(name, f"must be a non-empty list of rows; got {value!r}")
        rows = value if isinstance(value[0], list) else [value]
        out: list[list[float]] = []
        for row in rows:
            if not isinstance(row, list) or len(row) != len(rows[0]) or not row:
                raise self.error(name, "must be a list of rows of equal, non-zero length")
            out.append([self._check_number(name, v) for v in row])
        return out

    def table(self, name: str, default: Any = REQUIRED) -> TableReader | None:
        value = self.raw(name, default)
        if value is None:
            return None
        return TableReader(value, self.key(name), self.source)

    def tables(self, name: str) -> list[TableReader]:
        """An array of tables (``[[name]]``); a single table is accepted too."""
        value = self.raw(name, [])
        if isinstance(value, Mapping):
            value = [value]
        if not isinstance(value, list):
            raise self.error(name, f"must be an array of tables [[{name}]]; got {value!r}")
        return [TableReader(v, f"{self.key(name)}[{i}]", self.source)
                for i, v in enumerate(value)]

    def finish(self) -> None:
        """Reject keys that were never read, naming the first and suggesting a fix."""
        unknown = [k for k in self._table if k not in self._used]
        if unknown:
            name = unknown[0]
            close = difflib.get_close_matches(name, sorted(self._used), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            known = ", ".join(sorted(self._used)) or "none"
            raise self.error(name, f"unknown key{hint}; known keys here: {known}")
