"""docs/jobs.md: its key tables are generated from the spec, and must match it."""

from __future__ import annotations

import dataclasses
import math

import pytest
from helpers import ROOT

from mukade.jobs.format import docs
from mukade.jobs.format.job import section_keys
from mukade.jobs.format.schema import keys_of
from mukade.jobs.format.spec import FK, IK, Body, Gait, Physics, Render
from mukade.sim.model import Dimensions, FKSettings, GaitSettings, IKSettings, PhysicsSettings

JOBS_MD = ROOT / "docs" / "jobs.md"


@pytest.fixture(scope="module")
def text():
    if not JOBS_MD.exists():
        pytest.skip("no docs/ beside the tests (not a source tree)")
    return JOBS_MD.read_text(encoding="utf-8")


def test_the_key_tables_are_the_specs(text):
    assert docs.update(text) == text, "docs/jobs.md is out of date with the spec: make docs"


def test_every_key_is_in_the_docs(text):
    for table, keys in section_keys().items():
        for key in keys:
            assert f"| `{key}` |" in text, f"docs/jobs.md does not show {table}.{key}"


def test_a_row_says_what_the_messages_say():
    row = next(line for line in docs.key_table(Render).splitlines()
               if line.startswith("| `width` |"))
    expect = keys_of(Render)["width"].metadata["spec"].expect()
    assert f"| {expect} |" in row and "from `quality`" in row


def test_a_changed_spec_shows_as_a_stale_table(text):
    stale = text.replace("| `fps` | an integer in [1, 240]", "| `fps` | an integer in [1, 24]")
    assert stale != text and docs.update(stale) == text


def test_a_missing_table_is_an_error(text):
    start = text.index("<!-- generated from the spec: video -->")
    end = text.index(docs.END, start) + len(docs.END)
    with pytest.raises(ValueError, match="lack the generated tables of video"):
        docs.update(text[:start] + text[end:])


def test_make_docs_check(tmp_path, text):
    path = tmp_path / "jobs.md"
    path.write_text(text.replace("| `crf` | an integer in [1, 51]", "| `crf` | 1 to 51"))
    assert docs.main([str(path), "--check"]) == 1
    assert docs.main([str(path)]) == 0 and path.read_text() == text
    assert docs.main([str(path), "--check"]) == 0


@pytest.mark.parametrize("table, settings", [
    (Gait, GaitSettings), (Body, Dimensions), (IK, IKSettings), (FK, FKSettings),
    (Physics, PhysicsSettings)])
def test_the_simulators_settings_are_the_one_home_of_defaults_and_docs(table, settings):
    """Each key of [gait], [body], [ik], [fk] and [physics] takes its default, unit and doc
    from the simulator's dataclass of the same settings (undulation_max_deg converts the
    radians), and turns into it (Gait.settings and the others)."""
    sim = {f.name: f for f in dataclasses.fields(settings)}
    for name, f in keys_of(table).items():
        own = sim["undulation_max" if name == "undulation_max_deg" else name]
        kind = f.metadata["spec"]
        assert kind.doc == own.metadata["doc"] and kind.doc, name
        if name == "undulation_max_deg":
            assert math.radians(f.default) == own.default
            continue
        assert f.default == own.default, name
        assert getattr(kind, "unit", "") == own.metadata["unit"], name
    assert set(keys_of(table)) - {"undulation_max_deg"} == set(sim) - {"undulation_max"}
