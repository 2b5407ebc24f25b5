"""Work a command cannot finish is refused (or capped where the answer is the same) before it starts, with what to
change; options that would silently mean something else are refused; spill files never land in the working folder.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pylogmine.errors import OptionError
from pylogmine.sequences import counting
from pylogmine.sequences.counting import MiningParams
from pylogmine.sequences.from_files import mine_files
from pylogmine.sequences.session import close_private, private_connection
from pylogmine.summary import integrated, store


def _cli(args: list[str]):
    from pylogmine.cli import _register_commands
    from pylogmine.cli.app import app

    _register_commands()
    return CliRunner().invoke(app, args)


@pytest.fixture
def small(tmp_path: Path) -> tuple[Path, Path]:
    seq = tmp_path / "d.seq"
    seq.write_text("a b a b c\nb a b\na b c a\n")
    tax = tmp_path / "t.tax"
    tax.write_text("a X\nb X\nc Y\n")
    return seq, tax


def test_a_gap_past_the_longest_sequence_is_capped(small: tuple[Path, Path]) -> None:
    seq, tax = small
    wide = mine_files(seq, tax, MiningParams(1, 100_000, 2))
    exact = mine_files(seq, tax, MiningParams(1, 3, 2))  # the longest sequence has 5 items: 3 between first and last
    assert wide.rows == exact.rows and len(exact.rows) > 10


def test_too_many_ground_patterns_are_refused_with_settings_that_fit(small, monkeypatch) -> None:
    seq, tax = small
    # 12 items x 3^2 gap choices = 108 ground patterns of length 3 at gap 2; allow 50
    monkeypatch.setattr(counting, "MAX_GROUND_TUPLES", 50)
    with pytest.raises(OptionError) as caught:
        mine_files(seq, tax, MiningParams(1, 2, 3))
    assert str(caught.value) == (
        "--gap 2 --max-len 3 would start from up to 108 ground patterns (12 items x 3^2 gap choices; at most 50): "
        "use --max-len 2 or --gap 1"
    )
    assert counting.ground_tuples(303_380, 8, 6) == 17_914_285_620  # the real 2018 log's --gap 8 --max-len 6


def test_max_len_past_128_bits_says_the_longest_that_fits(small) -> None:
    seq, tax = small
    result = _cli(["mine", "--sequences", str(seq), "--taxonomy", str(tax), "--min-support", "1", "--max-len", "50",
                   "--patterns", str(seq.with_suffix(".tsv"))])
    assert result.exit_code == 1
    assert "--max-len 50 is too long for 5 taxonomy nodes" in result.output
    assert "--max-len can be at most 42" in " ".join(result.output.split())


def test_mine_json(small, tmp_path) -> None:
    seq, tax = small
    result = _cli(["mine", "--sequences", str(seq), "--taxonomy", str(tax), "--min-support", "2", "--gap", "1",
                   "--patterns", str(tmp_path / "p.tsv"), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert (report["sequences"], report["items"], report["taxonomy_nodes"]) == (3, 12, 5)
    assert report["patterns"] == len((tmp_path / "p.tsv").read_text().splitlines()) > 0


@pytest.mark.parametrize(("option", "message"), [
    (["--budget", "-5"], "--budget must be a positive number, got -5.0"),
    (["--budget", "nan"], "--budget must be a positive number, got nan"),
    (["--k", "2", "--time-limit", "nan"], "--time-limit must be a positive number of seconds, got nan"),
])
def test_summary_options_that_would_mean_something_else(option, message, small) -> None:
    seq, tax = small
    result = _cli(["summarize", "--sequences", str(seq), "--taxonomy", str(tax), "--length", "2", "--method",
                   "knapsack", *option])
    assert result.exit_code == 1 and result.output.count("\n") == 1, result.output
    assert message in result.output


def test_mixed_lengths_need_a_window_length(small) -> None:
    seq, tax = small
    summary = seq.with_name("s.tsv")
    summary.write_text("X X\t4\n")
    for command in (["score-summary", "--summary", str(summary)], ["summarize", "--k", "2"]):
        result = _cli([*command, "--sequences", str(seq), "--taxonomy", str(tax)])
        assert result.exit_code == 1, result.output
        assert f"{seq}: the lines have 3 to 5 items" in " ".join(result.output.split())
        assert "give --length L" in " ".join(result.output.split())
    scored = _cli(["score-summary", "--summary", str(summary), "--sequences", str(seq), "--taxonomy", str(tax),
                   "--length", "2", "--json"])
    measures = json.loads(scored.output)
    # 9 windows of 2; the 6 without c (ab ba ab, ba ab, ab) are under X X
    assert (measures["n"], measures["coverage"]) == (9, 6)
    result = _cli(["summarize", "--sequences", str(seq), "--taxonomy", str(tax), "--length", "9", "--k", "2"])
    assert result.exit_code == 1 and "no line has 9 or more items" in result.output


def test_summary_work_is_estimated_before_it_starts(small, monkeypatch) -> None:
    seq, tax = small
    monkeypatch.setattr(store, "MAX_POSTING_ROWS", 10)
    result = _cli(["summarize", "--sequences", str(seq), "--taxonomy", str(tax), "--length", "3", "--k", "2"])
    assert result.exit_code == 1
    # 4 distinct windows of 3 (aba bab abc bca), each item under itself and one class: 2 rows an item
    assert "D's 4 distinct elements of up to 3 items need 24 (element, position, class) rows" in " ".join(
        result.output.split())
    monkeypatch.setattr(store, "MAX_POSTING_ROWS", 10**9)
    monkeypatch.setattr(store, "MAX_GENERALISATIONS", 10)
    result = _cli(["summarize", "--sequences", str(seq), "--taxonomy", str(tax), "--length", "3", "--k", "2",
                   "--candidates", "5"])
    assert result.exit_code == 1 and "generalise into about 32 candidate patterns" in result.output  # 2^3 each
    monkeypatch.setattr(integrated, "MAX_BYTES", 1000)
    result = _cli(["summarize", "--sequences", str(seq), "--taxonomy", str(tax), "--length", "3", "--k", "2"])
    assert result.exit_code == 1 and "stopped at its memory bound" in result.output


def test_the_search_stops_at_its_measured_memory_too(small, monkeypatch) -> None:
    """The estimate leaves out Python's own cost per probed pattern (windows of 10 on one match held 4.8 GB at an
    estimate under 2 GB): the process's peak growth is checked as well. Here it is made to grow 3 GB at the first
    check, with an estimate far below the bound."""
    seq, tax = small
    peaks = iter([10**9, 4 * 10**9])
    monkeypatch.setattr(integrated, "_peak_rss", lambda: next(peaks, 4 * 10**9))
    monkeypatch.setattr(integrated, "RSS_EVERY", 1)
    result = _cli(["summarize", "--sequences", str(seq), "--taxonomy", str(tax), "--length", "3", "--k", "2"])
    assert result.exit_code == 1 and "stopped at its memory bound (2 GB) after counting 1 patterns" in result.output
    monkeypatch.setattr(integrated, "_peak_rss", lambda: 10**9)  # no growth: the same search ends normally
    assert _cli(["summarize", "--sequences", str(seq), "--taxonomy", str(tax), "--length", "3", "--k", "2"]
                ).exit_code == 0


def test_spill_files_go_to_the_system_temp_dir_and_are_removed(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    con = private_connection()
    spill = Path(con.execute("select current_setting('temp_directory')").fetchone()[0])
    assert spill.parent == Path(tempfile.gettempdir()) and spill.name.startswith("pylogmine-spill-") and spill.exists()
    close_private(con)
    assert not (tmp_path / ".tmp").exists()  # the folder itself goes at exit: the Ctrl-C test sees it gone


def test_the_first_ctrl_c_stops_a_long_count_at_once(tmp_path: Path) -> None:
    import random
    import signal
    import subprocess
    import sys
    import time

    rng = random.Random(0)
    seq = tmp_path / "big.seq"
    seq.write_text("".join(" ".join(f"i{rng.randrange(300)}" for _ in range(150)) + "\n" for _ in range(2000)))
    tax = tmp_path / "big.tax"
    tax.write_text("".join(f"i{i} c{i % 30}\nc{i % 30} r{i % 3}\n" for i in range(300)))
    temp = tmp_path / "temp"
    temp.mkdir()
    env = {**os.environ, "TMPDIR": str(temp)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "pylogmine", "mine", "--sequences", str(seq), "--taxonomy", str(tax),
         "--min-support", "1", "--gap", "3", "--max-len", "4", "--patterns", str(tmp_path / "p.tsv")],
        stderr=subprocess.PIPE, text=True, env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # a background runner ignores SIGINT
    )
    deadline = time.time() + 120
    while not any(temp.glob("pylogmine-spill-*")) and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)  # the counting has started once its private database exists
    time.sleep(1.0)
    assert proc.poll() is None, "the count ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    sent = time.time()
    _, stderr = proc.communicate(timeout=30)
    assert time.time() - sent < 10  # within a second on an idle machine; the slack is for a loaded one
    assert proc.returncode == 130, stderr
    assert stderr.strip() == "interrupted"
    assert not (tmp_path / "p.tsv").exists() and not list(temp.glob("pylogmine-spill-*"))
