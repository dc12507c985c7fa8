"""Logs on disk: writing the simulator's logs (CSV, Parquet) with their metadata, atomically, and reading logs as users have them (`read_table`: CSV, gzip CSV with ``#`` comment lines, Parquet, HDF5, ``.npy`` memory-mapped).

- CSV: the columns, and the metadata in a sidecar ``FILE.meta.json``;
- Parquet: the columns, and the metadata as JSON under the schema key ``tfgyro``.

A file appears under its name only when it is complete: it is written beside its target under a
temporary name and renamed at the end, so an interrupted run leaves no truncated output.

pyarrow is imported by the functions that read or write CSV and Parquet, so that a command on a
``.npy`` log does not pay its import (0.1 s).
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import TfgyroError

if TYPE_CHECKING:
    import pyarrow as pa

__all__ = ["LogError", "FolderBusyError", "FileColumns", "text_layout", "abandon_writes", "atomic_path", "writing_folder", "check_complete", "INCOMPLETE", "log_format", "write_log", "read_metadata", "read_table", "column_names",
           "iter_batches", "stream_to_memmap", "READ_FORMATS", "STREAM_ROWS"]

LOG_FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
METADATA_KEY = b"tfgyro"


class LogError(TfgyroError):
    """A log that cannot be written or read; the message names the file and the fix."""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale_partials(path: Path) -> None:
    """Remove ``.NAME.partial-PID`` files beside ``path`` left by processes that were killed."""
    prefix = f".{path.name}.partial-"
    try:
        candidates = list(path.parent.glob(prefix + "*"))
    except OSError:
        return
    for stale in candidates:
        pid = stale.name[len(prefix):]
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            stale.unlink(missing_ok=True)


_UNFINISHED: set = set()
"""Temporary files and folder locks of this process's writes in progress (`abandon_writes`)."""


def abandon_writes() -> None:
    """Remove this process's unfinished temporary files and release its folder locks, at once.

    For a handler of SIGTERM that ends the process without unwinding: the outputs that were being
    written never appear, and an incomplete folder keeps its `INCOMPLETE` marker.
    """
    for path in list(_UNFINISHED):
        Path(path).unlink(missing_ok=True)
    _UNFINISHED.clear()


@contextmanager
def atomic_path(path: Path):
    """Yield a temporary path beside ``path``; rename it to ``path`` only if the block succeeds.

    Debris of a writer that was killed (its process is gone) is removed first. An error writing the
    temporary file names ``path``, not the temporary name.

    Parameters
    ----------
    path : pathlib.Path
        The file to write.

    Yields
    ------
    pathlib.Path
        ``.NAME.partial-PID`` in the same folder; removed if the block fails.

    Raises
    ------
    LogError
        The folder is missing or cannot be written.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise LogError(f"cannot write it: the folder {path.parent} does not exist; create it first", file=path,
                       parameter="out")
    _remove_stale_partials(path)
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    _UNFINISHED.add(tmp)
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        if str(tmp) not in f"{exc} {exc.filename}":
            raise
        reason = (exc.strerror or str(exc).splitlines()[0]).replace(str(tmp), str(path))
        raise LogError(f"cannot write it ({reason})", file=path) from None
    finally:
        _UNFINISHED.discard(tmp)
        if tmp.exists():
            tmp.unlink()


INCOMPLETE = ".tfgyro-incomplete"
"""The marker a folder carries while it is being written (and after its writer was killed)."""
LOCK = ".tfgyro-lock"
"""The lock file of a folder's one writer: its process id."""


class FolderBusyError(LogError):
    """A folder that another process is writing."""


@contextmanager
def writing_folder(folder: str | Path, what: str):
    """Hold a folder as its one writer while the block writes it; mark it incomplete until the block ends.

    Parameters
    ----------
    folder : str or pathlib.Path
        Created if absent.
    what : str
        The writer, for the marker and messages ("campaign").

    Yields
    ------
    pathlib.Path
        The folder.

    Raises
    ------
    FolderBusyError
        Another live process holds the folder (a lock left by a killed process is taken over).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    lock = folder / LOCK
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            text = lock.read_text(errors="replace").strip()
            if text.isdigit() and _alive(int(text)):
                raise FolderBusyError(f"another {what} (process {text}) is writing this folder; wait for it or "
                                      "choose another folder", file=folder) from None
            lock.unlink(missing_ok=True)  # its writer was killed
            continue
        with os.fdopen(fd, "w") as handle:
            handle.write(f"{os.getpid()}\n")
        _UNFINISHED.add(lock)
        break
    else:
        raise FolderBusyError(f"cannot take the folder's lock {LOCK}", file=folder)
    marker = folder / INCOMPLETE
    marker.write_text(f"{what} started by process {os.getpid()}; not complete until this file is gone\n")
    try:
        yield folder
        marker.unlink()
    finally:
        _UNFINISHED.discard(lock)
        lock.unlink(missing_ok=True)


def check_complete(folder: str | Path) -> None:
    """Refuse a folder whose writer has not finished (or was killed).

    Parameters
    ----------
    folder : str or pathlib.Path
        A folder of logs.

    Raises
    ------
    LogError
        The folder carries the `INCOMPLETE` marker.
    """
    marker = Path(folder) / INCOMPLETE
    if marker.exists():
        raise LogError(f"the folder is incomplete ({marker.read_text(errors='replace').strip()}); run its writer "
                       "again to the end before using it", file=folder)


def log_format(path: str | Path) -> str:
    """Return the format a log is written in, from its file name.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    str
        ``"csv"`` or ``"parquet"``.

    Raises
    ------
    LogError
        Any other suffix.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in LOG_FORMATS:
        raise LogError(f"unknown log format '{suffix}'; use .csv or .parquet", file=path)
    return LOG_FORMATS[suffix]


def _table(columns: Mapping) -> pa.Table:
    """Numeric columns as float64; text columns (labels) as strings."""
    import pyarrow as pa

    return pa.table({name: pa.array(values if np.asarray(values).dtype.kind in "UO" else np.asarray(values, dtype=np.float64))
                     for name, values in columns.items()})


def write_log(path: str | Path, columns: Mapping, metadata: dict) -> None:
    """Write a log's columns and metadata atomically (.csv with a .meta.json sidecar, or .parquet).

    Parameters
    ----------
    path : str or pathlib.Path
        The file; its folder must exist.
    columns : dict
        {name: (n,) array}; numeric columns are written as float64, text columns as strings.
    metadata : dict
        JSON-serialisable (numpy scalars and arrays allowed).

    Raises
    ------
    LogError
        Unknown format or missing folder.
    """
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    path = Path(path)
    fmt = log_format(path)
    table = _table(columns)
    meta_text = json.dumps(metadata, indent=1, default=_json_default)
    if fmt == "parquet":
        table = table.replace_schema_metadata({METADATA_KEY: meta_text.encode()})
        with atomic_path(path) as tmp:
            pq.write_table(table, tmp)
        return
    sidecar = path.with_name(path.name + ".meta.json")
    with atomic_path(sidecar) as tmp_meta, atomic_path(path) as tmp:
        tmp_meta.write_text(meta_text, encoding="utf-8")
        pacsv.write_csv(table, tmp)


def read_metadata(path: str | Path) -> dict:
    """Return the metadata stored with a log (Parquet schema key or ``FILE.meta.json``), else {}.

    Parameters
    ----------
    path : str or pathlib.Path
        The log.

    Returns
    -------
    dict
        The metadata; {} for a log that has none (a user's CSV, HDF5, .npy).

    Raises
    ------
    LogError
        Metadata that are present but not readable JSON.
    """
    path = Path(path)
    try:
        if _suffix(path) in (".parquet", ".pq"):
            import pyarrow.parquet as pq

            _check_readable(path)
            raw = pq.read_schema(path).metadata or {}
            doc = json.loads(raw.get(METADATA_KEY, b"{}"))
        else:
            sidecar = path.with_name(path.name + ".meta.json")
            doc = json.loads(sidecar.read_text(encoding="utf-8")) if sidecar.is_file() else {}
    except (OSError, ValueError, *_arrow_exception()) as exc:
        raise LogError(f"cannot read the log's metadata ({str(exc).splitlines()[0] if str(exc) else exc})",
                       file=path) from None
    if not isinstance(doc, dict):
        raise LogError("the log's metadata are not a JSON object", file=path)
    return doc


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot store {type(value).__name__} in log metadata")


READ_FORMATS = (".csv", ".csv.gz", ".txt", ".parquet", ".pq", ".h5", ".hdf5", ".npy")


def _suffix(path: Path) -> str:
    name = path.name.lower()
    for ending in sorted(READ_FORMATS, key=len, reverse=True):
        if name.endswith(ending):
            return ending
    return path.suffix.lower()


TEXT_KINDS = (".csv", ".csv.gz", ".txt")
DELIMITERS = (",", "\t", ";", " ")
"""Column separators a text log may use, sniffed from its header row in this order."""


@dataclass(frozen=True)
class TextLayout:
    """How a text log is laid out: lines before the header, the separator, the column names."""

    skip: int
    delimiter: str
    names: list


def _open_text(path: Path):
    import gzip

    return gzip.open(path, "rb") if path.name.lower().endswith(".gz") else open(path, "rb")


def text_layout(path: str | Path) -> TextLayout:
    """Read a text log's head: ``#`` comment lines, the header row, its separator and column names.

    A UTF-8 byte-order mark is skipped; UTF-16/32 and binary files are refused, as are duplicate or
    empty column names.

    Parameters
    ----------
    path : str or pathlib.Path
        A .csv, .csv.gz or .txt log.

    Returns
    -------
    TextLayout
        Lines to skip before the data (comments and the header), separator, names.

    Raises
    ------
    LogError
        Not UTF-8 text, no header row, or a header whose names repeat or are empty.
    """
    path = Path(path)
    with _arrow_errors(path, "text"), _open_text(path) as handle:
        head = handle.read(1 << 16)
        if head.startswith((b"\xff\xfe", b"\xfe\xff")) or head[:200].count(b"\x00") > 2:
            kind = "UTF-16 or UTF-32 text" if head.startswith((b"\xff\xfe", b"\xfe\xff")) else "binary data"
            raise LogError(f"the file holds {kind}, not a UTF-8 text log; save it as UTF-8 CSV", file=path)
        handle.seek(0)
        skip = 0
        for raw in handle:
            line = raw.decode("utf-8", errors="strict").lstrip("\ufeff").rstrip("\r\n")
            skip += 1
            if line.startswith("#") or not line.strip():
                continue
            delimiter = next((d for d in DELIMITERS if d in line.strip()), ",")
            parts = line.strip().split() if delimiter == " " else line.split(delimiter)
            names = [name.strip().strip('"') for name in parts]
            break
        else:
            raise LogError("no header row (a line of column names) in the file", file=path)
    if delimiter == " " and "  " in line.strip():
        raise LogError("the columns are separated by runs of spaces; separate them by one comma or one tab",
                       file=path)
    empty = [k + 1 for k, name in enumerate(names) if not name]
    if empty:
        raise LogError(f"column {empty[0]} of the header has no name; name every column", file=path)
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise LogError(f"column name '{repeated[0]}' appears {names.count(repeated[0])} times in the header; each "
                       "column needs a name of its own", file=path, column=repeated[0])
    return TextLayout(skip, delimiter, names)


def _csv_options(layout: TextLayout, columns=None, block_size: int | None = None):
    import pyarrow.csv as pacsv

    read = pacsv.ReadOptions(skip_rows=layout.skip, column_names=layout.names,
                             **({"block_size": block_size} if block_size else {}))
    parse = pacsv.ParseOptions(delimiter=layout.delimiter)
    convert = pacsv.ConvertOptions(include_columns=columns) if columns else pacsv.ConvertOptions()
    return {"read_options": read, "parse_options": parse, "convert_options": convert}


def _arrow_exception() -> tuple:
    """Return pyarrow's exception base if a reader has loaded pyarrow (only then can it be raised), else ()."""
    arrow = sys.modules.get("pyarrow")
    return (arrow.ArrowException,) if arrow is not None else ()


@contextmanager
def _arrow_errors(path: Path, kind: str):
    """Turn what a reader raises on a damaged file into one `LogError` naming the file."""
    try:
        yield
    except LogError:
        raise
    except UnicodeDecodeError as exc:
        raise LogError(f"not UTF-8 text (byte {exc.start} of a line); save it as UTF-8", file=path) from None
    except FileNotFoundError:
        raise LogError("no such file", file=path) from None
    except IsADirectoryError:
        raise LogError("is a folder, not a log file; give a log file", file=path) from None
    except (OSError, ValueError, KeyError, EOFError, *_arrow_exception()) as exc:
        first = (str(exc).splitlines() or [type(exc).__name__])[0]
        where = _row_of(first)
        raise LogError(f"cannot read it as {kind} ({first}){where}", file=path) from None


def _row_of(message: str) -> str:
    """Pyarrow's "Row #N" in a CSV error, told as a data row."""
    import re

    match = re.search(r"[Rr]ow #(\d+)", message)
    return f"; look at line {match.group(1)} of the file" if match else ""


def _check_readable(path: Path) -> None:
    if not path.exists():
        raise LogError("no such file", file=path)
    if path.is_dir():
        raise LogError("is a folder, not a log file; give a log file", file=path)


def read_table(path: str | Path) -> dict:
    """Return all columns of a user's log as {name: 1-D array}, in file order.

    Parameters
    ----------
    path : str or pathlib.Path
        Text (.csv, .csv.gz, .txt) with a header row after any ``#`` comment lines, separated by
        commas, tabs, semicolons or single spaces (`text_layout`); Parquet; HDF5 (each 1-D dataset is a
        column); ``.npy`` (memory-mapped; a 1-D array is the column ``data``, a 2-D array's columns
        are ``column_0`` …).

    Returns
    -------
    dict
        {name: (n,) numpy.ndarray}.

    Raises
    ------
    LogError
        Missing, unreadable, damaged or of an unknown format; names the file and what is wrong.
    """
    path = Path(path)
    _check_readable(path)
    kind = _suffix(path)
    with _arrow_errors(path, kind):
        if kind in TEXT_KINDS:
            import pyarrow.csv as pacsv

            table = pacsv.read_csv(path, **_csv_options(text_layout(path)))
            return {name: table.column(name).to_numpy() for name in table.column_names}
        if kind in (".parquet", ".pq"):
            import pyarrow.parquet as pq

            table = pq.read_table(path)
            _check_unique(table.column_names, path)
            return {name: table.column(name).to_numpy() for name in table.column_names}
        if kind in (".h5", ".hdf5"):
            import h5py

            out: dict = {}
            with h5py.File(path, "r") as handle:
                handle.visititems(lambda name, obj: out.__setitem__(name, obj[()])
                                  if isinstance(obj, h5py.Dataset) and obj.ndim == 1 else None)
            if not out:
                raise LogError("no 1-D datasets (columns) in the HDF5 file", file=path)
            return out
        if kind == ".npy":
            array = np.load(path, mmap_mode="r")
            if array.ndim == 1:
                return {"data": array}
            if array.ndim == 2:
                return {f"column_{j}": array[:, j] for j in range(array.shape[1])}
            raise LogError(f"a .npy log must be 1-D or 2-D, this one has shape {array.shape}", file=path)
    raise LogError(f"unknown log format; use one of {', '.join(READ_FORMATS)}", file=path)


def _check_unique(names, path: Path) -> None:
    repeated = sorted({name for name in names if list(names).count(name) > 1})
    if repeated:
        raise LogError(f"column name '{repeated[0]}' appears more than once; each column needs a name of its own",
                       file=path, column=repeated[0])


STREAM_ROWS = 1 << 20
"""Rows per batch when a log is streamed (CSV blocks of about this size, Parquet row batches)."""


def column_names(path: str | Path) -> list[str]:
    """Return the column names of a log without reading its data (text header, Parquet schema; else all).

    Parameters
    ----------
    path : str or pathlib.Path
        The log.

    Returns
    -------
    list of str
        The names, in file order.

    Raises
    ------
    LogError
        No header row, repeated names, or a file `read_table` cannot read.
    """
    path = Path(path)
    _check_readable(path)
    kind = _suffix(path)
    if kind in TEXT_KINDS:
        return text_layout(path).names
    if kind in (".parquet", ".pq"):
        import pyarrow.parquet as pq

        with _arrow_errors(path, "Parquet"):
            names = list(pq.read_schema(path).names)
        _check_unique(names, path)
        return names
    return list(read_table(path))


def iter_batches(path: str | Path, columns: list[str] | None = None):
    """Yield a text or Parquet log in record batches, in order, with bounded memory.

    Parameters
    ----------
    path : str or pathlib.Path
        A text (`text_layout`) or Parquet log.
    columns : list of str, optional
        Read only these columns (all by default).

    Yields
    ------
    pyarrow.RecordBatch
        About `STREAM_ROWS` rows of text, or one Parquet row group (a property of the file; writers
        use about 1e6 rows), at a time.

    Raises
    ------
    LogError
        Any other format, or a damaged file (named, with the line where pyarrow says).
    """
    path = Path(path)
    _check_readable(path)
    kind = _suffix(path)
    with _arrow_errors(path, kind.lstrip(".")):
        if kind in TEXT_KINDS:
            import pyarrow.csv as pacsv

            yield from pacsv.open_csv(path, **_csv_options(text_layout(path), columns, STREAM_ROWS * 16))
        elif kind in (".parquet", ".pq"):
            import pyarrow.parquet as pq

            parquet = pq.ParquetFile(path, pre_buffer=False)
            _check_unique(parquet.schema_arrow.names, path)
            # one row group at a time: iter_batches reads ahead and its memory grows with the file
            for group in range(parquet.num_row_groups):
                yield from parquet.read_row_group(group, columns=columns, use_threads=False).to_batches()
        else:
            raise LogError("only text and Parquet logs are streamed", file=path)


def stream_to_memmap(path: str | Path, names: list[str], folder: str | Path) -> dict:
    """Stream columns of a CSV or Parquet log into float64 files in ``folder``; return them memory-mapped.

    Memory stays bounded whatever the log's length (`iter_batches`). Rows keep their order and none
    is dropped.

    Parameters
    ----------
    path : str or pathlib.Path
        The log.
    names : list of str
        The columns to read.
    folder : str or pathlib.Path
        A temporary folder for the float64 files.

    Returns
    -------
    dict
        {name: (n,) numpy.memmap}.

    Raises
    ------
    LogError
        A non-numeric column (named), an unreadable file, or no rows.
    """
    import pyarrow as pa
    import pyarrow.compute as pc

    path = Path(path)
    files = {name: open(Path(folder) / f"{index}.f64", "wb") for index, name in enumerate(names)}
    rows = 0
    try:
        for batch in iter_batches(path, names):
            for name in names:
                column = batch.column(batch.schema.get_field_index(name))
                try:
                    values = pc.cast(column, "float64").to_numpy(zero_copy_only=False)
                except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
                    raise LogError(f"{path}: column '{name}' is not numeric near row {rows + 1}") from None
                files[name].write(np.ascontiguousarray(values).tobytes())
            rows += batch.num_rows
    except (pa.ArrowInvalid, OSError) as exc:
        raise LogError(f"{path}: cannot stream it ({str(exc).splitlines()[0]})") from None
    finally:
        for handle in files.values():
            handle.close()
    if rows == 0:
        raise LogError(f"{path}: the log has no rows")
    return {name: np.memmap(Path(folder) / f"{index}.f64", dtype=np.float64, mode="r", shape=(rows,))
            for index, name in enumerate(names)}


class FileColumns(Mapping):
    """The columns of a text or Parquet log as a read-only mapping, each streamed on first use.

    A column is read once, with bounded memory (`stream_to_memmap`), into a float64 file in ``folder``
    and memory-mapped: a `Log` over it holds logs of any length. `prefetch` reads several columns in
    one pass over the file.

    Parameters
    ----------
    path : str or pathlib.Path
        The log.
    folder : str or pathlib.Path
        A temporary folder that outlives the columns' use.

    Examples
    --------
    >>> columns = FileColumns("long.parquet", tmp)  # doctest: +SKIP
    >>> columns.prefetch(["time_s", "gyro_dps"]); columns["gyro_dps"][:3]  # doctest: +SKIP
    memmap([0.01, 0.02, 0.0])
    """

    def __init__(self, path: str | Path, folder: str | Path):
        self.path, self.folder = Path(path), Path(folder)
        self.names = column_names(path)
        self._cache: dict = {}

    def prefetch(self, names) -> None:
        """Stream the columns ``names`` (those the log has) in one pass."""
        import tempfile

        todo = [n for n in dict.fromkeys(names) if n in self.names and n not in self._cache]
        if todo:
            self._cache.update(stream_to_memmap(self.path, todo, tempfile.mkdtemp(dir=self.folder)))

    def __getitem__(self, name: str) -> np.ndarray:
        """Return one column, memory-mapped (streamed now if it was not yet)."""
        if name not in self.names:
            raise KeyError(name)
        self.prefetch([name])
        return self._cache[name]

    def __iter__(self):
        """Iterate over the column names, in file order."""
        return iter(self.names)

    def __len__(self) -> int:
        """Return the number of columns."""
        return len(self.names)
