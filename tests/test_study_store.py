"""Study stores hold data only: a planted pickle (or any file) never runs, a bad stored run is
reported by name and computed again, a store of another version or plan is refused, finished
tables survive an interrupted rerun, and one study folder takes one study at a time."""

from __future__ import annotations

import json
import pickle
from dataclasses import fields

import numpy as np
import pytest
from shared_inputs import MATERIAL_ONLY

from hipocp.errors import InputError
from hipocp.folders import locked_folder
from hipocp.problem import default_problem
from hipocp.results import Results
from hipocp.solve import solve
from hipocp.studies.montecarlo import monte_carlo
from hipocp.studies.sensitivity import LI_VARIANTS, sensitivity_study
from hipocp.studies.store import FORMAT, ResultStore


@pytest.fixture(scope="module")
def small():
    return default_problem(n_instants=4)


class _Planted:
    """Unpickling this creates the file ``marker``: proof that a pickle was executed."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def test_results_round_trip_through_json_and_npz(small, tmp_path):
    res = solve(small, progress=False)
    store = ResultStore(tmp_path, plan={"p": 1})
    store.save("run", res, {"pid": 1})
    back, meta = store.load("run")
    assert meta == {"pid": 1} and isinstance(back, Results)
    for f in fields(Results):
        a, b = getattr(res, f.name), getattr(back, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b)
        else:
            assert a == b, f.name
    assert not list(tmp_path.glob("*.pkl")) and not list(tmp_path.glob(".*part*"))


def test_planted_files_in_a_result_folder_never_run(small, tmp_path, recwarn):
    """A pickle under the old name, a pickled object array in the ``.npz`` and a JSON record
    pointing at it: none is executed; the run is computed again and the files are named."""
    runs = tmp_path / "runs"
    runs.mkdir()
    marker = tmp_path / "pwned"
    (runs / "original__coupled.pkl").write_bytes(pickle.dumps(_Planted(marker)))
    with (runs / "original__coupled.npz").open("wb") as fh:
        np.savez(fh, forces_n=np.array([_Planted(marker)], dtype=object))
    res = solve(small, progress=False)
    (runs / "original__coupled.json").write_text(
        json.dumps({"format": FORMAT, "key": "original__coupled", "type": "results",
                    "value": {"problem_name": res.problem_name}, "meta": {}})
    )  # fmt: skip
    study = sensitivity_study(
        small, variants=LI_VARIANTS[:1], modes=("coupled",), store=ResultStore(runs), progress=False
    )
    assert not marker.exists()
    assert ("original", "coupled") in study.results
    messages = [str(w.message) for w in recwarn]
    assert any("original__coupled.npz" in m and "computing run" in m for m in messages), messages
    # the recomputed run replaced the planted files with data-only ones
    with np.load(runs / "original__coupled.npz", allow_pickle=False) as z:
        assert z["forces_n"].dtype == float
    assert not marker.exists()


def test_truncated_sample_is_named_and_recomputed(small, tmp_path):
    first = monte_carlo(small, tmp_path, n_samples=2, distributions=MATERIAL_ONLY, progress=False)
    bad = tmp_path / "samples" / "sample_00001.json"
    bad.write_text(bad.read_text()[:40])
    with pytest.warns(UserWarning, match=r"sample_00001\.json: not a whole stored run"):
        again = monte_carlo(
            small, tmp_path, n_samples=2, distributions=MATERIAL_ONLY, progress=False
        )
    assert (again.status, again.reused, again.computed) == ("complete", 1, 1)
    assert "sample_00001" in again.rejected
    hcf_first, hcf_again = ([r["peak_hcf_bw"] for r in o.rows] for o in (first, again))
    assert hcf_again[0] == hcf_first[0]  # read back as stored
    # computed again, to the solver's tolerance: its instants now start from this process's
    # last solution of that sample, not from sample 0's as in the first run
    assert hcf_again[1] == pytest.approx(hcf_first[1], rel=1e-9)
    assert json.loads(bad.read_text())["format"] == FORMAT


def test_foreign_sample_is_named_and_recomputed(small, tmp_path):
    monte_carlo(small, tmp_path, n_samples=1, distributions=MATERIAL_ONLY, progress=False)
    path = tmp_path / "samples" / "sample_00000.json"
    path.write_text(json.dumps({"format": "someone-else/9", "value": 1}))
    with pytest.warns(UserWarning, match=r"sample_00000\.json: format 'someone-else/9'"):
        again = monte_carlo(
            small, tmp_path, n_samples=1, distributions=MATERIAL_ONLY, progress=False
        )
    assert again.computed == 1 and again.status == "complete"


def test_store_of_another_version_is_refused_by_name(tmp_path):
    ResultStore(tmp_path, plan={"p": 1})
    plan = json.loads((tmp_path / "_plan.json").read_text())
    (tmp_path / "_plan.json").write_text(json.dumps(plan | {"hipocp_version": "0.0.1"}))
    with pytest.raises(InputError, match=r"holds runs of another hipocp version .*hipocp_version"):
        ResultStore(tmp_path, plan={"p": 1})
    (tmp_path / "_plan.json").write_text("\x00garbage")
    with pytest.raises(InputError, match=r"_plan.json: not a study plan"):
        ResultStore(tmp_path, plan={"p": 1})


def test_interrupted_rerun_keeps_the_finished_tables(small, tmp_path):
    monte_carlo(small, tmp_path, n_samples=2, distributions=MATERIAL_ONLY, progress=False)
    table = (tmp_path / "monte_carlo.csv").read_text()

    class Stop(Exception):
        pass

    def stop(key, value):
        raise Stop

    with pytest.raises(Stop):
        monte_carlo(
            small, tmp_path, n_samples=4, distributions=MATERIAL_ONLY, progress=False,
            on_result=stop,
        )  # fmt: skip
    assert (tmp_path / "monte_carlo.csv").read_text() == table
    assert (tmp_path / "percentiles.csv").is_file() and (tmp_path / "monte_carlo.png").is_file()
    status = json.loads((tmp_path / "study.json").read_text())
    assert status["status"] == "interrupted" and status["n_finished"] == 3
    assert status["missing"] == ["sample_00003"]


def test_one_study_folder_takes_one_study_at_a_time(small, tmp_path):
    with locked_folder(tmp_path / "mc"):
        with pytest.raises(InputError, match=r"mc: another run is writing this folder"):
            monte_carlo(small, tmp_path / "mc", n_samples=1, progress=False)
    assert not (tmp_path / "mc" / "samples").exists()
    out = monte_carlo(
        small, tmp_path / "mc", n_samples=1, distributions=MATERIAL_ONLY, progress=False
    )
    assert out.status == "complete"


def test_interrupted_study_says_what_was_kept(small, tmp_path):
    import signal

    from hipocp.errors import Interrupted

    def ctrl_c(key, value):
        raise Interrupted(signal.SIGINT)

    with pytest.raises(Interrupted) as err:
        monte_carlo(
            small, tmp_path, n_samples=3, distributions=MATERIAL_ONLY, progress=False,
            on_result=ctrl_c,
        )  # fmt: skip
    assert err.value.exit_code == 130
    assert err.value.kept == (
        f"1 of 3 samples kept in {tmp_path / 'samples'}; run the same command again to resume"
    )
