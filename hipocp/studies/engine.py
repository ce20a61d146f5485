"""Studies of many runs on Dask: one task per run, the NLP built once per worker, results stored
as they arrive.

A study is a module-level function ``fn(**shared, **kwargs)`` and a mapping ``key -> kwargs`` of
its runs. :func:`run_study` submits one Dask task per run (``shared`` data, such as the base
problem, are scattered to the workers once), shows progress as runs finish, keeps going when a
run fails (its reason is recorded) and, with a :class:`ResultStore`, writes each finished run
to its own data-only files at once (:mod:`hipocp.studies.store`: JSON and ``.npz``, never a
pickle) and skips the runs already stored, so that an interrupted study resumes where it
stopped; a stored run that does not read back whole is reported by name and computed again.
Results are written by the client, so workers need no shared file system.

On a worker, :func:`solve_cached` solves a :class:`~hipocp.problem.Problem` with an NLP taken
from a per-worker cache keyed by the problem's :func:`structural_signature`: runs that differ
only in their trial or cartilage material reuse one NLP (see
:meth:`hipocp.nlp.InstantNLP.with_cartilage`). CasADi objects never travel: problems are plain
data and every worker builds what it needs.
"""

from __future__ import annotations

import hashlib
import os
import threading
import time
import uuid
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

from tqdm import tqdm

from hipocp.nlp import InstantNLP
from hipocp.problem import Problem
from hipocp.results import Results
from hipocp.studies.store import KEY as _KEY
from hipocp.studies.store import ResultStore

__all__ = ["ResultStore", "run_study", "solve_cached", "StudyOutcome"]

_CACHE_SIZE = 4


# ---------------------------------------------------------------- worker side


def structural_signature(problem: Problem, *, face_capacity: int | None = None) -> str:
    """Hash of everything that is built into the problem's NLP.

    The model, mode, objective terms, solver options and the cartilage surface, head centre,
    law, clearance and smoothing; not the trial, the number of instants, objective parameter
    values or the cartilage thickness, modulus and Poisson's ratio (parameters of the NLP).
    With ``face_capacity`` (the faces as parameters, :func:`hipocp.nlp.build_instant_nlp`)
    the cartilage's surface, gaps and clearance are parameters too: only its head centre,
    law and smoothing and the capacity are built in.
    """
    import cloudpickle
    import numpy as np

    cart = problem.cartilage
    contact = None
    if cart is not None and face_capacity is not None:
        contact = (
            "faces as parameters",
            int(face_capacity),
            tuple(float(c) for c in cart.head_centre_m),
            cart.law,
            float(cart.smoothing_m),
        )
    elif cart is not None:
        contact = (
            cart.mesh.points_m.tobytes(),
            cart.mesh.faces.tobytes(),
            tuple(float(c) for c in cart.head_centre_m),
            cart.law,
            float(cart.clearance_m),
            float(cart.smoothing_m),
            cart.face_x_m.tobytes(),
            cart.face_gap_m.tobytes(),
            (cart.face_h_m / cart.thickness_m).tobytes(),
            np.ascontiguousarray(cart.face_centres_m).tobytes(),
            cart.face_kappa.tobytes(),
        )
    parts = [_digest(problem.model), _digest(problem.terms), _digest(problem.options)]
    blob = cloudpickle.dumps((parts, problem.mode, contact), protocol=5)
    return hashlib.sha256(blob).hexdigest()[:16]


_DIGESTS: OrderedDict[int, tuple[object, bytes]] = OrderedDict()
_DIGEST_LOCK = threading.Lock()


def _digest(obj) -> bytes:
    """SHA-256 of the pickled ``obj`` (a frozen part of a problem: its model, trial, terms or
    options), remembered by identity for the few objects seen last: a study's runs share
    these parts of its base problem, and pickling the model and trial took about 3 ms per
    run. The object is kept with its digest, so that its identity is not reused."""
    import cloudpickle

    with _DIGEST_LOCK:
        hit = _DIGESTS.get(id(obj))
        if hit is not None and hit[0] is obj:
            _DIGESTS.move_to_end(id(obj))
            return hit[1]
    digest = hashlib.sha256(cloudpickle.dumps(obj, protocol=5)).digest()
    with _DIGEST_LOCK:
        _DIGESTS[id(obj)] = (obj, digest)
        while len(_DIGESTS) > 4 * _CACHE_SIZE:
            _DIGESTS.popitem(last=False)
    return digest


class _WorkerState(threading.local):
    def __init__(self):
        self.nlps: OrderedDict[str, InstantNLP] = OrderedDict()
        self.starts: OrderedDict[str, dict] = OrderedDict()
        self.stances: OrderedDict[str, object] = OrderedDict()
        self.builds = 0


_STATE = _WorkerState()
_SOLVE_LOCK = threading.Lock()  # Ipopt's linear solver is not known to be thread-safe


def cached_nlp(problem: Problem, *, face_capacity: int | None = None) -> tuple[InstantNLP, bool]:
    """The problem's NLP from this worker thread's cache, and whether it was built now.

    The cache holds the last few structures (least recently used dropped first). With
    ``face_capacity`` the NLP takes the cartilage's faces as parameters
    (:func:`hipocp.nlp.build_instant_nlp`), so that problems differing in their cartilage's
    geometry share it.
    """
    from hipocp.solve import build_nlp

    sig = structural_signature(problem, face_capacity=face_capacity)
    built = sig not in _STATE.nlps
    if built:
        _STATE.nlps[sig] = build_nlp(problem, face_capacity=face_capacity)
        _STATE.builds += 1
        while len(_STATE.nlps) > _CACHE_SIZE:
            _STATE.nlps.popitem(last=False)
    _STATE.nlps.move_to_end(sig)
    nlp = _STATE.nlps[sig]
    if problem.cartilage is not None:
        nlp = nlp.with_cartilage(problem.cartilage)
    return nlp, built


def nlp_builds() -> int:
    """How many NLPs this worker thread has built."""
    return _STATE.builds


def start_signature(problem: Problem) -> str:
    """Hash of what makes two problems' solutions good starts for each other, instant by
    instant: the NLP's layout (model, mode, objective terms, options) and the stance (trial,
    number of instants, objective parameter values); not the cartilage."""
    import cloudpickle

    parts = [_digest(getattr(problem, k)) for k in ("model", "terms", "options", "trial")]
    blob = cloudpickle.dumps(
        (parts, problem.mode, problem.n_instants, problem.parameter_values), protocol=5
    )
    return hashlib.sha256(blob).hexdigest()[:16]


def _lru(cache: OrderedDict, key: str, make: Callable):
    if key not in cache:
        cache[key] = make()
        while len(cache) > _CACHE_SIZE:
            cache.popitem(last=False)
    cache.move_to_end(key)
    return cache[key]


def cached_stance(problem: Problem) -> Problem:
    """The problem with its trial expressed instant by instant (a
    :class:`~hipocp.trial.StanceLoads`), from this worker thread's cache: runs on one trial
    (a Monte Carlo study's samples) compute the muscle geometry and loads of its instants once.
    """
    import cloudpickle

    from hipocp.trial import StanceLoads

    if isinstance(problem.trial, StanceLoads):
        return problem
    parts = [_digest(problem.model), _digest(problem.trial)]
    blob = cloudpickle.dumps((parts, problem.n_instants, problem.inertia), protocol=5)
    stance = _lru(_STATE.stances, hashlib.sha256(blob).hexdigest()[:16], problem.stance_loads)
    return replace(problem, trial=stance)


def solve_cached(
    problem: Problem, *, reuse_starts: bool = False, face_capacity: int | None = None
) -> Results:
    """:func:`hipocp.solve.solve` with the worker's cached NLP and stance (:func:`cached_stance`),
    without a progress bar.

    With ``face_capacity`` the cached NLP takes the cartilage's faces as parameters
    (:func:`cached_nlp`): runs that differ in their cartilage's geometry (spherical, linear
    law, up to that many faces) share one NLP and Ipopt solver.

    With ``reuse_starts``, every instant is warm-started from the same instant of the last run
    this worker thread solved with the same :func:`start_signature` (runs that differ only in
    their cartilage, as the samples of a Monte Carlo study): a few Ipopt iterations per instant
    instead of a cold start's tens at widely spaced instants. The solution is the same to the
    solver's tolerance; which earlier run a start comes from depends on how the tasks were
    spread over the workers.
    """
    from hipocp.solve import solve

    with _SOLVE_LOCK:
        nlp, _ = cached_nlp(problem, face_capacity=face_capacity)
        starts = _lru(_STATE.starts, start_signature(problem), dict) if reuse_starts else None
        return solve(cached_stance(problem), nlp=nlp, progress=False, starts=starts)


def _execute(fn: Callable, key: str, shared: dict, kwargs: dict):
    """Run one task on a worker; returns ``(value, meta)``."""
    builds, t0, c0 = nlp_builds(), time.perf_counter(), time.thread_time()
    value = fn(**shared, **kwargs)
    meta = {
        "key": key,
        "pid": os.getpid(),
        "host": os.uname().nodename,
        "wall_time_s": time.perf_counter() - t0,
        "cpu_time_s": time.thread_time() - c0,  # of the thread that ran the task
        "nlps_built": nlp_builds() - builds,
    }
    return value, meta


# ---------------------------------------------------------------- storage


def problem_fingerprint(problem: Problem) -> str:
    """Hash of the whole problem (trial, instants and cartilage material included)."""
    import cloudpickle

    return hashlib.sha256(cloudpickle.dumps(problem, protocol=5)).hexdigest()[:16]


def study_problem(
    trial_csv=None, *, n_instants: int = 14, allow_implausible: bool = False
) -> Problem:
    """The default problem, or the generic model scaled to a trial table
    (:func:`hipocp.trial.read_trial_csv`) with the generic cartilage.

    The table is checked first (:func:`hipocp.plausibility.check_trial`: angles, GRF); an
    implausible one is refused unless ``allow_implausible``."""
    from dataclasses import replace

    from hipocp.problem import default_problem

    problem = default_problem(n_instants=n_instants)
    if trial_csv is None:
        return problem
    from hipocp.generic.model import generic_model
    from hipocp.plausibility import check_trial
    from hipocp.trial import read_trial_csv

    trial = read_trial_csv(trial_csv)
    check_trial(trial, allow=allow_implausible, source=trial_csv)
    model = generic_model(height_m=trial.height_m, body_mass_kg=trial.body_mass_kg)
    return replace(problem, model=model, trial=trial, name=Path(trial_csv).stem)


def write_rows(path, rows: list[dict]) -> Path:
    """Write a list of dicts as a CSV table (columns: every key, in first-seen order)."""
    from hipocp.io import write_table

    header = list(dict.fromkeys(k for r in rows for k in r))
    return write_table(path, header, [[r.get(h, "") for h in header] for r in rows])


# ---------------------------------------------------------------- the study loop


@dataclass
class StudyOutcome:
    """What a study produced: finished runs (``values`` and ``meta``, stored ones included),
    failed runs with their reason, the keys reloaded from the store, the stored files refused
    (key -> why; those runs were computed again) and the wall time."""

    values: dict[str, object] = field(default_factory=dict)
    meta: dict[str, dict] = field(default_factory=dict)
    failed: dict[str, str] = field(default_factory=dict)
    reused: list[str] = field(default_factory=list)
    rejected: dict[str, str] = field(default_factory=dict)
    wall_time_s: float = 0.0

    def missing(self, keys) -> list[str]:
        """Keys of ``keys`` with neither a result nor a recorded failure."""
        return [k for k in keys if k not in self.values and k not in self.failed]

    @property
    def computed(self) -> list[str]:
        return [k for k in self.values if k not in self.reused]


def run_study(
    fn: Callable,
    runs: Mapping[str, dict],
    *,
    shared: dict | None = None,
    client=None,
    store: ResultStore | None = None,
    progress: bool = True,
    description: str = "study",
    on_result: Callable[[str, object], None] | None = None,
) -> StudyOutcome:
    """Run ``fn(**shared, **runs[key])`` for every key, one Dask task each.

    Parameters
    ----------
    fn : a module-level function (importable on the workers) returning a dict of plain data
        or :class:`~hipocp.results.Results` (what a store can keep).
    runs : ``key -> keyword arguments`` (plain data); keys name the stored files.
    shared : keyword arguments common to every run, scattered to the workers once.
    client : a :class:`distributed.Client`; ``None`` runs every task here, one after the other.
    store : where finished runs are written as they arrive and found again on a rerun.
    on_result : called with ``(key, value)`` after each finished run is stored.

    A failed run (an exception in ``fn``, or a task that keeps killing its workers) is recorded
    in ``outcome.failed`` with its reason and the study goes on.
    """
    bad = [k for k in runs if not _KEY.match(k)]
    if bad:
        raise ValueError(
            f"run keys must be letters, digits, '_', '.' or '-', starting with a letter or "
            f"digit; got {bad[:3]}"
        )
    t0 = time.perf_counter()
    outcome = StudyOutcome()
    todo = dict(runs)
    if store is not None:
        for key, (value, meta) in store.load_all(runs).items():
            outcome.values[key], outcome.meta[key] = value, meta
            outcome.reused.append(key)
            del todo[key]
        outcome.rejected = dict(store.rejected)
    shared = dict(shared or {})

    def finish(key, value, meta):
        if store is not None:
            store.save(key, value, meta)
        outcome.values[key], outcome.meta[key] = value, meta
        if on_result is not None:
            on_result(key, value)

    bar = tqdm(total=len(runs), initial=len(outcome.reused), desc=description, disable=not progress)
    try:
        if client is None:
            for key, kwargs in todo.items():
                try:
                    value, meta = _execute(fn, key, shared, kwargs)
                except Exception as err:  # noqa: BLE001 - a failed run is reported, not fatal
                    outcome.failed[key] = f"{type(err).__name__}: {err}"
                else:
                    finish(key, value, meta)
                bar.update()
        elif todo:
            _run_on_dask(client, fn, todo, shared, outcome, finish, bar)
    finally:
        bar.close()
        outcome.wall_time_s = time.perf_counter() - t0
    return outcome


def _run_on_dask(client, fn, todo, shared, outcome, finish, bar):
    from distributed import as_completed

    scattered = {
        name: client.scatter(value, broadcast=True, hash=False) for name, value in shared.items()
    }
    token = uuid.uuid4().hex[:8]
    futures = {
        client.submit(_execute, fn, key, scattered, kwargs, key=f"{key}-{token}", pure=False): key
        for key, kwargs in todo.items()
    }
    try:
        for future in as_completed(futures):
            key = futures[future]
            try:
                value, meta = future.result()
            except Exception as err:  # noqa: BLE001 - the run's error, or its lost worker's
                outcome.failed[key] = f"{type(err).__name__}: {err}"
            else:
                finish(key, value, meta)
            bar.update()
    finally:
        client.cancel(list(futures) + list(scattered.values()))
