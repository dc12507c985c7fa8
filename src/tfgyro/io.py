"""Logs on disk: writing the simulator's logs (CSV, Parquet) with their metadata, atomically, and reading logs as users have them (`read_table`: CSV, gzip CSV with ``#`` comment lines, Parquet, HDF5, ``.npy`` memory-mapped).

- CSV: the columns, and the metadata in a sidecar ``FILE.meta.json``;
- Parquet: the columns, and the metadata as JSON under the schema key ``tfgyro``.

A file appears under its name only when it is complete: it is written beside its target under a
temporary name and renamed at the end, so an interrupted run leaves no truncated output.
"""

from __future__ import annotations

import json
import os
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pyarrow as pa

from .errors import TfgyroError

__all__ = ["LogError", "atomic_path", "log_format", "write_log", "read_metadata", "read_table", "column_names",
           "iter_batches", "stream_to_memmap", "READ_FORMATS", "STREAM_ROWS"]

LOG_FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
METADATA_KEY = b"tfgyro"


class LogError(TfgyroError):
    """A log that cannot be written or read; the message names the file and the fix."""


@contextmanager
def atomic_path(path: Path):
    """Yield a temporary path beside ``path``; rename it to ``path`` only if the block succeeds.

    Parameters
    ----------
    path : pathlib.Path
        The file to write.

    Yields
    ------
    pathlib.Path
        ``.NAME.partial-PID`` in the same folder; removed if the block fails.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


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


def _table(columns: dict) -> pa.Table:
    """Numeric columns as float64; text columns (labels) as strings."""
    return pa.table({name: pa.array(values if np.asarray(values).dtype.kind in "UO" else np.asarray(values, dtype=np.float64))
                     for name, values in columns.items()})


def write_log(path: str | Path, columns: dict, metadata: dict) -> None:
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
    if not path.parent.exists():
        raise LogError(f"the folder {path.parent} does not exist", file=path)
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
    import pyarrow.parquet as pq

    path = Path(path)
    try:
        if _suffix(path) in (".parquet", ".pq"):
            raw = pq.read_schema(path).metadata or {}
            doc = json.loads(raw.get(METADATA_KEY, b"{}"))
        else:
            sidecar = path.with_name(path.name + ".meta.json")
            doc = json.loads(sidecar.read_text(encoding="utf-8")) if sidecar.is_file() else {}
    except (OSError, ValueError, pa.ArrowException) as exc:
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


def _comment_lines(path: Path) -> int:
    import gzip

    opener = gzip.open if path.name.lower().endswith(".gz") else open
    count = 0
    with opener(path, "rt", encoding="utf-8", errors="replace") as handle:
        for line in handle:
            if not line.startswith("#"):
                break
            count += 1
    return count


def read_table(path: str | Path) -> dict:
    """Return all columns of a user's log as {name: 1-D array}, in file order.

    Parameters
    ----------
    path : str or pathlib.Path
        CSV (also ``.gz``) with a header row, after any leading ``#`` comment lines; Parquet; HDF5
        (each 1-D dataset is a column); ``.npy`` (memory-mapped; a 1-D array is the column ``data``,
        a 2-D array's columns are ``column_0`` …).

    Returns
    -------
    dict
        {name: (n,) numpy.ndarray}.

    Raises
    ------
    LogError
        Missing, unreadable or of an unknown format; names the file and what is wrong.
    """
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such file")
    kind = _suffix(path)
    try:
        if kind in (".csv", ".csv.gz", ".txt"):
            import pyarrow.csv as pacsv

            skip = _comment_lines(path)
            table = pacsv.read_csv(path, read_options=pacsv.ReadOptions(skip_rows=skip))
            return {name: table.column(name).to_numpy() for name in table.column_names}
        if kind in (".parquet", ".pq"):
            import pyarrow.parquet as pq

            table = pq.read_table(path)
            return {name: table.column(name).to_numpy() for name in table.column_names}
        if kind in (".h5", ".hdf5"):
            import h5py

            out: dict = {}
            with h5py.File(path, "r") as handle:
                handle.visititems(lambda name, obj: out.__setitem__(name, obj[()])
                                  if isinstance(obj, h5py.Dataset) and obj.ndim == 1 else None)
            if not out:
                raise LogError(f"{path}: no 1-D datasets (columns) in the HDF5 file")
            return out
        if kind == ".npy":
            array = np.load(path, mmap_mode="r")
            if array.ndim == 1:
                return {"data": array}
            if array.ndim == 2:
                return {f"column_{j}": array[:, j] for j in range(array.shape[1])}
            raise LogError(f"{path}: a .npy log must be 1-D or 2-D, this one has shape {array.shape}")
    except LogError:
        raise
    except (OSError, ValueError, KeyError) as exc:
        raise LogError(f"{path}: cannot read it as {kind} ({str(exc).splitlines()[0]})") from None
    raise LogError(f"{path}: unknown log format; use one of {', '.join(READ_FORMATS)}")


STREAM_ROWS = 1 << 20
"""Rows per batch when a log is streamed (CSV blocks of about this size, Parquet row batches)."""


def column_names(path: str | Path) -> list[str]:
    """Return the column names of a log without reading its data (CSV header, Parquet schema; else all).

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
        No header row, or a file `read_table` cannot read.
    """
    path = Path(path)
    kind = _suffix(path)
    if kind in (".csv", ".csv.gz", ".txt"):
        import gzip

        opener = gzip.open if path.name.lower().endswith(".gz") else open
        with opener(path, "rt", encoding="utf-8", errors="replace") as handle:
            for line in handle:
                if not line.startswith("#"):
                    return [name.strip().strip('"') for name in line.rstrip("\n").split(",")]
        raise LogError(f"{path}: no header row")
    if kind in (".parquet", ".pq"):
        import pyarrow.parquet as pq

        return list(pq.read_schema(path).names)
    return list(read_table(path))


def iter_batches(path: str | Path, columns: list[str] | None = None):
    """Yield a CSV or Parquet log in record batches, in order, with bounded memory.

    Parameters
    ----------
    path : str or pathlib.Path
        A CSV (also .gz) or Parquet log.
    columns : list of str, optional
        Read only these columns (all by default).

    Yields
    ------
    pyarrow.RecordBatch
        About `STREAM_ROWS` rows of CSV, or one Parquet row group (a property of the file; writers
        use about 1e6 rows), at a time.

    Raises
    ------
    LogError
        Any other format.
    """
    path = Path(path)
    kind = _suffix(path)
    if kind in (".csv", ".csv.gz", ".txt"):
        import pyarrow.csv as pacsv

        convert = pacsv.ConvertOptions(include_columns=columns) if columns else None
        yield from pacsv.open_csv(path, read_options=pacsv.ReadOptions(skip_rows=_comment_lines(path),
                                                                       block_size=STREAM_ROWS * 16),
                                  convert_options=convert)
    elif kind in (".parquet", ".pq"):
        import pyarrow.parquet as pq

        parquet = pq.ParquetFile(path, pre_buffer=False)
        # one row group at a time: iter_batches reads ahead and its memory grows with the file
        for group in range(parquet.num_row_groups):
            yield from parquet.read_row_group(group, columns=columns, use_threads=False).to_batches()
    else:
        raise LogError("only CSV and Parquet logs are streamed", file=path)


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
