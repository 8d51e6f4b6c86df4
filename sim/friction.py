"""How the feet's friction settles where a body goes: each stance foot wishes for a velocity
(the one that keeps it where it is), and the body takes the one their friction settles on.

- ``dry`` (Coulomb) friction: the velocity that needs the least total sliding, the geometric
  median of the wishes, regularised below a smoothing speed so that it is unique and smooth
  (:func:`dry_median`, :func:`dry_median_path` along a sequence);
- ``viscous`` friction: the least-squares velocity, their mean;
- with torque balance, the body's yaw rate as well as its velocity (:func:`torque_balance`).

Numerical kernels only: Newton steps with a Weiszfeld fall-back, vectorised over sets.
"""

from __future__ import annotations

import numpy as np

#: most Newton steps of the torque balance (each until its step is below 1e-10)
BALANCE_ITERATIONS = 40
#: most Newton steps of the dry-friction median (a set stops once a step is below its
#: tolerance, 1e-6; three or four are the rule)
MEDIAN_ITERATIONS = 30
#: evaluations a Newton step may take: the full step, three halvings, a Weiszfeld step
TRIALS_PER_STEP = 5


def torque_balance(wx: np.ndarray, wy: np.ndarray, fx: np.ndarray, fy: np.ndarray,
                   smoothing, viscous: bool, tolerance: float = 1e-10,
                   iterations: int = BALANCE_ITERATIONS,
                   weights: np.ndarray | None = None) -> np.ndarray:
    """(G, 3) the body's velocity (x, y) and yaw rate, per radian of phase, that the stance
    feet's friction settles on, for G sets of n feet: ``wx``, ``wy`` (n, G) the velocity each
    foot asks for (the one that keeps it still), ``fx``, ``fy`` (n, G) where the foot is,
    relative to the point whose velocity is solved for.

    Turning the body at yaw rate ``w`` moves a foot at ``r`` by ``w (-r_y, r_x)``, so foot i
    slips at ``e_i = v + w J r_i - wish_i``. ``viscous``: the least-squares ``(v, w)``;
    otherwise (dry, Coulomb) the one with the least total sliding, ``sum sqrt(|e_i|^2 + s^2)``
    (``smoothing`` s, one number or one per set), by Newton's method from the least-squares
    answer, each step halved (up to 8 times) until it lowers the sum, until a step is below
    ``tolerance`` times the largest wish (or 1). A vanishing regularisation
    of the yaw rate keeps a single foot (one segment) well posed: it does not turn the body.
    ``weights`` (n, G): each foot's share (1 down, 0 in the air; None: every foot counts)."""
    n = wx.shape[0]

    def S(a):                                  # a sum over the feet that count
        return a.sum(0) if weights is None else (a * weights).sum(0)
    jx, jy = -fy, fx                                       # J r: where turning moves each foot
    ridge = 1e-12 * max(1.0, float(np.max(fx * fx + fy * fy, initial=0.0))) * n

    def solve(hvv, hvw, hww, hvv_xy, g):
        h = np.empty(g.shape[:-1] + (3, 3))
        h[..., 0, 0], h[..., 1, 1] = hvv[0], hvv[1]
        h[..., 0, 1] = h[..., 1, 0] = hvv_xy
        h[..., 0, 2] = h[..., 2, 0] = hvw[0]
        h[..., 1, 2] = h[..., 2, 1] = hvw[1]
        h[..., 2, 2] = hww + ridge
        return np.linalg.solve(h, g[..., None])[..., 0]

    # least squares: sum A_i^T A_i x = sum A_i^T wish_i, A_i = [I | J r_i]
    g = np.stack([S(wx), S(wy), S(jx * wx + jy * wy)], axis=-1)
    count = np.full(wx.shape[1], float(n)) if weights is None else S(np.ones_like(wx))
    x = solve((count,) * 2, (S(jx), S(jy)),
              S(jx * jx + jy * jy), np.zeros(wx.shape[1]), g)
    if viscous:
        return x
    e2 = np.asarray(smoothing, dtype=np.float64) ** 2
    tolerance = tolerance * max(1.0, float(np.abs(wx).max(initial=0.0)),
                                float(np.abs(wy).max(initial=0.0)))

    def total(v):
        ex = v[:, 0] + v[:, 2] * jx - wx
        ey = v[:, 1] + v[:, 2] * jy - wy
        return ex, ey, np.sqrt(ex * ex + ey * ey + e2)

    for _ in range(iterations):
        ex, ey, r = total(x)
        f = S(r)
        inv = 1.0 / r
        ux, uy = ex * inv, ey * inv
        g = np.stack([S(ux), S(uy), S(jx * ux + jy * uy)], axis=-1)
        kxx, kxy, kyy = (1.0 - ux * ux) * inv, -ux * uy * inv, (1.0 - uy * uy) * inv
        kjx, kjy = kxx * jx + kxy * jy, kxy * jx + kyy * jy
        step = solve((S(kxx), S(kyy)), (S(kjx), S(kjy)),
                     S(jx * kjx + jy * kjy), S(kxy), g)
        scale = np.ones(len(f))
        trial = x - step
        for _ in range(8):                     # halve the step where it does not lower the sum
            worse = S(total(trial)[2]) > f
            if not worse.any():
                break
            scale = np.where(worse, 0.5 * scale, scale)
            trial = x - scale[:, None] * step
        worse = S(total(trial)[2]) > f
        x = np.where(worse[:, None], x, trial)
        if float(np.abs(scale[:, None] * step).max(initial=0.0)) <= tolerance:
            break
    return x


def dry_median(points: np.ndarray, smoothing, tolerance: float = 1e-6,
               iterations: int = MEDIAN_ITERATIONS, start: np.ndarray | None = None
               ) -> np.ndarray:
    """(G, 2) the point minimising sum_i sqrt(|y - p_i|^2 + smoothing^2) for each of G sets of
    ``points`` (G, n, 2); ``smoothing`` is one number or one per set (G,). The sum is smooth
    and strictly convex, so its minimum is unique: Newton's method from the coordinate-wise
    median (or from ``start``, (G, 2)), a step halved (up to three times) where it does not
    lower the sum, and where even that fails a Weiszfeld step; each set until a Newton step is
    below ``tolerance`` (Newton converges quadratically, so the point is then within about
    ``tolerance**2`` of the minimum); a set gets ``iterations`` Newton steps' worth of trials
    (``TRIALS_PER_STEP`` each)."""
    px = np.ascontiguousarray(np.asarray(points, dtype=np.float64)[..., 0].T)
    py = np.ascontiguousarray(np.asarray(points, dtype=np.float64)[..., 1].T)
    x, y = (np.median(px, axis=0), np.median(py, axis=0)) if start is None else \
        (start[:, 0].astype(np.float64), start[:, 1].astype(np.float64))
    smooth2 = np.broadcast_to(np.asarray(smoothing, dtype=np.float64) ** 2, x.shape)
    return np.stack(_median_xy(px, py, smooth2, x, y, tolerance, iterations), axis=-1)


def _median_xy(px: np.ndarray, py: np.ndarray, smooth2: np.ndarray, x: np.ndarray,
               y: np.ndarray, tolerance: float, iterations: int,
               pw: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`dry_median` on the points' coordinates ``px``, ``py`` (n, G: the points of a
    set down a column) from ``x``, ``y`` (G,), ``smooth2`` the squared smoothing (G,); returns
    the minimum's x and y (G,).

    Each evaluation gives the sum, its gradient and its Hessian at once, at a trial point: a
    trial that lowers the sum is taken and the next Newton step planned from it; one that does
    not is retried at half the step (three times), then from a Weiszfeld step, and a set whose
    Weiszfeld step fails too stays where it is. Finished sets drop out of the arrays now and
    then (compacting costs a copy, so not after every evaluation). ``pw`` (n, G): each
    point's weight (None: one each)."""
    x, y = x.copy(), y.copy()
    rows = np.arange(len(x))                   # the working sets' indices into x, y
    qx, qy, e2, qw = px, py, np.array(smooth2, dtype=np.float64), pw
    tx, ty = x.copy(), y.copy()                # trial points
    bx, by = x.copy(), y.copy()                # the best point so far and its sum
    bf = np.full(len(x), np.inf)
    sx, sy = np.zeros(len(x)), np.zeros(len(x))
    scale = np.ones(len(x))                    # of the step tried; 0 for a Weiszfeld trial
    live = np.ones(len(x), bool)
    for _ in range(iterations * TRIALS_PER_STEP):
        dx, dy = tx - qx, ty - qy
        r = np.sqrt(dx * dx + dy * dy + e2)
        f = r.sum(axis=0) if qw is None else (r * qw).sum(axis=0)
        better = (f < bf) & live
        if better.any():
            inv = 1.0 / r
            ux, uy = dx * inv, dy * inv
            if qw is None:
                gx, gy = ux.sum(axis=0), uy.sum(axis=0)
                total_inv = inv.sum(axis=0)
            else:                              # each point's terms times its weight
                gx, gy = (ux * qw).sum(axis=0), (uy * qw).sum(axis=0)
                inv = inv * qw
                total_inv = inv.sum(axis=0)
            # the Hessian: sum of (I - u u^T) / r, u the unit vector from each point
            uxi = ux * inv
            hxx = total_inv - np.einsum("ij,ij->j", uxi, ux)
            hxy = -np.einsum("ij,ij->j", uxi, uy)
            hyy = total_inv - np.einsum("ij,ij->j", uy * inv, uy)
            det = hxx * hyy - hxy * hxy
            nx, ny = (hyy * gx - hxy * gy) / det, (hxx * gy - hxy * gx) / det
            bx, by, bf = np.where(better, tx, bx), np.where(better, ty, by), np.where(better, f, bf)
            sx, sy = np.where(better, nx, sx), np.where(better, ny, sy)
            scale = np.where(better, 1.0, scale)
            small = better & (np.hypot(nx, ny) <= tolerance)
            # converged: take the last step as it is
            x[rows[small]], y[rows[small]] = bx[small] - nx[small], by[small] - ny[small]
            live &= ~small
        worse = live & ~better
        failed = worse & (scale == 0.0)        # even the Weiszfeld step: stay at the best
        x[rows[failed]], y[rows[failed]] = bx[failed], by[failed]
        live &= ~failed
        worse &= ~failed
        scale = np.where(worse, 0.5 * scale, scale)
        weiszfeld = np.flatnonzero(worse & (scale < 0.1))
        scale[weiszfeld] = 0.0
        tx = np.where(live, bx - scale * sx, tx)
        ty = np.where(live, by - scale * sy, ty)
        if len(weiszfeld):                     # Newton failed: a Weiszfeld step from the best
            wqx, wqy = qx[:, weiszfeld], qy[:, weiszfeld]
            w = 1.0 / np.sqrt((bx[weiszfeld] - wqx) ** 2 + (by[weiszfeld] - wqy) ** 2
                              + e2[weiszfeld])
            if qw is not None:
                w = w * qw[:, weiszfeld]
            tx[weiszfeld] = (w * wqx).sum(axis=0) / w.sum(axis=0)
            ty[weiszfeld] = (w * wqy).sum(axis=0) / w.sum(axis=0)
        n_live = int(np.count_nonzero(live))
        if not n_live:
            return x, y
        if n_live < 0.75 * len(live):          # compact the working arrays
            keep = np.flatnonzero(live)
            rows, qx, qy, e2 = rows[keep], qx[:, keep], qy[:, keep], e2[keep]
            qw = None if qw is None else qw[:, keep]
            tx, ty, bx, by, bf = tx[keep], ty[keep], bx[keep], by[keep], bf[keep]
            sx, sy, scale, live = sx[keep], sy[keep], scale[keep], live[keep]
    x[rows[live]], y[rows[live]] = bx[live], by[live]     # out of evaluations: the best so far
    return x, y


def dry_median_path(wx: np.ndarray, wy: np.ndarray, smoothing: np.ndarray, levels: int = 2,
                    weights: np.ndarray | None = None) -> np.ndarray:
    """(S, G, 2) :func:`dry_median` along S sequences of G point sets each, the points' x and
    y ``wx``, ``wy`` (S, n, G), sets that change smoothly from one to the next, ``smoothing``
    (S,): every ``2**levels``-th set from the coordinate-wise median, then the sets between,
    each level from the mean of its two solved neighbours, which needs a Newton step or two.
    The answer is the same (to the tolerance); it is only cheaper. ``weights`` (S, n, G):
    each point's weight (None: one each; a weighted set starts from its weighted mean)."""
    S, n, G = wx.shape
    out = np.empty((S, G, 2))
    stride = 2 ** levels
    first = np.unique(np.concatenate([np.arange(0, G, stride), [G - 1]]))

    def solve(columns, start_x, start_y):
        qx = wx[:, :, columns].transpose(1, 0, 2).reshape(n, -1)
        qy = wy[:, :, columns].transpose(1, 0, 2).reshape(n, -1)
        qw = None if weights is None else \
            weights[:, :, columns].transpose(1, 0, 2).reshape(n, -1)
        if start_x is None and qw is None:
            start_x, start_y = np.median(qx, axis=0), np.median(qy, axis=0)
        elif start_x is None:
            start_x, start_y = ((qx * qw).sum(axis=0) / qw.sum(axis=0),
                                (qy * qw).sum(axis=0) / qw.sum(axis=0))
        e2 = np.repeat(np.asarray(smoothing, dtype=np.float64) ** 2, len(columns))
        x, y = _median_xy(qx, qy, e2, start_x.reshape(-1), start_y.reshape(-1), 1e-6,
                          MEDIAN_ITERATIONS, qw)
        out[:, columns, 0], out[:, columns, 1] = x.reshape(S, -1), y.reshape(S, -1)

    solve(first, None, None)
    while stride > 1:
        half = stride // 2
        mid = np.arange(half, G - 1, stride)
        mid = mid[(mid % stride) != 0]
        if len(mid):
            right = np.minimum(mid + half, G - 1)
            guess = 0.5 * (out[:, mid - half] + out[:, right])
            solve(mid, guess[..., 0], guess[..., 1])
        stride = half
    return out
