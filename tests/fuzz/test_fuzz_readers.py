"""A bounded, deterministic run of the reader fuzzer (tests/fuzz/fuzz_readers.py), and its findings as regressions.

``make fuzz`` runs the same target for ``FUZZ_SECONDS``; here it is 2,000
executions from a fixed seed over the seed corpus (a few seconds).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from breakline.errors import InputError
from breakline.io import read_las

pytest.importorskip("atheris")

HERE = Path(__file__).parent
TARGET = HERE / "fuzz_readers.py"
CORPUS = HERE / "corpus"


def _fuzz(tmp_path: Path, *flags: str) -> subprocess.CompletedProcess[str]:
    corpus = tmp_path / "corpus"
    subprocess.run([sys.executable, str(TARGET), "--seed-corpus", str(corpus)], check=True, capture_output=True)
    return subprocess.run(
        [
            sys.executable,
            str(TARGET),
            *flags,
            "-timeout=20",
            "-rss_limit_mb=3000",
            f"-artifact_prefix={tmp_path}/",
            str(corpus),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )


def test_bounded_fuzz_run_finds_nothing(tmp_path: Path) -> None:
    run = _fuzz(tmp_path, "-runs=2000", "-seed=1")
    assert run.returncode == 0, run.stderr[-4000:]
    assert "Done 2000 runs" in run.stderr
    assert not list(tmp_path.glob("crash-*")) and not list(tmp_path.glob("timeout-*"))


def test_the_target_reports_an_exception_that_is_not_a_breakline_error(tmp_path: Path) -> None:
    # the oracle can fail: a LAS file that laspy reads with a ValueError, with the reader's refusal undone
    data = (CORPUS / "las-compressed-format-without-laszip-vlr").read_bytes()
    probe = tmp_path / "probe.py"
    probe.write_text(
        "import sys, breakline.io.las as las\n"
        "las._PARSE_ERRORS = (OSError,)\n"
        f"sys.path.insert(0, {str(HERE)!r})\n"
        "import fuzz_readers\n"
        f"fuzz_readers.one_input({data!r})\n"
    )
    run = subprocess.run([sys.executable, str(probe)], capture_output=True, text=True, timeout=120)
    assert run.returncode != 0 and "ValueError: VLR 'LasZipVlr' could not be found" in run.stderr


def test_las_with_a_compressed_format_and_no_laszip_vlr_is_an_input_error(tmp_path: Path) -> None:
    # found by the fuzzer: laspy raised ValueError (a 500 over HTTP, a traceback in the CLI)
    p = tmp_path / "bad.las"
    p.write_bytes((CORPUS / "las-compressed-format-without-laszip-vlr").read_bytes()[1:])
    with pytest.raises(InputError, match="cannot read LAS file"):
        read_las(p)
