"""The simulator's output: numpy arrays of every model, sample, segment and leg.

Shapes use M models, F samples, N segments (the largest model's; smaller models are padded with
NaN, False, or -1), 2 sides (0 left, 1 right), and K footholds. World frame: z up, travel along
+y, lanes along x; metres and radians.
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

#: the version of the file's layout (``schema_version`` in ``trajectory.npz``): raised when an
#: array is renamed, removed or changes meaning; docs/trajectory.md describes this version
SCHEMA_VERSION = 1

#: per-model dimensions stored beside the arrays (each an (M,) array of that name)
DIMENSION_KEYS = ("segments", "segment_spacing", "segment_length", "segment_width", "hip_offset",
                  "leg_reach", "body_height", "coxa_length", "femur_length", "tibia_length")


@dataclass
class Trajectory:
    """time : (F,) seconds, sample ``f`` at ``f / fps``.
    labels : (M,) str; walk, undulation : (M,) the thesis' weights; cycle_speed : (M,) C;
    lane_x : (M,) lane centre.
    body_position : (M, F, N, 3) segment centres; body_forward : (M, F, N, 3) unit direction.
    phase : (M, F, N) each segment's phase angle, its P is sin(phase) (IK: the head's, which
    each segment re-lives; FK: the segment's own, theta - i * lag).
    foot_position : (M, F, N, 2, 3) foot tips reached by the legs.
    foot_stance : (M, F, N, 2) bool, foot on the ground.
    foothold_id : (M, F, N, 2) index into ``footholds`` of the stance foot's foothold, -1 in swing.
    footholds : (M, K, 3) every foothold some segment stands on in the run (IK: those the head
    chose; FK: each contact's own).
    joint_angles : (M, F, N, 2, 3) L0, L1, L2 (conventions in docs/trajectory.md).
    ik_residual : (M, F, N, 2) distance from foot tip to its IK target (NaN for FK legs).
    dims : per-model dimensions, {name: (M,)} for ``DIMENSION_KEYS``.
    """

    time: np.ndarray
    fps: float
    labels: np.ndarray
    walk: np.ndarray
    undulation: np.ndarray
    cycle_speed: np.ndarray
    lane_x: np.ndarray
    body_position: np.ndarray
    body_forward: np.ndarray
    phase: np.ndarray
    foot_position: np.ndarray
    foot_stance: np.ndarray
    foothold_id: np.ndarray
    footholds: np.ndarray
    joint_angles: np.ndarray
    ik_residual: np.ndarray
    dims: dict

    @property
    def models(self) -> int:
        return len(self.labels)

    @property
    def samples(self) -> int:
        return len(self.time)

    @property
    def segment_spacing(self) -> np.ndarray:
        return self.dims["segment_spacing"]

    @property
    def leg_reach(self) -> np.ndarray:
        return self.dims["leg_reach"]

    def segments(self, m: int) -> int:
        return int(self.dims["segments"][m])

    def to_arrays(self) -> dict[str, np.ndarray]:
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "dims":
                out.update({k: np.asarray(v) for k, v in value.items()})
            else:
                out[f.name] = np.asarray(value)
        return out

    def to_bytes(self) -> bytes:
        """The ``trajectory.npz`` file: the arrays and ``schema_version``."""
        buf = io.BytesIO()
        np.savez(buf, schema_version=np.int32(SCHEMA_VERSION), **self.to_arrays())
        return buf.getvalue()

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Read a ``trajectory.npz``; a ValueError (which does not repeat the path) if it is not
        one, lacks an array, or is of a newer schema than this mukade reads (a file without
        ``schema_version`` is of version 1). Arrays this version does not know are ignored."""
        expected = "expected a trajectory.npz (mukade simulate or run writes one)"
        try:
            data = np.load(path, allow_pickle=False)
        except ValueError:           # numpy's words for bytes that are neither .npz nor .npy
            raise ValueError(f"not a numpy .npz archive; {expected}") from None
        except (zipfile.BadZipFile, EOFError) as exc:
            raise ValueError(f"a damaged .npz archive ({exc}); {expected}") from None
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ValueError(f"a single numpy array, not an .npz archive; {expected}")
        arrays = {}
        with data:
            for name in data.files:
                try:
                    arrays[name] = data[name]
                except ValueError as exc:
                    if "pickle" not in str(exc):          # numpy's words for object arrays
                        raise ValueError(f"a damaged .npz archive (array {name}: {exc}); "
                                         f"{expected}") from None
                    raise ValueError(f"array {name} holds Python objects; {expected}") from None
                except (zipfile.BadZipFile, EOFError, OSError) as exc:
                    raise ValueError(f"a damaged .npz archive (array {name}: {exc}); "
                                     f"{expected}") from None
        version = int(arrays.pop("schema_version", 1))
        if version > SCHEMA_VERSION:
            raise ValueError(f"trajectory schema version {version}; this mukade reads "
                             f"versions up to {SCHEMA_VERSION} (upgrade mukade)")
        names = [f.name for f in fields(cls) if f.name != "dims"] + list(DIMENSION_KEYS)
        missing = [name for name in names if name not in arrays]
        if missing:
            raise ValueError(f"no array {', '.join(missing)}; expected every array of "
                             "docs/trajectory.md (a damaged or foreign file)")
        dims = {k: arrays[k] for k in DIMENSION_KEYS}
        values = {name: arrays[name] for name in names if name not in DIMENSION_KEYS}
        values["fps"] = float(values["fps"])
        return cls(dims=dims, **values)
