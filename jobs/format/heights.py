"""A height map's heights, read for a job's ``[ground]`` (``kind = "heightfield"`` with a
``file``): the simulator takes heights, not files.

The file is an input of the job (:mod:`.inputs`: inside the job file's folder, read once,
known by its SHA-256); its format is what its bytes say, its size is checked from its header
before a pixel is decoded, and its heights must be ones a ground can have
(:data:`MAX_HEIGHT`; the slopes are the job's to check, with the map's cell).
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from mukade.sim.terrain import MAX_HEIGHT, HeightMap

from .inputs import (
    MAGIC,
    InputFile,
    header_size,
    image_format,
    in_memory,
    most_bytes,
    read_at,
    read_input,
)

#: the maps decoded lately, by (SHA-256, scale): a job's map is read once however often its
#: world is asked for
_DECODED: OrderedDict[tuple[str, float], HeightMap] = OrderedDict()
_KEEP = 4


def read_heights(name: str, source: str | None, scale: float, pixels: int
                 ) -> tuple[HeightMap, InputFile]:
    """The heights of the map ``name`` (relative to the job file ``source``'s folder) times
    ``scale``, and the file as the job knows it; at most ``pixels`` pixels. ValueError naming
    what is wrong with the file."""
    found, data = read_input("ground.file", name, source, most_bytes(pixels))
    key = (found.sha256, float(scale))
    if key not in _DECODED:
        _DECODED[key] = HeightMap(decode(name, data, pixels) * scale)
        while len(_DECODED) > _KEEP:
            _DECODED.popitem(last=False)
    heights = _DECODED[key]
    _DECODED.move_to_end(key)
    top = float(np.abs(heights.grid).max())
    if top > MAX_HEIGHT:
        raise ValueError(f"{name!r}: heights up to {top:.4g} m (its values times scale "
                         f"{scale:g}); expected at most {MAX_HEIGHT:g} m up or down")
    return heights, found


def heights_of(found: InputFile, scale: float, pixels: int) -> HeightMap:
    """The heights of a map the job has read (:func:`read_heights`): from memory if its
    content was decoded lately, else read again, which must give the same SHA-256."""
    cached = _DECODED.get((found.sha256, float(scale)))
    if cached is not None:
        return cached
    again, data = read_at(found.key, found.path, found.path, most_bytes(pixels))
    if again.sha256 != found.sha256:
        raise ValueError(f"{found.path!r} changed after the job was read (its SHA-256 was "
                         f"{found.sha256[:12]}..., now {again.sha256[:12]}...); expected it "
                         "to stay as it is while the job runs")
    heights = HeightMap(decode(found.path, data, pixels) * scale)
    _DECODED[(found.sha256, float(scale))] = heights
    return heights


def _check_size(name: str, width: int, height: int, pixels: int) -> None:
    if width * height > pixels:
        raise ValueError(f"{name!r}: {width} x {height} pixels ({width * height:,}), over the "
                         f"limit of {pixels:,}; expected a smaller map (raise with --limit "
                         "map_pixels=N)")
    if min(width, height) < 2:
        raise ValueError(f"{name!r}: {width} x {height} pixels; expected at least 2 x 2")


def decode(name: str, data: bytes, pixels: int) -> np.ndarray:
    """(rows, cols) heights of a map's bytes: a 16-bit PNG (0..1, its values over 65535) or
    an EXR (its values), the first channel, rows along +y (the image's bottom row first);
    ValueError naming what is wrong. Its header is read first: a map over ``pixels`` pixels,
    or of a format its first bytes do not say, is refused before any pixel is decoded."""
    import OpenImageIO as oiio

    fmt = image_format(name, data)
    reader = MAGIC[fmt][1]
    size = header_size(fmt, data)
    if size is None:
        raise ValueError(f"{name!r}: a damaged {fmt.upper()} (its header cannot be read); "
                         "expected a whole 16-bit PNG or EXR image")
    _check_size(name, *size, pixels)
    with in_memory(data, fmt) as path:
        inp = oiio.ImageInput.open(path)
        if inp is None:
            oiio.geterror()                  # (its words may quote the bytes: not shown)
            raise ValueError(f"{name!r}: a damaged {fmt.upper()} (its header cannot be "
                             "read); expected a whole 16-bit PNG or EXR image")
        try:
            if inp.format_name() != reader:
                raise ValueError(f"{name!r}: read as {inp.format_name()}, not as the "
                                 f"{fmt.upper()} its first bytes say; expected a 16-bit PNG "
                                 "or an EXR image")
            spec = inp.spec()
            width, height = spec.width, spec.height
            _check_size(name, width, height, pixels)
            if fmt == "png" and spec.format != oiio.UINT16:
                raise ValueError(f"{name!r}: {spec.format} pixels; expected 16-bit (8 bits "
                                 "give only 256 heights)")
            pixels_read = inp.read_image(0, 0, 0, 1, "float")
            if pixels_read is None:
                inp.geterror()
                raise ValueError(f"{name!r}: its pixels cannot be decoded (a damaged or "
                                 f"cut-short {fmt.upper()}); expected a whole image")
        finally:
            inp.close()
    grid = np.asarray(pixels_read, dtype=np.float64).reshape(height, width)
    if not np.isfinite(grid).all():
        raise ValueError(f"{name!r}: holds NaN or infinity; expected finite heights")
    # rows run along +y: the image's first row is the map's far end
    return grid[::-1].copy()
