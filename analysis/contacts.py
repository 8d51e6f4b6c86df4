"""Where the feet touch the ground, measured on the sampled foot tips: each stance contact,
how far a stance foot slips, where each foot falls and how far that is from the fall of the
foot in front (contact-point following, the thesis' rule for followers), and the head's
contacts in time order."""

from __future__ import annotations

import math

import numpy as np

from mukade.sim.trajectory import Trajectory


def contacts_of(traj: Trajectory, m: int):
    """Stance samples of model ``m``: sample, segment, side, foothold id, position, and one
    key per contact (a foot standing on one foothold); all flat."""
    n = traj.segments(m)
    stance = traj.foot_stance[m, :, :n]
    f, seg, side = np.nonzero(stance)
    ids = traj.foothold_id[m, :, :n][stance]
    pos = traj.foot_position[m, :, :n][stance]
    span = int(ids.max()) + 1 if len(ids) else 1
    key = (seg * 2 + side).astype(np.int64) * span + ids
    return f, seg, side, ids, pos, key


def stance_slip(traj: Trajectory, m: int, contacts=None) -> float:
    """Largest distance a stance foot moves from where it touched down (metres)."""
    f, seg, side, ids, pos, key = contacts or contacts_of(traj, m)
    if len(f) == 0:
        return 0.0
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    return float(np.max(np.linalg.norm(pos - pos[first][inverse.reshape(-1)], axis=-1)))


def slip_paths(traj: Trajectory, m: int, contacts=None) -> tuple[np.ndarray, np.ndarray]:
    """(C,) the distance each contact's foot slides while it is down (metres): the length of
    its path over the contact's samples (0 for a foot that holds); and (C,) bool, whether the
    contact is a whole stance (not already down at the first sample, nor still down at the
    last: the run cuts those short)."""
    f, seg, side, ids, pos, key = contacts or contacts_of(traj, m)
    if len(f) == 0:
        return np.zeros(0), np.zeros(0, bool)
    order = np.lexsort((f, key))                     # by contact, then in time
    key, pos, f = key[order], pos[order], f[order]
    step = np.linalg.norm(np.diff(pos, axis=0), axis=-1)
    same = key[1:] == key[:-1]
    uniq, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    path = np.zeros(len(uniq))
    np.add.at(path, inverse[1:][same], step[same])
    last = np.append(first[1:], len(key)) - 1           # sorted by contact: runs of samples
    whole = (f[first] > 0) & (f[last] < traj.samples - 1)
    return path, whole


def touchdowns(traj: Trajectory, m: int) -> tuple[np.ndarray, np.ndarray]:
    """(F, N, 2) bool: a foot comes down at this sample (it was up at the one before; a foot
    already down at the first sample is no touch-down), and the feet's positions."""
    n = traj.segments(m)
    stance = traj.foot_stance[m, :, :n]
    down = stance.copy()
    down[1:] &= ~stance[:-1]
    down[0] = False
    return down, traj.foot_position[m, :, :n]


def footfalls(traj: Trajectory, m: int) -> np.ndarray:
    """(N, 2, K, 2) where each foot came down (x, y), in time order, NaN after its last."""
    down, pos = touchdowns(traj, m)
    n = down.shape[1]
    seg, side, f = np.nonzero(np.transpose(down, (1, 2, 0)))       # foot by foot, in time
    foot = seg * 2 + side
    counts = np.bincount(foot, minlength=2 * n)
    k = max(int(counts.max()) if len(counts) else 0, 1)
    rank = np.arange(len(foot)) - np.repeat(np.cumsum(counts) - counts, counts)
    out = np.full((2 * n, k, 2), np.nan)
    out[foot, rank] = pos[f, seg, side, :2]
    return out.reshape(n, 2, k, 2)


#: the most footfall pairs whose distances are held at once (:func:`_nearest`)
PAIRS_AT_ONCE = 1 << 20


def _nearest(mine: np.ndarray, front: np.ndarray) -> np.ndarray:
    """(..., K) the distance from each point of ``mine`` (..., K, 2) to the nearest point of
    ``front`` (..., K, 2) of the same leading indices, NaN points left out (inf where
    there is none). Every pair is compared, a block of points at a time, so that memory
    stays linear in K (the pairs' count is in the job's work estimate)."""
    lead, k = mine.shape[:-2], mine.shape[-2]
    out = np.full(lead + (k,), np.inf)
    block = max(1, PAIRS_AT_ONCE // max(k, 1))
    for index in np.ndindex(*lead):
        there = front[index]
        there = there[~np.isnan(there).any(axis=-1)]
        if not len(there):
            continue
        here, tx, ty = mine[index], there[:, 0], there[:, 1]
        for a in range(0, k, block):
            dx = here[a:a + block, 0, None] - tx
            dy = here[a:a + block, 1, None] - ty
            # the least squared distance, then its root: the norm's own numbers, since the
            # root is monotonic and exactly rounded
            least = np.min(dx * dx + dy * dy, axis=-1)
            least[np.isnan(here[a:a + block]).any(axis=-1)] = np.inf
            out[index + (slice(a, a + block),)] = np.sqrt(least)
    return out


def footfall_errors(traj: Trajectory, m: int, falls: np.ndarray | None = None) -> np.ndarray:
    """How far each follower's footfall lands from the nearest footfall of the same side of
    the segment in front (metres), one value per footfall that the run shows: a contact's
    first sample in stance. Contacts already down at the first sample are not footfalls, and
    footfalls behind the first footfall of the segment in front are left out (the foothold they
    would follow was chosen before the run began)."""
    falls = footfalls(traj, m) if falls is None else falls
    if falls.shape[0] < 2:
        return np.zeros(0)
    mine, front = falls[1:], falls[:-1]                              # (N-1, 2, K, 2)
    nearest = _nearest(mine, front)                                  # (N-1, 2, K)
    first_y = np.min(np.where(np.isnan(front[..., 1]), np.inf, front[..., 1]), axis=-1)
    ys = falls[..., 1][~np.isnan(falls[..., 1])]
    moving = len(ys) > 1 and np.ptp(ys) > 1e-9        # the model's feet come down ahead
    keep = ~np.isnan(mine[..., 1]) & np.isfinite(nearest)
    if moving:
        with np.errstate(invalid="ignore"):
            keep &= mine[..., 1] >= first_y[..., None] - 1e-9
    return nearest[keep]


def foothold_error(traj: Trajectory, m: int, contacts=None) -> float:
    """Largest distance between a follower's stance foot and the foot of the segment in front
    on the same foothold, over the footholds both are seen standing on (metres); NaN when no
    foothold is shared (a model that stands still, or a run too short to tell)."""
    f, seg, side, ids, pos, _ = contacts or contacts_of(traj, m)
    if len(f) == 0:
        return math.nan
    span = ids.max() + 1
    key = (seg * 2 + side).astype(np.int64) * span + ids
    uniq, inverse = np.unique(key, return_inverse=True)
    inverse = inverse.reshape(-1)
    mean = np.zeros((len(uniq), 3))
    np.add.at(mean, inverse, pos)
    mean /= np.bincount(inverse, minlength=len(uniq))[:, None]
    # the same foothold under the segment in front: key shifted by one segment
    front = key - 2 * span
    where = np.searchsorted(uniq, front)
    where = np.minimum(where, len(uniq) - 1)
    found = (seg > 0) & (uniq[where] == front)
    if not found.any():
        return math.nan
    return float(np.max(np.linalg.norm(pos[found] - mean[where[found]], axis=-1)))


def head_contacts(traj: Trajectory, m: int) -> list[tuple[int, int, np.ndarray]]:
    """The head's contacts in time order: (first sample, side, foothold (x, y))."""
    out = []
    for side in (0, 1):
        down = traj.foot_stance[m, :, 0, side]
        starts = np.flatnonzero(np.diff(np.concatenate([[0], down.astype(np.int8)])) == 1)
        ids = traj.foothold_id[m, starts, 0, side]
        for f, k in zip(starts, ids, strict=True):
            hold = traj.footholds[m, k, :2]
            out.append((int(f), side, np.asarray(hold)))
    return sorted(out, key=lambda c: c[0])
