"""The README's bad-input table is the one the case tables give today."""

from pathlib import Path

from bad_inputs import counts, report


def test_readme_reports_the_current_bad_input_counts():
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    assert report() in readme, "README's Reliability table is stale: paste the output of `python tests/bad_inputs.py`"


def test_every_kind_has_cases():
    assert all(n > 0 for _, n, _, _ in counts())
