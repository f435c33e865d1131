"""The time-series files: Arrow tables built on NumPy buffers and read back from them (no pandas)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from srlvic.experiment.assemble import arrow_table, numpy_column, read_log


def _columns() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(7)
    block = rng.normal(size=(13, 3))
    return {
        "f": block[:, 1],  # a strided view
        "flag": rng.random(13) > 0.5,  # 13 bits: not a whole number of bytes
        "late": (rng.random(20) > 0.3)[7:],  # a view that starts inside a byte
        "n": rng.integers(-5, 5, size=13),
        "single": rng.normal(size=13).astype(np.float32),
    }


def test_the_table_equals_pyarrows_own_conversion() -> None:
    cols = _columns()
    ours = arrow_table(cols)
    reference = pa.table({k: pa.array(v) for k, v in cols.items()})
    assert ours.schema == reference.schema
    for name in cols:
        assert ours.column(name).to_pylist() == reference.column(name).to_pylist()


def test_a_parquet_round_trip_is_exact(tmp_path: Path) -> None:
    cols = _columns()
    path = tmp_path / "t.parquet"
    pq.write_table(arrow_table(cols), path, use_dictionary=False)
    read = pq.ParquetFile(path).read()
    table = pa.concat_tables([read.slice(0, 5), read.slice(5)])  # chunked columns too
    assert table.column("f").num_chunks == 2
    for name, values in cols.items():
        back = numpy_column(table, name, path)
        assert back.dtype == values.dtype
        np.testing.assert_array_equal(back, values)
    sliced = table.slice(4, 6)  # a column whose values start at an offset
    np.testing.assert_array_equal(numpy_column(sliced, "flag", path), cols["flag"][4:10])
    np.testing.assert_array_equal(numpy_column(sliced, "f", path), cols["f"][4:10])


def test_what_is_not_a_numeric_column_is_refused_by_name(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"'m'.*1-D"):
        arrow_table({"m": np.zeros((3, 2))})
    path = tmp_path / "bad.parquet"
    table = pa.table({"gap": pa.array([1.0, None, 3.0]), "word": pa.array(["a", "b", "c"])})
    with pytest.raises(ValueError, match=r"bad\.parquet: column 'gap' has missing values"):
        numpy_column(table, "gap", path)
    with pytest.raises(ValueError, match=r"bad\.parquet: column 'word' is string"):
        numpy_column(table, "word", path)


def test_a_cut_or_gappy_time_series_is_refused_naming_the_file(tmp_path: Path) -> None:
    path = tmp_path / "timeseries_vic.parquet"
    pq.write_table(arrow_table({"t": np.arange(10) * 1e-3}), path)
    path.write_bytes(path.read_bytes()[:-20])  # cut inside the footer
    with pytest.raises(ValueError, match=r"timeseries_vic\.parquet: not a readable Parquet file"):
        read_log(path)
    pq.write_table(pa.table({"t": pa.array([0.0, None])}), path)
    with pytest.raises(ValueError, match=r"timeseries_vic\.parquet: column 't' has missing values"):
        read_log(path)
    pq.write_table(arrow_table({"t": np.zeros(0)}), path)
    with pytest.raises(ValueError, match=r"timeseries_vic\.parquet: column .* missing"):
        read_log(path)  # an empty file of one column: the first missing column is named
