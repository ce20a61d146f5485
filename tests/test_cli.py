"""The shared command-line options of the problem scripts (hipocp.cli)."""

import argparse
import logging
from pathlib import Path

import pytest

from hipocp import cli
from hipocp.objectives import BUILTIN_TERMS
from hipocp.studies.cluster import cluster_options


def parser(*adders) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="script", exit_on_error=False)
    for add in adders:
        add(ap)
    return ap


def test_defaults_and_values():
    ap = parser(
        lambda p: cli.add_instants(p, default=14),
        lambda p: cli.add_objective(p, default="activation_cubed", why="as the paper"),
        lambda p: cli.add_out(p, default=Path("results/x")),
        cli.add_trial,
        cli.add_mode,
        cli.add_equilibrium,
        cli.add_progress,
        cli.add_no_figures,
    )
    args = ap.parse_args([])
    assert args.instants == 14
    assert args.objective == "activation_cubed"
    assert args.out == Path("results/x")
    assert args.trial is None and args.mode == "coupled" and args.equilibrium == "leg"
    assert not args.no_progress and not args.no_figures
    args = ap.parse_args(["--instants", "7", "--objective", "min_max", "--mode", "rigid"])
    assert (args.instants, args.objective, args.mode) == (7, "min_max", "rigid")


def test_help_states_the_defaults():
    ap = parser(
        lambda p: cli.add_objective(p, default="activation_squared", why="as OpenSim"),
        lambda p: cli.add_instants(p, default=81),
    )
    text = " ".join(ap.format_help().split())
    assert "default activation_squared, as OpenSim" in text
    assert "(81)" in text


def test_objective_choices_are_the_builtin_terms():
    ap = parser(cli.add_objective)
    for name in BUILTIN_TERMS:
        assert ap.parse_args(["--objective", name]).objective == name
    with pytest.raises(argparse.ArgumentError, match="invalid choice"):
        ap.parse_args(["--objective", "stress_cubed"])


def test_out_without_default_is_required(capsys):
    ap = argparse.ArgumentParser(prog="script")
    cli.add_out(ap)
    with pytest.raises(SystemExit):
        ap.parse_args([])
    assert "--out" in capsys.readouterr().err
    assert ap.parse_args(["--out", "d"]).out == Path("d")


def test_cluster_options_round_trip():
    ap = parser(lambda p: cli.add_cluster(p, workers=3))
    options = cluster_options(ap.parse_args([]))
    assert (options.workers, options.threads, options.scheduler) == (3, 1, None)
    options = cluster_options(
        ap.parse_args(["--scheduler", "tcp://h:8786", "--scheduler-timeout", "2"])
    )
    assert options.scheduler == "tcp://h:8786" and options.timeout_s == 2.0


def test_repeated_warnings_are_printed_once(caplog):
    log = logging.getLogger("hipocp")
    once = cli.warn_once()
    try:
        assert cli.warn_once() is once  # installed once
        with caplog.at_level(logging.WARNING, logger="hipocp"):
            for _ in range(3):
                log.warning("%s: takes its torque from %r", "loads.xml", "left_foot_torque_")
            for value in (1.0, 2.0):  # the same kind about the same source, other values
                log.warning("%s: outside its range: %s", "coordinates", value)
            log.warning("%s: outside its range: %s", "other.mot", 3.0)  # another source
            log.warning("another message")
        messages = [r.getMessage() for r in caplog.records]
        assert messages == [
            "loads.xml: takes its torque from 'left_foot_torque_'",
            "coordinates: outside its range: 1.0",
            "other.mot: outside its range: 3.0",
            "another message",
        ]
    finally:
        log.removeFilter(once)
