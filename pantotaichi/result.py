"""Result of one simulated instance, the same object from every engine."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import indices as idx


@dataclass
class Result:
    """Resampled histories of one instance (n_t samples at the timeline's sample rate).

    Histories may be empty (shape (0, ...)) when a sweep keeps indices only.
    """

    t: np.ndarray                 # (n_t,) sample times [s]
    strip_force: np.ndarray       # (n_t, k) contact force F_i of each strip (rear, front) [N]
    pitch: np.ndarray             # (n_t,) panhead pitch φ4 [rad] (0 for the lumped variant)
    strip_height: np.ndarray      # (n_t, k) strip contact-point height y_si [m]
    contact_position: np.ndarray  # (n_t, k) contact position s_i on the line [m]
    friction: np.ndarray          # (n_t, k) friction coefficient μ_i at the contacts [-]
    deflection_t: np.ndarray      # (n_snap,) times of the beam snapshots [s]
    deflection: np.ndarray        # (n_snap, n_nodes) wire displacement y at the nodes [m]
    node_x: np.ndarray            # (n_nodes,) node positions [m]
    indices: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    status: str = "ok"            # "ok" | "diverged"

    @property
    def total_force(self) -> np.ndarray:
        """F_Σ = F1 + F2 [N], (n_t,)."""
        return self.strip_force.sum(axis=1)

    def acceptance(self, window_start: float | None = None, sample_rate: float | None = None) -> dict:
        """The acceptance summary (``indices.ACCEPTANCE_KEYS``, EN 50367 style) of this result:
        from its indices, or computed from its histories over the window from
        ``window_start`` [s] at ``sample_rate`` [Hz] when the indices lack it (an archive
        written before the summary existed); NaN where neither is possible."""
        if all(k in self.indices for k in idx.ACCEPTANCE_KEYS):
            return {k: self.indices[k] for k in idx.ACCEPTANCE_KEYS}
        if window_start is None or sample_rate is None or len(self.t) < 2:
            return {k: float("nan") for k in idx.ACCEPTANCE_KEYS}
        total = self.total_force[idx.window_mask(self.t, window_start)]
        return idx.acceptance(total, sample_rate)

    def compute_indices(self, window_start: float, sample_rate: float, extended: bool = False) -> dict:
        """(Re)compute the SPEC §4 indices from the stored histories."""
        self.indices = idx.compute(self.t, self.strip_force, self.pitch, window_start, sample_rate,
                                   extended=extended)
        return self.indices


def diverged_result(meta: dict, reason: str, k: int, n_nodes: int) -> Result:
    """Placeholder for an instance that was flagged and stopped: NaN indices, no histories."""
    e = np.empty((0,))
    nan = float("nan")
    ind = {k_: nan for k_ in idx.INDEX_KEYS}
    return Result(e, np.empty((0, k)), e, np.empty((0, k)), np.empty((0, k)), np.empty((0, k)),
                  e, np.empty((0, n_nodes)), e, ind, dict(meta, divergence=reason), "diverged")
