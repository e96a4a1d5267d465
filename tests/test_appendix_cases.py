"""The appendix's verification section names every further check case of the record (issue 11: the 2pi
spec's in-band sweeps live in the record's cases, not only in its primary sweep)."""

from pathlib import Path

from perturb import verify
from perturb.codegen.latex import verification

ROOT = Path(__file__).resolve().parents[1]


def test_every_check_case_is_stated_with_its_interval_and_slope():
    record = verify.load_record("vertical_string_harmonic_2pi", ROOT)
    assert record.cases, "the 2pi record has its in-band cases"
    text = verification("vertical_string_harmonic_2pi", record.order, record.sha256, ROOT)["text"]
    for case in record.cases:
        assert f"{case.label}, on" in text
        assert f"slope {case.slope:.3f}" in text
    assert any(c.tmax is not None and c.tmax < 1 for c in record.cases)
    assert f"{min(c.tmax or 1 for c in record.cases):.3g}/\\varepsilon" in text
