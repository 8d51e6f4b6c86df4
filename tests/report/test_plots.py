"""The plots, the gait metrics and the biology table: checked on their content.

The figures are read back through their matplotlib artists (each carries a gid), and every
gait metric is recomputed here from the trajectory alone, by other means than sim/metrics.py.
"""

from __future__ import annotations

import csv
import io
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from helpers import artist, build

from mukade.analysis.metrics import run_metrics
from mukade.files import json_safe
from mukade.report.biology import biology_markdown
from mukade.report.figures import figures, hex_colours
from mukade.report.tables import distances_csv
from mukade.sim.model import Dimensions
from mukade.sim.trajectory import Trajectory


@pytest.fixture(scope="module")
def four():
    """The four mixes simulated (nine segments, 3 s at 10 fps): (trajectory, metrics.json's
    content, biology.md)."""
    traj = build.trajectory("verification1", duration=3.0, fps=10,
                            dims=Dimensions(segments=9))
    metrics = run_metrics(traj)
    written = json.loads(json.dumps(json_safe(metrics.as_json("four", {}))))
    return traj, written, biology_markdown(metrics, "four")


@pytest.fixture(scope="module")
def figs(four):
    traj, _, _ = four
    return figures(traj, hex_colours(traj.models))


def test_the_footfall_diagram_shows_the_duty_factor(four, figs):
    traj, metrics, _ = four
    fig = figs["footfall"]
    duration = traj.time[-1] - traj.time[0]
    for m, row in enumerate(metrics["models"]):
        n = traj.segments(m)
        down = 0.0
        for side in "LR":
            for i in range(n):
                bars = artist(fig, f"stance:{row['label']}:{side}{i + 1}")
                for path in bars.get_paths():
                    x = path.vertices[:, 0]
                    down += x.max() - x.min()
        assert down / (2 * n * duration) == pytest.approx(row["duty_factor"], abs=1e-9)


def test_the_distance_plot_ends_at_the_tables_distance(four, figs):
    traj, metrics, _ = four
    text = distances_csv(run_metrics(traj), {})
    table = {r["label"]: float(r["distance_m"]) for r in csv.DictReader(io.StringIO(text))}
    for row in metrics["models"]:
        line = artist(figs["distance"], f"distance:{row['label']}")
        assert line.get_ydata()[-1] == pytest.approx(row["distance_m"], abs=1e-12)
        assert line.get_ydata()[-1] == pytest.approx(table[row["label"]], abs=1e-3)


def test_the_body_wave_plot_holds_every_heading(four, figs):
    traj, _, _ = four
    image = artist(figs["body_wave"], "heading:B").get_array()
    fwd = traj.body_forward[1]
    assert np.allclose(image, np.degrees(np.arctan2(-fwd[..., 0], fwd[..., 1])).T)


def independent_metrics(traj: Trajectory, m: int) -> dict:
    """The gait metrics, recomputed with loops and least squares."""
    n = traj.segments(m)
    t = traj.time
    omega = math.pi * traj.cycle_speed[m]
    period = 2.0 / traj.cycle_speed[m]
    whole = t < t[0] + math.floor((t[-1] - t[0]) / period + 1e-9) * period - 1e-9
    head = traj.body_position[m, :, 0]
    length = (n - 1) * traj.segment_spacing[m] + traj.dims["segment_length"][m]
    distance = head[-1, 1] - head[0, 1]
    out = {"distance_m": distance,
           "body_lengths_per_cycle": distance / ((t[-1] - t[0]) / period) / length,
           "body_lengths_per_second": distance / (t[-1] - t[0]) / length,
           "lateral_amplitude_m": (head[:, 0].max() - head[:, 0].min()) / 2,
           "duty_factor": traj.foot_stance[m, whole, :n].sum() / (whole.sum() * n * 2)}
    strides = []
    for i in range(n):
        for side in (0, 1):
            downs = [traj.foot_position[m, f, i, side, :2] for f in range(1, traj.samples)
                     if traj.foot_stance[m, f, i, side] and not traj.foot_stance[m, f - 1, i,
                                                                                   side]]
            strides += [np.hypot(*(b - a)) for a, b in zip(downs, downs[1:])]
    out["stride_length_m"] = np.mean(strides)
    angles = []
    for f in range(traj.samples):
        for i in range(n - 1):
            a, b = traj.body_forward[m, f, i, :2], traj.body_forward[m, f, i + 1, :2]
            angles.append(math.degrees(math.acos(min(1.0, float(a @ b)))))
    out["bend_mean_deg"], out["bend_max_deg"] = np.mean(angles), np.max(angles)

    def phase_of(signal):                         # least-squares fit a cos wt + b sin wt
        basis = np.stack([np.cos(omega * t[whole]), np.sin(omega * t[whole])], axis=1)
        (a, b), *_ = np.linalg.lstsq(basis, signal[whole], rcond=None)
        return math.atan2(-b, a), math.hypot(a, b)
    legs = [phase_of(np.where(traj.foot_stance[m, :, i, 1], 1.0, -1.0)) for i in range(n)]
    fwd = traj.body_forward[m, :, :n]
    body = [phase_of(np.arctan2(-fwd[:, i, 0], fwd[:, i, 1])) for i in range(n)]

    def wrapped(x):
        return (x + math.pi) % (2 * math.pi) - math.pi
    lag = np.mean([wrapped(legs[i][0] - legs[i + 1][0]) for i in range(n - 1)])
    out["phase_lag_rad"] = lag
    out["leg_waves"] = lag * n / (2 * math.pi)
    if min(a for _, a in body) > 1e-6:
        blag = np.mean([wrapped(body[i][0] - body[i + 1][0]) for i in range(n - 1)])
        out["body_waves"] = blag * n / (2 * math.pi)
        out["body_leg_offset_rad"] = wrapped(np.angle(np.mean(
            [np.exp(1j * (body[i][0] - legs[i][0])) for i in range(n)])))
    return out


def test_every_gait_metric_matches_a_recomputation(four):
    traj, metrics, _ = four
    for m, row in enumerate(metrics["models"]):
        for key, value in independent_metrics(traj, m).items():
            assert row[key] == pytest.approx(value, rel=1e-6, abs=1e-9), (row["label"], key)
        assert row["leg_wave_direction"] == "head to tail"
    a = metrics["models"][0]
    assert a["body_waves"] is None and a["body_leg_offset_rad"] is None   # no undulation
    assert a["bend_max_deg"] == pytest.approx(0.0, abs=1e-9)


def test_the_biology_table(four):
    _, _, text = four
    assert "| *Scolopendra polymorpha* | source |" in text
    for figure in ("0.41 ± 0.05", "1.6", "2.51 ± 0.71", "head to tail"):
        assert figure in text
    for source in ("chong2020:", "pierce2026:", "diaz2023:", "kuroda2022:", "froude:"):
        assert source in text
    row = next(line for line in text.splitlines() if line.startswith("| duty factor"))
    assert [cell.strip() for cell in row.split("|")[2:6]] == ["0.5"] * 4
    assert "Where the model differs from the animal:" in text


@pytest.mark.parametrize("per_cycle, verdict", [
    ([0.27, 0.519, 0.504, 0.519], "none within its range (some farther, some shorter)"),
    ([0.40, 0.50], "within its range for 1 of the 2 models"),
    ([0.38, 0.4649], "within its range."),                   # 0.4649 reads 0.46: inside
    ([0.5, 0.6], "farther per cycle than the animal"),
    ([0.1, 0.2], "shorter per cycle than the animal")])
def test_the_distance_per_cycle_is_judged_against_the_animals_range(per_cycle, verdict):
    from mukade.analysis.biology import differences
    nan = float("nan")
    rows = [SimpleNamespace(body_lengths_per_cycle=b, leg_waves=nan, body_waves=nan,
                            duty_factor=0.5, body_aspect=9.0, leg_wave_direction="head to tail",
                            lateral_amplitude_m=1.0, bend_max_deg=3.0, froude_number=0.03)
            for b in per_cycle]
    assert differences(rows)[0].endswith(verdict if verdict.endswith(".") else verdict + ".")
