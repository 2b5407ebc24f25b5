"""The thesis' own numbers: Table 8.5 (five summaries of the eight case forms of `the`) and Tables 8.2-8.4."""

from __future__ import annotations

from fractions import Fraction

import pytest

from pylogmine.summary import reference as ref
from pylogmine.summary import store

# Table 8.3, the eight `the` forms. The text extraction lost some capitals ("THE" twice); the eight case
# forms of t-h-e each appear once, and the counts add up to |D| = 31668 as Table 8.5 says.
THE = {"The": 4059, "the": 3915, "ThE": 4032, "THe": 3987, "thE": 3854, "tHe": 3881, "THE": 3999, "tHE": 3941}
# Table 8.3's two-letter forms (for Tables 8.2-8.4).
CH = {"cH": 203, "ch": 197, "CH": 209, "Ch": 203}
BG = {"Bg": 201, "bg": 195, "bG": 207, "BG": 201}
# Figure 7-2's one-level taxonomy: x and X generalise to x'.
EDGES = [(c, c.lower() + "'") for c in "tThHeEcCbBgG"]


def spaced(word: str) -> str:
    return " ".join(word)


def elements(*forms: dict[str, int]) -> list[str]:
    return [spaced(w) for f in forms for w, n in f.items() for _ in range(n)]


@pytest.fixture(scope="module")
def the_run():
    data = elements(THE)
    con = store.file_connection(EDGES, {i for e in data for i in e.split()})
    run = store.new_run(con, data, source="thesis table 8.3")
    return con, run


# Table 8.5: the summaries (K = |SDS|) and psi. Row 5's first column reads "(the, 3915), (the, 31668)" in
# the extracted text, but its K is 1 and its Ground column is gts(t'h'e', .) alone: it is {(t'h'e', 31668)}.
TABLE_8_5 = [
    ([("T h e", 4059)], 1, Fraction(4059, 31668), Fraction(4059, 31668)),
    ([("T h e", 4059), ("t h e", 3915)], 2, Fraction(7974, 31668), Fraction(7974, 31668)),
    ([("T h e", 4059), ("t' h e", 7974)], 2, Fraction(7974, 31668), Fraction(7902, 31668)),
    ([("t h e", 3915), ("t' h e", 7974)], 2, Fraction(7974, 31668), Fraction(7902, 31668)),
    ([("t' h' e'", 31668)], 1, Fraction(1), Fraction(31182, 31668)),
]
PRINTED_ACCURACY = [0.1282, 0.2518, 0.2495, 0.2495, 0.9847]


@pytest.mark.parametrize("row", range(5))
def test_table_8_5(the_run, row):
    con, run = the_run
    sds, k, rc, psi = TABLE_8_5[row]
    store.put_summary(con, run, sds)
    got = store.measures(con, run)
    assert got["n"] == 31668
    assert got["k"] == k
    assert got["relative_coverage"] == pytest.approx(float(rc), abs=1e-12)
    assert got["accuracy"] == pytest.approx(float(psi), abs=1e-12)
    assert round(got["accuracy"], 4) == PRINTED_ACCURACY[row]
    assert got["compactness"] == pytest.approx(k / 8)
    # the same numbers from the definitions
    data = ref.dataset(tuple(e.split()) for e in elements(THE))
    tax = ref.Taxonomy.from_edges(EDGES)
    exact = ref.measures([(tuple(p.split()), c) for p, c in sds], data, tax)
    assert exact["accuracy"] == psi and exact["relative_coverage"] == rc


def test_table_8_5_ground_of_row_5(the_run):
    """Ground(SDS) of {(t'h'e', 31668)}: eight tuples of 31668 / 8 each, whatever their frequency in D."""
    con, run = the_run
    store.put_summary(con, run, [("t' h' e'", 31668)])
    ground = con.execute("select seq, cnt from internal.summary_ground where run_id = ? order by seq", [run]).fetchall()
    assert len(ground) == 8 and {c for _, c in ground} == {31668 / 8}
    assert {s.replace(" ", "") for s, _ in ground} == set(THE)


def test_minimal_prefers_the_most_accurate_count(the_run):
    """Adding (the, 3915) to row 5: `the` keeps its exact count, the other seven keep 3958.5."""
    con, run = the_run
    store.put_summary(con, run, [("t h e", 3915), ("t' h' e'", 31668)])
    minimal = dict(con.execute("select seq, cnt from internal.summary_minimal where run_id = ?", [run]).fetchall())
    assert minimal["t h e"] == 3915 and minimal["T h e"] == 3958.5
    # 31182 - (7830 - 3958.5) + 3915 = 31225.5
    assert store.measures(con, run)["accuracy"] == pytest.approx(31225.5 / 31668, abs=1e-12)


def test_leaves_counts_of_the_examples():
    """Eq. 8.5's examples: |Leaves| of The, t'he, c'h', Bg', t'h'e' is 1, 2, 4, 2, 8."""
    data = elements(THE, CH, BG)
    con = store.file_connection(EDGES, {i for e in data for i in e.split()})
    run = store.new_run(con, data)
    store.put_summary(con, run, [("T h e", 1), ("t' h e", 1), ("c' h'", 1), ("B g'", 1), ("t' h' e'", 1)])
    counts = [r[0] for r in con.execute(
        "select n_leaves from internal.summary_tuple_leaf_count where run_id = ? order by tuple_id", [run]).fetchall()]
    assert counts == [1, 2, 4, 2, 8]


@pytest.fixture(scope="module")
def full_run():
    """D^full: Table 8.3's sixteen ground sequences, lengths 2 and 3 (a pattern only generalises its own length)."""
    data = elements(THE, CH, BG)
    con = store.file_connection(EDGES, {i for e in data for i in e.split()})
    return con, store.new_run(con, data, source="thesis table 8.3")


def test_table_8_3_ground_truth_summary(full_run):
    con, run = full_run
    gt = [(spaced(w), n) for f in (THE, CH, BG) for w, n in f.items()]
    store.put_summary(con, run, gt)
    got = store.measures(con, run)
    assert got == {"compactness": 1.0, "coverage": 33284, "relative_coverage": 1.0, "accuracy": 1.0,
                   "k": 16, "n": 33284}


def test_table_8_4_general_summary(full_run):
    """SDS_g = {(t'h'e', 31668), (b'g', 804), (c'h', 812)}: full coverage, 3/16 compactness."""
    con, run = full_run
    store.put_summary(con, run, [("t' h' e'", 31668), ("b' g'", 804), ("c' h'", 812)])
    got = store.measures(con, run)
    # the forms: 31182 correct (Table 8.5); c'h' gives 812 / 4 = 203 each: cH 203, ch 2 * 197 - 203 = 191,
    # CH 203 (under 209), Ch 203; b'g' gives 201 each: Bg 201, bg 2 * 195 - 201 = 189, bG 201, BG 201.
    expected = 31182 + (203 + 191 + 203 + 203) + (201 + 189 + 201 + 201)
    assert got["k"] == 3 and got["compactness"] == 3 / 16
    assert got["coverage"] == 33284 and got["relative_coverage"] == 1.0
    assert got["accuracy"] == pytest.approx(expected / 33284, abs=1e-12)


def test_table_8_2_summary(full_run):
    """Table 8.2's SDS_Dest with the counts as printed (some are not Freq: b'g 816, b'G 4059, t'h'e' 31688)."""
    con, run = full_run
    sds = [("T h e", 4059), ("t h e'", 7769), ("t H e'", 7822), ("t' h' e'", 31688), ("c' h'", 812),
           ("b' g", 816), ("b' G", 4059)]
    store.put_summary(con, run, sds)
    got = store.measures(con, run)
    data = ref.dataset(tuple(e.split()) for e in elements(THE, CH, BG))
    tax = ref.Taxonomy.from_edges(EDGES)
    exact = ref.measures([(tuple(p.split()), c) for p, c in sds], data, tax)
    assert got["coverage"] == 33284 == exact["coverage"]
    assert got["accuracy"] == pytest.approx(float(exact["accuracy"]), abs=1e-12)
    # by hand: the' = 7769 over {the, thE} gives 3884.5 each: the 3884.5, thE 2 * 3854 - 3884.5 = 3823.5;
    # tHe' = 7822 gives 3911 each: tHe 2 * 3881 - 3911 = 3851, but tHE is better served by t'h'e'
    # (31688 / 8 = 3961): 2 * 3941 - 3961 = 3921 > 3911; The 4059 (exact tuple); ThE, THe, THE 3961 each;
    # c'h' 203 + 191 + 203 + 203; b'g (816 / 2 = 408 > 2 x 201) and b'G (2029.5) predict nothing correctly.
    by_hand = (3884.5 + 3823.5 + 3851 + 3921 + 4059 + 3961 * 3) + (203 + 191 + 203 + 203)
    assert got["accuracy"] == pytest.approx(by_hand / 33284, abs=1e-12)
