"""The one reader of .seq, .tax and pattern lists: every command refuses the same malformed files, with file and line.

`a<TAB>b  c` (a tab inside an item, two spaces) and a cyclic taxonomy (`a A` / `A a`) were accepted by the summary
commands' own lax reader (a cyclic taxonomy gave accuracy 1.0) while `mine` refused them; a count of -3 in a summary
gave accuracy -1.5. Each case here goes through the command line, as a user meets it.
"""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from pylogmine.sequences import formats
from pylogmine.summary import store


def _cli(args: list[str]):
    from pylogmine.cli import _register_commands
    from pylogmine.cli.app import app

    _register_commands()
    return CliRunner().invoke(app, args)


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    good = {
        "seq": "a b c\nb c a\na b c\n",
        "tax": "a A\nb A\n",
        "summary": "A A c\t2\n",
    }
    paths = {}
    for name, text in good.items():
        paths[name] = tmp_path / f"good.{name}"
        paths[name].write_text(text)
    return paths


def _commands(seq: Path, tax: Path, summary: Path, out: Path) -> dict[str, list[str]]:
    return {
        "mine": ["mine", "--sequences", str(seq), "--taxonomy", str(tax), "--min-support", "1", "--patterns", str(out)],
        "summarize": ["summarize", "--sequences", str(seq), "--taxonomy", str(tax), "--k", "2", "--length", "3"],
        "score-summary": ["score-summary", "--summary", str(summary), "--sequences", str(seq), "--taxonomy", str(tax),
                          "--length", "3"],
    }


def _one_line_error(result, expected: str) -> None:
    assert result.exit_code == 1, result.output
    assert result.output.count("\n") == 1 and "Traceback" not in result.output, result.output
    assert " ".join(expected.split()) in " ".join(result.output.split()), result.output


def test_the_good_files_pass_every_command(files: dict[str, Path], tmp_path: Path) -> None:
    for name, args in _commands(files["seq"], files["tax"], files["summary"], tmp_path / "o.tsv").items():
        result = _cli(args)
        assert result.exit_code == 0, (name, result.output)


@pytest.mark.parametrize("command", ["mine", "summarize", "score-summary"])
def test_a_tab_and_two_spaces_in_a_sequence_are_refused(command: str, files: dict[str, Path], tmp_path: Path) -> None:
    bad = tmp_path / "bad.seq.gz"  # gzipped: the same reader, the same message
    bad.write_bytes(gzip.compress(b"a b c\na\tb  c\n"))
    result = _cli(_commands(bad, files["tax"], files["summary"], tmp_path / "o.tsv")[command])
    _one_line_error(result, f"{bad}:2: empty item")


@pytest.mark.parametrize("command", ["mine", "summarize", "score-summary"])
def test_a_cyclic_taxonomy_is_refused(command: str, files: dict[str, Path], tmp_path: Path) -> None:
    cyclic = tmp_path / "cyclic.tax"
    cyclic.write_text("a A\nA a\n")
    result = _cli(_commands(files["seq"], cyclic, files["summary"], tmp_path / "o.tsv")[command])
    _one_line_error(result, f"{cyclic}:1: the taxonomy has a cycle")
    assert not (tmp_path / "o.tsv").exists()


@pytest.mark.parametrize("command", ["mine", "summarize", "score-summary"])
def test_a_cycle_below_a_root_is_named(command: str, files: dict[str, Path], tmp_path: Path) -> None:
    """A cycle whose nodes have a parent outside it (A -> Top): the ancestors of a cycle are left over too, and a
    search that walked up from them ended at the root with a StopIteration traceback."""
    cyclic = tmp_path / "above.tax"
    cyclic.write_text("a X\nX Y\nY X\nX Top\nb Top\n")  # Top sorts before X and Y
    result = _cli(_commands(files["seq"], cyclic, files["summary"], tmp_path / "o.tsv")[command])
    _one_line_error(result, f"{cyclic}:2: the taxonomy has a cycle X -> Y -> X (lines 2, 3)")
    assert not (tmp_path / "o.tsv").exists()


def test_find_cycle_names_the_cycle_not_what_is_above_it() -> None:
    assert formats.find_cycle([("a", "X"), ("X", "Y"), ("Y", "Z"), ("Z", "X"), ("Z", "Top"), ("Top", "Root")]) \
        == ["Z", "X", "Y", "Z"]  # each node's parent follows it
    assert formats.find_cycle([("a", "A"), ("A", "Top")]) is None


@pytest.mark.parametrize(("line", "message"), [
    ("a b c\t-3", ":1: the count must be a non-negative integer, got '-3'"),
    ("a b c\t1.5", ":1: the count must be a non-negative integer, got '1.5'"),
    ("a\tb  c", ":1: the count must be a non-negative integer, got 'b  c'"),
    ("a  b\t3", ":1: empty item"),
    ("a b c", ":1: expected `items<TAB>count`"),
])
def test_a_summary_line_is_checked(line: str, message: str, files: dict[str, Path], tmp_path: Path) -> None:
    summary = tmp_path / "s.tsv"
    summary.write_text(line + "\n")
    result = _cli(_commands(files["seq"], files["tax"], summary, tmp_path / "o.tsv")["score-summary"])
    _one_line_error(result, f"{summary}{message}")


def test_empty_inputs(files: dict[str, Path], tmp_path: Path) -> None:
    empty = tmp_path / "empty.seq"
    empty.write_text("\n\n")
    for name, args in _commands(empty, files["tax"], files["summary"], tmp_path / "o.tsv").items():
        _one_line_error(_cli(args), f"{empty}: no sequences")
    nothing = tmp_path / "nothing.tsv"
    nothing.write_text("")
    _one_line_error(_cli(_commands(files["seq"], files["tax"], nothing, tmp_path / "o.tsv")["score-summary"]),
                    f"{nothing}: the summary has no tuples")


def test_deep_and_wide_taxonomies_are_refused_before_any_closure(tmp_path: Path) -> None:
    chain = tmp_path / "chain.tax"
    chain.write_text("".join(f"n{i} n{i + 1}\n" for i in range(5000)))
    with pytest.raises(formats.InputError, match=r"chain.tax:4936: the taxonomy is more than 64 levels deep above 'n4935'"):
        formats.taxonomy_edges(chain)
    wide = tmp_path / "wide.tax"
    wide.write_text("".join(f"a P{i}\n" for i in range(3000)))
    with pytest.raises(formats.InputError, match=r"wide.tax:65: 'a' has 3,000 parents \(at most 64\)"):
        store.read_taxonomy(wide)
    # the limits themselves are allowed
    ok = tmp_path / "ok.tax"
    ok.write_text("".join(f"n{i} n{i + 1}\n" for i in range(64)) + "".join(f"n0 Q{i}\n" for i in range(63)))
    assert len(formats.taxonomy_edges(ok)) == 127


def test_writer_and_reader_round_trip(tmp_path: Path) -> None:
    rows = [("kick#75#105 turn#?", 12), ("dash#Low#Fwd", 0)]
    for name in ("p.tsv", "p.tsv.gz"):
        assert formats.write_patterns(rows, tmp_path / name) == 2
        assert formats.read_patterns(tmp_path / name) == rows
    assert (tmp_path / "p.tsv.gz").read_bytes()[:2] == b"\x1f\x8b"


def test_sequences_encode_as_ids_of_first_appearance_with_empty_lines_kept(tmp_path: Path) -> None:
    path = tmp_path / "s.seq"
    path.write_text("b a b\n\nc a\nd\n")
    vocabulary = formats.Vocabulary()
    vocabulary.id("a")  # already known (as a taxonomy read first would make it): keeps its id
    encoded = formats.read_sequences(path, vocabulary)
    assert vocabulary.ids == {"a": 1, "b": 2, "c": 3, "d": 4}
    # one row per item: (line - 1, position in its line, id); the empty line 2 is a sequence without rows
    assert list(zip(encoded.sid.tolist(), encoded.pos.tolist(), encoded.item.tolist())) == [
        (0, 0, 2), (0, 1, 1), (0, 2, 2), (2, 0, 3), (2, 1, 1), (3, 0, 4)]
    assert encoded.n_sequences == 4
    assert {encoded.sid.dtype, encoded.pos.dtype, encoded.item.dtype} == {np.dtype("uint32")}


def test_file_mode_renders_the_closure_without_the_shipped_domain(monkeypatch) -> None:
    """`mine` on files needs only sql/sequences/taxonomy_closure.sql: loading and checking the shipped domain file
    (its expressions through sqlglot) cost the command 0.1 s of start-up for nothing."""
    from pylogmine import views
    from pylogmine.sequences.session import closure_sql

    def refuse() -> None:
        raise AssertionError("the shipped domain file was loaded")

    monkeypatch.setattr(views, "_default_domain", refuse)
    sql = closure_sql("_mine_edge")
    assert "_mine_edge" in sql and "recursive" in sql
