"""Studies end to end on tiny configurations (numpy engine): CLI, report, directions.

Timelines are 0.2–0.3 s of running so each launch takes a few seconds; the numbers they
give are not the paper's protocol, only the plumbing and the signs are checked.
"""
import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from pantotaichi.model import Timeline
from pantotaichi.studies import runner
from pantotaichi.studies.montecarlo import run_monte_carlo, run_scan
from pantotaichi.indices import PRIMARY_KEYS
from pantotaichi.studies.objective import improvement_pct
from pantotaichi.studies.runner import DESIGN_VARS, design_from_r, quick_config, run_specs, spec
from pantotaichi_cli.main import app

TINY = ["--engine", "numpy", "--quick", "--t-end", "3.22"]


def test_reproduce_quick_writes_report_and_summary(tmp_path, monkeypatch):
    # --quick with an even shorter protocol (0.1 s of running, statistics over all of it)
    # so the whole pipeline (≈ 16 launches) fits in well under a minute
    monkeypatch.setattr(runner, "QUICK_TIMELINE", Timeline(t_end=3.1, window_start=3.0))
    out = tmp_path / "rep"
    res = CliRunner().invoke(app, ["reproduce", "--engine", "numpy", "--quick", "--seeds", "2", "--json",
                                   "--out", str(out)])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    for key in ("table1", "table2", "table4", "table5", "table8", "sensitivity_ranking", "wall_s", "bands", "seeds"):
        assert key in data
    # issue 18: two realisations, every statement with a median, a band and a verdict
    d = data["directions"]
    assert data["seeds"]["n"] == 2 and d["seeds"] == 2
    assert d["held"] + d["contradicted"] + d["unresolved"] == d["total"] == len(d["statements"]) > 28
    for s in d["statements"]:
        assert s["verdict"] in ("holds", "contradicted", "unresolved") and s["seeds"] in (0, 1, 2)
        assert len(s["band"]) == 2 and len(s["values"]) == 2
    assert {s["seeds"] for s in d["statements"]} == {1, 2}     # the search and Table 3: reference only
    assert data["bands"]["table2"]["adverse"]["mean"]["n"] == 2
    assert set(data["bands"]) >= {"table1", "table2", "table5", "table6", "table7", "table8"}
    assert set(data["table4"]["r"]) == {"l0", "lk", "kb", "cb"}
    assert all(abs(v) <= 0.30 + 1e-12 for v in data["table4"]["r"].values())
    assert sorted(data["sensitivity_ranking"]["eta_phi"]) == ["cb", "kb", "l0", "lk"]
    for case in ("baseline", "adverse"):
        assert set(data["table2"][case]) == {"max", "min", "mean", "std"}
    report = (out / "report.md").read_text()
    assert "Table 2" in report and "Table 8" in report and "263.92" in report   # paper value beside ours
    assert "Over 2 realisations (Table 2)" in report and "paper's percentile" in report
    assert len(list(out.glob("fig*.png"))) == 16
    # the search never ends above its start: J(r*) ≤ J(0) = 1
    opt = json.loads((out / "summary.json").read_text())["optimisation"]
    assert opt["J0"] == 1.0 and opt["J"] <= opt["J0"]


def test_study_sensitivity_cli_one_launch():
    res = CliRunner().invoke(app, ["study", "sensitivity", *TINY, "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["n_instances"] == 31
    assert set(data["f0_check"]["max_abs_pct"]) == {"eta_phi", "eta_sigma", "eta_U"}


def test_bad_r_is_a_one_line_error():
    res = CliRunner().invoke(app, ["study", "robustness", *TINY, "--r", "0,0,0.5,0"])
    assert res.exit_code == 2 and "--r needs" in res.output


def test_headline_directions_short_run():
    # Measured with this configuration (0.3 s running, numpy, dt 0.2 ms): adverse raises
    # the pitch (0.63° → 1.37°), and a shorter spring box lowers pitch and imbalance
    # (paper §4.1: "a moderate reduction in lk moves the response towards the low-pitch,
    # low-imbalance region"; our lk trend +0.86 %/% on η_φ, +0.63 %/% on η_U).
    cfg = quick_config("numpy").with_(timeline=Timeline(t_end=3.3, window_start=3.2))
    lk = 0.1506
    r = run_specs(cfg, [spec(cfg, scenario="baseline"), spec(cfg), spec(cfg, {"lk": 0.7 * lk}),
                        spec(cfg, {"lk": 1.3 * lk})])
    eta = [x.indices for x in r]
    assert eta[1]["eta_phi"] > 1.5 * eta[0]["eta_phi"]
    assert eta[2]["eta_phi"] < eta[1]["eta_phi"] < eta[3]["eta_phi"]
    assert eta[2]["eta_U"] < eta[1]["eta_U"] < eta[3]["eta_U"]


def test_monte_carlo_and_scan_tiny():
    """The summaries are their definitions applied to the per-realisation (per-design) lists,
    a realisation's improvement is that of its own two instances run alone (bitwise: the
    numpy engine's arithmetic per instance does not depend on the batch), and the shorter
    spring box (r_lk = −0.3) lowers the pitch in every realisation (test_headline_directions)."""
    cfg = quick_config("numpy").with_(timeline=Timeline(t_end=3.22, window_start=3.2), elements_per_span=2)
    r_opt = (0.0, -0.3, 0.0, 0.0)
    mc = run_monte_carlo(cfg, r_opt, n=3)
    imp = {k: np.array(v) for k, v in mc["improvements_pct"].items()}
    assert mc["n"] == 3 and len(imp["eta_phi"]) == 3 and len(mc["seeds"]) == 3
    assert mc["p_all_better"] == np.mean(np.all([imp[k] > 0 for k in PRIMARY_KEYS], axis=0))
    for k in PRIMARY_KEYS:
        s = mc["improvement"][k]
        half = 1.96 * np.std(imp[k], ddof=1) / math.sqrt(3)
        assert s["mean"] == pytest.approx(np.mean(imp[k]), rel=1e-12)
        assert s["mean_ci95"] == pytest.approx((np.mean(imp[k]) - half, np.mean(imp[k]) + half), rel=1e-12)
        assert s["p_better"] == np.mean(imp[k] > 0)
    assert mc["improvement"]["eta_phi"]["p_better"] == 1.0
    fs, hs = mc["seeds"][0]
    alone = run_specs(cfg, [spec(cfg, friction_seed=fs, height_seed=hs),
                            spec(cfg, design_from_r(r_opt, cfg.params), friction_seed=fs, height_seed=hs)])
    for k in PRIMARY_KEYS:
        assert imp[k][0] == improvement_pct(alone[0].indices[k], alone[1].indices[k])
    sc = run_scan(cfg, r_opt, n=8)
    assert sc["n_designs"] == 8 and len(sc["r"]) == 8
    feasible = np.array(sc["feasible"])
    assert sc["n_feasible"] == feasible.sum()
    # the Pareto front, by brute force: the feasible designs no other feasible design dominates
    eta = np.array(sc["eta"])[feasible]
    front = [i for i in range(len(eta)) if not np.any(np.all(eta <= eta[i], 1) & np.any(eta < eta[i], 1))]
    assert sorted(map(tuple, (np.array(sc["r"])[feasible][front]).tolist())) == \
        sorted(tuple(p["r"][v] for v in DESIGN_VARS) for p in sc["pareto"])
    assert sc["best"]["J"] == min(np.array(sc["J"])[feasible])
    assert sc["J_search"] < 1.0          # the search optimum improves on the baseline (J = 1)
