"""Text in the report's formats: markdown shows every markup character as text (the
commands' side, a job's text in every product, is tests/jobs/runner/test_job_text.py)."""

from __future__ import annotations

from mukade.report.tables import markdown_text


def test_markdown_text_escapes_every_markup_character():
    assert markdown_text("a|b*c_d`e[f]g<h>i#j~k!l&m\\n") == \
        r"a\|b\*c\_d\`e\[f\]g\<h\>i\#j\~k\!l\&m\\n"
    assert markdown_text("Verification 1 (table 4.1)") == "Verification 1 (table 4.1)"
