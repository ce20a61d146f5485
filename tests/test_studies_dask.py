"""The Dask engine of the studies: same numbers as serial runs, NLP reuse, failures reported,
killed workers, resumed studies, and clear errors for bad input."""

from __future__ import annotations

import json
import os
import signal
import time
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from shared_inputs import MATERIAL_ONLY

from hipocp.objectives import Term
from hipocp.problem import default_problem
from hipocp.solve import build_nlp, solve
from hipocp.studies.cluster import ClusterOptions, SchedulerUnreachable, dask_client
from hipocp.studies.distributions import ContactDistributions, Fixed, TruncatedNormal, Uniform
from hipocp.studies.engine import ResultStore, run_study
from hipocp.studies.montecarlo import monte_carlo
from hipocp.studies.sensitivity import CartilageVariant, sensitivity_study

# A LocalCluster that is torn down while a worker restarts, or whose killed worker's comms
# close under it, may leave sockets for the garbage collector; those ResourceWarnings come from
# distributed's teardown, not from hipocp.
pytestmark = pytest.mark.filterwarnings("ignore::ResourceWarning")


@pytest.fixture(scope="module")
def small():
    return default_problem(n_instants=5)


@pytest.fixture(scope="module")
def client():
    with dask_client(ClusterOptions(workers=2, threads=1)) as c:
        yield c


@pytest.mark.slow
def test_shared_nlp_gives_the_numbers_of_a_fresh_one(small):
    """The foundation's thickness and modulus are NLP parameters: rebinding the cartilage is
    exact."""
    base = build_nlp(small)
    cart = small.cartilage
    for varied in (cart.with_thickness(1.25 * cart.thickness_m), cart.with_modulus(6e6)):
        for mode in ("coupled", "uncoupled"):
            p = small.with_cartilage(varied).with_mode(mode)
            nlp = base if mode == "coupled" else build_nlp(small.with_mode(mode))
            fresh = solve(p, progress=False)
            shared = solve(p, nlp=nlp.with_cartilage(p.cartilage), progress=False)
            np.testing.assert_array_equal(shared.forces_n, fresh.forces_n)
            np.testing.assert_array_equal(shared.translation_m, fresh.translation_m)
            np.testing.assert_array_equal(shared.pressures_pa, fresh.pressures_pa)


def test_shared_nlp_refuses_another_surface(small):
    nlp = build_nlp(small)
    other = replace(small.cartilage, clearance_m=1e-3)
    with pytest.raises(ValueError, match=r"differs from the NLP's in \['clearance_m'\]"):
        nlp.with_cartilage(other)


@pytest.mark.slow
def test_two_worker_study_equals_serial_runs(small, client):
    variants = (CartilageVariant("original"), CartilageVariant("stiffer_50", modulus_factor=1.5))
    serial = sensitivity_study(small, variants=variants, progress=False)
    on_dask = sensitivity_study(small, variants=variants, client=client, progress=False)
    assert set(serial.results) == set(on_dask.results) and len(serial.results) == 4
    for key, res in serial.results.items():
        np.testing.assert_array_equal(on_dask.results[key].forces_n, res.forces_n)
        np.testing.assert_array_equal(on_dask.results[key].hcf_pelvis_n, res.hcf_pelvis_n)
        np.testing.assert_array_equal(on_dask.results[key].pressures_pa, res.pressures_pa)


@pytest.mark.slow
def test_each_worker_builds_one_nlp_per_structure(small, client, tmp_path):
    outcome = monte_carlo(
        small, tmp_path, n_samples=8, distributions=MATERIAL_ONLY, client=client, progress=False
    )
    assert outcome.status == "complete"
    metas = [json.loads(p.read_text())["meta"] for p in (tmp_path / "samples").glob("s*.json")]
    builds = {}
    for m in metas:
        builds[m["pid"]] = builds.get(m["pid"], 0) + m["nlps_built"]
    assert all(b <= 1 for b in builds.values()), builds  # one build per worker at most
    assert sum(m["nlps_built"] == 0 for m in metas) >= 6


def test_failed_run_is_reported_and_the_study_goes_on(client, tmp_path):
    from study_helpers import square_or_fail

    runs = {f"r{i}": {"x": x} for i, x in enumerate([1, -2, 3])}
    for c in (None, client):
        out = run_study(square_or_fail, runs, shared={"offset": 1}, client=c, progress=False)
        assert {k: v["y"] for k, v in out.values.items()} == {"r0": 2, "r2": 10}
        assert out.failed == {"r1": "ValueError: negative input -2"}


@pytest.mark.slow
def test_killed_worker_loses_no_finished_result(small, client, tmp_path):
    pids = sorted(client.run(os.getpid).values())
    stamps = {}

    def kill_after_first(key, value):
        path = tmp_path / "samples" / f"{key}.json"
        stamps[key] = path.stat().st_mtime_ns
        if len(stamps) == 1:
            os.kill(pids[0], signal.SIGKILL)  # a worker process of this test's cluster

    outcome = monte_carlo(
        small,
        tmp_path,
        n_samples=12,
        distributions=MATERIAL_ONLY,
        client=client,
        progress=False,
        on_result=kill_after_first,
    )
    assert outcome.status == "complete" and not outcome.failed and len(outcome.rows) == 12
    for key, stamp in stamps.items():  # nothing written twice
        assert (tmp_path / "samples" / f"{key}.json").stat().st_mtime_ns == stamp
    assert (tmp_path / "monte_carlo.csv").is_file()
    deadline = time.monotonic() + 30
    while len(client.scheduler_info()["workers"]) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)  # the nanny restarts the killed worker for the next tests
    assert pids[0] not in client.run(os.getpid).values()  # it was killed and replaced


@pytest.mark.slow
def test_interrupted_study_resumes_without_recomputing(small, tmp_path):
    class Stop(Exception):
        pass

    def stop_after_three(key, value):
        if len(list((tmp_path / "samples").glob("sample_*.json"))) == 3:
            raise Stop

    with pytest.raises(Stop):
        monte_carlo(small, tmp_path, n_samples=6, progress=False, on_result=stop_after_three)
    status = json.loads((tmp_path / "study.json").read_text())
    assert status["status"] == "interrupted" and status["n_finished"] == 3
    assert len(status["missing"]) == 3
    assert not (tmp_path / "monte_carlo.csv").exists()  # no complete table of a partial study
    first = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "samples").glob("sample_*")}
    again = monte_carlo(small, tmp_path, n_samples=6, progress=False)
    assert (again.status, again.reused, again.computed) == ("complete", 3, 3)
    for name, stamp in first.items():
        assert (tmp_path / "samples" / name).stat().st_mtime_ns == stamp
    assert (tmp_path / "monte_carlo.csv").read_text().count("\n") == 7
    assert not list(tmp_path.rglob("*.part"))


def _needs_a_target(ctx):
    return ca.sumsqr(ctx.activations) + ca.sumsqr(ctx.parameter("target", 1))


def test_failed_samples_make_a_partial_study(small, tmp_path):
    """An objective parameter without values fails every run: the study says so, with the
    reason, and writes no complete table."""
    broken = small.with_objective(Term("needs_target", _needs_a_target))
    outcome = monte_carlo(
        broken, tmp_path, n_samples=2, distributions=MATERIAL_ONLY, progress=False
    )
    assert outcome.status == "partial" and not outcome.rows
    assert all("'target' needs a value" in r for r in outcome.failed.values())
    status = json.loads((tmp_path / "study.json").read_text())
    assert status["status"] == "partial" and len(status["failed"]) == 2
    assert not (tmp_path / "monte_carlo.csv").exists()
    assert not (tmp_path / "monte_carlo_partial.csv").exists()  # no rows to write


def test_a_folder_of_another_plan_is_refused(small, tmp_path):
    monte_carlo(small, tmp_path, n_samples=1, distributions=MATERIAL_ONLY, progress=False)
    with pytest.raises(ValueError, match=r"holds runs of another study .*'seed'"):
        monte_carlo(
            small, tmp_path, n_samples=1, distributions=MATERIAL_ONLY, seed=1, progress=False
        )
    with pytest.raises(ValueError, match="holds runs of another study"):
        ResultStore(tmp_path / "samples", plan={"other": 1})


@pytest.mark.parametrize(
    ("field", "dist", "message"),
    [
        ("thickness_m", TruncatedNormal(4e-3, 1e-3, -1e-3, 6e-3), r"thickness_m: .*bound -0.001"),
        ("thickness_m", TruncatedNormal(4e-3, 1e-3), r"thickness_m: .*lower bound -inf"),
        ("modulus_pa", Uniform(2e7, 1e7), r"modulus_pa: the lower bound .* must be below"),
        ("coverage_deg", Uniform(80.0, 190.0), r"coverage_deg: .*upper bound 190"),
        ("head_radius_m", TruncatedNormal(0.025, 0.0, 0.02, 0.03), r"head_radius_m: the standard"),
        ("inclination_deg", Fixed(-5.0), r"inclination_deg: .*lower bound -5"),
    ],
)
def test_invalid_distributions_name_the_parameter(field, dist, message):
    with pytest.raises(ValueError, match=message):
        ContactDistributions(**{field: dist})


def test_samples_do_not_depend_on_the_number_drawn():
    d = ContactDistributions()
    assert d.sample(3, 7) == d.sample(3, 7)
    s = d.sample(0, 0)
    assert 2.5e-3 <= s["thickness_m"] <= 5.5e-3 and 75 <= s["coverage_deg"] <= 95


def test_local_workers_run_without_the_profiler_unless_asked(client):
    import dask

    def enabled():
        return dask.config.get("distributed.worker.profile.enabled")

    assert set(client.run(enabled).values()) == {False}
    with dask_client(ClusterOptions(workers=1, profile=True)) as profiled:
        assert set(profiled.run(enabled).values()) == {True}


def test_local_cluster_monitors_at_the_stated_interval(client):
    import dask

    keys = (
        "distributed.admin.tick.interval",
        "distributed.admin.system-monitor.interval",
        "distributed.worker.memory.monitor-interval",
    )

    def intervals():
        return tuple(dask.config.get(k) for k in keys)

    assert set(client.run(intervals).values()) == {("1000ms",) * 3}
    with dask_client(ClusterOptions(workers=1, monitor_interval_s=0.25)) as fast:
        assert set(fast.run(intervals).values()) == {("250ms",) * 3}
        scheduler = fast.cluster.scheduler
        ticks = [pc.callback_time for name, pc in scheduler.periodic_callbacks.items()]
        assert 250 in ticks  # the scheduler (in this process) ticks at that interval too
    with pytest.raises(ValueError, match="monitor_interval_s must be positive, got 0"):
        ClusterOptions(monitor_interval_s=0)


def test_unreachable_scheduler_is_named_quickly(tmp_path):
    t0 = time.perf_counter()
    with pytest.raises(SchedulerUnreachable, match=r"'tcp://127.0.0.1:1' within 1 s"):
        with dask_client(ClusterOptions(scheduler="tcp://127.0.0.1:1", timeout_s=1.0)):
            pass
    assert time.perf_counter() - t0 < 10


def test_monte_carlo_script_writes_nothing_without_a_scheduler(tmp_path):
    from problems import monte_carlo as script

    out = tmp_path / "mc"
    with pytest.raises(SchedulerUnreachable, match="127.0.0.1:1"):
        script.main(
            [
                "--samples",
                "2",
                "--instants",
                "5",
                "--out",
                str(out),
                "--scheduler",
                "tcp://127.0.0.1:1",
                "--scheduler-timeout",
                "1",
            ]
        )
    assert not out.exists()
