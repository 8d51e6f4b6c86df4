"""Display frames: linear renders -> sRGB with the overlay drawn; stills, figures and contact
sheets.

Everything is composed in numpy. OpenImageIO draws text, but only onto small single-channel
buffers (one per distinct string, cached) that are then blended into the frame: converting a
whole frame to an ImageBuf costs far more than the text.
"""

from __future__ import annotations

import functools

import numpy as np

from mukade.scene.overlay import WHITE, Fill, Item, Shade, Text
from mukade.scene.style import srgb8_of, to_srgb8

from .images import oiio

FONT = "DroidSans"
FONT_BOLD = "DroidSans-Bold"


@functools.lru_cache(maxsize=1024)
def text_mask(text: str, size: int, bold: bool = False) -> np.ndarray:
    """(h, w) float32 coverage of ``text`` at ``size`` px, tight around the glyphs."""
    font = FONT_BOLD if bold else FONT
    roi = oiio.ImageBufAlgo.text_size(text, size, font)
    if not roi.defined or roi.width <= 0:
        font = FONT
        roi = oiio.ImageBufAlgo.text_size(text, size, font)
    if not roi.defined or roi.width <= 0:
        return np.zeros((size, 1), dtype=np.float32)
    pad = 2
    w, h = roi.width + 2 * pad, roi.height + 2 * pad
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, 1, oiio.FLOAT))
    oiio.ImageBufAlgo.render_text(buf, pad - roi.xbegin, pad - roi.ybegin, text, size, font,
                                  [1.0])
    mask = buf.get_pixels(oiio.FLOAT)[..., 0].astype(np.float32)
    mask.flags.writeable = False
    return mask


def blend(img: np.ndarray, x: int, y: int, alpha: np.ndarray, colour) -> None:
    """Blend ``colour`` (uint8-scale RGB) into ``img`` (uint8 HxWx3) with coverage ``alpha``
    (h, w) whose top-left corner goes at (x, y); clipped to the image."""
    H, W = img.shape[:2]
    h, w = alpha.shape
    x0, y0, x1, y1 = max(x, 0), max(y, 0), min(x + w, W), min(y + h, H)
    if x0 >= x1 or y0 >= y1:
        return
    a = alpha[y0 - y:y1 - y, x0 - x:x1 - x, None]
    region = img[y0:y1, x0:x1].astype(np.float32)
    img[y0:y1, x0:x1] = (region * (1.0 - a) + np.asarray(colour, np.float32) * a + 0.5
                         ).astype(np.uint8)


def shade(img: np.ndarray, x0: int, y0: int, x1: int, y1: int, amount: float = 0.55) -> None:
    """Darken a rectangle (a backing for text)."""
    H, W = img.shape[:2]
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, W), min(y1, H)
    if x0 < x1 and y0 < y1:
        img[y0:y1, x0:x1] = (img[y0:y1, x0:x1] * (1.0 - amount)).astype(np.uint8)


def draw_text(img, text: str, x: int, y: int, size: int, colour=WHITE, bold=False,
              anchor: str = "lt") -> tuple[int, int]:
    """Draw ``text`` with its box anchored at (x, y): anchor is two letters, horizontal
    (l, c, r) then vertical (t, m, b). Returns the text box's (width, height)."""
    mask = text_mask(text, size, bold)
    h, w = mask.shape
    ox = {"l": 0, "c": w // 2, "r": w}[anchor[0]]
    oy = {"t": 0, "m": h // 2, "b": h}[anchor[1]]
    blend(img, x - ox, y - oy, mask, np.asarray(colour) * 255.0)
    return w, h


def text_box(text: str, size: int, bold: bool = False) -> tuple[int, int]:
    """(width, height) in pixels of ``text`` as :func:`draw_text` draws it: the overlay
    layout's ``measure``."""
    h, w = text_mask(text, size, bold).shape
    return w, h


def draw_overlay(img: np.ndarray, items: list[Item]) -> np.ndarray:
    """Draw an overlay layout (``mukade.scene.overlay`` items, in order) onto ``img`` (uint8
    HxWx3, in place)."""
    for item in items:
        if isinstance(item, Text):
            draw_text(img, item.text, item.x, item.y, item.size, item.colour, item.bold,
                      item.anchor)
        elif isinstance(item, Fill):
            img[item.y0:item.y1, item.x0:item.x1] = srgb8_of(item.colour)
        elif isinstance(item, Shade):
            shade(img, item.x0, item.y0, item.x1, item.y1, item.amount)
        else:
            raise TypeError(f"overlay item {item!r}; expected Text, Fill or Shade")
    return img


def display_image(linear: np.ndarray, items: list[Item] | None = None) -> np.ndarray:
    """A linear render (H, W, 3) -> the display image, uint8 sRGB, with the overlay drawn."""
    img = to_srgb8(linear)
    if items:
        draw_overlay(img, items)
    return img


def downscale(img: np.ndarray, width: int) -> np.ndarray:
    """Resize a uint8 RGB image to ``width`` (keeping the aspect) with a triangle filter as
    wide as two of the new pixels: smooth, and a tenth of the time of OpenImageIO's default
    (a quarter of a second a thumbnail of a 960x540 frame, on the core the workers need)."""
    h, w = img.shape[:2]
    height = max(2, int(round(h * width / w)))
    buf = oiio.ImageBuf(np.ascontiguousarray(img))
    out = oiio.ImageBufAlgo.resize(buf, filtername="triangle",
                                   roi=oiio.ROI(0, width, 0, height, 0, 1, 0, 3))
    return np.clip(out.get_pixels(oiio.FLOAT) * 255.0 + 0.5, 0, 255).astype(np.uint8)


def side_by_side(images: list[np.ndarray], captions: list[str], title: str,
                 gap: int = 12) -> np.ndarray:
    """Stills next to each other with a caption over each and a title on top (like the
    thesis' figures 4.1 and 4.2 printed side by side)."""
    h, w = images[0].shape[:2]
    scale = h / 540.0
    cap = int(round(40 * scale))
    top = int(round(46 * scale))
    width = len(images) * w + (len(images) + 1) * gap
    canvas = np.full((top + cap + h + gap, width, 3), 255, np.uint8)
    draw_text(canvas, title, width // 2, int(10 * scale), max(8, int(26 * scale)), bold=True,
              anchor="ct", colour=(0.1, 0.1, 0.1))
    for i, (img, caption) in enumerate(zip(images, captions)):
        x = gap + i * (w + gap)
        canvas[top + cap:top + cap + h, x:x + w] = img
        draw_text(canvas, caption, x + w // 2, top + cap // 2, max(8, int(22 * scale)),
                  anchor="cm", colour=(0.1, 0.1, 0.1))
    return canvas


def contact_sheet(thumbs: list[np.ndarray], captions: list[str], columns: int = 4,
                  gap: int = 6) -> np.ndarray:
    """Thumbnails in a grid, each captioned under it."""
    h, w = thumbs[0].shape[:2]
    cap = max(14, h // 8)
    rows = (len(thumbs) + columns - 1) // columns
    canvas = np.full((rows * (h + cap + gap) + gap, columns * (w + gap) + gap, 3), 255,
                     np.uint8)
    for i, (img, caption) in enumerate(zip(thumbs, captions)):
        r, c = divmod(i, columns)
        x, y = gap + c * (w + gap), gap + r * (h + cap + gap)
        canvas[y:y + h, x:x + w] = img
        draw_text(canvas, caption, x + w // 2, y + h + cap // 2, max(8, int(cap * 0.7)),
                  anchor="cm", colour=(0.1, 0.1, 0.1))
    return canvas


#: the colour of ID 0 (no part: the ground, the sky) in a preview of a mask
NO_PART = (48, 48, 48)


def id_colours(ids: np.ndarray, width: int | None = None) -> np.ndarray:
    """(H, W) integer IDs as an 8-bit RGB picture a person can read: ID 0 dark grey, every
    other ID its own bright hue (golden-ratio steps round the colour wheel, so neighbouring
    IDs differ), at most ``width`` pixels wide (every k-th pixel: IDs are not averaged)."""
    ids = np.asarray(ids)
    if width is not None and ids.shape[1] > width:
        step = -(-ids.shape[1] // width)
        ids = ids[::step, ::step]
    h6 = (ids.astype(np.float64) * 0.6180339887498949) % 1.0 * 6.0
    # the hue's pure colour, then HSV at saturation 0.75 and value 0.95
    rgb = np.clip(np.stack([np.abs(h6 - 3.0) - 1.0, 2.0 - np.abs(h6 - 2.0),
                            2.0 - np.abs(h6 - 4.0)], axis=-1), 0.0, 1.0)
    out = (0.95 * (1.0 - 0.75 * (1.0 - rgb)) * 255.0 + 0.5).astype(np.uint8)
    out[ids == 0] = NO_PART
    return out
