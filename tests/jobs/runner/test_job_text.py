"""Text from the job in every output format: data everywhere, never markup; what no format can
carry is refused when the job is read."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from mukade.jobs.runner.cli import main

SHORT = ("job.duration=0.5", "stills.times=[0.5]", "stills.contact_sheet=0")


def job_with(tmp_path, title_toml: str, labels=("A", "D")) -> str:
    """The tiny job with a title written as a TOML basic string (escapes and all)."""
    from conftest import write_job
    path = write_job(tmp_path, SHORT)
    text = path.read_text().replace('title = "Tiny"', f"title = {title_toml}")
    for old, new in zip(("A", "D"), labels):
        text = text.replace(f'label = "{old}"', f'label = "{new}"')
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("title, named", [
    (r'"two\nlines"', "U+000A"), (r'"bell\u0007"', "U+0007"), (r'"tab\there"', "U+0009"),
    (r'"para\u2029graph"', "U+2029"), (r'"nul\u0000"', "U+0000"), (r'"end\uFFFF"', "U+FFFF"),
])
def test_text_that_no_format_can_carry_is_refused_when_the_job_is_read(title, named, tmp_path,
                                                                       capsys):
    job = job_with(tmp_path, title)
    assert main(["validate", job]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "job.title: " in err and named in err, err
    assert main(["simulate", job, "--out", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "out").exists()


def test_markup_in_a_title_is_shown_as_text_everywhere(tmp_path, capsys):
    """A title with mathtext, markdown table syntax and XML's own characters: the plots are
    drawn (matplotlib would parse $...$), the SVGs are well-formed XML holding the text, and
    the tables have the rows they should."""
    title = '"$x^2$ | forged | row | <b>&amp;</b> *bold* costs $5"'
    out = tmp_path / "out"
    job = job_with(tmp_path, title, labels=("a_b_", "D"))
    assert main(["simulate", job, "--out", str(out), "-q", "--set", "plots.enabled=true"]) == 0
    for svg in (out / "plots").glob("*.svg"):
        root = ET.parse(svg).getroot()                  # well-formed, or this raises
        words = "".join(root.itertext())
        if svg.stem != "footholds":
            assert "$x^2$ | forged" in words, svg.name
    md = (out / "distances.md").read_text()
    table = [line for line in md.splitlines() if line.startswith("|")]
    assert [line.split(" | ")[0] for line in table] == [
        "| model", "|---|---|---|", "| walk", "| undulation", "| distance (m)"]
    assert md.splitlines()[0].startswith(r"**$x^2$ \| forged \| row \| \<b\>\&amp;\</b\>")
    assert r"| a\_b\_ |" in md
    biology = (out / "biology.md").read_text()
    assert biology.splitlines()[0].count("|") == biology.splitlines()[0].count(r"\|")
