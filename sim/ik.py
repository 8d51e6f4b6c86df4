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
    xs, ys = _pivots(np.asarray(angles, dtype=np.float64), np.asarray(lengths, np.float64))
    return np.stack([np.stack(xs, axis=-1), np.stack(ys, axis=-1)], axis=-1)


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
    all_x, all_y = _pivots(q, lengths)
    tx_all, ty_all = target[:, 0], target[:, 1]
    end = np.stack([all_x[-1], all_y[-1]], axis=-1)

    todo = np.flatnonzero(np.hypot(all_x[-1] - tx_all, all_y[-1] - ty_all) > tolerance)
    if todo.size:
        # work on contiguous per-joint columns of the chains still being solved
        ang = [q[todo, j] for j in range(joints)]
        px = [a[todo] for a in all_x]
        py = [a[todo] for a in all_y]
        tx, ty = tx_all[todo], ty_all[todo]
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
        # the residual of the angles returned: fresh forward kinematics (no accumulated drift)
        # for every chain that moved
        moved = np.flatnonzero(used)
        mx, my = _pivots(q[moved], lengths)
        end[moved, 0], end[moved, 1] = mx[-1], my[-1]
    residual = np.hypot(end[:, 0] - tx_all, end[:, 1] - ty_all)
    return CCDResult(angles=q, end=end, residual=residual, iterations=used)


def _pivots(angles: np.ndarray, lengths: np.ndarray) -> tuple[list, list]:
    """x and y of every joint pivot and the end, as lists of contiguous (n,) columns."""
    n, joints = angles.shape
    xs, ys = [np.zeros(n)], [np.zeros(n)]
    absolute = np.zeros(n)
    for j in range(joints):
        absolute = absolute + angles[:, j]
        xs.append(xs[-1] + lengths[j] * np.cos(absolute))
        ys.append(ys[-1] + lengths[j] * np.sin(absolute))
    return xs, ys


def ccd_planar_many(target: np.ndarray, lengths, start, lower, upper, iterations: int = 64,
                    tolerance: float = 1e-6, cell: float = 0.001) -> CCDResult:
    """:func:`ccd_planar` for a large batch, warm-started from a grid of solved targets.

    CCD converges linearly, so the start pose decides the cost. The plane is cut into square
    cells of side ``cell``; the corners of every cell that holds a target are solved from
    ``start``, and each target starts from the bilinear interpolation of its cell's corners,
    which is already within a hair of the answer (most need no sweep at all). Each chain still
    runs CCD until it meets ``tolerance`` (or ``iterations``); only the start differs. A
    target's start, and so its answer, depends on the target alone, never on the rest of the
    batch.
    """
    target = np.ascontiguousarray(target, dtype=np.float64).reshape(-1, 2)
    sx, sy = target[:, 0] / cell, target[:, 1] / cell
    fx, fy = np.floor(sx), np.floor(sy)
    bx, by = fx.astype(np.int64), fy.astype(np.int64)
    fx, fy = sx - fx, sy - fy                                  # position inside the cell
    cells, cell_of = _distinct_points(bx, by)
    cx = (cells[:, 0, None] + np.array([0, 1, 0, 1])).ravel()
    cy = (cells[:, 1, None] + np.array([0, 0, 1, 1])).ravel()
    grid, corner_of = _distinct_points(cx, cy)
    # the corners' own error must stay well below the tolerance of the targets they start
    solved = ccd_planar(grid * cell, lengths, start, lower, upper, max(iterations, 200),
                        tolerance * 0.1).angles
    # bilinear in each cell: q00 + fx (q10 - q00) + fy (q01 - q00) + fx fy (q11 - q10 - q01 + q00)
    q = solved[corner_of.reshape(-1, 4)]                      # (cells, 4 corners, J)
    c0, c1, c2 = q[:, 0], q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]
    c3 = q[:, 3] - q[:, 1] - q[:, 2] + q[:, 0]
    joints = q.shape[2]
    begin = np.empty((len(target), joints))
    for j in range(joints):
        begin[:, j] = (c0[cell_of, j] + fx * c1[cell_of, j]
                       + fy * (c2[cell_of, j] + fx * c3[cell_of, j]))
    return ccd_planar(target, lengths, begin, lower, upper, iterations, tolerance)


def _distinct_points(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct integer points among (x, y) as (P, 2), and for each input the row of its point.

    A dense table over the points' bounding box when it is small (no sorting), else a sort."""
    x0, y0 = int(x.min()), int(y.min())
    wide, high = int(x.max()) - x0 + 1, int(y.max()) - y0 + 1
    if wide * high <= 4 * len(x) + 1024:
        flat = (x - x0) * high + (y - y0)
        used = np.zeros(wide * high, dtype=bool)
        used[flat] = True
        cells = np.flatnonzero(used)
        row = np.cumsum(used) - 1
        grid = np.stack([cells // high + x0, cells % high + y0], axis=-1)
        return grid, row[flat]
    grid, inverse = np.unique(np.stack([x, y], axis=-1), axis=0, return_inverse=True)
    return grid, inverse.reshape(-1)
