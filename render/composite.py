"""Display frames: linear renders -> sRGB with labels; stills, figures and contact sheets.

Everything is composed in numpy. OpenImageIO draws text, but only onto small single-channel
buffers (one per distinct string, cached) that are then blended into the frame: converting a
whole frame to an ImageBuf costs far more than the text.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .camera import Camera
from .images import oiio

FONT = "DroidSans"
FONT_BOLD = "DroidSans-Bold"
WHITE = (1.0, 1.0, 1.0)

_LUT_SIZE = 16384


@functools.lru_cache(maxsize=1)
def _srgb_lut() -> np.ndarray:
    lin = np.linspace(0.0, 1.0, _LUT_SIZE)
    srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * np.power(lin, 1 / 2.4) - 0.055)
    return np.round(srgb * 255.0).astype(np.uint8)


def to_srgb8(linear: np.ndarray) -> np.ndarray:
    """(H, W, 3) linear float -> (H, W, 3) uint8 sRGB (clipped to [0, 1])."""
    idx = np.clip(linear * (_LUT_SIZE - 1) + 0.5, 0, _LUT_SIZE - 1).astype(np.int32)
    return _srgb_lut()[idx]


def srgb8_of(colour) -> np.ndarray:
    """A linear RGB colour as sRGB uint8 (3,)."""
    return to_srgb8(np.asarray(colour, dtype=np.float32).reshape(1, 1, 3))[0, 0]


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


@dataclass(frozen=True)
class Lane:
    label: str
    walk: float
    undulation: float
    colour: tuple[float, float, float]     # linear RGB
    lane_x: float


class Overlay:
    """The labels of a comparison frame: each lane's label, weights, colour and distance; the
    time; and the distance of each 10 m line."""

    def __init__(self, lanes: list[Lane], lines: tuple[float, ...], line_left_x: float,
                 width: int, height: int):
        self.lanes = lanes
        self.lines = lines
        self.line_left_x = line_left_x
        self.width, self.height = width, height
        self.scale = height / 540.0
        self.header = int(round(52 * self.scale))
        self.footer = int(round(30 * self.scale))

    def size(self, px: float) -> int:
        return max(8, int(round(px * self.scale)))

    def draw(self, img: np.ndarray, camera: Camera, t: float, distances) -> np.ndarray:
        """Draw onto ``img`` (uint8, in place) for time ``t`` and each lane's distance.

        Top band: each lane's label and colour above its lane, and its distance so far.
        Bottom band: the time, and each label's walk and undulation weights.
        Left of each 10 m line: its distance from the start."""
        s = self.size
        bottom = self.height - self.footer
        ends, depth = camera.project(np.array([[self.line_left_x, y, 0.0] for y in self.lines]))
        for (px, py), z, y in zip(ends, depth, self.lines):
            if z <= 0 or not (self.header + s(8) <= py <= bottom - s(8)):
                continue
            x = int(min(max(px - s(6), s(52)), self.width - s(4)))
            draw_text(img, f"{y:g} m", x, int(py), s(15), anchor="rm")

        shade(img, 0, 0, self.width, self.header, 0.7)
        centre = np.asarray(camera.target)
        xs, _ = camera.project(np.array([[lane.lane_x, centre[1], 0.0] for lane in self.lanes]))
        for lane, (px, _), dist in zip(self.lanes, xs, distances):
            x = int(px)
            w, h = draw_text(img, lane.label, x, s(4), s(22), bold=True, anchor="ct")
            sw = s(11)
            x0 = max(x - w // 2 - sw - s(4), 0)
            img[s(9):s(9) + sw, x0:x0 + sw] = srgb8_of(lane.colour)
            draw_text(img, f"{dist:.1f} m", x, s(31), s(14), bold=True, anchor="ct")

        shade(img, 0, bottom, self.width, self.height, 0.7)
        mid = bottom + self.footer // 2
        w, _ = draw_text(img, f"t = {t:.1f} s", s(8), mid, s(18), bold=True, anchor="lm")
        x = s(8) + w + s(18)
        for lane in self.lanes:
            if x >= self.width - s(20):
                break
            sw = s(10)
            img[mid - sw // 2:mid - sw // 2 + sw, x:x + sw] = srgb8_of(lane.colour)
            w, _ = draw_text(img, f"{lane.label}: walk {lane.walk:g}, undulation "
                             f"{lane.undulation:g}", x + sw + s(4), mid, s(12), anchor="lm")
            x += sw + s(4) + w + s(14)
        return img


def downscale(img: np.ndarray, width: int) -> np.ndarray:
    """Resize a uint8 RGB image to ``width`` (keeping the aspect) with a good filter."""
    h, w = img.shape[:2]
    height = max(2, int(round(h * width / w)))
    buf = oiio.ImageBuf(np.ascontiguousarray(img))
    out = oiio.ImageBufAlgo.resize(buf, roi=oiio.ROI(0, width, 0, height, 0, 1, 0, 3))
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
