"""The figure set of a sweep: per variation a heatmap of the distance over walk x undulation
(contours, the ridge, the thesis' models, the fastest mix) and, where the sweep has the walk
weight of verification 2, the distance against undulation at that walk; a sweep of one mix
over two settings, one heatmap over those two and its table."""

from __future__ import annotations

import numpy as np

from mukade.analysis.biology import (
    ANIMAL_BLC,
    ANIMAL_OFFSET,
    THEORY_BEST,
    THEORY_NO_UNDULATION_BLC,
    THEORY_WORST_BLC,
)
from mukade.analysis.conclusion import tie_relative
from mukade.analysis.sweep import (
    best_along,
    offset_series,
    ridge,
    settings_grid,
    sweep_grid,
    trend,
    within,
)
from mukade.analysis.thesis import LINE_WALKS, PAPER_POINTS
from mukade.sim.controllers import CONTROLLERS

from .tables import csv_table


def sweep_csv(table: list[dict]) -> str:
    """``sweep.csv``: the sweep's table, floats to 6 significant figures."""
    return csv_table(list(table[0]), ([f"{v:.6g}" if isinstance(v, float) else v
                                       for v in record.values()] for record in table))


def sweep_figures(table: list[dict], per: int, subtitles: list[str], duration: float) -> list:
    """Per variation (``per`` rows of ``table`` each, ``subtitles`` saying what it varies:
    the legs, the settings), (suffix, {name: Figure}): ``heatmap`` and, where the sweep has
    the walk weight of verification 2, ``lines``."""
    from . import plots  # matplotlib, only when drawing
    marks = [(label, group, w, u) for group, points in PAPER_POINTS.items()
             for label, w, u in points]
    out = []
    for v, subtitle in enumerate(subtitles):
        part = table[v * per:(v + 1) * per]
        top = max(part, key=lambda r: r["distance_m"])
        walks, unds, grid = sweep_grid(part)
        figs = {"heatmap": plots.heatmap_plot(
            walks, unds, grid, x_label="walk", y_label="undulation", unit="distance (m)",
            title=f"distance after {duration:g} s{subtitle}", ridge=ridge(walks, unds, grid),
            marks=[m for m in marks if within(m[2], walks) and within(m[3], unds)],
            best=(top["walk"], top["undulation"]))}
        present = [w for w in LINE_WALKS if np.isclose(walks, w).any()]
        if present and len(unds) > 1:
            ys = [grid[:, int(np.argmin(np.abs(walks - w)))] for w in present]
            # verification 2's models where the curve has them (np.interp would put one
            # beyond the swept undulations at the nearest end's distance)
            points = [(label, u, float(np.interp(u, unds, ys[0])))
                      for label, w, u in PAPER_POINTS["verification 2"] if within(u, unds)]
            figs["lines"] = plots.line_plot(
                unds, ys, [f"walk {w:g}" for w in present], x_label="undulation",
                y_label="distance (m)", marks=points,
                title=f"distance after {duration:g} s at the walk of verification 2{subtitle}")
        out.append(("" if len(subtitles) == 1 else f"_{v:02d}", figs))
    return out


def offset_figure(table: list[dict], duration: float):
    """A sweep over ``gait.body_phase``: distance per cycle (body lengths) against the
    measured body-leg offset, curve by curve (:func:`mukade.analysis.sweep.offset_series`),
    beside Chong et al.'s geometric-mechanics predictions and the running animal."""
    from . import plots  # matplotlib, only when drawing
    series = offset_series(table)
    curves = [c for c in series if np.isfinite(c[1]).any()]
    # a model without undulation has no body wave, so no offset: its speed is a line, in the
    # colour of the curve with the same legs
    colour = {name.split(",")[0]: f"C{i}" for i, (name, _, _) in enumerate(curves)}
    flat = [(f"{name} (no body wave)", float(np.mean(y)), colour.get(name.split(",")[0], "C7"))
            for name, x, y in series if not np.isfinite(x).any()]
    return plots.offset_plot(
        [x for _, x, _ in curves], [y for _, _, y in curves], [n for n, _, _ in curves],
        points=[("theory: best coordination", THEORY_BEST[0], THEORY_BEST[1], 0.0, 0.0),
                ("S. polymorpha, running", ANIMAL_OFFSET[0], ANIMAL_BLC[0], ANIMAL_OFFSET[1],
                 ANIMAL_BLC[1])],
        lines=[("theory: no undulation", THEORY_NO_UNDULATION_BLC, plots.INK),
               ("theory: worst coordination", THEORY_WORST_BLC, plots.INK)] + flat,
        x_label="body wave ahead of the leg wave (rad, measured)",
        y_label="distance per cycle (body lengths)",
        title=f"speed against the body-leg phase offset ({duration:g} s runs)")


def offset_markdown(table: list[dict]) -> str:
    """``phase_offset.md``: each curve's best and worst measured offset and distance per
    cycle, beside the theory's and the animal's."""
    from .tables import markdown_table, number
    rows = []
    for name, x, y in offset_series(table):
        if not np.isfinite(x).any():
            rows.append([f"{name} (no body wave)", "", number(float(np.mean(y)), ".3f"), "",
                         ""])
            continue
        best, worst = int(np.argmax(y)), int(np.argmin(y))
        rows.append([name, number(x[best], ".2f"), number(y[best], ".3f"),
                     number(x[worst], ".2f"), number(y[worst], ".3f")])
    rows.append(["geometric mechanics (Chong et al. 2020; a theory)", f"{THEORY_BEST[0]:.2f}",
                 f"{THEORY_BEST[1]:.2f}", "not given", f"{THEORY_WORST_BLC:.2f}"])
    rows.append(["*S. polymorpha*, running on a treadmill (Chong et al. 2020)",
                 f"{ANIMAL_OFFSET[0]:.2f} ± {ANIMAL_OFFSET[1]:.2f}",
                 f"{ANIMAL_BLC[0]:.2f} ± {ANIMAL_BLC[1]:.2f}", "", ""])
    lines = ["# Speed against the body-leg phase offset", "",
             "The offset is measured on each run (the body wave's phase minus the leg wave's, "
             "biology.md's `body_leg_offset_rad`), in [0, 2 pi); the theory's figures are "
             "predictions, the animal's a measurement.", "",
             *markdown_table(["curve", "best offset (rad)", "best (body lengths / cycle)",
                              "worst offset (rad)", "worst (body lengths / cycle)"], rows)]
    return "\n".join(lines) + "\n"


#: the lowest share of a column's fastest that a two-setting heatmap tells apart (what is
#: slower is drawn in the darkest colour, so that the colours resolve the optimum's width)
SHARE_FLOOR = 90.0
#: a two-setting table's measure of an optimum's width: the values within this share of it
NEAR = 0.01


def _scaled(values: np.ndarray, name: str) -> tuple[np.ndarray, str]:
    """A setting's values as a figure's axis: log10 of them where they are positive and
    span a factor of 10 or more (stiffnesses, gains), else themselves."""
    if (values > 0).all() and values.max() >= 10 * values.min():
        return np.log10(values), f"log10 {name}"
    return values, name


def settings_figure(table: list[dict], x_path: str, y_path: str, duration: float, said: str):
    """A sweep of one mix over two settings: the distance over them as a percentage of the
    fastest at the same ``x_path`` value (so that each column's optimum and its width show
    whatever the column's own speed), the fastest ``y_path`` value at each ``x_path`` value
    as the ridge, the fastest of all starred; titled with the run's ``duration`` and what
    the sweep holds fixed (``said``)."""
    from . import plots  # matplotlib, only when drawing
    xs, ys, grid = settings_grid(table, x_path, y_path)
    px, x_label = _scaled(xs, x_path)
    py, y_label = _scaled(ys, y_path)
    columns = best_along(xs, ys, grid, tie_relative(row.get("legs") for row in table))
    ridge_points = np.array([(px[np.searchsorted(xs, c.x)], py[np.searchsorted(ys, c.best)])
                             for c in columns]).reshape(-1, 2)
    top = max(columns, key=lambda c: c.distance_m)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = 100.0 * grid / np.nanmax(grid, axis=0, keepdims=True)
    return plots.heatmap_plot(
        px, py, np.maximum(share, SHARE_FLOOR), x_label=x_label, y_label=y_label,
        unit="distance, % of the fastest in its column",
        title=f"distance after {duration:g} s, {said}",
        ridge=ridge_points, ridge_label=f"fastest {y_path.split('.')[1]} for each "
        f"{x_path.split('.')[1]}",
        best=(px[np.searchsorted(xs, top.x)], py[np.searchsorted(ys, top.best)]))


def settings_markdown(table: list[dict], x_path: str, y_path: str, heading: str,
                      said: str = "") -> str:
    """``settings.md``: a sweep of one mix over two settings as a table of distances (a row
    per ``y_path`` value, a column per ``x_path`` value, the fastest in each column in
    bold), each column's fastest value and its tie band, and how the fastest moves."""
    from .tables import markdown_table
    xs, ys, grid = settings_grid(table, x_path, y_path)
    relative = tie_relative(row.get("legs") for row in table)
    columns = best_along(xs, ys, grid, relative)
    best = {c.x: c.best for c in columns}
    rows = []
    for j, y in enumerate(ys):
        cells = []
        for i, x in enumerate(xs):
            d = grid[j, i]
            cell = "" if not np.isfinite(d) else f"{d:.2f}"
            cells.append(f"**{cell}**" if cell and best.get(float(x)) == float(y) else cell)
        rows.append([f"{y:g}", *cells])
    summary = []
    for c in columns:
        column = grid[:, np.searchsorted(xs, c.x)]
        near = ys[np.isfinite(column) & (column >= (1 - NEAR) * c.distance_m)]
        summary.append([f"{c.x:g}", f"{c.best:g}", f"{c.distance_m:.3f}",
                        f"{min(c.tied):g} to {max(c.tied):g}" if len(c.tied) > 1 else "none",
                        f"{near.min():g} to {near.max():g}"])
    found = trend(columns)
    x_name, y_name = x_path.split(".")[1], y_path.split(".")[1]
    if found["word"] == "stays":
        sentence = f"The fastest {y_name} is {columns[0].best:g} at every {x_name}"
    else:
        words = {"rises": f"rises with {x_name}", "falls": f"falls as {x_name} rises",
                 "not monotonic": f"does not move one way with {x_name}"}[found["word"]]
        sentence = (f"The fastest {y_name} {words}, from {columns[0].best:g} at {x_name} "
                    f"{columns[0].x:g} to {columns[-1].best:g} at {columns[-1].x:g}; the first "
                    f"and last {x_name}'s tie bands "
                    + ("are apart, so the change is beyond the ties" if found["beyond_ties"]
                       else "overlap, so the change is within the ties"))
    if found["log_slope"] is not None:
        sentence += (f". A least-squares line of log {y_name} against log {x_name} has slope "
                     f"{found['log_slope']:.2f}")
        if found["log_slope_error"] is not None:
            sentence += f" (standard error {found['log_slope_error']:.2f})"
    lines = [f"# {heading}", ""]
    if said:
        lines += [said, ""]
    lines += [f"Distance (m) by `{y_path}` (rows) and `{x_path}` (columns); the fastest of each "
              "column in bold.", "",
              *markdown_table([f"{y_name} \\ {x_name}", *(f"{x:g}" for x in xs)], rows), "",
              *markdown_table([x_name, f"fastest {y_name}", "distance (m)",
                               f"tied with it ({100 * relative:g} %)",
                               f"within {100 * NEAR:g} %"], summary),
              "",
              sentence + "."]
    return "\n".join(lines) + "\n"


def fixed_words(mix: tuple[float, float], legs: str, body: str, friction: float,
                run: tuple[float, int] | None = None) -> str:
    """What a sweep of one ``mix`` (walk, undulation) over two settings holds fixed: the mix
    and the ``legs`` (physics legs: their ``body`` and ``friction``) and, with ``run``
    (duration in s, fps), how long each run is."""
    walk, undulation = mix
    controller = CONTROLLERS[legs]
    said = f"walk {walk:g}, undulation {undulation:g}, {controller.words}" + (
        f" ({body} body, mu {friction:g})" if controller.has_mass else "")
    if run is None:
        return said
    return (f"One mix, {said}; each run {run[0]:g} s at {run[1]} fps. The "
            "rest of the job's settings are in `manifest.json` (`job`).")
