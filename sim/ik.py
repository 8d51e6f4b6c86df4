"""Cyclic Coordinate Descent (CCD) inverse kinematics for planar chains, vectorised.

The thesis solves L1 and L2 with CCD. A leg's L1-L2 chain moves in the vertical plane that L0
points along, so the problem is planar: joint ``j`` rotates the rest of the chain about its own
pivot, and one CCD sweep visits the joints from the tip back to the root, turning each so that
the chain's end points at the target. Every chain in the batch is solved at once; chains that
have converged drop out of the batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class CCDResult:
    """angles : (n, J) relative joint angles; end : (n, 2) where the chain's end is;
    residual : (n,) end-to-target distance; iterations : (n,) sweeps each chain needed (0 if
    its start pose already met the tolerance).
    """

    angles: np.ndarray
    end: np.ndarray
    residual: np.ndarray
    iterations: np.ndarray


def chain_points(angles: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(n, J+1, 2) pivot of every joint and the chain's end, for relative ``angles`` (n, J)."""
    n, joints = angles.shape
    pts = np.zeros((n, joints + 1, 2))
    absolute = np.zeros(n)
    for j in range(joints):
        absolute = absolute + angles[:, j]
        pts[:, j + 1, 0] = pts[:, j, 0] + lengths[j] * np.cos(absolute)
        pts[:, j + 1, 1] = pts[:, j, 1] + lengths[j] * np.sin(absolute)
    return pts


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def ccd_planar(target: np.ndarray, lengths, start: np.ndarray, lower, upper,
               iterations: int = 64, tolerance: float = 1e-6) -> CCDResult:
    """Solve planar chains with CCD.

    target : (n, 2) end targets in the chain's plane, root at the origin
    lengths : (J,) bone lengths
    start : (J,) or (n, J) start angles (relative, radians)
    lower, upper : (J,) joint limits, radians
    iterations : most CCD sweeps per chain
    tolerance : a chain whose end is within this distance of its target stops
    """
    target = np.asarray(target, dtype=np.float64).reshape(-1, 2)
    n = target.shape[0]
    lengths = np.asarray(lengths, dtype=np.float64)
    joints = lengths.size
    lower = np.asarray(lower, dtype=np.float64)
    upper = np.asarray(upper, dtype=np.float64)
    q = np.array(np.broadcast_to(start, (n, joints)), dtype=np.float64)
    used = np.zeros(n, dtype=np.int64)
    pts = chain_points(q, lengths)

    todo = np.flatnonzero(np.hypot(pts[:, -1, 0] - target[:, 0], pts[:, -1, 1] - target[:, 1])
                          > tolerance)
    # work on contiguous per-joint columns of the chains still being solved
    ang = [q[todo, j].copy() for j in range(joints)]
    px = [pts[todo, k, 0].copy() for k in range(joints + 1)]
    py = [pts[todo, k, 1].copy() for k in range(joints + 1)]
    tx, ty = target[todo, 0].copy(), target[todo, 1].copy()
    for sweep in range(iterations):
        if todo.size == 0:
            break
        for j in range(joints - 1, -1, -1):
            ex, ey = px[-1] - px[j], py[-1] - py[j]
            gx, gy = tx - px[j], ty - py[j]
            turn = np.arctan2(ex * gy - ey * gx, ex * gx + ey * gy)
            new = np.clip(ang[j] + turn, lower[j], upper[j])
            turn = new - ang[j]
            ang[j] = new
            c, s = np.cos(turn), np.sin(turn)
            for k in range(j + 1, joints + 1):      # everything beyond joint j turns about it
                rx, ry = px[k] - px[j], py[k] - py[j]
                px[k] = px[j] + c * rx - s * ry
                py[k] = py[j] + s * rx + c * ry
        used[todo] = sweep + 1
        open_ = np.hypot(px[-1] - tx, py[-1] - ty) > tolerance
        if not open_.all():
            done = ~open_
            q[todo[done]] = np.stack([a[done] for a in ang], axis=-1)
            todo = todo[open_]
            ang = [a[open_] for a in ang]
            px = [a[open_] for a in px]
            py = [a[open_] for a in py]
            tx, ty = tx[open_], ty[open_]
    if todo.size:
        q[todo] = np.stack(ang, axis=-1)
    # report the residual of the angles returned (fresh forward kinematics, no accumulated drift)
    end = chain_points(q, lengths)[:, -1]
    residual = np.hypot(end[:, 0] - target[:, 0], end[:, 1] - target[:, 1])
    return CCDResult(angles=q, end=end, residual=residual, iterations=used)


def ccd_planar_many(target: np.ndarray, lengths, start, lower, upper, iterations: int = 64,
                    tolerance: float = 1e-6) -> CCDResult:
    """:func:`ccd_planar` for a large batch, warm-started from already solved neighbours.

    CCD converges linearly, so the start pose decides the cost. Identical targets are solved
    once; the distinct ones are ordered by height and solved coarse to fine:
    every ``stride``-th from ``start``, then each finer level from the interpolation of its two solved
    neighbours, which for a dense batch is already within a hair of the answer. Each chain still
    runs CCD until it meets ``tolerance`` (or ``iterations``); only the start differs.
    """
    target = np.asarray(target, dtype=np.float64).reshape(-1, 2)
    # targets that differ only by rounding noise count as one (1e-10 m, far below any tolerance)
    # (duplicates that do not end up side by side are merely solved twice)
    order = np.argsort(target[:, 1], kind="stable")
    sorted_targets = target[order]
    sorted_key = np.round(sorted_targets / 1e-10)      # rounding keeps the order
    fresh = np.ones(len(order), dtype=bool)
    fresh[1:] = ((sorted_key[1:, 0] != sorted_key[:-1, 0])
                 | (sorted_key[1:, 1] != sorted_key[:-1, 1]))
    ordered = sorted_targets[fresh]                     # distinct targets, in solving order
    slot = np.empty(len(order), dtype=np.int64)
    slot[order] = np.cumsum(fresh) - 1                  # each input's row in ``ordered``
    count = len(ordered)
    joints = np.asarray(lengths).size
    q = np.empty((count, joints))
    end = np.empty((count, 2))
    residual = np.empty(count)
    used = np.zeros(count, dtype=np.int64)

    def run(idx, begin):
        sol = ccd_planar(ordered[idx], lengths, begin, lower, upper, iterations, tolerance)
        q[idx], end[idx] = sol.angles, sol.end
        residual[idx], used[idx] = sol.residual, sol.iterations

    stride = 1
    while stride * 64 < count:
        stride *= 2
    run(np.unique(np.append(np.arange(0, count, stride), count - 1)), start)
    while stride > 1:
        stride //= 2
        idx = np.arange(stride, count - 1, 2 * stride)
        if idx.size:
            lo, hi = idx - stride, np.minimum(idx + stride, count - 1)
            # linear interpolation between the neighbours, by distance between targets
            near = np.linalg.norm(ordered[idx] - ordered[lo], axis=-1)
            far = np.linalg.norm(ordered[hi] - ordered[idx], axis=-1)
            w = (near / np.maximum(near + far, 1e-300))[:, None]
            run(idx, (1.0 - w) * q[lo] + w * q[hi])

    # a duplicate's residual is its representative's (they differ by < 1e-10 m)
    return CCDResult(angles=q[slot], end=end[slot], residual=residual[slot],
                     iterations=used[slot])
