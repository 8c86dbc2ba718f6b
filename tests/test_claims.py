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


# ---- every re-derived row follows from its own numbers by the report's stated rules --------------------

def _claims_now():
    from hgrbs import Parameters
    N = _numbers()
    return N, C.claims({k: v for k, v in N.items() if k != "claims"}, Parameters())


def test_row34_verdict_is_its_threshold():
    """Threshold "any named line newly present": none newly present is "differs", not "partly"."""
    N, cl = _claims_now()
    G = C.Readings(N)
    named = {"2f1", "2f2", "3f2", "f2-f1", "f2+f1"}
    new = set().union(*[(G.present_set("500_rho100", s) - G.present_set("500", s)) & named for s in C.LATERAL_ALL])
    assert cl["34"]["verdict"].startswith("confirmed" if new else "differs"), cl["34"]["verdict"]


def _sweep_numbers(y, present, top=None, key="gear2.theta@f2"):
    x = [300.0 + 20 * k for k in range(len(y))]
    return {"speed": {"n_in": x, "curves": {key: {"a": list(y), "present": "".join("1" if p else "0" for p in present),
                                                    "unit": "rad"}},
                      "top": {key.split("@")[0]: list(top if top is not None else [max(y)] * len(y))}},
            "runs": {}}


def test_a_dip_whose_lowest_point_is_absent_has_its_minimum_there():
    """The trend rule: the present points of gear2.theta f2 dip at 480 r/min, but 500 r/min lies lower still
    (below the presence rule): the minimum is at 500 (row 19's 480 was an artefact of leaving it out)."""
    y = [9, 8, 7, 6, 5, 4, 3, 2, 1.5, 0.01, 2, 3, 4, 5, 6, 7]
    pres = [True] * len(y)
    pres[9] = False
    G = C.Readings(_sweep_numbers(y, pres))
    t = C._trend_or_absent(G, "speed", "gear2.theta@f2")
    assert t.startswith("dips to a minimum at 480"), t
    # the committed row 19: its minimum is the lowest level of the curve, and the verdict is the threshold's
    N, cl = _claims_now()
    c = C.Readings(N).curve("speed", "gear2.theta@f2")
    top = np.array(N["speed"]["top"]["gear2.theta"], float)
    n_min = c.x[int(np.argmin(c.y / top))]
    assert f"minimum at {n_min:g} r/min" in cl["19"]["our"]
    assert cl["19"]["verdict"].startswith("confirmed" if abs(n_min - 600) <= 60 else "differs"), cl["19"]["verdict"]


def test_a_trend_needs_both_ends_and_three_quarters_of_the_points():
    """Row 23 read a trend of gear2.x f1, present at 6 of 11 eccentricities and not at 0: the rule refuses it."""
    y = np.arange(1.0, 12.0)
    pres = [False] * 5 + [True] * 6
    G = C.Readings(_sweep_numbers(y, pres, key="gear2.x@f1"))
    assert "no trend read" in C._trend_or_absent(G, "speed", "gear2.x@f1")
    N, cl = _claims_now()
    G = C.Readings(N)
    for s, lab in (("gear1.x", "f1"), ("gear1.x", "f2"), ("gear2.x", "f1"), ("gear2.x", "f2")):
        c = G.curve("eccentricity", f"{s}@{lab}")
        if not C.trend_readable(c):
            part = [p for p in cl["23"]["our"].split("; ") if p.startswith(f"{s} {lab}")][0]
            assert "no trend read" in part and not any(w in part for w in ("rises", "falls", "dips", "peaks")), part


def test_row15_explanation_agrees_with_its_numbers():
    """"f_m follows e_r ω²" means ×9 from 300 to 900 r/min; the row's own numbers rise ×1.2-2.3: an ω² law may
    be named as the cause only if the ratios are within 30 % of it."""
    N, cl = _claims_now()
    G = C.Readings(N)
    x = G.x("speed")
    w2 = (x[-1] / x[0]) ** 2
    r = [G.curve("speed", f"{s}@f_m").y[-1] / G.curve("speed", f"{s}@f_m").y[0] for s in C.GEARS]
    v = cl["15"]["verdict"]
    near = all(0.7 * w2 <= q <= 1.3 * w2 for q in r)
    assert ("follows" in v and "ω²" in v) == near, v
    assert f"×{min(r):.2f}" in cl["15"]["our"] + v and f"×{max(r):.2f}" in cl["15"]["our"] + v


def test_row5_does_not_blame_contact_loss_for_a_line_the_model_makes():
    """A combination line 14 dB (5×) over its local floor is in the spectrum without contact loss: "absent" is
    the 40 dB cut's, and the verdict must say so rather than "needs contact loss"."""
    N, cl = _claims_now()
    G = C.Readings(N)
    v = cl["5"]["verdict"]
    assert "contact loss) the loaded model does not reach" not in v
    for lab in ("f2-f1", "f2+f1", "2f2"):
        best = max(C._XY, key=lambda s: G.level("500", s, lab))
        fl = G.line("500", best, lab).get("floor_dB")
        if not any(G.present("500", s, lab) for s in C._XY) and fl is not None and fl >= 14:
            assert f"{lab} is in the spectrum" in v, (lab, v)


def test_true_by_construction_is_filled_where_it_holds():
    """Rows 25 (clearance model 1: δ = 0 at zero displacement for any γ0) and 29 (the mesh couples the shafts)
    were "confirmed" with the column blank; rows 9, 20, 22, 23, 28 likewise rest on the model's structure."""
    N, cl = _claims_now()
    for k in ("9", "20", "22", "23", "25", "28", "29"):
        assert cl[k]["by_construction"], k
        assert "by construction" in cl[k]["verdict"], (k, cl[k]["verdict"])
    assert "cm 1: confirmed (nothing changes by ×1.5 or more), true by construction" in cl["25"]["verdict"] or \
        "cm 1: differs" in cl["25"]["verdict"]


def test_one_rule_for_appears_in_rows_3_and_29():
    """Row 29 needed the line in one signal, row 3 in all six: both now use ``appears`` (every signal the
    sentence names), and its verdict word is the same function of the same kind of reading."""
    N, cl = _claims_now()
    G = C.Readings(N)
    w3, _ = C.appears(G, "500", C.LATERAL_DRIVING, ("f1", "f2"))
    wa, _ = C.appears(G, "500", C.GEARS[:3], ("f2",))
    wb, _ = C.appears(G, "500", C.GEARS[3:], ("f1",))
    assert cl["3"]["verdict"].split(":")[0].split(" ")[0] == w3
    assert cl["29"]["verdict"].split(":")[0].split(" ")[0] == (wa if wa == wb else "partly")
    for k in ("3", "4", "5", "8", "29"):
        assert "appears" in cl[k]["rule"], k
    # a line in one of three signals is "partly", not "confirmed"
    N2 = {"runs": {"r": {s: {"lines": {"f1": {"a": 1.0, "dB": 0.0, "present": s == "a"}}} for s in "abc"}}}
    assert C.appears(C.Readings(N2), "r", "abc", ("f1",))[0] == "partly"


def test_row33_reads_the_gear_angles():
    """Row 33 left out gear2.theta (the paper's θ2, where f1 is present): it is read, and its trend quoted."""
    N, cl = _claims_now()
    assert "gear2.theta" in cl["33"]["signals"]
    c = C.Readings(N).curve("speed", "gear2.theta@f1")
    if C.trend_readable(c):
        assert "gear2.theta f1 " + C.trend(*c.present_part()) in cl["33"]["our"]
