"""A run's conclusion: which model went furthest, by how much, and whether that is a win.

The thesis' verifications each end in an ordering of their models by distance (table 4.1:
"D is fastest"). A lead is a win only where it is larger than what the simulation's numerical
settings alone move it (``mukade robustness`` measures that), each controller's own
(:attr:`mukade.sim.controllers.Controller.tie_relative`; a comparison of several takes the
loosest, :func:`tie_relative`); a smaller lead is a tie, and the tables name the tied models
and the tolerance they used.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

#: a lead counts as a win only above this fraction of the winner's distance, where no
#: controller is named (IK's and FK's, :func:`tie_relative`). Chosen from
#: ``mukade robustness`` on the paper's verifications 1-3 with IK and FK legs (docs/science.md):
#: the numerical settings alone (15-240 fps, the FK integration step pi/8 to pi/128, its
#: friction smoothing x0.3-x3, the IK tolerance 1e-8 to 1e-4 m) move a winner's margin by at
#: most 0.081 % of its distance (FK legs, verification 1: 0.046 m of 56.3 m; IK legs: not
#: at all, the head's path is closed-form), so a lead must be above 0.2 %, about 2.5 times
#: that, to be told from the computation's own noise
TIE_RELATIVE = 0.002
#: ... and above this many metres, whatever the distance (a run that hardly moves)
TIE_ABSOLUTE = 0.001


def tie_relative(legs: Iterable[str] = ()) -> float:
    """The tie tolerance, a fraction of the winner's distance, of a comparison among models
    of the leg controllers ``legs``: the loosest of theirs (:data:`TIE_RELATIVE` for none)."""
    from mukade.sim.controllers import CONTROLLERS
    return max((CONTROLLERS[str(name)].tie_relative for name in legs
                if str(name) in CONTROLLERS), default=TIE_RELATIVE)


def tie_tolerance(distance: float, relative: float = TIE_RELATIVE) -> float:
    """The lead (metres) a model must have over the runner-up to be called the winner, for a
    winner that went ``distance`` metres (``relative``: the fraction, :func:`tie_relative`)."""
    return max(TIE_ABSOLUTE, relative * abs(distance))


@dataclass(frozen=True)
class Conclusion:
    """The ordering of a run's models by distance, fastest first, and what it amounts to.

    order : the labels, fastest first (equal distances keep the models' order).
    distances : metres, in the order of ``order``.
    lead_m : the fastest's lead over the runner-up (0 for one model: nobody to beat).
    tolerance_m : the smallest lead that counts as a win (:func:`tie_tolerance`), which is
        ``relative`` of the fastest's distance (or 1 mm).
    tied : the models within ``tolerance_m`` of the fastest, the fastest first, where there
        are at least two; empty where the fastest wins.
    """

    order: tuple[str, ...]
    distances: tuple[float, ...]
    lead_m: float
    tolerance_m: float
    tied: tuple[str, ...]
    relative: float = TIE_RELATIVE

    @property
    def winner(self) -> str | None:
        """The fastest model's label where its lead counts as a win; None for a tie."""
        return None if self.tied else self.order[0]


def conclude(labels: Sequence[str], distances: Sequence[float],
             relative: float = TIE_RELATIVE) -> Conclusion:
    """The :class:`Conclusion` of models ``labels`` that went ``distances`` metres, a win
    needing a lead of ``relative`` of the fastest's distance (:func:`tie_relative`)."""
    if not labels:
        raise ValueError("a conclusion needs at least one model")
    order = sorted(range(len(labels)), key=lambda i: -distances[i])
    d = [float(distances[i]) for i in order]
    lead = d[0] - d[1] if len(d) > 1 else 0.0
    tolerance = tie_tolerance(d[0], relative)
    tied = tuple(labels[i] for i, x in zip(order, d) if d[0] - x <= tolerance)
    return Conclusion(order=tuple(labels[i] for i in order), distances=tuple(d), lead_m=lead,
                      tolerance_m=tolerance, tied=tied if len(tied) > 1 else (),
                      relative=relative)


def margins(baseline: Conclusion, labels: Sequence[str], distances: Sequence[float]
            ) -> tuple[float, float]:
    """How the ``baseline``'s ordering fares among ``distances`` (metres, of ``labels``):
    (the baseline fastest's margin over the best of the others, the smallest margin between
    neighbours of the baseline's order); each negative where the ordering flipped there, NaN
    for one model."""
    at = dict(zip(labels, distances))
    d = [float(at[label]) for label in baseline.order]
    if len(d) < 2:
        return math.nan, math.nan
    return d[0] - max(d[1:]), min(a - b for a, b in zip(d, d[1:]))


def holding_range(values: Sequence[float], holds: Sequence[bool], base: float
                  ) -> tuple[float, float] | None:
    """The interval of tested ``values`` around ``base`` over which a conclusion holds: the
    run of consecutive values (sorted) that contains the value nearest ``base`` and where
    ``holds``; None where it does not hold there."""
    pairs = sorted(zip(values, holds))
    at = min(range(len(pairs)), key=lambda i: abs(pairs[i][0] - base))
    if not pairs[at][1]:
        return None
    lo = hi = at
    while lo > 0 and pairs[lo - 1][1]:
        lo -= 1
    while hi < len(pairs) - 1 and pairs[hi + 1][1]:
        hi += 1
    return pairs[lo][0], pairs[hi][0]
