"""Numbers and tables for people: one number formatter, one table writer for markdown and
one for CSV, and the tables of a run (``distances.csv``, ``distances.md``, the terminal's
summary). Text of a job (a title, a label) is escaped so that markdown shows it literally."""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Iterable, Sequence

from mukade.analysis.conclusion import Conclusion
from mukade.analysis.metrics import RunMetrics, controller_pairs
from mukade.sim.controllers import CONTROLLERS
from mukade.sim.model import GaitSettings

#: the thesis' own leg controller (the default): a table names the legs where a run has others
THESIS_LEGS = GaitSettings().legs


def number(value, spec: str = ".3f", missing: str = "") -> str:
    """``value`` formatted with ``spec``; ``missing`` for None and NaN (a metric that a run
    has no value of); text as it is."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return missing
    if isinstance(value, str):
        return value
    return format(value, spec)


#: what markdown reads as markup in running text and table cells (CommonMark lets a
#: backslash escape any ASCII punctuation)
_MARKUP = re.compile(r"([\\`*_\[\]<>|#~!&])")


def markdown_text(text: str) -> str:
    """Text of a job (a title, a label) as markdown shows it literally: its markup
    characters escaped, so that it is data, never markup (``|`` adds no cell, ``*`` no
    emphasis). Line breaks never get here: the job's text is refused with one."""
    return _MARKUP.sub(r"\\\1", text)


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """The lines of a markdown table: the header, its rule, a line per row (cells as given:
    escape a job's text with :func:`markdown_text` first)."""
    def line(cells) -> str:
        return "| " + " | ".join(cells) + " |"
    return [line(header), "|" + "---|" * len(header), *(line(row) for row in rows)]


def csv_table(header: Sequence[str], rows: Iterable[Sequence]) -> str:
    """A CSV file's text: the header, a line per row (``\\n`` line ends)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue()


def distances_csv(metrics: RunMetrics, paper: dict[str, float]) -> str:
    """``distances.csv``: per model its mix, distance, mean speed and the thesis' distance."""
    return csv_table(
        ["label", "legs", "walk", "undulation", "distance_m", "mean_speed_m_s",
         "paper_distance_m"],
        ([r.label, r.legs, f"{r.walk:g}", f"{r.undulation:g}",
          number(r.distance_m), number(r.mean_speed_m_s), number(paper.get(r.label))]
         for r in metrics.models))


def fastest_text(c: Conclusion, text=markdown_text) -> str:
    """A conclusion in words, wherever mukade says one (distances.md, the terminal,
    robustness.md, the paper's tables): 'D (lead 2.62 m, over the 0.116 m a win needs: 0.2 %
    of the distance)', or 'a tie: D and B (D leads by 0.005 m, under the 0.108 m a win needs:
    0.2 % of the distance)', the tolerance the conclusion used; labels through ``text``
    (markdown's escaping; ``str`` for the terminal)."""
    if not c.tied:
        lead = (f" (lead {c.lead_m:.3g} m, over the {c.tolerance_m:.3g} m a win needs: "
                f"{100 * c.relative:g} % of the distance)" if len(c.order) > 1 else "")
        return f"{text(c.order[0])}{lead}"
    names = [text(label) for label in c.tied]
    return (f"a tie: {', '.join(names[:-1])} and {names[-1]} ({names[0]} leads by "
            f"{c.lead_m:.3g} m, under the {c.tolerance_m:.3g} m a win needs: "
            f"{100 * c.relative:g} % of the distance)")


def world_text(world) -> str | None:
    """Where a run walked, in words (``world``: a :class:`mukade.sim.world.World`); None for
    the thesis' straight track on flat ground."""
    if world.plain:
        return None
    p, g = world.path, world.ground
    course = {"straight": "the straight track",
              "arc": f"an arc of {p.radius:g} m radius turning {p.turn}",
              "waypoints": "a curve from the start through "
              + ", ".join(f"({x:g}, {y:g})" for x, y in p.waypoints) + " m"}[p.kind]
    if g.kind == "heightfield" and g.file:
        ground = f"a height map ({g.file}, {g.cell:g} m a pixel, scale {g.scale:g})"
    else:
        ground = {"flat": "flat ground",
                  "slope": f"a slope of {g.angle_deg:g} degrees rising towards "
                  f"{g.direction_deg:g} degrees",
                  "steps": f"steps of {g.height:g} m every {g.spacing:g} m (risers "
                  f"{g.riser:g} m wide) towards {g.direction_deg:g} degrees",
                  "heightfield": f"seeded noise ({g.amplitude:g} m, a {g.wavelength:g} m "
                  f"lattice, {g.octaves} octaves, seed {g.seed})"}[g.kind]
    along = "; distances are along the course" if p.kind != "straight" else ""
    return f"Walked on {course}, over {ground}{along} (docs/method.md)."


def distances_markdown(metrics: RunMetrics, paper: dict[str, float], title: str,
                       legs: dict[str, str] | None = None, world=None) -> str:
    """A table in the style of the thesis' table 4.3: one column per model; where a mix runs
    with both leg controllers, a second table sets IK, FK and the thesis' figure side by side
    with the FK feet's slip and footfall error. ``legs``: each FK model's leg settings in
    words (its lag and where it comes from), a row of the table; ``world``: where the run
    walked (:func:`world_text`, a line under the title off the thesis' track)."""
    rows = metrics.models
    body = [["walk", *(f"{r.walk:g}" for r in rows)],
            ["undulation", *(f"{r.undulation:g}" for r in rows)]]
    if any(r.legs != THESIS_LEGS for r in rows):
        body.append(["legs", *(CONTROLLERS[r.legs].short for r in rows)])
        if legs:
            body.append(["leg waves (FK, physics)", *(markdown_text(legs.get(r.label, ""))
                                                      for r in rows)])
    body.append(["distance (m)", *(number(r.distance_m) for r in rows)])
    if any(paper.get(r.label) is not None for r in rows):
        body.append(["thesis (m)", *(number(paper.get(r.label)) for r in rows)])
    where = None if world is None else world_text(world)
    lines = [f"**{markdown_text(title)}** (after {metrics.duration_s:g} s)", "",
             *([markdown_text(where), ""] if where else []),
             *markdown_table(["model", *(markdown_text(r.label) for r in rows)], body),
             "", f"Fastest: {fastest_text(metrics.conclusion)}.", ""]
    pairs = controller_pairs(rows)
    if pairs:
        a, b = (CONTROLLERS[r.legs].short for r in pairs[0])
        lines += [f"**{a} and {b} legs, mix by mix**", ""]
        lines += markdown_table(
            ["walk", "undulation", f"{a} (m)", f"{b} (m)", f"{b} - {a} (m)", "thesis (m)",
             f"{b} slid per stance (m)", f"{b} footfall error (m)"],
            ([f"{ik.walk:g}", f"{ik.undulation:g}", number(ik.distance_m, ".2f"),
              number(fk.distance_m, ".2f"),
              number(fk.distance_m - ik.distance_m, ".2f"),
              number(next((t for t in (paper.get(ik.label), paper.get(fk.label))
                           if t is not None), None)),
              number(fk.mean_stance_slip_m, ".2f"), number(fk.footfall_error_mean_m, ".2f")]
             for ik, fk in pairs))
        lines.append("")
    return "\n".join(lines)


def summary_table(metrics: RunMetrics) -> str:
    """The distances and the health checks of a run, for the terminal: per model its legs, the
    distance and speed, how far its stance feet slip (most from a touch-down, and slid per
    stance on average), how far its footfalls land from those of the segment in front, the
    spacing of its segments and the IK's miss."""
    width = max([5] + [len(r.label) for r in metrics.models]) + 2
    head = (f"{'model':<{width}}{'legs':>8}{'walk':>6}{'undul.':>8}{'distance m':>12}"
            f"{'speed m/s':>11}{'slip m':>9}{'slid m':>9}{'footfall m':>12}{'spacing':>14}"
            f"{'IK miss m':>11}")
    lines = [head]
    for r in metrics.models:
        spacing = f"{r.spacing_ratio_min:.3f}-{r.spacing_ratio_max:.3f}"
        lines.append(f"{r.label:<{width}}{r.legs:>8}{r.walk:>6g}{r.undulation:>8g}"
                     f"{number(r.distance_m, '.2f'):>12}"
                     f"{number(r.mean_speed_m_s, '.2f'):>11}"
                     f"{number(r.max_stance_slip_m, '.2g', '-'):>9}"
                     f"{number(r.mean_stance_slip_m, '.2g', '-'):>9}"
                     f"{number(r.footfall_error_mean_m, '.2g', '-'):>12}{spacing:>14}"
                     f"{number(r.ik_residual_max_m, '.1e', '-'):>11}")
    lines.append(f"fastest: {fastest_text(metrics.conclusion, str)}")
    return "\n".join(lines)


def spp_text(made) -> str:
    """The sampling of rendered pictures (a run's picture result: sampling, spp, frames
    rendered, pixels refined, image size), in words: '9 spp', or '16 spp at 4.7% of pixels'."""
    if made.sampling != "adaptive" or made.spp == 1:
        return f"{made.spp} spp"
    if not made.rendered:
        return f"adaptive, {made.spp} spp at edges"
    share = made.refined_pixels / (made.rendered * made.width * made.height)
    return f"adaptive, {made.spp} spp in {100 * share:.1f}% of pixels, 1 elsewhere"
