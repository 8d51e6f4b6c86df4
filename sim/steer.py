"""FK legs that follow a course: the turn comes from the legs.

A body whose feet settle its translation and its yaw (``gait.balance = 'force_torque'``)
turns when its two sides stride unequally (Hoffman and Wood, IEEE BioRob 2012, turn a
robotic centipede by offsetting its contralateral legs). So a steered model's inner legs
stride ``alpha (1 - |delta|)`` and its outer legs ``alpha``: ``delta > 0`` shortens the left
strokes and turns it left, ``delta < 0`` the right ones. ``delta`` is the steering, decided
every ``CHUNK`` radians of the head's phase (a quarter cycle) from where the head is against the
course and ramped linearly to the new value over the next chunk, so every joint angle stays
continuous (the stance feet's wishes include the stride's rate of change).

The rule is a PD law on the head's mean course: its distance ``e`` to the right of the
course and the body's yaw error ``h`` (its yaw minus the course's tangent), each less the
straight walk's own sway at that phase of the cycle (measured once per model), with the
bend's curvature ``kappa`` fed forward:

    yaw rate = kappa v + k_e (e + k_i integral(e)) - k_h h,
    k_e = w^2 / v, k_h = 2 w, k_i = w / 3,   w = 1 / (2 pi) at most

per radian of phase, ``v`` the model's straight speed per radian: a critically damped
response that settles in about a cycle and passes little of the gait's own sway (at one and
two per cycle) to the steering; slower for a model whose legs turn it little (an error of a
leg reach asks for at most its tightest turn, ``Turning.gains``). The slow integral takes
out what the turn table, measured walking straight, gets wrong in a bend. The table is
measured once per model: the mean yaw rate of a cycle at each of ``LEVELS`` steerings up to
``STEER_LIMIT`` (a left turn taken as the mirror of a right one); the law's yaw rate
becomes a steering by the table's mean slope. Beyond the limit the steering stays there and
the model's course bends wider than the path (its tightest turn: :meth:`Turning.radius`).
A model whose legs cannot turn it (no stride, ``walk = 0``) walks straight on.
"""

from __future__ import annotations

import math

import numpy as np

from . import fk, friction
from .course import Course
from .gait import strides

#: radians of the head's phase between steering decisions
CHUNK = 0.5 * math.pi
#: the largest steering: the inner side's stride shortens by at most this fraction
STEER_LIMIT = 0.8
#: the steering's natural frequency, per radian of phase (one cycle is 2 pi), at most
BANDWIDTH = 1.0 / (2.0 * math.pi)
#: the share of a model's tightest turn that an error of a leg reach may ask for (a quarter
#: and a half made the law too slow on a bend, twice kept walking alone at its limit)
AUTHORITY = 1.0
#: steerings tried once per model, from 0 to ``STEER_LIMIT``, to measure how fast each turns
LEVELS = 9


def _rates(one: dict, along: np.ndarray, theta: np.ndarray, delta: np.ndarray,
           d_delta: np.ndarray, smoothing: float, viscous: bool, duty: float = 0.5
           ) -> np.ndarray:
    """(G, 3) the body-frame velocity (x, y) and yaw rate per radian of phase the stance
    feet settle on at head phases ``theta`` (G,) under steering ``delta`` (G,) changing at
    ``d_delta`` (G,) per radian, for a gait of duty factor ``duty``."""
    left, right = strides(delta)
    q = dict(one)
    q["alpha"] = one["alpha"] * left[None, None, :]
    q["right_stride"] = (right / left)[None, None, :]
    d_left, d_right = np.where(delta > 0, -d_delta, 0.0), np.where(delta < 0, d_delta, 0.0)
    q["d_alpha"] = (one["alpha"] * d_left[None, None, :], one["alpha"] * d_right[None, None, :])
    if duty != 0.5:                  # each foot on its own, weighed by whether it is down
        w, down = fk._duty_wishes(theta[None, None, :] - along, q, duty, True)
        return friction.torque_balance(*(a[0] for a in w), smoothing, viscous, weights=down[0])
    w = fk._wishes(theta[None, None, :] - along, *fk._sin_cos(theta, along), q, where=True)
    return friction.torque_balance(*(a[0] for a in w), smoothing, viscous)


def _integrate(rates: np.ndarray, theta: np.ndarray, head0: np.ndarray, yaw0: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """The head (G, 2) and yaw (G,) over ``theta`` from ``head0``, ``yaw0`` (trapezoids)."""
    dt = np.diff(theta)
    yaw = yaw0 + np.concatenate([[0.0], np.cumsum(0.5 * (rates[1:, 2] + rates[:-1, 2]) * dt)])
    c, s = np.cos(yaw), np.sin(yaw)
    vx = c * rates[:, 0] - s * rates[:, 1]
    vy = s * rates[:, 0] + c * rates[:, 1]
    head = np.empty((len(theta), 2))
    head[:, 0] = head0[0] + np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * dt)])
    head[:, 1] = head0[1] + np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * dt)])
    return head, yaw


class Turning:
    """How a model turns, measured once on a cycle from t = 0 at each steering: ``levels``
    (0 to ``STEER_LIMIT``) and the mean yaw rate each gives (``turns``, made
    non-decreasing), the straight speed (m per radian of phase), and the straight walk's own
    sway: how far the head is to the right of its mean course (``sway``) and how far its yaw
    is off the course's (``wobble``) at each phase of a cycle (``phases``)."""

    def __init__(self, one: dict, along: np.ndarray, step: float, smoothing: float,
                 viscous: bool, duty: float = 0.5):
        theta = np.linspace(0.0, 2.0 * math.pi, int(math.ceil(2.0 * math.pi / step)) + 1)
        zero = np.zeros_like(theta)
        span = theta[-1] - theta[0]

        def mean(v):
            return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(theta)) / span)
        self.levels = np.linspace(0.0, STEER_LIMIT, LEVELS)
        rates = [_rates(one, along, theta, zero + d, zero, smoothing, viscous, duty)
                 for d in self.levels]
        yaw = np.array([mean(r[:, 2]) for r in rates])
        self.turns = np.maximum.accumulate(yaw - yaw[0])
        self.speed = mean(rates[0][:, 1])
        head, heading = _integrate(rates[0], theta, np.zeros(2), 0.0)
        # the sway about the cycle's own trend (its mean, and its drift over the cycle)
        trend = (theta - theta.mean()) / span
        self.phases = theta
        self.sway = head[:, 0] - mean(head[:, 0]) - (head[-1, 0] - head[0, 0]) * trend
        self.wobble = heading - mean(heading) - (heading[-1] - heading[0]) * trend

    def gains(self, scale: float) -> tuple[float, float, float]:
        """The law's gains k_e, k_h, k_i for this model: natural frequency ``BANDWIDTH``, or
        less where its legs turn it so little that an error of ``scale`` metres (its leg
        reach) would ask for more than ``AUTHORITY`` times its tightest turn (walking alone
        turns by a hair: a stiff law would keep its steering at the limit, which shortens
        its strides and slows it)."""
        if not self.can_turn:
            return 0.0, 0.0, 0.0
        w = min(BANDWIDTH, math.sqrt(AUTHORITY * self.turns[-1] * self.speed / scale))
        return w * w / self.speed, 2.0 * w, w / 3.0

    @classmethod
    def of(cls, spec) -> Turning:
        """The turn table of a model (``ModelSpec``) on FK legs that balance torques."""
        p = fk._columns([spec])
        along = (np.arange(spec.dims.segments) * p["lag"]).transpose(0, 2, 1)
        return cls(p, along, spec.fk.step, spec.fk.smoothing * spec.dims.leg_reach,
                   spec.gait.friction == "viscous", spec.gait.duty_factor)

    @property
    def can_turn(self) -> bool:
        return self.turns[-1] > 1e-9 and self.speed > 1e-9

    def radius(self) -> float:
        """The tightest turn (at ``STEER_LIMIT``), metres of radius; infinite for a model
        that cannot turn."""
        return self.speed / self.turns[-1] if self.can_turn else math.inf

    def steering(self, yaw_rate: float) -> float:
        """The steering for ``yaw_rate`` by the table's mean slope (its turn at the limit over
        the limit; a left turn the mirror of a right one), within the limit. The mean slope,
        not the table itself: a table nearly flat near no steering (walking alone turns by
        a hair until its inner stride is well shortened) would make small corrections large
        and the steering swing from limit to limit."""
        if not self.can_turn:
            return 0.0
        return float(np.clip(yaw_rate * STEER_LIMIT / self.turns[-1], -STEER_LIMIT,
                             STEER_LIMIT))

    def sway_at(self, theta: float) -> tuple[float, float]:
        """The straight walk's sway and wobble at head phase ``theta``."""
        phase = theta % (2.0 * math.pi)
        return (float(np.interp(phase, self.phases, self.sway)),
                float(np.interp(phase, self.phases, self.wobble)))


def steered_motion(one: dict, along: np.ndarray, grid: np.ndarray, course: Course,
                   lane_x: float, step: float, smoothing: float, viscous: bool,
                   duty: float = 0.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The head (G, 2), the body's yaw (G,) and the steering ``delta`` (G,) of one model on
    the ``grid`` of head phases (starting at t = 0), steered along its lane's ``course``.
    ``one``: the model's parameters (fk's columns); ``along`` (1, N, 1) its segments' phase
    offsets."""
    if grid[0] != 0.0:
        raise ValueError("a steered model's grid starts at t = 0")
    turning = Turning(one, along, step, smoothing, viscous, duty)
    k_e, k_h, k_i = turning.gains(float(one["reach"][0, 0, 0]))
    G = len(grid)
    head, yaw, delta = np.empty((G, 2)), np.empty(G), np.zeros(G)
    # start where the straight walk's mean course lies on the course (its sway about it at
    # t = 0 is the gait's own), as the IK models do
    sway, wobble = turning.sway_at(0.0)
    head[0], yaw[0] = (lane_x + sway * math.cos(wobble), sway * math.sin(wobble)), wobble
    nodes = np.unique(np.concatenate([np.searchsorted(grid, np.arange(0.0, grid[-1], CHUNK)),
                                      [G - 1]]))
    near, now, total = 0.0, 0.0, 0.0
    for a, b in zip(nodes[:-1], nodes[1:]):
        near, right, psi = course.locate(head[a], lane_x, near)
        sway, wobble = turning.sway_at(grid[a])          # the gait's own, not an error
        turn = math.remainder(yaw[a] - wobble - psi, 2.0 * math.pi)
        error = right - sway
        want = (course.curvature_at(near) * turning.speed + k_e * (error + k_i * total)
                - k_h * turn)
        after = turning.steering(want)
        if abs(after) < STEER_LIMIT:                     # no wind-up while it is at its limit
            total += error * (grid[b] - grid[a])
        theta = grid[a:b + 1]
        rate = (after - now) / (theta[-1] - theta[0])
        delta[a:b + 1] = now + rate * (theta - theta[0])
        rates = _rates(one, along, theta, delta[a:b + 1], np.full(len(theta), rate), smoothing,
                       viscous, duty)
        head[a:b + 1], yaw[a:b + 1] = _integrate(rates, theta, head[a], yaw[a])
        now = after
    return head, yaw, delta


def tightest_turn(spec) -> float:
    """The tightest turn the legs of an FK model (``ModelSpec``, balance 'force_torque') give
    it, metres of radius (:meth:`Turning.radius`); infinite for one that cannot turn."""
    return Turning.of(spec).radius()


def steer_models(specs: list, p: dict, along: np.ndarray, grid: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Head (M, G, 2), yaw (M, G) and steering (M, G) of FK models steered along their
    world's course on the ``grid`` (fk's parameter columns ``p``, offsets ``along``), one by
    one (each steering decision needs the state the last one led to)."""
    course = specs[0].world.course()
    out = [steered_motion({key: value[m:m + 1] for key, value in p.items()}, along[m:m + 1],
                          grid, course, spec.lane_x, spec.fk.step,
                          spec.fk.smoothing * spec.dims.leg_reach, spec.gait.friction == "viscous",
                          spec.gait.duty_factor)
           for m, spec in enumerate(specs)]
    return tuple(np.stack([o[k] for o in out]) for k in range(3))


class BodySteering:
    """Steering for a body with mass (physics legs), decided a chunk at a time from its
    segments' centres: its mean course is their centroid (the sway of a gait averages out
    along the body), its yaw the direction from the last segment to the head (parallel to
    the course's tangent at the centroid on a bend). The law is :func:`steered_motion`'s,
    with the turn table and the speed of the same model on FK legs (``force_torque``): the
    feedback and the integral take out what a body with mass turns differently."""

    def __init__(self, spec):
        self.turning = Turning.of(spec)
        self.course = spec.world.course()
        self.lane = spec.lane_x
        self.theta = spec.gait_law().theta
        self.k_e, self.k_h, self.k_i = self.turning.gains(spec.dims.leg_reach)
        self.near = self.total = self.last = 0.0

    def decide(self, centres: np.ndarray, t: float) -> float:
        """The steering from the segments' centres ``centres`` (N, 2) at time ``t``."""
        centroid = centres.mean(axis=0)
        chord = centres[0] - centres[-1]
        yaw = math.atan2(-chord[0], chord[1]) if len(centres) > 1 else 0.0
        self.near, right, psi = self.course.locate(centroid, self.lane, self.near)
        turn = math.remainder(yaw - psi, 2.0 * math.pi)
        want = (self.course.curvature_at(self.near) * self.turning.speed
                + self.k_e * (right + self.k_i * self.total) - self.k_h * turn)
        after = self.turning.steering(want)
        theta = float(self.theta(t))
        if abs(after) < STEER_LIMIT:                     # no wind-up while it is at its limit
            self.total += right * (theta - self.last)
        self.last = theta
        return after
