"""Logs on disk: writing the simulator's logs (CSV, Parquet) with their metadata, atomically.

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

LOG_FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
METADATA_KEY = b"tfgyro"


class LogError(ValueError):
    """A log that cannot be written or read; the message names the file and the fix."""


@contextmanager
def atomic_path(path: Path):
    """Yield a temporary path beside ``path``; rename it to ``path`` only if the block succeeds."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def log_format(path: str | Path) -> str:
    """'csv' or 'parquet' from the file name, or `LogError`."""
    suffix = Path(path).suffix.lower()
    if suffix not in LOG_FORMATS:
        raise LogError(f"{path}: unknown log format '{suffix}'; use .csv or .parquet")
    return LOG_FORMATS[suffix]


def _table(columns: dict) -> pa.Table:
    return pa.table({name: pa.array(np.asarray(values, dtype=np.float64)) for name, values in columns.items()})


def write_log(path: str | Path, columns: dict, metadata: dict) -> None:
    """Write a log's columns and metadata to ``path`` (.csv with a .meta.json sidecar, or .parquet)."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    path = Path(path)
    fmt = log_format(path)
    if not path.parent.exists():
        raise LogError(f"{path}: the folder {path.parent} does not exist")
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
    """The metadata stored with a log written by `write_log`."""
    import pyarrow.parquet as pq

    path = Path(path)
    if log_format(path) == "parquet":
        raw = pq.read_schema(path).metadata or {}
        return json.loads(raw.get(METADATA_KEY, b"{}"))
    sidecar = path.with_name(path.name + ".meta.json")
    return json.loads(sidecar.read_text(encoding="utf-8")) if sidecar.exists() else {}


def read_columns(path: str | Path) -> dict:
    """All columns of a log written by `write_log`, as float64 numpy arrays."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    path = Path(path)
    table = pq.read_table(path) if log_format(path) == "parquet" else pacsv.read_csv(path)
    return {name: table.column(name).to_numpy().astype(np.float64) for name in table.column_names}


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot store {type(value).__name__} in log metadata")
