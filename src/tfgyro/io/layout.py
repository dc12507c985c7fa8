"""The layout of a text log: delimiter, header, comment lines and units row, sniffed once."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .formats import LogError, arrow_errors

if TYPE_CHECKING:
    pass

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
    with arrow_errors(path, "text"), _open_text(path) as handle:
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


def csv_options(layout: TextLayout, columns=None, block_size: int | None = None):
    """Return pyarrow's read, parse and convert options for a text log of this layout."""
    import pyarrow.csv as pacsv

    read = pacsv.ReadOptions(skip_rows=layout.skip, column_names=layout.names,
                             **({"block_size": block_size} if block_size else {}))
    parse = pacsv.ParseOptions(delimiter=layout.delimiter)
    convert = pacsv.ConvertOptions(include_columns=columns) if columns else pacsv.ConvertOptions()
    return {"read_options": read, "parse_options": parse, "convert_options": convert}
