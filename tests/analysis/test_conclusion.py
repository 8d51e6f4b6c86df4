"""A run's conclusion: winners only above the tie tolerance, margins that say where an
ordering flips, and the ranges over which it holds."""

from __future__ import annotations

import math

import pytest

from mukade.analysis.conclusion import (
    TIE_ABSOLUTE,
    TIE_RELATIVE,
    conclude,
    holding_range,
    margins,
    tie_relative,
    tie_tolerance,
)
from mukade.analysis.robustness import Trial, summarise
from mukade.report.tables import fastest_text  # the one wording of a conclusion


def test_a_lead_within_the_tolerance_is_a_tie_and_names_the_tied_models():
    """Table 4.2 as mukade's IK legs give it: D ahead of B by 5 mm of 54 m is a tie."""
    c = conclude(["A", "B", "C", "D"], [28.284, 54.237, 52.728, 54.242])
    assert c.order == ("D", "B", "C", "A")
    assert c.lead_m == pytest.approx(0.005)
    assert c.tolerance_m == pytest.approx(TIE_RELATIVE * 54.242)
    assert c.tied == ("D", "B") and c.winner is None
    assert fastest_text(c, str).startswith("a tie: D and B (D leads by 0.005 m, under the")
    assert fastest_text(conclude(["A", "D"], [40.0, 58.0]), str) == \
        "D (lead 18 m, over the 0.116 m a win needs: 0.2 % of the distance)"


def test_a_lead_above_the_tolerance_is_a_win():
    c = conclude(["A", "B", "C", "D"], [32.071, 49.884, 50.436, 50.044])
    assert c.winner == "C" and not c.tied
    assert c.lead_m == pytest.approx(0.392)


def test_each_controller_has_its_own_tolerance_and_a_mix_takes_the_loosest():
    """Physics margins move up to 1.63 % with the time step (FK's 0.081 %): a physics lead
    needs 4 % of the winner's distance, an IK or FK lead 0.2 %; verification 2 at mu 1.0
    (C 0.86 m ahead of 44.6 m, 2 %) is a tie with physics legs, a win by IK's rule; the text
    names the tolerance it used."""
    assert tie_relative(["ik"]) == tie_relative(["fk", "ik"]) == TIE_RELATIVE
    assert tie_relative(["ik", "physics"]) == tie_relative(["physics"]) == 0.04
    assert tie_relative([]) == TIE_RELATIVE
    labels, mu1 = ["A", "B", "C", "D"], [28.01, 43.73, 44.59, 43.05]
    physics = conclude(labels, mu1, tie_relative(["physics"]))
    assert physics.tied == ("C", "B", "D") and physics.relative == 0.04
    assert "4 % of the distance" in fastest_text(physics, str)
    assert conclude(labels, mu1).winner == "C"


def test_the_tolerance_has_a_floor_and_one_model_always_wins():
    assert tie_tolerance(0.0) == TIE_ABSOLUTE
    assert tie_tolerance(-100.0) == pytest.approx(TIE_RELATIVE * 100.0)
    alone = conclude(["A"], [3.0])
    assert alone.winner == "A" and alone.lead_m == 0.0
    three = conclude(["A", "B", "C"], [10.0, 10.0 + 0.5 * tie_tolerance(10.0), 10.0])
    assert three.tied == ("B", "A", "C")          # equal distances keep the models' order
    with pytest.raises(ValueError):
        conclude([], [])


def test_margins_say_where_the_order_flips():
    base = conclude(["A", "B", "C"], [30.0, 56.2, 56.3])        # C > B > A
    assert margins(base, ["A", "B", "C"], [30.0, 56.2, 56.3]) == pytest.approx((0.1, 0.1))
    winner, order = margins(base, ["A", "B", "C"], [57.0, 56.0, 56.5])
    assert winner == pytest.approx(-0.5)            # C behind A by 0.5 m
    assert order == pytest.approx(-1.0)             # B behind A by 1 m (C still ahead of B)
    assert all(math.isnan(x) for x in margins(conclude(["A"], [1.0]), ["A"], [2.0]))


def test_a_holding_range_is_the_run_of_values_around_the_base():
    values = [0.5, 0.75, 1.0, 1.25, 1.5, 1.75]
    holds = [False, True, True, True, False, True]
    assert holding_range(values, holds, 1.0) == (0.75, 1.25)
    assert holding_range(values, holds, 0.5) is None
    assert holding_range(values, [True] * 6, 1.1) == (0.5, 1.75)


def test_a_summary_finds_the_ranges_and_what_numerical_settings_move():
    labels = ["A", "B"]
    base = [10.0, 12.0]                                        # B wins by 2 m
    trials = [Trial("job.fps", "numerical", 60, "value", (10.0, 12.01)),
              Trial("job.fps", "numerical", 15, "value", (10.02, 12.0)),
              Trial("body.segments", "model", 11, "value", (12.5, 12.0)),
              Trial("body.segments", "model", 15, "value", (11.0, 12.0)),
              Trial("body.segments", "model", 31, "value", (10.0, 13.0)),
              Trial("gait.legs", "choice", "fk", "value", (13.0, 12.0))]
    r = summarise(labels, base, trials, {"job.fps": 30, "body.segments": 21, "gait.legs": "ik"})
    assert r.baseline.winner == "B" and r.base_margin_m == pytest.approx(2.0)
    assert r.numerical_shift_m == pytest.approx(0.02)
    assert r.numerical_shift_fraction == pytest.approx(0.02 / 12.0)
    fps, segments, legs = r.settings
    assert fps.winner_holds == (15, 60) and fps.always
    assert segments.winner_holds == (15, 31) and segments.flips == (11,)
    assert segments.margin_low == pytest.approx(-0.5) and segments.margin_high == 3.0
    assert legs.flips == ("fk",) and not legs.always


def test_a_sweep_names_the_mixes_it_cannot_tell_from_the_best():
    from mukade.analysis.sweep import tied_with_best
    table = [{"distance_m": d} for d in (50.0, 58.0, 57.95, 57.0, 57.9)]
    assert tied_with_best(table) == [1, 2, 4]          # within 0.2 % of 58 m: 0.116 m
    assert tied_with_best([{"distance_m": 3.0}]) == [0]
