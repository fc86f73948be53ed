"""Paths of the test fixtures and of the oracles' own test files."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

FIXTURES = Path(__file__).resolve().parent / "fixtures"
OPENFAST_FIXTURES = ("AOC_WSt.out", "AOC_WSt.outb", "DLC1.1_0_NREL5MW_OC3_spar_0.outb", "Test2.outb")


def wetb_file(*parts: str) -> Path:
    """A file shipped in the installed wetb package (the HAWC2/gtsdf oracle, test-time only)."""
    return Path(str(resources.files("wetb").joinpath(*parts)))


def hawc2io(name: str) -> Path:
    return wetb_file("hawc2", "tests", "test_files", "hawc2io", name)


def gtsdf_test_file() -> Path:
    return wetb_file("gtsdf", "tests", "test_files", "test.hdf5")
