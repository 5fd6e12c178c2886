"""The docs' bad-input table (docs/reliability.md) is the one the case tables give today."""

from pathlib import Path

from bad_inputs import counts, report

PAGE = Path(__file__).parents[1] / "docs" / "reliability.md"


def test_reliability_page_reports_the_current_bad_input_counts():
    assert report() in PAGE.read_text(), (
        "docs/reliability.md's bad-input table is stale: paste the output of `python tests/bad_inputs.py`"
    )


def test_every_kind_has_cases():
    assert all(n > 0 for _, n, _, _ in counts())
