"""Thesis Tables 7.1 and 7.2: the word `the` in mixed case over the one-level upper/lower-case taxonomy (Fig. 7-2).

Every word is one sequence; x' generalises x and X. Table 7.2 is the hierarchical count of every generalised form.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from pylogmine.sequences.counting import MiningParams
from pylogmine.sequences.from_files import mine_files

# Table 7.1: the ground words and their counts (the 15 other case mixes appear 0 times).
TABLE_7_1 = {"the": 3000, "The": 2000, "tHe": 2, "thE": 5, "tHE": 7}

# Table 7.2, row by row (s1..s27), letters separated as sequence items. The thesis prints two rows that its own
# counts contradict: s4 t'He and s5 t'hE are shown as 0, but tHe (2, Table 7.1) is an instance of t'He and thE (5) one
# of t'hE, exactly as tHe makes th'e 3002 in s21. Those two rows carry the value the definition gives. s3 repeats s1's
# THE in the print; it is the remaining all-upper-T form THe, also 0.
TABLE_7_2 = [
    ("T H E", 0), ("T h E", 0), ("T H e", 0), ("t' H e", 2), ("t' h E", 5), ("T h' E", 0), ("T H e'", 0),
    ("t H e", 2), ("t h E", 5), ("t H E", 7), ("t' H E", 7), ("t H e'", 9), ("t' H e'", 9), ("t h' E", 12),
    ("t' h' E", 12), ("T h e", 2000), ("T h e'", 2000), ("T h' e", 2000), ("T h' e'", 2000), ("t h e", 3000),
    ("t h' e", 3002), ("t h e'", 3005), ("t h' e'", 3014), ("t' h e", 5000), ("t' h' e", 5002), ("t' h e'", 5005),
    ("t' h' e'", 5014),
]


@pytest.fixture
def english(tmp_path: Path) -> tuple[Path, Path]:
    seq = tmp_path / "the.seq"
    tax = tmp_path / "case.tax"
    with seq.open("w") as handle:
        for word, count in TABLE_7_1.items():
            handle.write((" ".join(word) + "\n") * count)
    tax.write_text("".join(f"{c} {c.lower()}'\n{c.upper()} {c.lower()}'\n" for c in "the"))
    return seq, tax


@pytest.mark.parametrize("occurrences", [False, True])
def test_table_7_2(english: tuple[Path, Path], occurrences: bool) -> None:
    # one word per sequence: support (sequences) and Freq over windows of 3 agree
    out = mine_files(*english, MiningParams(1, 0, 3, occurrences=occurrences))
    three = out.patterns[out.patterns["length"] == 3]
    got = dict(zip(three["pattern"], three["support"].astype(int)))
    for pattern, count in TABLE_7_2:
        assert got.get(pattern, 0) == count, pattern
    # and nothing else: every generalised `the` with a count is a row of the table
    assert set(got) == {p for p, c in TABLE_7_2 if c > 0}
    assert max(got.values()) == 5014


def test_table_7_1_ground_counts(english: tuple[Path, Path]) -> None:
    out = mine_files(*english, MiningParams(1, 0, 3))
    got = dict(zip(out.patterns["pattern"], out.patterns["support"].astype(int)))
    for word, count in TABLE_7_1.items():
        assert got[" ".join(word)] == count
    assert "T H E" not in got and "T h E" not in got


def test_closed_keeps_the_informative_rows(english: tuple[Path, Path]) -> None:
    out = mine_files(*english, MiningParams(1, 0, 3, closed=True))
    three = out.patterns[out.patterns["length"] == 3]
    got = dict(zip(three["pattern"], three["support"].astype(int)))
    # T h e' (2000) has the child T h e with the same count, so only the most specific of the 2000s stays
    assert got["T h e"] == 2000
    assert "T h e'" not in got and "T h' e" not in got and "T h' e'" not in got
    # t' h' e' (5014) has no child with 5014: it is closed
    assert got["t' h' e'"] == 5014


# Table 8.1: a partial English dataset D^part, one word per element, and the Freq values 8.1.3 works out from it.
TABLE_8_1 = ["the", "the", "the", "The", "The", "The", "The", "thE", "ThE", "tHE", "ThE", "ch", "the", "the", "CH",
             "the", "ch", "ch", "ch", "CH", "Ch", "bg", "bg", "BG"]


def test_freq_of_section_8_1_3(tmp_path: Path) -> None:
    seq = tmp_path / "part.seq"
    tax = tmp_path / "case.tax"
    seq.write_text("".join(" ".join(word) + "\n" for word in TABLE_8_1))
    tax.write_text("".join(f"{c} {c}'\n{c.upper()} {c}'\n" for c in "thecbg"))
    out = mine_files(seq, tax, MiningParams(1, 0, 3, occurrences=True))
    freq = dict(zip(out.patterns["pattern"], out.patterns["support"].astype(int)))
    assert freq["t h e"] == 6
    assert freq["t' h e"] == 10
    assert freq["b' g'"] == 3
