"""The sweep file: rows appended one line per finished case (flushed and fsync'd), a torn last
line cut on resume, and the file read back into a :class:`~.table.SweepResult`."""

from __future__ import annotations

import csv
import os

from ..errors import InputError
from .table import SweepResult, format_value, parse_value


def check_format(path) -> None:
    """Refuse a sweep file whose ending names a format other than CSV."""
    p = os.fspath(path)
    if p.lower().endswith(".csv"):
        return
    if p.lower().endswith(".parquet"):
        raise InputError(f"{p}: Parquet output is not supported (it cannot be appended row by "
                         "row); use a .csv file")
    raise InputError(f"{p}: the sweep file's format follows its ending; supported: .csv")


def read_rows(path, *, repair: bool) -> tuple[list[str], list[dict]]:
    """Header and rows of a sweep file. A last line cut short by a kill (no newline, or too few
    fields) is dropped, and with ``repair`` cut off the file so that appending continues it."""
    with open(path, "rb") as fh:
        data = fh.read()
    keep = data.rfind(b"\n") + 1  # complete lines only; 0 when even the header is torn
    header: list[str] = []
    rows = []
    pos = 0
    lines = data[:keep].split(b"\n")[:-1]
    for k, raw in enumerate(lines, start=1):
        line_start, pos = pos, pos + len(raw) + 1
        fields = next(csv.reader([raw.decode("utf-8", errors="replace").rstrip("\r")]), [])
        if k == 1:
            header = fields
            continue
        if len(fields) != len(header):
            if k == len(lines):  # a torn last line
                keep = line_start
                break
            raise InputError(f"{path}: line {k} has {len(fields)} fields, the header "
                             f"{len(header)}; not a sweep file or edited by hand")
        rows.append({c: parse_value(c, v) for c, v in zip(header, fields)})
    if repair and keep != len(data):
        with open(path, "r+b") as fh:
            fh.truncate(keep)
            fh.flush()
            os.fsync(fh.fileno())
        if keep == 0:
            header = []
    return header, rows


def read_sweep(path) -> SweepResult:
    """Read a sweep file (CSV) back into a :class:`SweepResult`.

    The parameter columns are those before ``converged``; the swept ones are those of them that
    take more than one value.
    """
    check_format(path)
    header, rows = read_rows(path, repair=False)
    if "converged" not in header:
        raise InputError(f"{path}: not a rotortrim sweep file (no 'converged' column)")
    params = header[: header.index("converged")]
    swept = [p for p in params if len({r.get(p) for r in rows}) > 1]
    return SweepResult(rows, header, params, swept, {}, os.fspath(path))


class CsvLog:
    """Append rows to a CSV file, each flushed and fsync'd before the next case is accepted."""

    def __init__(self, path, columns: list[str], fresh: bool):
        self.path = os.fspath(path)
        self.columns = columns
        new = fresh or not os.path.exists(self.path) or os.path.getsize(self.path) == 0
        self._fh = open(self.path, "w" if new else "a", newline="",  # noqa: SIM115
                        encoding="utf-8")
        self._w = csv.writer(self._fh, lineterminator="\n")
        if new:
            self._w.writerow(columns)
            self._sync()
            fsync_dir(self.path)

    def write(self, row: dict) -> None:
        self._w.writerow([format_value(row.get(c)) for c in self.columns])
        self._sync()

    def _sync(self):
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self):
        if not self._fh.closed:
            self._fh.close()


def fsync_dir(path: str) -> None:
    """fsync the directory of ``path``, so that a file created there survives a crash."""
    try:
        fd = os.open(os.path.dirname(os.path.abspath(path)), os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. Windows
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)
