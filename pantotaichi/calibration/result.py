"""What a calibration returns: the optimum, its residuals, the identified ranges, the
calibrated parameter set, every evaluated candidate and what they cost."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params import EffectiveParams
from .free import overrides
from .objective import residual_rows, seed_jackknife
from .setup import scan_spacing

OBJECTIVE_TEXT = {
    "rms": "sqrt(sum_k w_k e_k^2 / sum_k w_k), e_k = (seed mean of the model statistic - measured) / |measured|",
    "mean-max": "mean over cases of the mean over seeds of max_k (w_k / max w) |model - measured| / |measured|",
    "worst": "max_k (w_k / max w) |e_k|, e_k = the error of the seed mean of the model statistic (relative to "
             "|measured|, or beyond the target's tolerance relative to its scale)",
}


@dataclass
class CalibrationResult:
    """The outcome of :func:`~.method.calibrate` (``as_dict`` for JSON; ``params`` for ``--params``)."""

    setup: object
    start: object                 # Candidate at the starting parameters (clipped to the bounds)
    scan: list                    # Candidates of the scan
    search: object                # studies.search.SearchResult in r = u − 0.5, or None
    best: object                  # Candidate
    profiles: list                # per free parameter: {"u": grid, "candidates": [...]}
    candidates: list              # every evaluated Candidate, in order
    cost: dict
    wall_s: float
    params: EffectiveParams       # the calibrated parameter set

    @classmethod
    def assemble(cls, setup, ev, start, scan, search, best, profiles, *, wall_s: float) -> "CalibrationResult":
        where = f"calibrate {setup.targets.source or 'targets'}"
        label = f"{setup.start.label} calibrated on {setup.targets.name or setup.targets.source or 'a line test'}"
        params = setup.start.with_overrides(overrides(setup.free, best.values, setup.start.params), where, label)
        cost = dict(ev.cost)
        cost["per_candidate_s"] = cost["wall_s"] / max(cost["candidates"], 1)
        cost["per_instance_s"] = cost["simulate_s"] / max(cost["instances"], 1)
        cost["instances_per_candidate"] = cost["instances"] / max(cost["candidates"], 1)
        return cls(setup, start, scan, search, best, profiles, list(ev.order), cost, wall_s, params)

    @property
    def J(self) -> float:
        return self.best.J(self.setup.objective)

    def values(self, cand=None) -> dict:
        """{name: value [SI]} of the free parameters at ``cand`` (default: the optimum)."""
        cand = cand or self.best
        return {f.name: float(v) for f, v in zip(self.setup.free, cand.values)}

    def residuals(self, cand=None) -> list:
        cand = cand or self.best
        return residual_rows(self.setup.targets.cases, cand.stats) if cand.status == "ok" else []

    def identified(self) -> dict:
        """Per free parameter: where J stays within ``profile_tolerance`` of J* — along the
        line scan through the optimum (``lo``/``hi``: the others held) and along the scan's
        lower envelope (``envelope``: the others free, at the envelope's bin resolution)."""
        obj, tol, env = self.setup.objective, self.setup.profile_tolerance, self.envelopes()
        out = {}
        for j, (f, p) in enumerate(zip(self.setup.free, self.profiles)):
            row = identified_range(f, p["u"], [c.J(obj) for c in p["candidates"]], self.best.u[j], self.J, tol)
            row["envelope"] = envelope_range(f, env[f.name], self.J, tol)
            out[f.name] = row
        return out

    def seed_se(self, cand=None) -> float:
        """Jackknife (leave-one-seed-out) standard error of J at ``cand`` (default: the optimum)."""
        cand = cand or self.best
        if cand.status != "ok":
            return math.nan
        return seed_jackknife(self.setup.targets.cases, cand.stats, self.setup.objective)

    def envelopes(self) -> dict:
        """Per free parameter: the lower envelope of every evaluated candidate's J projected on
        that axis (the others free) — for each of ≈ 2√n_scan equal bins of the unit axis, its
        bounds [SI] and the lowest J in it: an upper bound on the parameter's profile
        (J minimised over the others), as fine as the scan and the refinement sampled it."""
        bins = max(4, int(round(2 * math.sqrt(len(self.scan)))))
        js = np.array([c.J(self.setup.objective) for c in self.candidates])
        out = {}
        for j, f in enumerate(self.setup.free):
            u = np.array([c.u[j] for c in self.candidates])
            rows = lower_envelope(u, js, bins)
            out[f.name] = {"lo": [f.value(a) for a, _, _ in rows], "hi": [f.value(b) for _, b, _ in rows],
                           "J": [v for _, _, v in rows]}
        return out

    def as_dict(self) -> dict:
        s, obj = self.setup, self.setup.objective
        h = scan_spacing(s.n_scan, len(s.free))
        return {
            "targets": {"file": s.targets.source, "name": s.targets.name,
                        "cases": [c.describe(s.n_seeds) for c in s.targets.cases]},
            "free": [f.describe() for f in s.free],
            "objective": obj, "objective_definition": OBJECTIVE_TEXT[obj],
            "best": _cand_dict(self, self.best) | {"J_seed_se": self.seed_se(), "residuals": self.residuals()},
            "start": _cand_dict(self, self.start) | {"J_seed_se": self.seed_se(self.start),
                                                      "label": s.start.label, "hash": s.start.hash,
                                                      "residuals": self.residuals(self.start)},
            "identified": self.identified(),
            "params": {"label": self.params.label, "hash": self.params.hash},
            "method": {"n_scan": s.n_scan, "scan_seed": s.scan_seed, "n_seeds_default": s.n_seeds,
                       "scan_spacing_unit": h,
                       "scan_resolution": {f.name: f.resolution(h) for f in s.free},
                       "refine": bool(s.refine), "refine_steps_unit": list(s.refine_step_sizes()) if s.refine else [],
                       "refine_passes": s.refine_passes, "diagonals": s.diagonals,
                       "profile_points": s.profile_points, "profile_tolerance": s.profile_tolerance},
            "engine": _engine_dict(s),
            "refinement": None if self.search is None else self.search.as_dict(),
            "profiles": {f.name: {"values": [f.value(x) for x in p["u"]],
                                  "J": [c.J(obj) for c in p["candidates"]]}
                         for f, p in zip(s.free, self.profiles)},
            "envelopes": self.envelopes(),
            "candidates": [_cand_dict(self, c) for c in self.candidates],
            "cost": self.cost, "wall_s": self.wall_s,
        }


def _cand_dict(res: CalibrationResult, c) -> dict:
    return {"phase": c.phase, "values": res.values(c), "u": list(c.u), "J": c.J(res.setup.objective),
            "J_rms": c.J("rms"), "J_mean_max": c.J("mean-max"), "worst": c.J("worst"), "status": c.status}


def _engine_dict(s) -> dict:
    cfg = s.engine_config()
    out = {"engine": s.engine, "variant": s.variant, "elements_per_span": s.elements_per_span,
           "chunk_size": s.chunk_size}
    if s.engine == "reference":
        out.update({k: getattr(cfg.reference, k) for k in ("rtol", "atol", "max_step")})
    else:
        out.update({k: getattr(cfg, k) for k in ("dt", "precision", "backend")})
    return out


def identified_range(f, grid, js, u_best: float, j_best: float, tol: float) -> dict:
    """The run of the profile ``(grid, js)`` around ``u_best`` with J ≤ J* + tol, in f's values."""
    grid, js = np.asarray(grid, float), np.asarray(js, float)
    i0 = int(np.argmin(np.abs(grid - u_best)))
    ok = js <= j_best + tol
    lo = hi = i0
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(grid) - 1 and ok[hi + 1]:
        hi += 1
    return {"lo": f.value(grid[lo]), "hi": f.value(grid[hi]), "best": f.value(u_best), "unit": f.unit,
            "at_lower_bound": bool(lo == 0 and ok[0]), "at_upper_bound": bool(hi == len(grid) - 1 and ok[-1]),
            "tolerance": tol}


def envelope_range(f, env: dict, j_best: float, tol: float) -> dict:
    """The span of the envelope bins with J ≤ J* + tol (a bin at a bound of ``f`` flags that bound)."""
    ok = [i for i, v in enumerate(env["J"]) if v <= j_best + tol]
    if not ok:
        return {"lo": math.nan, "hi": math.nan, "at_lower_bound": False, "at_upper_bound": False}
    lo, hi = env["lo"][ok[0]], env["hi"][ok[-1]]
    return {"lo": lo, "hi": hi, "at_lower_bound": bool(math.isclose(lo, f.lo, rel_tol=1e-9, abs_tol=1e-300)),
            "at_upper_bound": bool(math.isclose(hi, f.hi, rel_tol=1e-9))}


def lower_envelope(u: np.ndarray, js: np.ndarray, bins: int) -> list:
    """(bin start, bin end, min J) of the points ``u`` ∈ [0, 1] in each of ``bins`` equal bins
    (bins without a finite J dropped)."""
    edges = np.linspace(0.0, 1.0, bins + 1)
    idx = np.clip(np.searchsorted(edges, u, side="right") - 1, 0, bins - 1)
    out = []
    for b in range(bins):
        sel = (idx == b) & np.isfinite(js)
        if np.any(sel):
            out.append((float(edges[b]), float(edges[b + 1]), float(np.min(js[sel]))))
    return out
