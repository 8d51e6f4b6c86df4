"""The figure set of the paper: the thesis' figures of the gait and the method (2.2, 2.3,
2.4, 3.3 and 3.4), drawn from one model's trajectory, and the index of the paper's folder.

References
----------
.. [1] The 2018 thesis on centipede walking with body undulation that mukade reproduces
   (``../shared/seed/000_4acccad3a642138c.txt``): figures 2.2 to 3.4, chapters 2 and 3.
"""

from __future__ import annotations

import numpy as np

from mukade.analysis.conclusion import TIE_RELATIVE, Conclusion
from mukade.analysis.contacts import head_contacts
from mukade.sim.controllers import CONTROLLERS

from . import plots
from .tables import fastest_text, markdown_table, markdown_text

#: the figures of the gait and the method, drawn from the trajectory (:func:`method_figures`)
METHOD_FIGURES = ("2.2", "2.3", "2.4", "3.3", "3.4")
#: the first line of the paper folder's index
INDEX_TITLE = "# The thesis' figures and tables, reproduced by mukade"


def method_figures(traj, m: int, colour: str, label: str, warn):
    """(number, figure, what it shows) of the thesis' figures 2.2, 2.3, 2.4, 3.3 and 3.4, drawn
    from model ``m`` of a trajectory; ``warn`` (a function of a message) hears of a figure
    that the run cannot show."""
    period = 2.0 / float(traj.cycle_speed[m])
    until = min(float(traj.time[-1]), 3 * period)
    time = traj.time
    height = traj.foot_position[m, :, 0, :, 2].T[None, None]              # (1, 1, 2, F)
    right = np.repeat(height[:, :, 1:], 2, axis=2)
    yield ("2.2", plots.foot_height_plot(
        time, right, ["head"], [label], "the legs of a pair in phase, as a millipede walks "
        "(a schematic: mukade's centipede legs, the left drawn with the right's timing)",
        until=until), "the walking cycle of a millipede, whose left and right legs move in "
        "phase: a schematic drawn from mukade's foot-height profile (mukade simulates "
        "centipedes)")
    yield ("2.3", plots.foot_height_plot(
        time, height, ["head"], [label], "the legs of a pair half a cycle apart, as a "
        "centipede walks", until=until),
        f"the walking cycle of a centipede: foot height of the left and right legs of the "
        f"head of verification 1's model {label}")
    mid = float(traj.time[-1]) / 2.0
    picks = [int(np.argmin(np.abs(traj.time - mid)))]
    yield ("2.4", plots.bodies_plot(
        traj.body_position[m, picks, :, :2], traj.body_forward[m, picks, :, :2],
        traj.foot_position[m, picks, :, :, :2], traj.foot_stance[m, picks],
        [float(traj.time[f]) for f in picks], colour,
        f"model {label}: segments and feet at t = {traj.time[picks[0]]:g} s", downward=True),
        f"the positions and directions of the segments while walking (model {label}), seen "
        "from above with the travel downward as in the thesis; where feet overlap (each "
        "follower on the foothold of the segment in front) they are down")
    P = np.sin(traj.phase[m, :, 0])[None, None]
    yield ("3.3", plots.phase_plot(time, P, traj.foot_stance[m, :, 0, 1][None], ["head"],
                                   [label], [colour], "the phase value P over time",
                                   until=until),
           "the phase value P over time; the right leg is down (shaded) while P falls")
    contacts = head_contacts(traj, m)
    f_mid = int(np.argmin(np.abs(traj.time - mid)))
    current = max((k for k, c in enumerate(contacts) if c[0] <= f_mid), default=0)
    if not 0 < current < len(contacts) - 1:
        warn(
            f"figure 3.4 is left out: it shows the head's footholds before, at and after "
            f"t = {mid:g} s, and the run has {len(contacts)} footholds of the head, "
            f"{'none' if not contacts else 'not one on each side'} of that time (a longer "
            "run, or more frames a second, has them)")
        return
    j = np.array([contacts[current - 1][2], contacts[current][2], contacts[current + 1][2]])
    along = j[2] - j[0]
    normal = np.array([-along[1], along[0]])
    near = np.abs(traj.time - mid) <= period
    path = np.where(near[:, None], traj.body_position[m, :, 0, :2], np.nan)
    window = [c for c in contacts if near[c[0]]]
    holds = np.array([[*c[2], c[1]] for c in window]).reshape(-1, 3)
    n = traj.body_position.shape[2]
    yield ("3.4", plots.footholds_plot(
        path[None], [holds], j[None], np.array([[j[1], j[1] + normal]]),
        np.zeros((1, 0, n, 2)), np.zeros((1, 0, n, 2)), [label], [colour],
        "footholds of the head seen from above"),
        "the footholds over time seen from above: the current foothold j_t, the previous j_t-1 "
        "and the next j_t+1, mirror images across the axis X")


def index_markdown(index: list[dict]) -> str:
    """The paper folder's ``README.md``: each file (``index`` entries: file, also, reproduces)
    and what it reproduces."""
    lines = [INDEX_TITLE, "",
             "`mukade paper` wrote this folder; `runs/` holds the runs it comes from.", ""]
    lines += markdown_table(["file", "reproduces"], (
        [f"`{e['file']}`" + (f" (and `{e['also']}`)" if e.get("also") else ""), e["reproduces"]]
        for e in index))
    return "\n".join(lines) + "\n"


def paper_table(number: str, title: str, duration: float, labels: list[str],
                mixes: list[tuple[float, float]], thesis: dict[str, float], said: str,
                found: dict[str, dict], links: dict[str, str]) -> str:
    """Table ``number`` (4.1 to 4.3): each model's mix and distance in the thesis, with IK
    and with FK legs; each controller's conclusion (a tie called a tie); and how far each
    holds (``found``: by legs, robustness.json's content; ``links``: by legs, where the
    whole robustness table is)."""
    rows = [["walk", *(f"{w:g}" for w, _ in mixes)],
            ["undulation", *(f"{u:g}" for _, u in mixes)]]
    if thesis:
        rows.append(["thesis (m)", *(number_text(thesis.get(x)) for x in labels)])
    for legs, data in found.items():
        at = dict(zip(data["baseline"]["order"], data["baseline"]["distances_m"]))
        rows.append([f"{CONTROLLERS[legs].words} (m)", *(f"{at[x]:.3f}" for x in labels)])
    lines = [f"# Table {number}", "", f"**{markdown_text(title)}** (after {duration:g} s)", "",
             *markdown_table(["model", *(markdown_text(x) for x in labels)], rows), "",
             f"- The thesis: {said}."]
    for legs, data in found.items():
        lines.append(f"- {CONTROLLERS[legs].words}: "
                     f"{fastest_text(conclusion_of(data['baseline']))}.")
    lines += ["", "**How far each conclusion holds** (`mukade robustness`: each setting "
              "changed on its own, every model alike; the values over which the fastest "
              "model stays the fastest):", ""]
    paths = list(dict.fromkeys(s["setting"] for data in found.values()
                               for s in data["settings"]))
    table = []
    for path in paths:
        cells = [f"`{path}`"]
        for data in found.values():
            s = next((s for s in data["settings"] if s["setting"] == path), None)
            cells.append(holds_text(s))
        table.append(cells)
    heads = [f"{legs.upper()}: {markdown_text(d['baseline']['order'][0])} stays the fastest for"
             + (" (a tie as the job is)" if d["baseline"]["tied"] else "")
             for legs, d in found.items()]
    lines += markdown_table(["setting", *heads], table)
    lines += ["", "Numerical settings alone move the winner's margin by at most "
              + ", ".join(f"{data['numerical_shift_m']:.3g} m ({legs.upper()})"
                          for legs, data in found.items())
              + ". Whole tables: " + ", ".join(f"[{legs.upper()}]({link})"
                                                 for legs, link in links.items()) + "."]
    return "\n".join(lines) + "\n"


def number_text(value) -> str:
    return "" if value is None else f"{value:.3f}"


def conclusion_of(base: dict) -> Conclusion:
    """robustness.json's baseline as the :class:`Conclusion` it was written from."""
    return Conclusion(order=tuple(base["order"]), distances=tuple(base["distances_m"]),
                      lead_m=base["lead_m"], tolerance_m=base["tolerance_m"],
                      tied=tuple(base["tied"]),
                      relative=base.get("tolerance_relative", TIE_RELATIVE))


def holds_text(s: dict | None) -> str:
    """A setting's range of robustness.json in words ('' where it was not varied)."""
    if s is None:
        return "(not varied)"
    factor = s["scale"] == "factor"

    def v(x):
        return x if isinstance(x, str) else (f"x{x:.4g}" if factor else f"{x:.4g}")
    if s["kind"] == "choice":
        return "yes" if not s["flips"] else "no: " + ", ".join(v(x) for x in s["flips"])
    found = s["winner_holds"]
    numbers = [x for x in (*s["values"], s["base"]) if isinstance(x, (int, float))]
    if found is None:
        return "nowhere"
    if found[0] <= min(numbers) and found[1] >= max(numbers):
        return f"all tested ({v(min(numbers))} to {v(max(numbers))})"
    span = v(found[0]) if found[0] == found[1] else f"{v(found[0])} to {v(found[1])}"
    return f"{span} (tested {v(min(numbers))} to {v(max(numbers))})"
