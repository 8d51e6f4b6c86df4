"""The files of ``mukade robustness``: the ranges table, every trial, the summary, the tornado.

The figures are :class:`mukade.analysis.robustness.Robustness`'s; this module only words and
draws them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from mukade.analysis.robustness import Robustness, SettingSummary, Trial

from .tables import csv_table, fastest_text, markdown_table, markdown_text, number


def value_text(value, scale: str = "value") -> str:
    if value is None:
        return "per model"
    if isinstance(value, str):
        return value
    text = f"{value:.4g}"
    return f"x{text}" if scale == "factor" else text


def range_text(found: tuple[float, float] | None, s: SettingSummary) -> str:
    """An interval of a setting's values in words; 'everywhere' where it spans the tested
    range, 'nowhere' where not even the job's own value holds."""
    if found is None:
        return "nowhere"
    numbers = [v for v in (*s.values, s.base) if isinstance(v, (int, float))]
    if found[0] <= min(numbers) and found[1] >= max(numbers):
        return "all tested"
    lo, hi = (value_text(v, s.scale) for v in found)
    return lo if lo == hi else f"{lo} to {hi}"


def tested_text(s: SettingSummary) -> str:
    if s.kind == "choice":
        return ", ".join(value_text(v) for v in s.values)
    numbers = [v for v in (*s.values, s.base) if isinstance(v, (int, float))]
    return f"{value_text(min(numbers), s.scale)} to {value_text(max(numbers), s.scale)}"


def ranges_rows(r: Robustness) -> list[list[str]]:
    rows = []
    for s in r.settings:
        if s.kind == "choice":
            holds = "yes" if s.always else "no: " + ", ".join(value_text(v) for v in s.flips)
            rows.append([s.path, s.kind, value_text(s.base), tested_text(s), holds, "",
                         number(s.margin_low, "+.2f"), number(s.margin_high, "+.2f"),
                         ties_text(s)])
            continue
        rows.append([s.path, s.kind, value_text(s.base, s.scale), tested_text(s),
                     range_text(s.winner_holds, s), range_text(s.order_holds, s),
                     number(s.margin_low, "+.2f"), number(s.margin_high, "+.2f"),
                     ties_text(s)])
    return rows


RANGES_HEADER = ["setting", "kind", "the job's", "tested", "winner holds for",
                 "whole order holds for", "margin low (m)", "margin high (m)", "ties"]


def ties_text(s: SettingSummary) -> str:
    """How many of a setting's trials end in a tie for the lead (the winner's margin, either
    way, within the tolerance)."""
    return f"{len(s.ties)} of {len(s.values)}" if s.ties else ""


def robustness_markdown(r: Robustness, title: str, skipped: Sequence[str], legs: str) -> str:
    """``robustness.md``: the baseline's conclusion, the ranges table, what numerical settings
    alone do to the winner's margin, and the values that could not be run."""
    b = r.baseline
    order = " > ".join(f"{markdown_text(label)} ({d:.3f} m)" for label, d in
                       zip(b.order, b.distances))
    lines = [f"# Robustness: {markdown_text(title)}", "",
             f"Legs: {markdown_text(legs)}. Ordering as the job is: {order}.", "",
             f"Conclusion: {fastest_text(b)}. The winner's margin is its lead over the "
             "best of the others (negative: it lost); the whole order holds where every "
             "neighbour of the job's order keeps its place; 'ties' counts the trials whose "
             "lead, either way, is within the tolerance a win needs.", "",
             "Each setting is changed on its own, for every model alike, all else as the job "
             "has it; `xF` is F times each model's own value (`gait.leg_waves`: the leg waves "
             "the job's FK lag comes to).", ""]
    lines += markdown_table(RANGES_HEADER, ranges_rows(r))
    shift = r.numerical_shift_m
    lines += ["", f"Numerical settings alone move the winner's margin by at most "
              f"{shift:.3g} m ({100 * r.numerical_shift_fraction:.3g} % of the winner's "
              f"distance). A lead counts as a win above {100 * b.relative:g} % of the "
              f"winner's distance ({b.tolerance_m:.3g} m here)"
              + (": within that, a tie." if shift <= b.tolerance_m else
                 "; here the numerical settings move it by more, so this job's conclusion "
                 "is no firmer than that.")]
    if skipped:
        lines += ["", "Not run:", ""]
        lines += [f"- {markdown_text(line)}" for line in skipped]
    return "\n".join(lines) + "\n"


def robustness_csv(r: Robustness, trials: Sequence[Trial]) -> str:
    """Every trial: the setting, its value, each model's distance, the winner's margin, the
    whole order's smallest margin, and each margin between neighbours of the job's order."""
    from mukade.analysis.conclusion import margins
    order = r.baseline.order
    pairs = list(zip(order, order[1:]))
    header = ["setting", "kind", "scale", "value"] + [f"distance_{x}_m" for x in r.labels] + [
        "winner_margin_m", "order_margin_m"] + [f"margin_{a}_over_{b}_m" for a, b in pairs]

    def row(distances):
        at = dict(zip(r.labels, distances))
        w, o = margins(r.baseline, r.labels, distances)
        return ([repr(float(d)) for d in distances] + [repr(w), repr(o)]
                + [repr(float(at[a] - at[b])) for a, b in pairs])
    rows = [["(the job)", "", "", ""] + row(_by_label(r))]
    rows += [[t.path, t.kind, t.scale, value_text(t.value)] + row(t.distances) for t in trials]
    return csv_table(header, rows)


def _by_label(r: Robustness) -> list[float]:
    at = dict(zip(r.baseline.order, r.baseline.distances))
    return [at[label] for label in r.labels]


def robustness_json(r: Robustness, trials: Sequence[Trial], skipped: Sequence[str]) -> dict:
    b = r.baseline
    return {
        "labels": list(r.labels),
        "baseline": {"order": list(b.order), "distances_m": list(b.distances),
                     "lead_m": b.lead_m, "tolerance_m": b.tolerance_m,
                     "tolerance_relative": b.relative, "winner": b.winner,
                     "tied": list(b.tied)},
        "numerical_shift_m": r.numerical_shift_m,
        "numerical_shift_fraction": r.numerical_shift_fraction,
        "settings": [{"setting": s.path, "kind": s.kind, "scale": s.scale, "base": s.base,
                      "values": list(s.values),
                      "winner_holds": list(s.winner_holds) if s.winner_holds else None,
                      "order_holds": list(s.order_holds) if s.order_holds else None,
                      "margin_low_m": s.margin_low, "margin_high_m": s.margin_high,
                      "flips": list(s.flips), "ties": list(s.ties)} for s in r.settings],
        "trials": len(trials),
        "skipped": list(skipped),
    }


def tornado_figure(r: Robustness, title: str):
    """The winner's margin over each setting's tested range (:func:`plots.tornado_plot`)."""
    from . import plots
    known = [s for s in r.settings if not math.isnan(s.margin_low)]
    lows = [min(s.margin_low, r.base_margin_m) for s in known]
    highs = [max(s.margin_high, r.base_margin_m) for s in known]
    return plots.tornado_plot([s.path for s in known], lows, highs, [s.kind for s in known],
                              r.base_margin_m, r.baseline.tolerance_m,
                              x_label=f"{r.baseline.order[0]}'s margin over the best of the "
                              "others (m)", title=f"{title}: robustness of the winner")
