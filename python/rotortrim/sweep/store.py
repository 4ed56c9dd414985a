"""The sweep file: held under an exclusive lock for the whole run, its settings recorded, one row
appended per finished case (flushed and fsync'd), resumed and read back.

Two formats, chosen by the file's ending:

* ``.csv``: a first line ``# rotortrim-sweep {settings as JSON}``, the header, then one line per
  case. A kill leaves at most a torn last line, which a resume cuts off.
* ``.parquet``: Parquet cannot be appended to, so the rows of a running sweep go to a journal
  ``FILE.journal`` beside it (a CSV file of the same form); when the run ends, the Parquet file
  and the journal are merged into a new Parquet file that atomically replaces the old one, and
  the journal is removed. A killed run leaves the journal, which a resume (and
  :func:`read_sweep`) reads with the Parquet file.

A row for a case that is already in the file supersedes the earlier one (``--retry-failed``
appends the new rows); when the run completes, the file is rewritten with one row per case.

The lock is ``fcntl.flock`` on the file itself (POSIX; on a network file system it is only as
good as the server's locking). A file rewritten under the lock is locked before it replaces the
old one, and a writer that locked a file since replaced looks again, so two writers never hold
the same path.
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import os
from contextlib import contextmanager

from ..errors import InputError, RotortrimError
from .table import TEXT_COLUMNS, SweepResult, format_value, parse_value

#: The first line of a CSV sweep file starts with this, then the settings as JSON.
SETTINGS_PREFIX = "# rotortrim-sweep "

#: The key of the settings in a Parquet file's schema metadata.
PARQUET_KEY = b"rotortrim-sweep"

FORMATS = (".csv", ".parquet")

#: Integer columns (for the Parquet schema); the rest of the non-text columns are floats.
_INT_COLUMNS = {"iterations", "periods", "cold_periods", "periods_identify", "order"}


class SweepFileLocked(RotortrimError, OSError):
    """Another running sweep holds the lock on the sweep file."""


def package_version() -> str:
    """The installed rotortrim version ("unknown" when not installed as a distribution)."""
    try:
        from importlib import metadata  # ~20 ms to import: only when a sweep file is written

        return metadata.version("rotortrim")
    except ImportError:  # pragma: no cover - run from a source tree
        return "unknown"


def file_format(path) -> str:
    """".csv" or ".parquet", from the file's ending; other endings are refused."""
    p = os.fspath(path)
    for ext in FORMATS:
        if p.lower().endswith(ext):
            return ext
    raise InputError(f"{p}: the sweep file's format follows its ending; supported: .csv, "
                     ".parquet")


def row_key(row: dict, swept: list[str]) -> tuple:
    """The case a row belongs to: its swept parameter values."""
    return tuple(float(row[p]) for p in swept)


def _pyarrow():
    # pyarrow is an optional extra (rotortrim[parquet]), needed only for .parquet files.
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise InputError("Parquet sweep files need pyarrow: pip install 'rotortrim[parquet]' "
                         "(or write a .csv file)") from None
    return pa, pq


# --------------------------------------------------------------------------------------------
# the lock


def lock(path: str) -> int:
    """Open (creating if need be, never truncating) and lock ``path``; the descriptor holds the
    lock until it is closed. A second writer gets :class:`SweepFileLocked` at once."""
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise SweepFileLocked(f"{path} is being written by another sweep (it holds the "
                                  "file's lock): wait for it to finish, or write to another "
                                  "file") from None
        except BaseException:
            os.close(fd)
            raise
        try:
            st = os.stat(path)
        except FileNotFoundError:
            st = None
        mine = os.fstat(fd)
        if st is not None and (st.st_dev, st.st_ino) == (mine.st_dev, mine.st_ino):
            return fd
        os.close(fd)  # the file was replaced or removed while we waited: lock the new one


@contextmanager
def naming(path: str):
    """Give an OSError that names no file (a full disk on write) the sweep file's name."""
    try:
        yield
    except OSError as exc:
        if exc.filename is None and not isinstance(exc, SweepFileLocked):
            raise OSError(exc.errno, exc.strerror or str(exc), path) from exc
        raise


def fsync_dir(path: str) -> None:
    """fsync the directory of ``path``, so that a file created or renamed there survives a
    crash."""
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


# --------------------------------------------------------------------------------------------
# CSV lines


def _parse_csv(data: bytes, path) -> tuple[dict | None, list[str], list[dict], int]:
    """(settings or None, header, rows, the length of the complete part) of a CSV sweep file's
    bytes. A last line cut short by a kill (no newline, or too few fields) is not complete."""
    keep = data.rfind(b"\n") + 1  # complete lines only
    settings = None
    header: list[str] = []
    rows = []
    pos = 0
    lines = data[:keep].split(b"\n")[:-1]
    for k, raw in enumerate(lines, start=1):
        line_start, pos = pos, pos + len(raw) + 1
        text = raw.decode("utf-8", errors="replace").rstrip("\r")
        if not header and text.startswith("#"):
            if text.startswith(SETTINGS_PREFIX):
                try:
                    settings = json.loads(text[len(SETTINGS_PREFIX):])
                except ValueError:
                    raise InputError(f"{path}: line {k}: the settings are not JSON") from None
            continue
        fields = next(csv.reader([text]), [])
        if not header:
            header = fields
            continue
        if len(fields) != len(header):
            if k == len(lines):  # a torn last line
                keep = line_start
                break
            raise InputError(f"{path}: line {k} has {len(fields)} fields, the header "
                             f"{len(header)}; not a sweep file or edited by hand")
        rows.append({c: parse_value(c, v) for c, v in zip(header, fields)})
    if not header:
        keep = 0
    return settings, header, rows, keep


def _csv_lines(settings: dict | None, columns: list[str], rows: list[dict], *,
               head: bool = True) -> str:
    """The text of a CSV sweep file (``head``: with its settings line and header)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    if head:
        buf.write(SETTINGS_PREFIX + json.dumps(settings, sort_keys=True) + "\n")
        w.writerow(columns)
    for r in rows:
        w.writerow([format_value(r.get(c)) for c in columns])
    return buf.getvalue()


def _read_all(fd: int) -> bytes:
    os.lseek(fd, 0, os.SEEK_SET)
    chunks = []
    while chunk := os.read(fd, 1 << 20):
        chunks.append(chunk)
    return b"".join(chunks)


def _write_all(fd: int, text: str) -> None:
    data = text.encode("utf-8")
    while data:
        data = data[os.write(fd, data):]
    os.fsync(fd)


# --------------------------------------------------------------------------------------------
# Parquet tables


def _parquet_table(settings: dict | None, columns: list[str], rows: list[dict]):
    pa, _ = _pyarrow()
    fields = []
    for c in columns:
        t = (pa.string() if c in TEXT_COLUMNS else pa.bool_() if c == "converged"
             else pa.int64() if c in _INT_COLUMNS else pa.float64())
        fields.append(pa.field(c, t))
    meta = {PARQUET_KEY: json.dumps(settings, sort_keys=True).encode()} if settings else None
    schema = pa.schema(fields, metadata=meta)
    data = {c: [r.get(c) for r in rows] for c in columns}
    return pa.Table.from_pydict(data, schema=schema)


def _read_parquet(path) -> tuple[dict | None, list[str], list[dict]]:
    _, pq = _pyarrow()
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: not a Parquet file ({exc})") from None
    meta = table.schema.metadata or {}
    settings = json.loads(meta[PARQUET_KEY]) if PARQUET_KEY in meta else None
    return settings, list(table.column_names), table.to_pylist()


def journal_path(path) -> str:
    """Where the rows of a running Parquet sweep are journaled."""
    return os.fspath(path) + ".journal"


def _merge(rows: list[dict], swept: list[str] | None) -> list[dict]:
    """One row per case, the last written winning (in the order the cases first appear)."""
    if not swept:
        return rows
    out: dict[tuple, dict] = {}
    for r in rows:
        try:
            k = row_key(r, swept)
        except (KeyError, TypeError, ValueError):
            raise InputError("a row of the sweep file lacks the swept values") from None
        out[k] = r
    return list(out.values())


# --------------------------------------------------------------------------------------------
# the open file of a running sweep


def _differences(mine: dict, theirs: dict) -> list[str]:
    out = []
    for k in sorted(set(mine) | set(theirs)):
        a, b = mine.get(k, "(unset)"), theirs.get(k, "(unset)")
        if isinstance(a, dict) and isinstance(b, dict):
            out += [f"{k}.{d}" for d in _differences(a, b)]
        elif a != b:
            out.append(f"{k}: {json.dumps(a)} here, {json.dumps(b)} in the file")
    return out


class SweepStore:
    """A sweep file open for a run: locked from here to :meth:`close`.

    Parameters
    ----------
    path : path
        ``.csv`` or ``.parquet``.
    columns : list of str
        The table's columns; the parameter columns are those before ``converged``.
    settings : dict
        What changes the results (task, model, options, package version), recorded in the file.
    resume : bool
        Continue a file that holds rows; without it such a file is refused.

    Attributes
    ----------
    rows : list of dict
        The rows already in the file, one per case (a later row superseding an earlier one).
    """

    def __init__(self, path, columns: list[str], settings: dict, *, resume: bool):
        self.path = os.fspath(path)
        self.format = file_format(path)
        self.columns = list(columns)
        self.params = self.columns[: self.columns.index("converged")]
        self.settings = json.loads(json.dumps(settings, sort_keys=True))  # as the file holds it
        if self.format == ".parquet":
            _pyarrow()  # refuse before any file is made
        existed = os.path.exists(self.path)
        self._log: int | None = None
        self._keys: set[tuple] = set()
        self._superseded = False
        with naming(self.path):
            self._fd = lock(self.path)
        try:
            with naming(self.path):
                self._open(resume)
        except BaseException:
            self.close(remove=not existed)
            raise

    # reading what is there -----------------------------------------------------------------
    def _check(self, where: str, settings, header) -> None:
        if header != self.columns:
            if settings is None and "converged" not in header:
                raise InputError(f"{where}: not a rotortrim sweep file (no 'converged' column)")
            raise InputError(f"{where} holds a different sweep: its columns {header} differ "
                             f"from this sweep's {self.columns}")
        if settings is None:
            raise InputError(f"{where} records no settings (written by an older rotortrim), so a "
                             "resume cannot tell whether it was made with the same ones: write "
                             "to a new file")
        diff = _differences(self.settings, settings)
        if diff:
            raise InputError(f"{where} was made with other settings ({'; '.join(diff)}): resume "
                             "with the settings it was made with, or write to a new file")

    def _open(self, resume: bool) -> None:
        rows: list[dict] = []
        if self.format == ".csv":
            data = _read_all(self._fd)
            if data and not resume:
                raise InputError(f"{self.path} already exists: resume it with resume=True "
                                 "(--resume), or remove it")
            settings, header, rows, keep = _parse_csv(data, self.path)
            if header:
                self._check(self.path, settings, header)
            self._log = self._fd
            self._continue(self._fd, keep, len(data))
        else:
            jpath = journal_path(self.path)
            size = os.fstat(self._fd).st_size
            jfd = os.open(jpath, os.O_RDWR | os.O_CREAT, 0o666)
            self._log = jfd
            jdata = _read_all(jfd)
            if (size or jdata) and not resume:
                raise InputError(f"{self.path} already exists: resume it with resume=True "
                                 "(--resume), or remove it")
            if size:
                settings, header, rows = _read_parquet(self.path)
                self._check(self.path, settings, header)
            settings, header, more, keep = _parse_csv(jdata, jpath)
            if header:
                self._check(jpath, settings, header)
            rows += more
            self._continue(jfd, keep, len(jdata))
        self._superseded = len(_merge(rows, self.params)) != len(rows)
        self.rows = _merge(rows, self.params)
        self._keys = {row_key(r, self.params) for r in self.rows}

    def _continue(self, fd: int, keep: int, size: int) -> None:
        """Cut a torn last line (or an incomplete head) off the log and start it if empty."""
        if keep != size:
            os.ftruncate(fd, keep)
            os.fsync(fd)
        os.lseek(fd, 0, os.SEEK_END)
        if keep == 0:
            _write_all(fd, _csv_lines(self.settings, self.columns, []))
            fsync_dir(self.path)

    # writing ----------------------------------------------------------------------------------
    def write(self, row: dict) -> None:
        """Append one case's row; on disk (fsync'd) when this returns."""
        key = row_key(row, self.params)
        self._superseded |= key in self._keys
        self._keys.add(key)
        self.rows.append(row)
        with naming(self.path):
            _write_all(self._log, _csv_lines(None, self.columns, [row], head=False))

    def finish(self) -> None:
        """At the end of a complete run: one row per case in the file (CSV: rewritten only if a
        row was superseded), the journal of a Parquet file merged into it."""
        if self.format == ".csv" and not self._superseded:
            return
        with naming(self.path):
            self._rewrite()

    def _rewrite(self) -> None:
        rows = _merge(self.rows, self.params)
        tmp = f"{self.path}.tmp-{os.getpid()}"
        fd = lock(tmp)
        try:
            os.ftruncate(fd, 0)
            if self.format == ".csv":
                _write_all(fd, _csv_lines(self.settings, self.columns, rows))
            else:
                _, pq = _pyarrow()
                pq.write_table(_parquet_table(self.settings, self.columns, rows), tmp)
                os.fsync(fd)
            os.replace(tmp, self.path)  # locked before it takes the name
            fsync_dir(self.path)
        except BaseException:
            os.close(fd)
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        old, self._fd = self._fd, fd
        if self.format == ".parquet":
            os.close(self._log)
            os.unlink(journal_path(self.path))
            fsync_dir(self.path)
        self._log = None if self.format == ".parquet" else fd
        os.close(old)

    def close(self, remove: bool = False) -> None:
        """Release the lock (``remove``: delete the file first, for one made by this run that
        was refused)."""
        if remove:
            for p in (self.path, journal_path(self.path)):
                if os.path.exists(p) and os.path.getsize(p) == 0:
                    os.unlink(p)
        for fd in {self._log, self._fd} - {None}:
            os.close(fd)
        self._log = self._fd = None


def read_sweep(path) -> SweepResult:
    """Read a sweep file (``.csv`` or ``.parquet``, with the journal of a Parquet sweep that was
    killed) back into a :class:`SweepResult`, one row per case.

    The parameter columns are those before ``converged``; the swept ones are those of them that
    take more than one value.
    """
    path = os.fspath(path)
    fmt = file_format(path)
    rows: list[dict] = []
    header: list[str] = []
    settings = None
    if fmt == ".parquet":
        if os.path.getsize(path):
            settings, header, rows = _read_parquet(path)
        if os.path.exists(journal_path(path)):
            with open(journal_path(path), "rb") as fh:
                jsettings, jheader, more, _ = _parse_csv(fh.read(), journal_path(path))
            settings, header, rows = settings or jsettings, header or jheader, rows + more
    else:
        with open(path, "rb") as fh:
            settings, header, rows, _ = _parse_csv(fh.read(), path)
    if "converged" not in header:
        raise InputError(f"{path}: not a rotortrim sweep file (no 'converged' column)")
    params = header[: header.index("converged")]
    rows = _merge(rows, params)
    swept = [p for p in params if len({r.get(p) for r in rows}) > 1]
    return SweepResult(rows, header, params, swept, {"settings": settings}, path)
