"""`mukade replay RUN_DIR`: each physics model of a run played again in MuJoCo, from the MJCF
the run wrote and the servo targets its trajectory keeps (:mod:`mukade.sim.replay`), and how
far the replay kept to the run."""

from __future__ import annotations

from pathlib import Path

from mukade.analysis.metrics import controller
from mukade.errors import bad_input
from mukade.names import physics_model_path
from mukade.sim.controllers import CONTROLLERS
from mukade.sim.replay import Replay, replay

from .plots import read_run_trajectory


def replay_run(run_dir: Path) -> list[Replay]:
    """The replay of every physics model of the run in ``run_dir``."""
    run_dir = Path(run_dir)
    traj = read_run_trajectory(run_dir)
    models = [m for m in range(traj.models) if CONTROLLERS[controller(traj, m)].has_mass]
    if not models:
        raise bad_input(f"{run_dir}: no model with physics legs; expected a run of a job with "
                        'gait.legs = "physics"')
    if traj.body_target is None:
        raise bad_input(f"{run_dir}: a run of an earlier mukade, whose trajectory keeps no "
                        "body_target; expected a run of this one (run the job again)")
    out = []
    for m in models:
        path = run_dir / physics_model_path(m, str(traj.labels[m]))
        if not path.is_file():
            raise bad_input(f"{path}: missing; expected the MJCF the run wrote for model "
                            f"{traj.labels[m]!r}")
        out.append(replay(path.read_text(), traj, m))
    return out
