"""The LASH/DESQ fixture of ../shared/data/sequences: both reference pattern files, line for line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from pylogmine.sequences.counting import MiningParams
from pylogmine.sequences.formats import read_patterns
from pylogmine.sequences.from_files import mine_files


@pytest.mark.parametrize(
    "reference, min_support, gap",
    [("hh_s300_g0_l3.tsv.gz", 300, 0), ("hh_s150_g1_l3.tsv.gz", 150, 1)],
)
def test_reference_patterns(shared_data: Path, tmp_path: Path, reference: str, min_support: int, gap: int) -> None:
    folder = shared_data / "sequences"
    out = mine_files(folder / "hh.seq.gz", folder / "hh.tax.gz", MiningParams(min_support, gap, 3))
    assert out.stats.n_sequences == 2002
    assert out.stats.n_items == 293825
    written = tmp_path / "out.tsv"
    out.write(written)
    assert read_patterns(written) == read_patterns(folder / reference)


def test_cli_file_mode(shared_data: Path, tmp_path: Path) -> None:
    folder = shared_data / "sequences"
    out = tmp_path / "patterns.tsv"
    result = subprocess.run(
        [sys.executable, "-m", "pylogmine", "mine", "--sequences", str(folder / "hh.seq.gz"),
         "--taxonomy", str(folder / "hh.tax.gz"), "--min-support", "300", "--gap", "0", "--max-len", "3",
         "--patterns", str(out)],
        capture_output=True, text=True, timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert out.read_bytes() == _gunzip(folder / "hh_s300_g0_l3.tsv.gz")


def test_cli_reports_bad_line(tmp_path: Path) -> None:
    (tmp_path / "x.seq").write_text("a b\na  b\n")
    (tmp_path / "x.tax").write_text("a X\n")
    result = subprocess.run(
        [sys.executable, "-m", "pylogmine", "mine", "--sequences", str(tmp_path / "x.seq"),
         "--taxonomy", str(tmp_path / "x.tax"), "--min-support", "1", "--gap", "0", "--max-len", "2",
         "--patterns", str(tmp_path / "o.tsv")],
        capture_output=True, text=True, timeout=120,
    )
    assert result.returncode == 1
    assert "x.seq:2: empty item" in result.stderr


def _gunzip(path: Path) -> bytes:
    import gzip

    return gzip.decompress(path.read_bytes())
