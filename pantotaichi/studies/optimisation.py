"""Engineering-constrained optimisation of l0, lk, kb, cb (SPEC §5, paper §4.2; Tables 4–5).

The coordinate search (:mod:`.search`) proposes change ratios r; :class:`DesignEvaluator`
turns each pass's candidates into one ensemble launch and returns their J
(:mod:`.objective`), relative to the baseline design r = 0 at the same operating point.
Results are cached by r, so a point met twice is simulated once, and the baseline and
optimum histories are kept for Figs 11–16.
"""
from __future__ import annotations

from ..indices import PRIMARY_KEYS
from .objective import Penalty, Weights, evaluate, improvement_pct
from .runner import DESIGN_VARS, StudyConfig, baseline_design, design_from_r, run_specs, spec
from .search import STEPS, coordinate_search

CORRELATION_KEYS = ("pearson_pitch_diff", "xcorr_max", "xcorr_lag")


class DesignEvaluator:
    """``evaluate_batch`` for the search: r vectors → J, one launch per call.

    ``results[r]`` keeps the :class:`~pantotaichi.result.Result` of every point evaluated;
    the first point ever evaluated must be the baseline r = 0 unless ``base`` is given.
    """

    def __init__(self, cfg: StudyConfig, weights: Weights = Weights(), penalty: Penalty = Penalty(),
                 base_result=None, progress=None):
        self.cfg, self.weights, self.penalty, self.progress = cfg, weights, penalty, progress
        self.results = {}
        self.launches = 0
        if base_result is not None:
            self.results[(0.0,) * len(DESIGN_VARS)] = base_result

    @property
    def base(self) -> dict:
        res = self.results[(0.0,) * len(DESIGN_VARS)]
        if res.status != "ok":   # no reference for J: the study itself is void
            raise RuntimeError(f"baseline design diverged: {res.meta.get('divergence')}")
        return res.indices

    def simulate(self, rs: list) -> None:
        """Simulate every r of ``rs`` not seen yet, as one launch."""
        todo = [tuple(r) for r in rs if tuple(r) not in self.results]
        todo = list(dict.fromkeys(todo))
        if not todo:
            return
        specs = [spec(self.cfg, design_from_r(r, self.cfg.params)) for r in todo]
        self.launches += 1
        for r, res in zip(todo, run_specs(self.cfg, specs, self.progress)):
            self.results[r] = res

    def details(self, r) -> dict:
        return evaluate(self.results[tuple(r)].indices, self.base, self.weights, self.penalty)

    def __call__(self, rs: list) -> list:
        self.simulate(rs)
        return [self.details(r)["J"] for r in rs]


def table4(r_opt, params=None) -> dict:
    """Baseline values, change ratios and optimised values of l0, lk, kb, cb (Table 4)."""
    x0 = baseline_design(params)
    x = design_from_r(r_opt, params)
    return {k: {"baseline": x0[k], "r": float(rj), "optimised": x[k]} for k, rj in zip(DESIGN_VARS, r_opt)}


def table5(before: dict, after: dict) -> dict:
    """η before/after, improvements [%], and the pitch–force-difference correlations."""
    out = {"before": {k: before[k] for k in PRIMARY_KEYS}, "after": {k: after[k] for k in PRIMARY_KEYS},
           "improvement_pct": {k: improvement_pct(before[k], after[k]) for k in PRIMARY_KEYS}}
    for k in CORRELATION_KEYS:
        out[f"{k}_before"], out[f"{k}_after"] = before.get(k), after.get(k)
    for k in ("mean", "max", "min", "std"):
        out.setdefault("force_before", {})[k] = before[k]
        out.setdefault("force_after", {})[k] = after[k]
    return out


def run_optimisation(cfg: StudyConfig, weights: Weights = Weights(), penalty: Penalty = Penalty(),
                     steps=STEPS, base_result=None, progress=None) -> dict:
    """Coordinate search from the baseline; returns the summary and the evaluator.

    Summary keys: ``r`` (dict by variable), ``table4``, ``table5``, ``J0``, ``J``,
    ``J_reduction_pct``, ``search`` (full history), ``launches``, ``n_simulated``.
    """
    ev = DesignEvaluator(cfg, weights, penalty, base_result, progress)
    res = coordinate_search(ev, n_dim=len(DESIGN_VARS), steps=steps)
    before = ev.results[(0.0,) * len(DESIGN_VARS)]
    after = ev.results[tuple(res.r)]
    out = {"r": dict(zip(DESIGN_VARS, res.r)), "table4": table4(res.r, cfg.params),
           "table5": table5(before.indices, after.indices), "J0": res.J0, "J": res.J,
           "J_reduction_pct": improvement_pct(res.J0, res.J), "objective": ev.details(res.r),
           "search": res.as_dict(), "launches": ev.launches, "n_simulated": len(ev.results),
           "weights": list(weights.w), "config": cfg.describe()}
    return {"summary": out, "evaluator": ev, "before": before, "after": after}
