"""Sweeps: many models simulated in parallel, a table, a heatmap and the best mix.

The models of a sweep are simulated in chunks by :class:`SweepWorker` on the run's executor
(local worker processes or Ray actors); each chunk returns only its metrics (not its
trajectories), so a sweep of thousands of models needs little memory.
"""

from __future__ import annotations

import csv
import io
import time
from dataclasses import replace

import numpy as np

from mukade.jobs.format.job import Job
from mukade.jobs.format.schema import setting_text
from mukade.jobs.format.spec import SWEEP_CHUNK
from mukade.sim.metrics import run_metrics
from mukade.sim.simulate import sample_times, simulate

from .executors import RunOptions, run_chunks, usable_cores
from .outputs import OutputDir

#: the thesis' verification runs' models (label, walk, undulation), marked on heatmaps; the
#: label is the run's number and the model's letter (2C: verification 2, model C)
PAPER_POINTS = {
    "verification 1": (("1A", 1.0, 0.0), ("1B", 0.33, 0.66), ("1C", 0.66, 0.33),
                       ("1D", 0.0, 1.0)),
    "verification 2": (("2A", 0.5, 0.0), ("2B", 0.5, 0.66), ("2C", 0.5, 0.5),
                       ("2D", 0.5, 0.65)),
    "verification 3": (("3A", 1.0, 0.0), ("3B", 0.111, 0.833), ("3C", 0.0, 1.0)),
}
#: the walk weight of verification 2, whose distance against undulation gets a line plot
LINE_WALKS = (0.5,)
METRIC_COLUMNS = ("legs", "distance_m", "mean_speed_m_s", "body_lengths_per_cycle",
                  "lateral_amplitude_m", "max_stance_slip_m", "mean_stance_slip_m",
                  "footfall_error_mean_m", "leg_waves", "spacing_ratio_min", "spacing_ratio_max",
                  "ik_residual_max_m")


#: models per chunk of work handed to a worker (the job format bounds a chunk's memory)
MODELS_PER_CHUNK = SWEEP_CHUNK


class SweepWorker:
    """A worker type for the executors: simulates chunks of models for ``(duration, fps)``
    and returns each model's metrics."""

    def __init__(self, setup: tuple[float, int]):
        self.duration, self.fps = setup

    def run(self, specs) -> list[dict]:
        traj = simulate(list(specs), sample_times(self.duration, self.fps), self.fps)
        return run_metrics(traj)["models"]


def run_sweep(job: Job, out: OutputDir, options: RunOptions | None = None):
    """Simulate every combination of ``job.sweep``; write sweep.csv, sweep.json, heatmap(s).

    Returns (summary, entries, table): the summary written to sweep.json (count, best mix,
    time, throughput), the sweep's models and one table row per model."""
    options = options or RunOptions()
    entries = job.sweep_models()
    specs = [replace(spec, lane_x=0.0)                  # side by side is meaningless here
             for spec in job.model_specs(entries)]
    workers = options.workers or usable_cores()
    started = time.perf_counter()
    rows: list[dict] = []
    for chunk in run_chunks(SweepWorker, (job.job.duration, job.job.fps), specs, options,
                            most=MODELS_PER_CHUNK, inline=True,
                            name=lambda spec: f"the simulation of {spec.label!r}"):
        rows += chunk
    elapsed = time.perf_counter() - started

    variations = job.sweep.variations()
    per = len(job.sweep.mixes())
    table = []
    for k, (entry, row) in enumerate(zip(entries, rows)):
        record = {"walk": entry.walk, "undulation": entry.undulation}
        record.update(variations[k // per])
        record.update({c: row[c] for c in METRIC_COLUMNS})
        table.append(record)
    best = max(table, key=lambda r: r["distance_m"])

    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(table[0]), lineterminator="\n")
    writer.writeheader()
    for record in table:
        writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v)
                         for k, v in record.items()})
    out.write_text("sweep.csv", buf.getvalue())

    heatmaps = write_sweep_plots(out, job, table, variations, per) if job.plots.enabled else []

    summary = {"combinations": len(table), "workers": workers, "simulate_s": elapsed,
               "simulations_per_s": len(table) / elapsed if elapsed > 0 else None,
               "best": best, "heatmaps": heatmaps,
               "axes": {"walk": list(job.sweep.walk), "undulation": list(job.sweep.undulation),
                        "points": [list(p) for p in job.sweep.points],
                        "vary": {p: list(v) for p, v in job.sweep.vary}}}
    # the file holds what the sweep found; how long it took (and on how many workers) goes
    # to the manifest only, so that the same sweep writes the same sweep.json
    out.write_json("sweep.json", {k: v for k, v in summary.items()
                                  if k not in ("workers", "simulate_s", "simulations_per_s")})
    return summary, entries, table


def sweep_grid(part: list[dict]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(walk values, undulation values, distances (len(undulation), len(walk)), NaN where the
    sweep has no such mix) of a sweep table's rows."""
    walks = np.unique([r["walk"] for r in part])
    unds = np.unique([r["undulation"] for r in part])
    grid = np.full((len(unds), len(walks)), np.nan)
    for r in part:
        grid[np.searchsorted(unds, r["undulation"]), np.searchsorted(walks, r["walk"])] = \
            r["distance_m"]
    return walks, unds, grid


def ridge(walks: np.ndarray, unds: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """(K, 2) for each walk weight with data, the undulation that goes furthest."""
    rows = []
    for i, w in enumerate(walks):
        column = grid[:, i]
        if np.isfinite(column).any():
            rows.append((w, unds[int(np.nanargmax(column))]))
    return np.array(rows).reshape(-1, 2)


def sweep_figures(job: Job, table: list[dict], variations: list[dict], per: int) -> list:
    """Per variation, (suffix, {name: Figure}): ``heatmap`` (distance over walk x undulation,
    contours, the ridge, the thesis' points, the fastest mix) and, where the sweep has the
    walk weight of verification 2, ``lines`` (distance against undulation at that walk)."""
    # imported here, not at the top: the sweep's worker processes import this module and
    # need only the simulator
    from mukade.render import plots
    marks = [(label, group, w, u) for group, points in PAPER_POINTS.items()
             for label, w, u in points]
    out = []
    for v, variation in enumerate(variations):
        part = table[v * per:(v + 1) * per]
        top = max(part, key=lambda r: r["distance_m"])
        # the legs of this variation (a sweep may vary them), then the other varied settings
        kind = variation.get("gait.legs", job.gait.legs)
        friction = variation.get("gait.friction", job.gait.friction)
        legs = (f", FK legs ({friction} friction)" if kind == "fk"
                else ", IK legs" if "gait.legs" in variation else "")
        said = {"gait.legs", "gait.friction"} if kind == "fk" else {"gait.legs"}
        caption = ", ".join(f"{p} = {setting_text(x)}" for p, x in variation.items()
                            if p not in said)
        title = (f"distance after {job.job.duration:g} s{legs}"
                 + (f" ({caption})" if caption else ""))
        walks, unds, grid = sweep_grid(part)
        figs = {"heatmap": plots.heatmap_plot(
            walks, unds, grid, x_label="walk", y_label="undulation", unit="distance (m)",
            title=title, ridge=ridge(walks, unds, grid),
            marks=[m for m in marks if _inside(m, walks, unds)],
            best=(top["walk"], top["undulation"]))}
        present = [w for w in LINE_WALKS if np.isclose(walks, w).any()]
        if present and len(unds) > 1:
            ys = [grid[:, int(np.argmin(np.abs(walks - w)))] for w in present]
            # verification 2's models where the curve has them (np.interp would put one
            # beyond the swept undulations at the nearest end's distance)
            points = [(label, u, float(np.interp(u, unds, ys[0])))
                      for label, w, u in PAPER_POINTS["verification 2"]
                      if _within(u, unds)]
            figs["lines"] = plots.line_plot(
                unds, ys, [f"walk {w:g}" for w in present], x_label="undulation",
                y_label="distance (m)", marks=points,
                title=f"distance after {job.job.duration:g} s at the walk of verification 2"
                f"{legs}" + (f" ({caption})" if caption else ""))
        out.append(("" if len(variations) == 1 else f"_{v:02d}", figs))
    return out


def write_sweep_plots(out: OutputDir, job: Job, table: list[dict], variations: list[dict],
                      per: int) -> list[str]:
    """Write :func:`sweep_figures` as PNG and SVG; returns the heatmaps' PNG names."""
    from mukade.render import plots
    heatmaps = []
    for suffix, figs in sweep_figures(job, table, variations, per):
        for name, fig in figs.items():
            for fmt, data in plots.encode(fig).items():
                out.write_bytes(f"{name}{suffix}.{fmt}", data)
        heatmaps.append(f"heatmap{suffix}.png")
    return heatmaps


def _within(value: float, axis: np.ndarray) -> bool:
    """Whether ``value`` lies within the swept values of ``axis`` (to rounding)."""
    return axis.min() - 1e-9 <= value <= axis.max() + 1e-9


def _inside(mark, walks, unds) -> bool:
    _, _, w, u = mark
    return _within(w, walks) and _within(u, unds)


def best_job(job: Job, entries, table: list[dict]) -> Job:
    """A side-by-side job of the sweep's ``job.sweep.best`` fastest mixes, labelled A, B, ...
    by rank (``entries`` and ``table`` as :func:`run_sweep` returns them)."""
    order = sorted(range(len(table)), key=lambda k: -table[k]["distance_m"])[:job.sweep.best]
    models = tuple(replace(entries[k], label=chr(ord("A") + rank))
                   for rank, k in enumerate(order))
    title = f"{job.job.title or job.name}: the {len(models)} fastest mixes"
    return replace(job, models=models, sweep=None,
                   job=replace(job.job, name=job.name + "-best", title=title))
