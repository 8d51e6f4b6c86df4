"""Followers: every segment behind the head re-lives the head's motion, spaced by arc length.

Segment ``i`` is where the head was when the head had travelled ``i * spacing`` less along its
own path. So at time ``t`` segment ``i`` takes the head's pose at the earlier phase ``theta_i``
that solves

    S(theta_i) = S(theta(t)) - i * spacing          (S: arc length of the head's path)

Consequences, all exact: each follower inherits the position and direction vector the segment
ahead had at that point of the path; its stance foot stands on a foothold the head (and so every
segment ahead) used; a stance foot never slips, because the head's never does; and neighbours
stay one ``spacing`` apart along the path (their straight-line distance is the chord, a little
shorter on a bend). The phase delay between neighbours is not a constant: it is whatever keeps
the arc-length spacing, which is what makes contact-point following hold for any gait.

A model that does not move at all (walk = undulation = 0) has no path to follow; its followers
stand in a straight line behind the head and step in place ``STATIONARY_LAG`` of a cycle later
each.
"""

from __future__ import annotations

import numpy as np

from .lead import LeadPath

#: per-segment phase lag, in cycles, for a model that does not travel
STATIONARY_LAG = 1.0 / 8.0

TWO_PI = 2.0 * np.pi


class ArcTable:
    """Arc length of the head's path over one cycle, and its inverse.

    samples_per_interval : chord samples per stance interval; the chord sum approximates the arc
    length to a relative error of about 1e-5 at the default (chords cut the bends short).
    """

    def __init__(self, lead: LeadPath, samples_per_interval: int = 256):
        self.lead = lead
        theta = lead.theta0 + np.linspace(0.0, TWO_PI, 2 * samples_per_interval + 1)
        body = lead.body(theta)
        seg = np.linalg.norm(np.diff(body, axis=0), axis=-1)
        self.theta = theta
        self.s = np.concatenate([[0.0], np.cumsum(seg)])
        self.cycle_length = float(self.s[-1])

    @property
    def moving(self) -> bool:
        return self.cycle_length > 1e-9

    def arc_length(self, theta: np.ndarray) -> np.ndarray:
        """S(theta), with S = 0 at ``lead.theta0``."""
        theta = np.asarray(theta, dtype=np.float64)
        cycles = np.floor((theta - self.lead.theta0) / TWO_PI)
        local = theta - cycles * TWO_PI
        return cycles * self.cycle_length + np.interp(local, self.theta, self.s)

    def phase_at(self, s: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`arc_length` (the head's phase when it had travelled ``s``)."""
        s = np.asarray(s, dtype=np.float64)
        cycles = np.floor(s / self.cycle_length)
        local = s - cycles * self.cycle_length
        return cycles * TWO_PI + np.interp(local, self.s, self.theta)


def follower_phases(table: ArcTable, theta: np.ndarray, segments: int,
                    spacing: float) -> np.ndarray:
    """(F, N) head phase re-lived by each segment at each of the head phases ``theta`` (F,).

    Column 0 is ``theta`` itself. For a model that does not travel, see ``STATIONARY_LAG``.
    """
    theta = np.asarray(theta, dtype=np.float64)
    idx = np.arange(segments, dtype=np.float64)
    if not table.moving:
        return theta[:, None] - idx[None, :] * (STATIONARY_LAG * TWO_PI)
    s_head = table.arc_length(theta)
    phases = table.phase_at(s_head[:, None] - idx[None, :] * spacing)
    phases[:, 0] = theta
    return phases


def stationary_shift(table: ArcTable, segments: int, spacing: float) -> np.ndarray:
    """(N, 2) offset added to each segment's re-lived head pose: zero for a travelling model,
    a straight line behind the head (along -y) for one that stands still."""
    shift = np.zeros((segments, 2))
    if not table.moving:
        shift[:, 1] = -spacing * np.arange(segments)
    return shift
