"""Shared test fixtures."""

import os
from pathlib import Path

import pytest

os.environ.setdefault("OPENMDAO_REPORTS", "0")

ROOT = Path(__file__).resolve().parents[1]
PAPER_CASE = ROOT / "cases" / "paper_100kg_600km.toml"


@pytest.fixture(scope="session")
def paper_case():
    """The paper's case, loaded once."""
    from slv_mdao.case import load_case

    return load_case(PAPER_CASE)


@pytest.fixture(scope="session")
def paper_case_path():
    """Path of the paper's case file."""
    return PAPER_CASE
