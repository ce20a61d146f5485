"""Command-line options shared by the problem scripts.

Each function adds one option (or one group) to an :class:`argparse.ArgumentParser`, with the
same name, type, default and help in every script that takes it::

    ap = argparse.ArgumentParser(description="...")
    add_instants(ap, default=14)
    add_objective(ap, default="stress_squared")
    add_out(ap, default=ROOT / "results" / "walking_default")
    add_cluster(ap)
    add_progress(ap)

The help text of an option states its default, so ``--help`` tells a user what a script does
when run without options.
"""

from __future__ import annotations

import argparse
from pathlib import Path

MODES = ("coupled", "rigid", "uncoupled")


def add_out(
    parser: argparse.ArgumentParser, *, default: Path | None = None, what: str = "output folder"
) -> None:
    """``--out``: where the outputs go; required when ``default`` is ``None``."""
    if default is None:
        parser.add_argument("--out", type=Path, required=True, help=what)
    else:
        parser.add_argument("--out", type=Path, default=default, help=f"{what} ({default})")


def add_instants(parser: argparse.ArgumentParser, *, default: int = 101) -> None:
    """``--instants``: number of instants over stance, evenly spaced in time."""
    parser.add_argument(
        "--instants", type=int, default=default, help=f"instants over stance ({default})"
    )


def add_trial(parser: argparse.ArgumentParser) -> None:
    """``--trial``: a trial table (:func:`hipocp.trial.read_trial_csv`) for the default stance."""
    parser.add_argument(
        "--trial",
        type=Path,
        help="trial table (read_trial_csv) instead of the representative stance",
    )


def add_objective(
    parser: argparse.ArgumentParser, *, default: str = "stress_squared", why: str = ""
) -> None:
    """``--objective``: one built-in term of :data:`hipocp.objectives.BUILTIN_TERMS`.

    ``why`` says where the default comes from (e.g. "as OpenSim's static optimisation").
    """
    from hipocp.objectives import BUILTIN_TERMS

    reason = f", {why}" if why else ""
    parser.add_argument(
        "--objective",
        choices=sorted(BUILTIN_TERMS),
        default=default,
        help=f"built-in objective (default {default}{reason})",
    )


def add_mode(
    parser: argparse.ArgumentParser,
    *,
    default: str | None = "coupled",
    choices: tuple[str, ...] = MODES,
    help: str | None = None,
) -> None:
    """``--mode``: coupled (contact in the NLP), rigid (no translation) or uncoupled."""
    parser.add_argument(
        "--mode",
        choices=list(choices),
        default=default,
        help=help or f"how contact enters the problem: {', '.join(choices)} ({default})",
    )


def add_equilibrium(parser: argparse.ArgumentParser, *, default: str = "leg") -> None:
    """``--equilibrium``: hip moments only, or the whole leg's joint moments too."""
    parser.add_argument(
        "--equilibrium",
        choices=["hip", "leg"],
        default=default,
        help=f"hip only, or hip plus knee/ankle/subtalar/mtp moments ({default})",
    )


def add_progress(parser: argparse.ArgumentParser) -> None:
    """``--no-progress``: hide the progress bar."""
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def add_cluster(parser: argparse.ArgumentParser, *, workers: int = 2) -> None:
    """``--workers``, ``--threads``, ``--scheduler`` and ``--scheduler-timeout`` (Dask).

    Read them back with :func:`hipocp.studies.cluster.cluster_options`.
    """
    group = parser.add_argument_group("Dask")
    group.add_argument(
        "--workers", type=int, default=workers, help=f"local worker processes ({workers})"
    )
    group.add_argument("--threads", type=int, default=1, help="threads per local worker (1)")
    group.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running Dask scheduler (tcp://host:8786) instead of a local cluster",
    )
    group.add_argument(
        "--scheduler-timeout",
        type=float,
        default=10.0,
        metavar="SECONDS",
        help="give up reaching --scheduler after this long (10)",
    )


def add_no_figures(parser: argparse.ArgumentParser) -> None:
    """``--no-figures``: write tables only (figures take most of a short run's time)."""
    parser.add_argument("--no-figures", action="store_true", help="write no figures")
