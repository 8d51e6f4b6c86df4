"""How far a run's conclusion holds: its ordering recomputed under changed settings.

``mukade robustness`` (:mod:`mukade.jobs.runner.robustness`) simulates a job again with one
setting changed at a time and hands the distances here, one :class:`Trial` per change; this
module says, setting by setting, over which of the tested values the job's winner and its
whole ordering stay as they are, how far the winner's margin moves, and how far the purely
numerical settings alone move it (the ground for each controller's tie tolerance,
:attr:`mukade.sim.controllers.Controller.tie_relative`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .conclusion import (
    TIE_RELATIVE,
    Conclusion,
    conclude,
    holding_range,
    margins,
    tie_tolerance,
)

#: the kinds of setting: numerical (how finely the same model is computed), model (a
#: continuous modelling choice), choice (a discrete one: the legs, the friction, ...)
KINDS = ("numerical", "model", "choice")


@dataclass(frozen=True)
class Trial:
    """One simulation of the job with ``path`` set to ``value`` (every model; ``scale``
    'factor': each model's own value times ``value``): each model's distance, metres."""

    path: str
    kind: str
    value: float | str
    scale: str
    distances: tuple[float, ...]


@dataclass(frozen=True)
class SettingSummary:
    """What one setting's trials found: ``base`` the job's own value (a factor: 1), the tested
    ``low`` and ``high`` (numbers) or ``values`` (choices); ``winner_holds`` and
    ``order_holds``: the interval of tested values around ``base`` over which the winner
    (the whole ordering) stays, None where not even there; ``margin_low`` and
    ``margin_high``: the smallest and largest winner's margin over the trials (metres; a
    negative one: the winner lost there); ``flips``: the values at which the winner lost;
    ``ties``: those at which the winner's margin, either way, is within the tie tolerance of
    that trial (:func:`mukade.analysis.conclusion.tie_tolerance`). ``base`` None: the models
    differ in this setting, so no tested value is the job's own."""

    path: str
    kind: str
    scale: str
    base: float | str
    values: tuple
    winner_holds: tuple[float, float] | None
    order_holds: tuple[float, float] | None
    margin_low: float
    margin_high: float
    flips: tuple
    ties: tuple = ()

    @property
    def always(self) -> bool:
        """Whether the winner held at every tested value."""
        return not self.flips


@dataclass(frozen=True)
class Robustness:
    """The baseline's conclusion, each setting's summary, and the largest change of the
    winner's margin that numerical settings alone made (metres, and as a fraction of the
    winner's distance)."""

    labels: tuple[str, ...]
    baseline: Conclusion
    settings: tuple[SettingSummary, ...]
    numerical_shift_m: float
    numerical_shift_fraction: float

    @property
    def base_margin_m(self) -> float:
        return self.baseline.lead_m


def summarise(labels: Sequence[str], base: Sequence[float], trials: Sequence[Trial],
              bases: dict[str, float | str], relative: float = TIE_RELATIVE) -> Robustness:
    """The :class:`Robustness` of a job whose models ``labels`` went ``base`` metres, from
    its ``trials``; ``bases``: each setting's own value (a factor setting's is 1; None where
    the models differ in it); ``relative``: the job's tie tolerance (its controllers',
    :func:`mukade.analysis.conclusion.tie_relative`), which every trial's ties use too."""
    baseline = conclude(labels, base, relative)
    base_margin = baseline.lead_m
    out = []
    shift = 0.0
    for path in dict.fromkeys(t.path for t in trials):
        mine = [t for t in trials if t.path == path]
        found = [margins(baseline, labels, t.distances) for t in mine]
        winner = [w for w, _ in found]
        if mine[0].kind == "numerical":
            shift = max([shift] + [abs(w - base_margin) for w in winner if not math.isnan(w)])
        out.append(_setting(mine, found, bases[path], relative))
    top = abs(baseline.distances[0]) if baseline.distances else 0.0
    return Robustness(labels=tuple(labels), baseline=baseline, settings=tuple(out),
                      numerical_shift_m=shift,
                      numerical_shift_fraction=shift / top if top > 0 else math.nan)


def _setting(trials: Sequence[Trial], found: Sequence[tuple[float, float]],
             base: float | str | None, relative: float) -> SettingSummary:
    first = trials[0]
    values = tuple(t.value for t in trials)
    winner = [w for w, _ in found]
    holds_winner = [w > 0 for w in winner]
    holds_order = [o > 0 for _, o in found]
    ranges = None, None
    if first.kind != "choice":
        # the job's own value holds (it is the baseline); where the models differ in the
        # setting there is none, and the ranges centre on the tested values' median
        shared = base is not None
        centre = base if shared else float(np.median(values))
        more, yes = ((base,), [True]) if shared else ((), [])
        ranges = (holding_range(values + more, holds_winner + yes, centre),
                  holding_range(values + more, holds_order + yes, centre))
    known = [w for w in winner if not math.isnan(w)]
    ties = tuple(t.value for t, w in zip(trials, winner)
                 if abs(w) <= tie_tolerance(max(t.distances), relative))
    return SettingSummary(
        path=first.path, kind=first.kind, scale=first.scale, base=base, values=values,
        winner_holds=ranges[0], order_holds=ranges[1],
        margin_low=min(known) if known else math.nan,
        margin_high=max(known) if known else math.nan,
        flips=tuple(v for v, w in zip(values, winner) if w <= 0), ties=ties)
