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
import logging
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path

from hipocp.errors import (
    EXIT_BUG,
    EXIT_FAILED_INSTANTS,
    EXIT_INPUT,
    EXIT_OK,
    EXIT_RESERVES,
    Interrupted,
    interruptible,
)

MODES = ("coupled", "rigid", "uncoupled")
#: Most instants a script solves over one stance (a stance of 1 s at 10 kHz); more is a typo.
MAX_INSTANTS = 10_000


def add_out(
    parser: argparse.ArgumentParser, *, default: Path | None = None, what: str = "output folder"
) -> None:
    """``--out``: where the outputs go; required when ``default`` is ``None``."""
    if default is None:
        parser.add_argument("--out", type=Path, required=True, help=what)
    else:
        parser.add_argument("--out", type=Path, default=default, help=f"{what} ({default})")


def add_instants(parser: argparse.ArgumentParser, *, default: int = 101) -> None:
    """``--instants``: number of instants over stance, evenly spaced in time (2 to
    :data:`MAX_INSTANTS`)."""
    parser.add_argument(
        "--instants",
        type=bounded_int(2, MAX_INSTANTS),
        default=default,
        metavar="N",
        help=f"instants over stance, 2 to {MAX_INSTANTS} ({default})",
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


# ---------------------------------------------------------------- checked values, exit codes


def bounded_int(low: int, high: int) -> Callable[[str], int]:
    """An argparse ``type``: an integer from ``low`` to ``high`` (a usage error otherwise)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value} is not from {low} to {high}")
        return value

    parse.__name__ = "integer"
    return parse


def bounded_float(
    low: float, high: float = float("inf"), *, open_low: bool = False
) -> Callable[[str], float]:
    """An argparse ``type``: a finite number in ``[low, high]`` (``(low, high]`` with
    ``open_low``)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        below = value <= low if open_low else value < low
        if not (value == value and abs(value) != float("inf")) or below or value > high:
            what = f"above {low:g}" if open_low else f"at least {low:g}"
            upper = f" and at most {high:g}" if high != float("inf") else ""
            raise argparse.ArgumentTypeError(f"{text} is not {what}{upper}")
        return value

    parse.__name__ = "number"
    return parse


def add_debug(parser: argparse.ArgumentParser) -> None:
    """``--debug``: show the traceback behind an error message."""
    parser.add_argument("--debug", action="store_true", help="on an error, print the traceback too")


def add_allow_implausible(parser: argparse.ArgumentParser) -> None:
    """``--allow-implausible``: solve input that fails the plausibility checks
    (:mod:`hipocp.plausibility`) instead of refusing it."""
    parser.add_argument(
        "--allow-implausible",
        action="store_true",
        help="solve input that fails the plausibility checks (angles outside the model's "
        "ranges, GRF outside 0.3-5 body weights) instead of refusing it",
    )


def add_input_checks(parser: argparse.ArgumentParser) -> None:
    """``--allow-implausible`` and ``--fill-gaps`` (NaN or missing samples in the stance)."""
    add_allow_implausible(parser)
    parser.add_argument(
        "--fill-gaps",
        action="store_true",
        help="interpolate NaN or missing samples inside the stance instead of refusing them",
    )


def add_cartilage_units(parser: argparse.ArgumentParser) -> None:
    """``--cartilage-units``: the length unit of cartilage mesh files."""
    parser.add_argument(
        "--cartilage-units",
        choices=["mm", "m"],
        default="mm",
        help="length unit of the cartilage mesh files (mm)",
    )


def add_cutoffs(parser: argparse.ArgumentParser, *, kinematics_hz: float = 6.0) -> None:
    """``--kinematics-cutoff`` and ``--grf-cutoff``: low-pass cut-offs (Hz), 0 for none."""
    for name, default in (("kinematics", kinematics_hz), ("grf", 0.0)):
        parser.add_argument(
            f"--{name}-cutoff",
            type=bounded_float(0.0),
            default=default,
            help=f"low-pass cut-off of the {name.replace('grf', 'GRF')} (Hz); 0 for none "
            f"({default:g})",
        )


def outcome_code(*summaries: dict) -> int:
    """Exit code of finished solves from their summaries (:meth:`Results.summary`):
    4 when an instant failed, 5 when all solved but reserves are flagged, else 0."""
    if any(s.get("instants_failed") for s in summaries):
        return EXIT_FAILED_INSTANTS
    if any(s.get("reserves_flagged") for s in summaries):
        return EXIT_RESERVES
    return EXIT_OK


class OnceFilter(logging.Filter):
    """Let each kind of message through once: a warning repeated by every instant, solve or
    worker of a run is printed the first time only.

    A kind is the message's template and the first thing it names (its first argument: the
    file, model or object), so ``"%s: coordinates outside the ranges ..."`` about one source
    is printed once even when the values it lists change from instant to instant.
    """

    def __init__(self):
        super().__init__()
        self.seen: set[tuple[int, str, str]] = set()

    def filter(self, record: logging.LogRecord) -> bool:
        args = record.args if isinstance(record.args, tuple) else ()
        key = (record.levelno, str(record.msg), str(args[0]) if args else "")
        if key in self.seen:
            return False
        self.seen.add(key)
        return True


def warn_once(logger: str = "hipocp") -> OnceFilter:
    """Print each message of ``logger`` once in this process (the problem scripts do, through
    :func:`run`); returns the filter, which ``logging.getLogger(logger).removeFilter`` undoes.
    """
    log = logging.getLogger(logger)
    for existing in log.filters:
        if isinstance(existing, OnceFilter):
            return existing
    once = OnceFilter()
    log.addFilter(once)
    return once


def run(main: Callable[[Sequence[str] | None], object], argv: Sequence[str] | None = None) -> int:
    """Run a script's ``main(argv)`` and return its exit code (see :mod:`hipocp.errors`).

    ``main`` returns a summary dict; its ``"exit_code"`` (default 0) is the code. An input
    error (:class:`ValueError`, :class:`OSError`) prints one line naming the culprit and
    returns 3; Ctrl-C / SIGTERM print one line saying what was kept and return 130 / 143; any
    other exception is a bug (one line, 1). ``--debug`` adds the traceback.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    prog = Path(sys.argv[0]).name or "hipocp"
    debug = "--debug" in argv
    once = warn_once()
    try:
        return _run(main, argv, prog=prog, debug=debug)
    finally:
        logging.getLogger("hipocp").removeFilter(once)


def _run(main, argv, *, prog: str, debug: bool) -> int:
    try:
        with interruptible():
            value = main(argv)
    except Interrupted as err:
        kept = getattr(err, "kept", None) or "nothing was written"
        print(f"{prog}: {err}; {kept}", file=sys.stderr)
        return err.exit_code
    except (ValueError, OSError) as err:
        if debug:
            traceback.print_exc()
        print(f"{prog}: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_INPUT
    except Exception as err:  # noqa: BLE001 - a bug: say so in one line, traceback on request
        if debug:
            traceback.print_exc()
        hint = "" if debug else " (run with --debug for the traceback)"
        print(
            f"{prog}: internal error: {type(err).__name__}: {_one_line(err)}{hint}", file=sys.stderr
        )
        return EXIT_BUG
    if isinstance(value, dict):
        value = [value]
    if isinstance(value, list):
        return max(
            (int(v.get("exit_code", EXIT_OK)) for v in value if isinstance(v, dict)),
            default=EXIT_OK,
        )
    return EXIT_OK


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split())
    return text if len(text) <= 600 else text[:597] + "..."
