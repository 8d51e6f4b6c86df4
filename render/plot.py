"""Plots drawn with numpy (and OpenImageIO for the text): a heatmap of a value over a plane of
two parameters, with axes, a colour bar and marked points."""

from __future__ import annotations

import numpy as np

from .composite import draw_text, text_mask

INK = (0.1, 0.1, 0.1)
#: a perceptually even blue-green-yellow map (anchors of matplotlib's viridis)
_ANCHORS = np.array([[68, 1, 84], [72, 40, 120], [62, 74, 137], [49, 104, 142], [38, 130, 142],
                     [31, 158, 137], [53, 183, 121], [109, 205, 89], [180, 222, 44],
                     [253, 231, 37]], dtype=np.float64)


def colour_map(t: np.ndarray) -> np.ndarray:
    """Values in [0, 1] (NaN allowed) -> (..., 3) uint8 colours; NaN is light grey."""
    t = np.asarray(t, dtype=np.float64)
    x = np.clip(np.nan_to_num(t, nan=0.0), 0, 1) * (len(_ANCHORS) - 1)
    i = np.minimum(x.astype(int), len(_ANCHORS) - 2)
    w = (x - i)[..., None]
    rgb = _ANCHORS[i] * (1 - w) + _ANCHORS[i + 1] * w
    rgb[np.isnan(t)] = 220
    return (rgb + 0.5).astype(np.uint8)


def _marker(img, x: float, y: float, shape: str, size: int, fill, edge=(255, 255, 255)):
    """A filled marker with an edge: 'o' circle, 's' square, '^' triangle, '*' cross."""
    h, w = img.shape[:2]
    r = size / 2.0
    yy, xx = np.mgrid[int(y - r - 2):int(y + r + 3), int(x - r - 2):int(x + r + 3)]
    ok = (yy >= 0) & (yy < h) & (xx >= 0) & (xx < w)
    dx, dy = xx - x, yy - y
    if shape == "o":
        d = np.hypot(dx, dy) - r
    elif shape == "s":
        d = np.maximum(np.abs(dx), np.abs(dy)) - r
    elif shape == "^":
        d = np.maximum(np.abs(dx) * 1.7 + dy * 1.0 - r, -dy - r * 0.8)
    else:                                                       # a bold x
        d = np.minimum(np.abs(dx - dy), np.abs(dx + dy)) / 1.4 - r * 0.35
        d = np.maximum(d, np.maximum(np.abs(dx), np.abs(dy)) - r)
    inside = ok & (d <= 0)
    rim = ok & (d > 0) & (d <= 1.6)
    img[yy[rim], xx[rim]] = edge
    img[yy[inside], xx[inside]] = fill


def heatmap(xs: np.ndarray, ys: np.ndarray, values: np.ndarray, *, title: str, x_label: str,
            y_label: str, unit: str, marks=(), best: tuple[float, float] | None = None,
            size: int = 440) -> np.ndarray:
    """A heatmap image (uint8 RGB).

    xs, ys, values : (K,) points; if they fill a grid, the cells are drawn, else dots.
    marks : (label, shape, [(x, y), ...]) groups of points to mark, listed in a legend.
    best : a point marked with a cross.
    """
    xs, ys, values = (np.asarray(a, dtype=np.float64) for a in (xs, ys, values))
    ux, uy = np.unique(xs), np.unique(ys)
    left, top, right, bottom = 70, 50, 140, 60 + 22 * (len(marks) + (best is not None))
    W, H = left + size + right, top + size + bottom
    img = np.full((H, W, 3), 255, np.uint8)
    lo, hi = np.nanmin(values), np.nanmax(values)
    span = hi - lo if hi > lo else 1.0
    x0, x1 = (ux[0], ux[-1]) if len(ux) > 1 else (ux[0] - 0.5, ux[0] + 0.5)
    y0, y1 = (uy[0], uy[-1]) if len(uy) > 1 else (uy[0] - 0.5, uy[0] + 0.5)

    def to_px(x, y):
        return (left + (np.asarray(x) - x0) / (x1 - x0) * size,
                top + size - (np.asarray(y) - y0) / (y1 - y0) * size)

    full_grid = len(ux) * len(uy) == len(xs) and len(ux) > 1 and len(uy) > 1
    if full_grid:
        grid = np.full((len(uy), len(ux)), np.nan)
        grid[np.searchsorted(uy, ys), np.searchsorted(ux, xs)] = values
        # cells centred on their values, the outer ones cut at the axis ends
        ex = np.concatenate([[ux[0]], (ux[1:] + ux[:-1]) / 2, [ux[-1]]])
        ey = np.concatenate([[uy[0]], (uy[1:] + uy[:-1]) / 2, [uy[-1]]])
        px_edges = np.round(to_px(ex, y0)[0]).astype(int)
        py_edges = np.round(to_px(x0, ey)[1]).astype(int)
        colours = colour_map((grid - lo) / span)
        for j in range(len(uy)):
            for i in range(len(ux)):
                img[py_edges[j + 1]:py_edges[j], px_edges[i]:px_edges[i + 1]] = colours[j, i]
    else:
        img[top:top + size, left:left + size] = 240
        for x, y, v in zip(xs, ys, values):
            px, py = to_px(x, y)
            _marker(img, px, py, "o", 12, colour_map((v - lo) / span), edge=(60, 60, 60))

    # frame, ticks and labels
    img[top:top + size + 1, [left - 1, left + size]] = 0
    img[[top - 1, top + size], left - 1:left + size + 1] = 0
    for t in np.linspace(0, 1, 6):
        xv, yv = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
        px, _ = to_px(xv, y0)
        _, py = to_px(x0, yv)
        img[top + size:top + size + 6, int(px)] = 0
        img[int(py), left - 6:left] = 0
        draw_text(img, f"{xv:g}", int(px), top + size + 8, 13, colour=INK, anchor="ct")
        draw_text(img, f"{yv:g}", left - 9, int(py), 13, colour=INK, anchor="rm")
    draw_text(img, x_label, left + size // 2, top + size + 26, 15, colour=INK, bold=True,
              anchor="ct")
    mask = text_mask(y_label, 15, True)
    rotated = np.ascontiguousarray(np.rot90(mask))
    hh, ww = rotated.shape
    ys_, xs_ = slice(top + size // 2 - hh // 2, top + size // 2 - hh // 2 + hh), slice(6, 6 + ww)
    region = img[ys_, xs_].astype(np.float32)
    img[ys_, xs_] = (region * (1 - rotated[..., None]) + 25 * rotated[..., None]).astype(np.uint8)
    draw_text(img, title, W // 2, 14, 17, colour=INK, bold=True, anchor="ct")

    # colour bar
    bx = left + size + 24
    bar = colour_map(np.linspace(1, 0, size)[:, None].repeat(18, axis=1))
    img[top:top + size, bx:bx + 18] = bar
    for t in np.linspace(0, 1, 5):
        py = int(top + size - t * (size - 1))
        img[py, bx + 18:bx + 24] = 0
        draw_text(img, f"{lo + t * span:.1f}", bx + 27, py, 12, colour=INK, anchor="lm")
    draw_text(img, unit, bx + 9, top - 8, 12, colour=INK, anchor="cb")

    # marks and legend
    y = top + size + 50
    legend = list(marks) + ([("best", "*", [best])] if best is not None else [])
    for label, shape, points in legend:
        fill = (230, 40, 40) if shape == "*" else (255, 255, 255)
        edge = (255, 255, 255) if shape == "*" else (0, 0, 0)
        for px_, py_ in points:
            px, py = to_px(px_, py_)
            _marker(img, float(px), float(py), shape, 13 if shape == "*" else 10, fill, edge)
        _marker(img, left + 8, y, shape, 13 if shape == "*" else 10, fill, edge)
        draw_text(img, label, left + 22, y, 13, colour=INK, anchor="lm")
        y += 22
    return img
