"""HDF5 files that are the same bytes every time: PyTables (which pandas writes ``.h5`` tables
with) stamps every object with the time it was made; here such a file is written anew, each
group, dataset and attribute with the same HDF5 type, shape and values, without the times."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np


def _copy_attributes(old, new) -> None:
    """Every attribute of ``old`` onto ``new`` (h5py objects), its type as it is in the file
    (PyTables' strings are null-terminated: a conversion through numpy would cut them)."""
    import h5py
    for name in old.attrs:
        a = h5py.h5a.open(old.id, name.encode())
        b = h5py.h5a.create(new.id, name.encode(), a.get_type(), a.get_space())
        if a.shape is not None:                    # an empty (null) attribute has no values
            values = np.empty(a.shape, a.dtype)
            a.read(values, mtype=a.get_type())
            b.write(values, mtype=a.get_type())


def _copy(old, new) -> None:
    import h5py
    _copy_attributes(old, new)
    for name in old:
        item = old[name]
        if isinstance(item, h5py.Group):
            _copy(item, new.create_group(name))
            continue
        kind, space = item.id.get_type(), item.id.get_space()
        untimed = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
        untimed.set_obj_track_times(False)
        made = h5py.h5d.create(new.id, name.encode(), kind, space, dcpl=untimed)
        if item.size:
            values = np.empty(item.shape, item.dtype)
            item.id.read(h5py.h5s.ALL, h5py.h5s.ALL, values, mtype=kind)
            made.write(h5py.h5s.ALL, h5py.h5s.ALL, values, mtype=kind)
        _copy_attributes(item, new[name])


def pandas_hdf_bytes(frame, key: str) -> bytes:
    """The bytes of ``frame.to_hdf(path, key=key)`` (pandas' fixed format, which
    ``pandas.read_hdf`` reads back), without PyTables' time stamps."""
    import h5py
    with tempfile.TemporaryDirectory(prefix="mukade-h5-") as tmp:
        stamped, plain = Path(tmp) / "stamped.h5", Path(tmp) / "plain.h5"
        frame.to_hdf(stamped, key=key, mode="w")
        with h5py.File(stamped, "r") as old, h5py.File(plain, "w") as new:
            _copy(old, new)
        return plain.read_bytes()
