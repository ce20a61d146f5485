"""Monte Carlo over the contact model: thickness, modulus, head radius, acetabular orientation and
coverage drawn from stated distributions, one coupled solve per sample on Dask.

Each sample replaces the problem's cartilage by a generic lunate
(:func:`hipocp.generic.cartilage.generic_cartilage`) of the sample's head radius, inclination,
anteversion and coverage, with the base cartilage's Poisson's ratio, law, clearance and
smoothing, and the sample's thickness and modulus. The springs sit on the acetabular articular
sphere, of radius head radius + the base clearance, as in the generic pair; the sample's
thickness enters the foundation law and the translation bound with the articular surfaces held
(a material change here, unlike the geometric thickness variants of the sensitivity study), so
that samples differing only in material share one NLP. With the geometry sampled, the faces
are parameters of the NLP as well (:func:`hipocp.contact.facesum.face_table`, padded with
faces of zero area to :func:`face_capacity`, which carry no force): each worker builds one NLP
and Ipopt solver for all its samples, and a sample is solved exactly as by an NLP built for
it (the linear law; with the log law every sample builds its own). On a worker, each
sample's instants are warm-started from the same instants of the sample solved before it
(:func:`~hipocp.studies.engine.solve_cached` with ``reuse_starts``): samples differ only in
their cartilage, so a few Ipopt iterations per instant suffice.

The study folder holds ``plan.json`` (distributions, seed, problem), ``samples/`` with one JSON
file per finished sample (written atomically as it arrives; a folder of another plan is refused;
a sample file that does not read back is reported by name and the sample computed again)
and, once every sample is done, ``monte_carlo.csv``, ``percentiles.csv`` and
``monte_carlo.png``. ``study.json`` says whether the study is ``complete``, ``partial`` (some
samples failed; their rows in ``monte_carlo_partial.csv``) or ``interrupted``, with the failed
samples (and why) and the missing ones. A rerun skips the samples already stored. The folder is
locked while the study runs: a second study on it is refused at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from hipocp.contact.foundation import Cartilage
from hipocp.errors import Interrupted
from hipocp.folders import locked_folder
from hipocp.io import write_summary, write_table
from hipocp.problem import Problem
from hipocp.studies.distributions import ContactDistributions
from hipocp.studies.engine import problem_fingerprint, run_study, solve_cached
from hipocp.studies.store import ResultStore, StoreError

OUTPUTS = {
    "peak_pressure_mpa": "peak pressure (MPa)",
    "max_contact_area_mm2": "max contact area (mm²)",
    "peak_hcf_bw": "peak HCF (BW)",
    "max_head_translation_mm": "max head translation (mm)",
}
PERCENTILES = (5, 25, 50, 75, 95)


@lru_cache(maxsize=8)
def _surface(head_radius_m, clearance_m, inclination_deg, anteversion_deg, coverage_deg, n_faces):
    """The lunate on the articular sphere and its face points projected onto it."""
    from hipocp.generic.cartilage import lunate_surface

    radius = head_radius_m + clearance_m
    mesh = lunate_surface(
        head_radius_m=head_radius_m,
        radius_m=radius,
        inclination_deg=inclination_deg,
        anteversion_deg=anteversion_deg,
        coverage_deg=coverage_deg,
        n_faces=n_faces,
    )
    x = mesh.centroids_m
    return mesh, radius * x / np.linalg.norm(x, axis=1, keepdims=True)


def sample_cartilage(base, sample: dict, *, n_faces: int = 2400):
    """The cartilage of one sample (see the module docstring)."""
    mesh, points = _surface(
        sample["head_radius_m"],
        base.clearance_m,
        sample["inclination_deg"],
        sample["anteversion_deg"],
        sample["coverage_deg"],
        n_faces,
    )
    return Cartilage(
        mesh=mesh,
        head_centre_m=(0.0, 0.0, 0.0),
        head_radius_m=sample["head_radius_m"],
        thickness_m=sample["thickness_m"],
        modulus_pa=sample["modulus_pa"],
        poisson=base.poisson,
        law=base.law,
        clearance_m=base.clearance_m,
        smoothing_m=base.smoothing_m,
        name="monte carlo lunate",
        face_points_m=points,
    )


#: Spare faces of a worker's NLP, as a fraction of the study's target face count, when the
#: faces are parameters of the NLP: the lunate's face count is within about 1 % of the target.
FACE_MARGIN = 0.02


def face_capacity(n_faces: int, n_cartilage: int = 0) -> int:
    """Faces of the NLP that a study's samples share (the faces as parameters of one NLP per
    worker): the target ``n_faces`` and :data:`FACE_MARGIN`, or more when a sample's
    cartilage has ``n_cartilage`` faces beyond that (that sample and any later one up to
    the larger count then share another NLP)."""
    capacity = math.ceil(n_faces * (1 + FACE_MARGIN))
    if n_cartilage > capacity:
        capacity = math.ceil(n_cartilage * (1 + FACE_MARGIN))
    return capacity


def _run_sample(problem: Problem, sample: dict, n_faces: int, faces_as_parameters=False) -> dict:
    """One sample (on a worker): coupled solve, scalar outputs. With
    ``faces_as_parameters`` the worker's NLP takes the faces as parameters (one NLP and
    Ipopt solver for every sampled geometry, :func:`face_capacity`)."""
    cart = sample_cartilage(problem.cartilage, sample, n_faces=n_faces)
    capacity = face_capacity(n_faces, cart.n_faces) if faces_as_parameters else None
    res = solve_cached(
        problem.with_cartilage(cart).with_mode("coupled"),
        reuse_starts=True,
        face_capacity=capacity,
    )
    s = res.summary()
    return dict(sample) | {
        "n_faces": cart.n_faces,
        "peak_pressure_mpa": s["peak_pressure_mpa"],
        "peak_pressure_time_pct": s["peak_pressure_time_pct"],
        "max_contact_area_mm2": s["max_contact_area_mm2"],
        "peak_hcf_bw": s["peak_hcf_bw"],
        "peak_hcf_time_pct": s["peak_hcf_time_pct"],
        "max_head_translation_mm": s["max_head_translation_mm"],
        "instants_solved": s["instants_solved"],
        "instants_failed": s["instants_failed"],
        "failed_instants": "; ".join(
            f"{f['stance_pct']:.0f} %: {f['reason']}" for f in s["failed_instants"]
        ),
        "solve_time_s": s["solve_time_s_total"],
    }


@dataclass(frozen=True)
class MonteCarloOutcome:
    """Rows of the finished samples (in sample order), failures, status and files written;
    ``rejected``: stored sample files that did not read back (sample -> why; recomputed)."""

    status: str
    rows: list[dict]
    failed: dict[str, str]
    missing: list[str]
    computed: int
    reused: int
    wall_time_s: float
    files: tuple[Path, ...]
    rejected: dict[str, str] = field(default_factory=dict)

    def column(self, name: str, *, solved_only: bool = True) -> np.ndarray:
        rows = [r for r in self.rows if r["instants_failed"] == 0 or not solved_only]
        return np.array([r[name] for r in rows], dtype=float)


def _plan(problem: Problem, distributions: ContactDistributions, seed: int, n_faces: int):
    return {
        "problem": problem.name,
        "problem_fingerprint": problem_fingerprint(problem),
        "trial": problem.trial.name,
        "n_instants": problem.n_instants,
        "mode": "coupled",
        "objective": [t.name for t in problem.terms],
        "base_cartilage": {
            "poisson": problem.cartilage.poisson,
            "law": problem.cartilage.law,
            "clearance_m": problem.cartilage.clearance_m,
            "thickness_m": problem.cartilage.thickness_m,
        },
        "n_faces": n_faces,
        "seed": seed,
        "distributions": distributions.describe(),
    }


def monte_carlo(
    problem: Problem,
    out_dir,
    *,
    n_samples: int,
    distributions: ContactDistributions | None = None,
    seed: int = 0,
    n_faces: int = 2400,
    client=None,
    progress: bool = True,
    figures: bool = True,
    on_result=None,
) -> MonteCarloOutcome:
    """Run (or resume) ``n_samples`` samples of the contact model on ``problem``.

    Parameters
    ----------
    problem : the base problem (its trial, model, objective, options and cartilage material).
    out_dir : study folder (see the module docstring); created if needed.
    distributions : :class:`~hipocp.studies.distributions.ContactDistributions` (defaults
        stated there).
    seed : sample ``i`` is drawn from the stream ``(seed, i)``; more samples extend a study.
    n_faces : target face count of every generated surface.
    client : a :class:`distributed.Client` (``None``: run here, one after the other).
    figures : write ``monte_carlo.png`` once the study is complete.
    on_result : called with ``(key, row)`` after each sample is stored.
    """
    if n_samples < 1:
        raise ValueError(f"n_samples must be at least 1, got {n_samples}")
    if problem.cartilage is None:
        raise ValueError("the Monte Carlo study needs a problem with a cartilage model")
    distributions = distributions or ContactDistributions()
    with locked_folder(out_dir) as out:
        return _monte_carlo(
            problem, out, n_samples, distributions, seed, n_faces, client, progress, figures,
            on_result,
        )  # fmt: skip


def _monte_carlo(
    problem, out, n_samples, distributions, seed, n_faces, client, progress, figures, on_result
):
    out.mkdir(exist_ok=True)
    plan = _plan(problem, distributions, seed, n_faces)
    store = ResultStore(out / "samples", plan=plan)
    write_summary(plan, out / "plan.json")
    keys = [f"sample_{i:05d}" for i in range(n_samples)]
    runs = {k: {"sample": distributions.sample(seed, i)} for i, k in enumerate(keys)}
    try:
        outcome = run_study(
            _run_sample,
            runs,
            shared={
                "problem": problem,
                "n_faces": n_faces,
                "faces_as_parameters": _faces_as_parameters(problem, distributions),
            },
            client=client,
            store=store,
            progress=progress,
            description="monte carlo",
            on_result=on_result,
        )
    except BaseException as err:  # the tables of an earlier run stay; study.json says what is done
        done = set()
        for key in store.done() & set(keys):
            try:
                store.load(key)
            except StoreError:
                continue
            done.add(key)
        _write_status(out, "interrupted", keys, done, {}, None)
        if isinstance(err, Interrupted):
            err.kept = (
                f"{len(done)} of {len(keys)} samples kept in {store.folder}; run the same "
                "command again to resume"
            )
        raise
    rows = [dict(sample=k) | outcome.values[k] for k in keys if k in outcome.values]
    missing = outcome.missing(keys)
    status = "complete" if len(rows) == len(keys) else "partial"
    files = _write_tables(out, rows, status, figures=figures)
    files.append(_write_status(out, status, keys, set(outcome.values), outcome.failed, rows))
    return MonteCarloOutcome(
        status=status,
        rows=rows,
        failed=dict(outcome.failed),
        missing=missing,
        computed=len(outcome.computed),
        reused=len(outcome.reused),
        wall_time_s=outcome.wall_time_s,
        files=tuple(files),
        rejected=dict(outcome.rejected),
    )


def _faces_as_parameters(problem: Problem, distributions: ContactDistributions) -> bool:
    """Whether the samples' faces are parameters of one NLP per worker: when the geometry is
    sampled and the sampled cartilages (the base's law, a spherical head) allow it."""
    from hipocp.nlp import faces_can_be_parameters

    linear = problem.cartilage.law == "linear"  # the samples' heads are spherical
    return (
        distributions.geometry_varies
        and linear
        and faces_can_be_parameters(None, "coupled", problem.options)
    )


def percentiles(rows: list[dict]) -> dict[str, dict[str, float]]:
    """Percentiles (5, 25, 50, 75, 95), mean and sd of each output over fully solved samples."""
    solved = [r for r in rows if r["instants_failed"] == 0]
    out = {}
    for name in OUTPUTS:
        v = np.array([r[name] for r in solved], dtype=float)
        if v.size == 0:
            continue
        out[name] = {f"p{p}": float(np.percentile(v, p)) for p in PERCENTILES} | {
            "mean": float(v.mean()),
            "sd": float(v.std(ddof=1)) if v.size > 1 else 0.0,
            "n": int(v.size),
        }
    return out


def _write_tables(out: Path, rows: list[dict], status: str, *, figures: bool = True) -> list[Path]:
    complete = [out / "monte_carlo.csv", out / "percentiles.csv", out / "monte_carlo.png"]
    files = _new_tables(out, rows, status, figures)
    # then (never before) drop an older complete table beside a partial study, or the reverse
    for path in [out / "monte_carlo_partial.csv"] if status == "complete" else complete:
        path.unlink(missing_ok=True)
    if not figures:  # nor a figure of an earlier study beside these tables
        (out / "monte_carlo.png").unlink(missing_ok=True)
    return files


def _new_tables(out: Path, rows: list[dict], status: str, figures: bool) -> list[Path]:
    if not rows:
        return []
    header = list(rows[0])
    table = out / ("monte_carlo.csv" if status == "complete" else "monte_carlo_partial.csv")
    files = [write_table(table, header, [[r[h] for h in header] for r in rows])]
    if status == "complete":
        pct = percentiles(rows)
        stats = ["n", "mean", "sd"] + [f"p{p}" for p in PERCENTILES]
        files.append(
            write_table(
                out / "percentiles.csv",
                ["output"] + stats,
                [[name] + [v[s] for s in stats] for name, v in pct.items()],
            )
        )
        if figures:
            from hipocp.studies.plots import plot_monte_carlo, save

            save(plot_monte_carlo(rows, OUTPUTS), out / "monte_carlo.png")
            files.append(out / "monte_carlo.png")
    return files


def _write_status(out, status, keys, done, failed, rows) -> Path:
    summary = {
        "status": status,
        "n_samples": len(keys),
        "n_finished": len(done),
        "failed": [{"sample": k, "reason": r} for k, r in sorted(failed.items())],
        "missing": [k for k in keys if k not in done and k not in failed],
    }
    if rows:
        unsolved = [r["sample"] for r in rows if r["instants_failed"]]
        summary |= {
            "samples_with_unsolved_instants": unsolved,
            "percentiles_over_fully_solved_samples": percentiles(rows),
        }
    return write_summary(summary, out / "study.json")
