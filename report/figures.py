"""The figure set of a run, for ``plots/``: what is drawn from the trajectory and the metrics.

``distance``, ``footfall``, ``phase``, ``foot_height``, ``footholds`` and ``body_wave``
(:mod:`mukade.report.plots` draws them; ``mukade simulate`` and ``run`` write them as PNG and
SVG, ``mukade plot RUN_DIR`` draws them again from a run's ``trajectory.npz``).
"""

from __future__ import annotations

import numpy as np

from mukade.analysis.metrics import controller
from mukade.analysis.series import (
    distance_series,
    head_footholds,
    heading_kymograph,
    right_touchdowns,
    sampled_frames,
    stepping_rows,
)
from mukade.scene.style import model_colour, srgb8_of
from mukade.sim.controllers import CONTROLLERS
from mukade.sim.trajectory import Trajectory

from . import plots

NAMES = ("distance", "footfall", "phase", "foot_height", "footholds", "body_wave")
FOLDER = "plots"
#: the gait plots (footfall, phase, foot height, body wave) show the run's first cycles
CYCLES_SHOWN = 3


def hex_colours(count: int, overrides=()) -> list[str]:
    """The lanes' colours as '#rrggbb' (sRGB), as the pictures show them."""
    overrides = tuple(overrides) + (None,) * count
    return ["#" + "".join(f"{c:02x}" for c in srgb8_of(model_colour(i, overrides[i])))
            for i in range(count)]


def key_segments(n: int) -> list[int]:
    """The head, a middle segment and the last one (as many as there are, in order)."""
    return sorted({0, n // 2, n - 1})


def figures(traj: Trajectory, colours: list[str], title: str = "") -> dict:
    """Every plot of a run: {name: matplotlib Figure}."""
    labels = [str(x) for x in traj.labels]
    M = traj.models
    time = traj.time
    until = min(float(time[-1]), float(time[0] + CYCLES_SHOWN * np.max(2.0 / traj.cycle_speed)))
    out = {}

    distance, speed = distance_series(traj)
    legs = [controller(traj, m) for m in range(M)]
    dashed = [CONTROLLERS[kind].dashed for kind in legs] if len(set(legs)) > 1 else None
    out["distance"] = plots.distance_plot(time, distance, speed, labels, colours, title,
                                          dashed)

    n_max = traj.foot_stance.shape[2]
    row_labels = [f"L{i + 1}" for i in range(n_max)] + [f"R{i + 1}" for i in range(n_max)]
    out["footfall"] = plots.footfall_plot(time[sampled_frames(traj)], stepping_rows(traj),
                                          row_labels, labels, colours, title, until)

    n_min = min(traj.segments(m) for m in range(M))
    chosen = key_segments(n_min)
    names = [_segment_name(i, n_min) for i in chosen]
    P = np.sin(traj.phase[:, :, chosen])                               # (M, F, K)
    right = traj.foot_stance[:, :, 0, 1]
    out["phase"] = plots.phase_plot(time, np.moveaxis(P, 1, 2), right, names, labels, colours,
                                    title, until)

    height = traj.foot_position[..., 2][:, :, chosen]                  # (M, F, K, 2)
    out["foot_height"] = plots.foot_height_plot(time, np.transpose(height, (0, 2, 3, 1)),
                                                names, labels, title, until=until)

    out["footholds"] = _footholds_figure(traj, labels, colours, title)

    onsets = [right_touchdowns(traj, m) for m in range(M)]
    out["body_wave"] = plots.body_wave_plot(time, heading_kymograph(traj), onsets, labels,
                                            title, until)
    return out


def _segment_name(i: int, n: int) -> str:
    return "head" if i == 0 else ("tail" if i == n - 1 else f"segment {i + 1}")


def _footholds_figure(traj: Trajectory, labels, colours, title):
    """The thesis' figures 3.4 and 2.4, one panel per model, around the middle of the run."""
    views = [head_footholds(traj, m) for m in range(traj.models)]
    n_max = traj.body_position.shape[2]

    def stacked(key, shape=None):
        values = np.array([v[key] for v in views])
        return values if shape is None else values.reshape(shape)
    return plots.footholds_plot(stacked("path"), [v["holds"] for v in views], stacked("marks"),
                                stacked("axis"), stacked("bodies", (traj.models, 3, n_max, 2)),
                                stacked("forwards", (traj.models, 3, n_max, 2)), labels,
                                colours, title)
