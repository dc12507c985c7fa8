"""Compensation: remove a calibrated error model from a log, streaming, every row kept in order.

`compensate_log(log, cal, out)` reads the log in batches (Parquet row groups, CSV blocks), adds
``gyro_comp_dps`` = `errormodel.invert` of ``gyro_dps`` with the log's temperature and specific force,
and writes the result under a temporary name, renamed only when complete. Rows in = rows out, checked.
Samples outside the calibration's valid ranges are counted (one warning) or, on request, refused.
`compensate_triad_log` does the same for an IMU triad (`triad.model`): rate and specific force of
three axes from their raw columns.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa

from .kernel import coefficient_vector, invert_kernel
from ..io import LogError, _comment_lines, _suffix, atomic_path
from ..units import G


class CompensationError(ValueError):
    """A log that cannot be compensated, or samples refused; names the file, column and fix."""


NEEDED = ("gyro_dps", "fx_g", "fz_g", "temp_c")



def _batches(path: Path):
    kind = _suffix(path)
    if kind in (".parquet", ".pq"):
        import pyarrow.parquet as pq

        parquet = pq.ParquetFile(path, pre_buffer=False)
        for group in range(parquet.num_row_groups):
            yield from parquet.read_row_group(group, use_threads=False).to_batches()
    elif kind in (".csv", ".csv.gz"):
        import pyarrow.csv as pacsv

        yield from pacsv.open_csv(path, read_options=pacsv.ReadOptions(skip_rows=_comment_lines(path)))
    else:
        raise CompensationError(f"{path}: compensate reads .parquet or .csv logs")


def rewrite_log(log, out, needed, transform) -> int:
    """Stream ``log`` to ``out`` (atomically) with the columns ``transform(col, names, first_row)`` adds.

    ``col`` holds the ``needed`` columns of one batch as float arrays, checked finite; the function
    returns {new column: array}. Returns the row count; rows in = rows out, in order, is checked.
    """
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    log, out = Path(log), Path(out)
    if not log.exists():
        raise CompensationError(f"{log}: no such file")
    out_kind = _suffix(out)
    if out_kind not in (".parquet", ".pq", ".csv"):
        raise CompensationError(f"{out}: write .parquet or .csv")
    rows_in = rows_out = 0
    writer = None
    with atomic_path(out) as tmp:
        try:
            for batch in _batches(log):
                names = batch.schema.names
                missing = [c for c in needed if c not in names]
                if missing:
                    raise CompensationError(f"{log}: missing column '{missing[0]}' (compensation needs "
                                            f"{', '.join(needed)})")
                col = {c: batch.column(names.index(c)).to_numpy(zero_copy_only=False).astype(float) for c in needed}
                for c, values in col.items():
                    bad = np.flatnonzero(~np.isfinite(values))
                    if bad.size:
                        raise CompensationError(f"{log}: column '{c}' row {rows_in + bad[0] + 1} is not finite")
                table = pa.Table.from_batches([batch])
                for name, values in transform(col, batch, rows_in).items():
                    table = table.append_column(name, pa.array(values))
                if writer is None:
                    writer = (pq.ParquetWriter(tmp, table.schema) if out_kind in (".parquet", ".pq")
                              else pacsv.CSVWriter(tmp, table.schema))
                writer.write_table(table)
                rows_in += batch.num_rows
                rows_out += table.num_rows
        except (pa.ArrowInvalid, OSError) as exc:
            raise LogError(f"{log}: cannot read it ({str(exc).splitlines()[0]})") from None
        finally:
            if writer is not None:
                writer.close()
        if rows_in == 0:
            raise CompensationError(f"{log}: the log has no rows")
        if rows_in != rows_out:
            raise CompensationError(f"{log}: {rows_in} rows read but {rows_out} written; nothing was kept")
    return rows_out


def compensate_log(log, cal: dict, out, refuse_out_of_range: bool = False) -> dict:
    """Write ``out`` = ``log`` plus ``gyro_comp_dps``; return {rows, outside, detail}."""
    needs_rate = bool(cal["coefficients_si"].get("bias_temp_rate", 0.0))
    vector = coefficient_vector(cal["coefficients_si"])
    t_ref = cal["reference_temperature_c"]
    ranges = cal.get("valid_ranges", {})
    counts = {"temperature_c": 0, "fx_g": 0, "fz_g": 0}

    def transform(col, batch, first_row):
        for key, column in (("temperature_c", "temp_c"), ("fx_g", "fx_g"), ("fz_g", "fz_g")):
            if key in ranges:
                low, high = ranges[key]
                outside = int(np.count_nonzero((col[column] < low - 1e-9) | (col[column] > high + 1e-9)))
                if outside and refuse_out_of_range:
                    raise CompensationError(f"{log}: {outside} samples with {column} outside the calibrated "
                                            f"range [{low:g}, {high:g}] (near row {first_row + 1}); "
                                            "calibrate over that range or drop --refuse-out-of-range")
                counts[key] += outside
        dT = col["temp_c"] - t_ref
        dtdt = np.zeros(batch.num_rows)
        if needs_rate:  # dT/dt from the log's own time and temperature (per batch)
            names = batch.schema.names
            if "time_s" not in names:
                raise CompensationError(f"{log}: the calibration has bias_temp_rate, which needs dT/dt: "
                                        "add the time_s column or recalibrate without that term (--terms)")
            if batch.num_rows > 1:
                time = batch.column(names.index("time_s")).to_numpy(zero_copy_only=False).astype(float)
                dtdt = np.gradient(col["temp_c"], time)
        rate = np.empty(batch.num_rows)
        invert_kernel(vector, np.radians(col["gyro_dps"]), dT, col["fx_g"] * G, col["fz_g"] * G, dtdt, rate)
        return {"gyro_comp_dps": np.degrees(rate)}

    rows = rewrite_log(log, out, NEEDED, transform)
    detail = ", ".join(f"{k}: {v}" for k, v in counts.items() if v)
    return {"rows": rows, "outside": max(counts.values()) if detail else 0, "detail": detail}


def compensate_triad_log(log, cal, out, acc_columns=None, gyro_columns=None) -> dict:
    """Write ``out`` = ``log`` plus the calibrated rate and specific force of a triad (`triad.model`).

    Adds ``gyro_comp_x_dps`` … (deg/s) and ``acc_comp_x_g`` … (g), from the raw columns the calibration
    was fitted with (or those given).
    """
    acc_columns = list(acc_columns or cal.columns["acc"])
    gyro_columns = list(gyro_columns or cal.columns["gyro"])
    for given, what in ((acc_columns, "accelerometer"), (gyro_columns, "gyro")):
        if len(given) != 3:
            raise CompensationError(f"{log}: give three {what} columns, not {len(given)} ({', '.join(given)})")

    def transform(col, batch, first_row):
        acc = np.column_stack([col[c] for c in acc_columns])
        rate = np.degrees(cal.rate(np.column_stack([col[c] for c in gyro_columns]), acc))
        force = cal.specific_force(acc) / G
        added = {f"gyro_comp_{a}_dps": rate[:, k] for k, a in enumerate("xyz")}
        added.update({f"acc_comp_{a}_g": force[:, k] for k, a in enumerate("xyz")})
        return added

    return {"rows": rewrite_log(log, out, acc_columns + gyro_columns, transform), "outside": 0, "detail": ""}
