"""The report generator refuses a verdict or a trend that reads a line below the presence rule, and the rules
table covers every claim with the signals it reads."""
import json
from pathlib import Path

import numpy as np
import pytest

from hgrbs_tools.studies import claims as C

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _numbers():
    return json.loads((DOCS / "figures" / "numbers.json").read_text(encoding="utf-8"))


def test_reading_an_absent_line_is_refused():
    N = _numbers()
    G = C.Readings(N)
    # gear1.z f1 at 500 r/min is absent by the presence rule (row 3 says so)
    assert not G.present("500", "gear1.z", "f1")
    with pytest.raises(C.AbsentLineError, match="gear1.z f1"):
        G.amp("500", "gear1.z", "f1")
    with pytest.raises(C.AbsentLineError):
        G.ratio("500_rho100", "500", "gear1.z", "f1")
    assert G.ratio_text("500_rho100", "500", "gear1.z", "f1").startswith("absent")
    assert np.isfinite(G.level("500", "gear1.z", "f1"))          # how far below may be said


def test_a_trend_over_an_absent_point_is_refused():
    c = C.Curve("x@f1", np.array([1.0, 2.0, 3.0]), np.array([1.0, 5.0, 2.0]), np.array([True, False, True]))
    with pytest.raises(C.AbsentLineError, match="absent"):
        C.trend(c.x, c)
    ok = C.Curve("x@f1", c.x, c.y, np.ones(3, bool))
    assert C.trend(ok.x, ok) == "peaks at 2"


def test_a_rule_that_reads_an_absent_line_fails_the_report():
    N = _numbers()
    from hgrbs import Parameters

    @C.rule(99, "test: gear1.z f1 doubles", ("gear1.z",), "ratio", "x2")
    def _bad(G, P):
        return f"×{G.ratio('500_rho100', '500', 'gear1.z', 'f1'):.2f}", "confirmed"
    try:
        with pytest.raises(C.AbsentLineError, match="row 99"):
            C.claims(N, Parameters())
    finally:
        C.RULES[:] = [r for r in C.RULES if r.row != 99]


def test_rules_table_covers_every_claim_and_names_its_signals():
    assert [r.row for r in C.RULES] == list(range(1, 37))
    for r in C.RULES:
        assert r.claim and r.signals and r.rule and r.threshold, r.row
    table = C.rules_table()
    assert table.count("\n") == 37 and "true by construction" in table
    # the committed verdicts are the table evaluated on the committed numbers
    N = _numbers()
    from hgrbs import Parameters
    got = C.claims({k: v for k, v in N.items() if k != "claims"}, Parameters())
    for k, row in got.items():
        assert row["verdict"] == N["claims"][k]["verdict"], k


def test_re_derived_rows_read_every_signal_of_their_sentence():
    N = _numbers()
    cl = N["claims"]
    # row 34/35: every lateral signal is counted (the paper's sentence covers x, y, z of both shafts)
    for k in ("34", "35"):
        assert all(s in cl[k]["signals"] for s in C.LATERAL_ALL), k
    # row 28: the axial response's vanishing without the axial force is said to be true by construction
    assert "by construction" in cl["28"]["verdict"]
    # row 36: 2f1 absent at every clearance: no trend is read from it
    assert "grows: confirmed" not in cl["36"]["verdict"]
