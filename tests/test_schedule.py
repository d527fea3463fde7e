"""The reproduction's scheduler (issue 16, item 3): studies merged into fewer ensembles give
bitwise the numbers of each study alone; jobs on different lines are never merged; a shared
run is not simulated twice; figures are drawn by a worker process."""
import numpy as np
import pytest

from pantotaichi.model import Timeline
from pantotaichi.studies.runner import quick_config, run_specs, spec
from pantotaichi.studies.schedule import Figures, Job, Plan, Runs, run_plan

TINY = Timeline(t_end=3.05, window_start=3.0)


def same(a, b) -> bool:
    """Bitwise the same histories and indices."""
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in ("t", "strip_force", "pitch")) and \
        a.indices["eta_sigma"] == b.indices["eta_sigma"] and a.indices["mean"] == b.indices["mean"]


@pytest.fixture(scope="module", params=["taichi", "numpy"])
def cfg(request):
    return quick_config(request.param).with_(timeline=TINY)


def test_merged_jobs_give_the_numbers_of_each_job_alone(cfg):
    a = [spec(cfg, scenario="baseline"), spec(cfg)]
    b = [spec(cfg, {"kb": 5000.0}), spec(cfg, friction_seed=7), spec(cfg)]       # spec(cfg) repeats a[1]
    alone = {"a": run_specs(cfg, a), "b": run_specs(cfg, b)}
    runs = Runs()
    out = runs.run_plans({"p": Plan({"a": Job(cfg, a), "b": Job(cfg, b)}, lambda r: r)})["p"]
    assert runs.launches == 1 and runs.simulated == 4 and runs.reused == 1
    assert out["b"][2] is out["a"][1]
    for name in ("a", "b"):
        assert all(same(x, y) for x, y in zip(alone[name], out[name]))


def test_jobs_on_different_lines_are_not_merged(cfg):
    """The widest strip spacing l0 = 0.6 m can need one more span of line than the default
    (on a protocol whose travel ends just short of a span boundary): merged, the first job
    would run on the longer line and its numbers would change; so it runs on its own."""
    from pantotaichi.ensemble import run_ensemble
    wide_l0 = {"l0": 0.6}
    cfg = next(c for c in (cfg.with_(timeline=Timeline(t_end=float(t), window_start=3.0))
                           for t in np.arange(3.05, 3.4, 0.0025))
               if c.ensemble.spans_for([spec(c)]) < c.ensemble.spans_for([spec(c, wide_l0)]))
    base, wide = [spec(cfg)], [spec(cfg, wide_l0)]
    runs = Runs()
    out = runs.run_jobs({"base": Job(cfg, base), "wide": Job(cfg, wide)})
    assert runs.launches == 2
    assert same(out["base"][0], run_specs(cfg, base)[0])
    longer = run_ensemble(cfg.ensemble, base, n_spans=cfg.ensemble.spans_for(wide))[0]   # what merging would do
    assert not same(longer, out["base"][0])


def test_shared_runs_serve_later_plans(cfg):
    runs = Runs()
    first = runs.run_jobs({"t2": Job(cfg, [spec(cfg)], share=True)})["t2"][0]
    later = runs.run_jobs({"t6": Job(cfg, [spec(cfg), spec(cfg, scenario="baseline")])})["t6"]
    assert later[0] is first and runs.simulated == 2 and runs.reused == 1 and runs.launches == 2
    unshared = runs.run_jobs({"x": Job(cfg, [spec(cfg, scenario="baseline")])})["x"][0]
    assert unshared is not later[1] and runs.simulated == 3          # not shared: simulated again


def test_run_plan_runs_each_job_as_the_study_always_did(cfg):
    plan = Plan({"a": Job(cfg, [spec(cfg)]), "none": Job(cfg, [])}, lambda r: (len(r["a"]), r["none"]))
    assert run_plan(plan) == (1, [])


def test_figures_are_drawn_by_a_worker(tmp_path):
    t7 = {"W1": {"w": [0.4, 0.3, 0.3], "J0": 1.0, "J_opt": 0.9, "reduction_pct": 10.0},
          "W2": {"w": [0.3, 0.4, 0.3], "J0": 1.0, "J_opt": 0.8, "reduction_pct": 20.0}}
    figs = Figures(tmp_path)
    figs.submit("Fig 19", "fig19.png", "figures_studies", "weights", (t7,))
    assert figs.collect() == {"Fig 19": "fig19.png"}
    assert (tmp_path / "fig19.png").stat().st_size > 1000
    failing = Figures(tmp_path)
    failing.submit("Fig 19", "fig19.png", "figures_studies", "weights", ({"W1": {}},))   # no "J0": KeyError
    with pytest.raises(KeyError):
        failing.collect()
