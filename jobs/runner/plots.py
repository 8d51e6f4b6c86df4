"""The plots of a run, written: ``plots/NAME.png`` and ``.svg`` of the run's figure set
(:mod:`mukade.report.figures`), by ``simulate`` and ``run``, and again by ``mukade plot
RUN_DIR`` from a run's ``trajectory.npz`` and the colours and title of its manifest.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from mukade.errors import MukadeError, bad_input, cannot_read
from mukade.jobs.engine.outputs import OutputDir
from mukade.jobs.engine.records import Records, read_state
from mukade.jobs.format.schema import uncarried
from mukade.jobs.format.spec import COLOUR
from mukade.names import MANIFEST, TRAJECTORY
from mukade.report import plots
from mukade.report.figures import FOLDER, figures, hex_colours
from mukade.sim import trajectory
from mukade.sim.trajectory import Trajectory


def write_plots(out: OutputDir, traj: Trajectory, colours: list[str], title: str = "",
                halt=None) -> dict:
    """Draw every plot and write ``plots/NAME.png`` and ``.svg``; returns {name: Figure}.
    halt : a threading.Event; once set, no further plot is drawn (the run is stopping)."""
    made = figures(traj, colours, title)
    contents = {}
    for name, fig in made.items():
        if halt is not None and halt.is_set():
            return made
        for fmt, data in plots.encode(fig).items():
            path = f"{FOLDER}/{name}.{fmt}"
            contents[path] = out.write_bytes(path, data, record=False)
    out.record_group(f"{FOLDER}/", "plots of the run: " + ", ".join(made) + " (PNG and SVG)",
                     contents)
    return made


def _manifest_job(manifest: Path) -> dict | None:
    """A run's manifest, if it is one (a JSON object with its ``job``); None if there is none,
    and a warning if it is damaged (the plots are drawn all the same)."""
    if not manifest.is_file() or manifest.is_symlink():
        return None
    try:
        data = json.loads(read_state(manifest, 64 << 20) or b"null")
    except (OSError, ValueError):
        data = None
    if not isinstance(data, dict) or not isinstance(data.get("job"), dict):
        print(f"warning: {manifest} is damaged; the plots are drawn in the default colours and "
              "it is left as it is", file=sys.stderr)
        return None
    return data


def _manifest_style(data: dict | None, models: int) -> tuple[list, str]:
    """The colours and title a run's manifest (:func:`_manifest_job`) gives its plots, each
    field checked (what is not a colour or a title is left out)."""
    if data is None:
        return [], ""
    job = data["job"]
    entries = job.get("models") if isinstance(job.get("models"), list) else []
    colours = [m.get("colour") if isinstance(m, dict) and isinstance(m.get("colour"), str)
               and re.fullmatch(COLOUR, m.get("colour")) else None
               for m in entries[:models]]
    title = (job.get("job") or {}).get("title") if isinstance(job.get("job"), dict) else None
    if not isinstance(title, str) or len(title) > 200 or uncarried(title) is not None:
        title = ""
    return colours, title


def _update_manifest(out: OutputDir, data: dict | None) -> None:
    """A run's manifest (:func:`_manifest_job`) lists the plots as they are now (their
    hashes), if it has one."""
    if data is None or not isinstance(data.get("outputs"), list):
        return
    data["outputs"] = [w for w in data["outputs"] if isinstance(w, dict)
                       and isinstance(w.get("path"), str)]
    fresh = {w["path"]: w for w in out.written}
    data["outputs"] = sorted([fresh.get(w.get("path"), w) for w in data.get("outputs", [])]
                             + [w for p, w in fresh.items()
                                if p not in {x.get("path") for x in data.get("outputs", [])}],
                             key=lambda w: w["path"])
    out.write_json(MANIFEST, data)


def read_run_trajectory(run_dir: Path) -> Trajectory:
    """A run's ``trajectory.npz``, checked field by field; one that the run's own records
    prove mukade wrote is read whatever its size (a run with a raised work limit writes
    larger ones), any other is bounded."""
    path = run_dir / TRAJECTORY
    if not path.is_file():
        raise bad_input(f"{run_dir}: no trajectory.npz; expected the folder of a run "
                        "(mukade simulate or run writes one)")
    records = Records(run_dir)
    records.load()
    bound = None if records.provably_ours(TRAJECTORY) else trajectory.MAX_BYTES
    try:
        return Trajectory.load(path, max_bytes=bound)
    except OSError as exc:
        raise cannot_read(path, exc) from None          # the system's words, the path once
    except ValueError as exc:
        raise cannot_read(path, str(exc)) from None


def redraw(run_dir: Path) -> list[str]:
    """``mukade plot RUN_DIR``: the plots of an existing run, drawn again from its
    ``trajectory.npz`` (and the colours and title of its ``manifest.json``, if there is one)."""
    run_dir = Path(run_dir)
    traj = read_run_trajectory(run_dir)
    manifest = _manifest_job(run_dir / MANIFEST)
    overrides, title = _manifest_style(manifest, traj.models)
    out = OutputDir(run_dir)
    out.prepare()
    try:
        out.adopt()                    # a folder of an earlier mukade: its manifest's files
        made = write_plots(out, traj, hex_colours(traj.models, overrides), title)
        _update_manifest(out, manifest)
    finally:
        out.release()
    if not made:
        raise MukadeError(f"{run_dir}: nothing to plot")
    return [f"{FOLDER}/{name}.{fmt}" for name in made for fmt in ("png", "svg")]

