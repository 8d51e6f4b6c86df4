"""HDF5 written without PyTables' time stamps: pandas reads the table back whole, and two
writes a second apart are the same bytes (PyTables stamps each object with the second it
was made)."""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from mukade.report.hdf5 import pandas_hdf_bytes


def _labels() -> pd.DataFrame:
    columns = pd.MultiIndex.from_tuples(
        [("mukade", ind, f"part{k}", c) for ind in ("A", "B") for k in range(7)
         for c in ("x", "y")], names=["scorer", "individuals", "bodyparts", "coords"])
    index = pd.MultiIndex.from_tuples([("labeled-data", "video", f"frame_{i:05d}.png")
                                       for i in range(5)])
    values = np.random.default_rng(3).normal(size=(5, len(columns)))
    values[values > 1.0] = np.nan
    return pd.DataFrame(values, index=index, columns=columns)


def test_pandas_reads_the_table_back_whole(tmp_path):
    table = _labels()
    path = tmp_path / "labels.h5"
    path.write_bytes(pandas_hdf_bytes(table, "df_with_missing"))
    back = pd.read_hdf(path, "df_with_missing")
    assert back.columns.names == table.columns.names
    assert back.index.equals(table.index) and back.columns.equals(table.columns)
    assert np.array_equal(back.to_numpy(), table.to_numpy(), equal_nan=True)


def test_two_writes_a_second_apart_are_the_same_bytes():
    table = _labels()
    first = pandas_hdf_bytes(table, "df_with_missing")
    time.sleep(1.1)
    assert pandas_hdf_bytes(table, "df_with_missing") == first
