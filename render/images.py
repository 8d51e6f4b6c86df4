"""Image files through OpenImageIO: PNG for display images, EXR for linear renders.

Every write goes to a temporary name (beside the target, or in a run's state folder) and gets
its final name only once it is on the disk and decodes to the pixels meant.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mukade.errors import cannot_read, cannot_write
from mukade.files import finish, program_path, temporary_path

try:
    import OpenImageIO as oiio
except ImportError as _exc:       # kept, and raised when an image is actually needed
    _IMPORT_ERROR = _exc

    class _Missing:
        def __getattr__(self, name):
            raise ImportError(f"OpenImageIO is not installed ({_IMPORT_ERROR}); run "
                              "`make install` or `pip install OpenImageIO`")
    oiio = _Missing()


#: libpng's PNG_FILTER_NONE, as OpenImageIO's "png:filter" takes it (a mask of row filters)
PNG_FILTER_NONE = 8

#: the temporary files being written right now (removed if the process is told to stop)
writing: list[Path] = []


def remove_partial() -> None:
    for tmp in list(writing):
        tmp.unlink(missing_ok=True)


def _attribute(spec, name: str, value) -> None:
    """One metadata attribute: a (4, 4) array as a matrix (OpenImageIO's row-vector
    convention, so the transpose of a column-vector matrix), else an int, float or text."""
    if isinstance(value, np.ndarray) and value.shape == (4, 4):
        spec.attribute(name, oiio.TypeMatrix, tuple(float(x) for x in value.T.ravel()))
    elif isinstance(value, bool | np.bool_):
        spec.attribute(name, int(value))
    elif isinstance(value, int | np.integer):
        spec.attribute(name, int(value))
    elif isinstance(value, float | np.floating):
        spec.attribute(name, float(value))
    else:
        spec.attribute(name, str(value))


def _decode(path: Path, fmt) -> tuple[np.ndarray | None, str]:
    """(pixels, '') of an image file in OpenImageIO ``fmt``, or (None, why it does not
    decode)."""
    inp = oiio.ImageInput.open(program_path(path))
    if inp is None:
        return None, oiio.geterror() or "it does not open"
    try:
        pixels = inp.read_image(fmt)
        if pixels is None:
            return None, inp.geterror() or "it does not decode"
        return pixels, ""
    finally:
        inp.close()


#: the pixel types written: numpy's -> OpenImageIO's (float32 is half in an EXR unless kept
#: whole, see :func:`write_image`)
PIXEL_TYPES = {np.dtype(np.uint8): "UINT8", np.dtype(np.uint16): "UINT16",
               np.dtype(np.float16): "HALF", np.dtype(np.float32): "FLOAT"}


def _decodes_to(expected: np.ndarray):
    """A check for :func:`mukade.files.finish`: the file decodes to ``expected``."""
    def check(path: Path) -> str | None:
        got, why = _decode(path, getattr(oiio, PIXEL_TYPES[expected.dtype]))
        if got is None:
            first = (why.strip().splitlines() or ["cut short"])[0]
            return f"the file written does not decode ({first}; is the disk full?)"
        # floats compared bit for bit (a lossless file keeps every bit, infinities and NaN
        # included), which is quicker than by value
        same = got.shape == expected.shape and (
            got.tobytes() == expected.tobytes() if expected.dtype.kind == "f"
            else np.array_equal(got, expected))
        if not same:
            return "the file written does not hold the pixels meant (is the disk full?)"
        return None
    return check


def _spec(pixels: np.ndarray, fmt: str, channels, attributes, whole: bool):
    """(the ImageSpec of an image file of ``pixels``, the numpy type it keeps): see
    :func:`write_image`."""
    exr = fmt == "exr"
    kept = (np.float32 if whole else np.float16) if exr else \
        (np.uint16 if pixels.dtype == np.uint16 else np.uint8)
    dtype = getattr(oiio, PIXEL_TYPES[np.dtype(kept)])
    # written straight to an ImageOutput (the same bytes as through an ImageBuf, a 16-bit PNG
    # in a quarter of the time)
    spec = oiio.ImageSpec(pixels.shape[1], pixels.shape[0], pixels.shape[2], dtype)
    if channels is not None:
        spec.channelnames = tuple(channels)
    if exr:
        # a whole float (depth) at zlib's fastest level: 20 % quicker, 9 % larger
        spec.attribute("compression", "zip:1" if whole else "zip")
        spec.attribute("DateTime", "")        # no date: the same pixels, the same bytes
    elif fmt == "png":
        # no row filter: rendered frames have large flat areas, where zlib alone packs
        # better than libpng's adaptive filters (a preview frame: 4.5 ms and 60 kB against
        # 17 ms and 71 kB), and zlib level 3 is fast with little lost against 6
        spec.attribute("png:compressionLevel", 3)
        spec.attribute("png:filter", PNG_FILTER_NONE)
    for name, value in (attributes or {}).items():
        _attribute(spec, name, value)
    return spec, kept


def write_image(path: Path, pixels: np.ndarray, fileformat: str | None = None,
                attributes: dict | None = None, tmp_folder: Path | None = None,
                make_folder: bool = True, on_verified=None, place=None,
                channels: tuple[str, ...] | None = None, whole: bool = False
                ) -> tuple[int, str]:
    """Write (H, W, C) ``pixels`` (uint8 -> 8-bit, uint16 -> 16-bit, float -> half for EXR, or
    32-bit float if ``whole``), its channels named ``channels`` if given, with metadata
    ``attributes`` (name -> value, see :func:`_attribute`). The file gets its name only once
    it is on the disk and decodes to exactly these pixels (:func:`mukade.files.finish`);
    returns (size, SHA-256). The temporary goes into ``tmp_folder`` (a run's state folder)
    if given; ``make_folder`` False: the target's folder must exist (a run's workers never
    make a folder that something else removed). ``on_verified``, ``place``: see
    :func:`mukade.files.finish`.
    A failure is a MukadeError naming the file."""
    path = Path(path)
    fmt = fileformat or path.suffix.lstrip(".").lower()
    if make_folder:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise cannot_write(path, exc) from None
    tmp = temporary_path(path, tmp_folder)
    tmp = tmp.with_name(tmp.name + f".{fmt}")        # OpenImageIO picks the format by suffix
    pixels = np.ascontiguousarray(pixels)
    spec, kept = _spec(pixels, fmt, channels, attributes, whole)
    expected = pixels.astype(kept, copy=False)
    writing.append(tmp)
    try:
        out = oiio.ImageOutput.create(program_path(tmp))
        if out is None or not out.open(program_path(tmp), spec):
            raise cannot_write(path, OSError(out.geterror() if out else oiio.geterror()))
        try:
            if not out.write_image(pixels):
                raise cannot_write(path, OSError(out.geterror() or oiio.geterror()))
        finally:
            out.close()
        return finish(tmp, path, check=_decodes_to(expected), on_verified=on_verified,
                      place=place)
    except OSError as exc:
        raise cannot_write(path, exc) from None
    finally:
        tmp.unlink(missing_ok=True)
        writing.remove(tmp)


def read_image(path: Path) -> np.ndarray:
    """(H, W, C) float32 pixels of an image file (8-bit files scaled to [0, 1]); a file that
    does not decode whole is a MukadeError naming it."""
    pixels, why = _decode(path, oiio.FLOAT)
    if pixels is None or pixels.size == 0:
        raise cannot_read(path, (why.strip().splitlines() or ["it holds no pixels"])[0])
    return pixels
