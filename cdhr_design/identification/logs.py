"""Reading test-bench logs (CSV with a header) into named SI columns, with validation.

Each identification declares the columns it needs (name -> description with unit);
``mapping`` renames the user's headers to those names, so a log is used as recorded. A
missing column, a non-numeric, empty or NaN cell, or a time column that is not strictly
increasing is a :class:`LogError` naming the file, the column and the row (1-based, the
header is row 1).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..fileio import atomic_write_text, read_text


class LogError(InputError):
    """A log cannot be used: the one-line message names file, column and row."""


@dataclass(frozen=True, eq=False)
class Log:
    """Columns of one CSV log, by the identification's column names (SI units)."""

    path: str
    columns: dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def n_rows(self) -> int:
        """Number of data rows."""
        return len(next(iter(self.columns.values())))


def parse_mapping(items: list[str] | None) -> dict[str, str]:
    """``["force_N=F1 [N]", ...]`` -> {"force_N": "F1 [N]"} (CLI ``--column``)."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise LogError(f"--column {item!r}: expected NAME=HEADER")
        name, header = item.split("=", 1)
        out[name.strip()] = header.strip()
    return out


def read_log(path: str | Path, required: dict[str, str], *,
             mapping: dict[str, str] | None = None, time_column: str | None = "time_s",
             min_rows: int = 10) -> Log:
    """Read the ``required`` columns of a CSV log.

    Parameters
    ----------
    path : CSV file with a header row.
    required : column name -> description (with unit) of every column needed.
    mapping : column name -> header in the file, for logs with other header names.
    time_column : name of the time column [s] that must be strictly increasing (or None).
    min_rows : fewer data rows than this is an error.

    Returns
    -------
    Log
    """
    path = Path(path)
    mapping = dict(mapping or {})
    unknown = set(mapping) - set(required)
    if unknown:
        raise LogError(f"{path}: --column {sorted(unknown)[0]}: not a column of this "
                       f"identification (columns: {', '.join(required)})")
    fh = io.StringIO(read_text(path, LogError, "CSV"))
    with fh:
        header_line = fh.readline().rstrip("\r\n")
        header = [h.strip() for h in next(csv.reader([header_line]))] if header_line else []
        index = {}
        for name, doc in required.items():
            want = mapping.get(name, name)
            if want not in header:
                raise LogError(f"{path}: column {want!r} ({doc}) missing; header has "
                               f"{', '.join(header) or 'nothing'}"
                               + ("" if name in mapping else f"; map another header with "
                                  f"--column {name}=HEADER"))
            if header.count(want) > 1:
                where = [k + 1 for k, h in enumerate(header) if h == want]
                raise LogError(f"{path}: column {want!r} appears {len(where)} times in the "
                               f"header (columns {', '.join(map(str, where))}); which one "
                               "is meant is ambiguous")
            index[name] = header.index(want)
        cols = sorted(set(index.values()))
        try:
            # comments=None: a cell "5#7" is an error, not the number 5 and a comment
            data = np.loadtxt(fh, delimiter=",", usecols=cols, ndmin=2, dtype=float,
                              comments=None)
        except ValueError:
            fh.seek(0)
            fh.readline()
            _locate_bad_cell(path, fh.read(), header, cols)
            raise LogError(f"{path}: cannot parse the numeric columns") from None
    if data.shape[0] < min_rows:
        raise LogError(f"{path}: {data.shape[0]} data rows, at least {min_rows} needed")
    pos = {c: k for k, c in enumerate(cols)}
    out = {}
    for name, col in index.items():
        values = data[:, pos[col]]
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.argmax(bad))
            raise LogError(f"{path}: column {header[col]!r}, row {row + 2}: "
                           f"{'NaN' if np.isnan(values[row]) else 'infinite'} value")
        out[name] = values
    if time_column is not None and time_column in out:
        t = out[time_column]
        step = np.diff(t)
        if np.any(step <= 0):
            row = int(np.argmax(step <= 0)) + 1
            raise LogError(f"{path}: column {header[index[time_column]]!r}, row {row + 2}: "
                           f"time not strictly increasing ({t[row - 1]:.6g} then "
                           f"{t[row]:.6g})")
    return Log(path=str(path), columns=out)


def _locate_bad_cell(path: Path, body: str, header: list[str], cols: list[int]) -> None:
    """Find the first empty or non-numeric cell among ``cols`` and raise about it."""
    for r, row in enumerate(csv.reader(io.StringIO(body))):
        if not row:
            continue
        for c in cols:
            cell = row[c].strip() if c < len(row) else ""
            if cell == "":
                raise LogError(f"{path}: column {header[c]!r}, row {r + 2}: empty cell")
            try:
                float(cell)
            except ValueError:
                raise LogError(f"{path}: column {header[c]!r}, row {r + 2}: not a number: "
                               f"{cell[:30]!r}") from None


def write_log(path: str | Path, columns: dict[str, np.ndarray], precision: int = 9) -> None:
    """Write columns to a CSV log atomically (header = column names)."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    buf = io.StringIO()
    buf.write(",".join(names) + "\n")
    np.savetxt(buf, data, delimiter=",", fmt=f"%.{precision}g")
    atomic_write_text(path, buf.getvalue())
