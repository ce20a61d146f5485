"""Summaries count solved instants only; exit codes follow failed instants and reserves."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hipocp import cli
from hipocp.errors import EXIT_FAILED_INSTANTS, EXIT_OK, EXIT_RESERVES
from hipocp.problem import default_problem
from hipocp.results import compare
from hipocp.solve import solve


@pytest.fixture(scope="module")
def solved():
    return solve(default_problem(n_instants=6), progress=False)  # coupled


def test_peaks_are_over_solved_instants_only(solved):
    k = int(np.argmax(solved.hcf_magnitude_n))
    records = list(solved.records)
    records[k] = replace(records[k], solved=False, reason="marked failed for the test")
    marked = replace(solved, records=tuple(records))
    s = marked.summary()
    others = np.delete(solved.hcf_magnitude_n, k)
    assert s["peaks_over_instants"] == 5 and s["instants_failed"] == 1
    assert s["peak_hcf_n"] == pytest.approx(others.max())
    assert s["peak_hcf_n"] < solved.summary()["peak_hcf_n"]
    assert cli.outcome_code(s) == EXIT_FAILED_INSTANTS
    assert cli.outcome_code(solved.summary()) == EXIT_OK
    cmp = compare(marked, solved)
    assert cmp["compared_instants"] == 5


def test_large_reserves_are_flagged_with_exit_5():
    cheap = default_problem(n_instants=3, mode="rigid").with_options(reserve_weight=1e-6)
    s = solve(cheap, progress=False).summary()
    assert s["instants_failed"] == 0
    assert s["reserves_flagged"] and s["max_reserve_bwm"] > s["reserve_limit_bwm"]
    assert cli.outcome_code(s) == EXIT_RESERVES
    dear = default_problem(n_instants=3, mode="rigid").with_options(reserve_weight=1e6)
    s = solve(dear, progress=False).summary()
    assert not s["reserves_flagged"] and cli.outcome_code(s) == EXIT_OK
