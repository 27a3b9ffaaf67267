"""Shared test fixtures."""

import os
from pathlib import Path

import pytest

from slv_mdao.testing import PAPER_CASE

os.environ.setdefault("OPENMDAO_REPORTS", "0")


@pytest.fixture(scope="session")
def paper_case():
    """The paper's case, loaded once."""
    from slv_mdao.case import load_case

    return load_case(PAPER_CASE)


@pytest.fixture(scope="session")
def paper_case_path():
    """Path of the paper's case file."""
    return PAPER_CASE


@pytest.fixture(scope="session")
def small_run_dir(paper_case, tmp_path_factory):
    """One small finished GA run folder (10 x 3) shared by the history, figure and report
    tests; tests that change a run folder copy it first."""
    from slv_mdao.optimization.run import optimize

    out = tmp_path_factory.mktemp("small_run")
    optimize(paper_case, pop_size=10, generations=3, out_dir=out, progress=False)
    return out


def _tree(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``folder``: relative path -> (size, mtime in ns)."""
    if not folder.exists():
        return {}
    return {
        str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture
def refused(capsys):
    """Run ``slv-mdao ARGV`` in-process on bad input and assert the one-line refusal.

    ``refused(argv, *needles, code=2, untouched=(), absent=())`` asserts the exit code, that
    stderr holds exactly one non-empty line and no traceback, that the line contains every
    needle (the field or flag and its value), that every folder of ``untouched`` is
    unchanged (same files, sizes and times) and that no path of ``absent`` exists
    afterwards. It returns the line.
    """
    from slv_mdao.cli.main import main

    def run(argv, *needles, code=2, untouched=(), absent=()):
        before = {Path(f): _tree(Path(f)) for f in untouched}
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse
            rc = exc.code
        out, err = capsys.readouterr()
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert rc == code, f"exit {rc}, expected {code}; stderr: {err!r}"
        assert "Traceback" not in out + err, err
        assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}: {err!r}"
        for needle in needles:
            assert str(needle) in lines[0], f"{needle!r} not in {lines[0]!r}"
        for folder, tree in before.items():
            assert _tree(folder) == tree, f"{folder} changed"
        for path in absent:
            assert not Path(path).exists(), f"{path} was written"
        return lines[0]

    return run
