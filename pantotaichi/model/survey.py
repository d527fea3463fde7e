"""The stretch of a surveyed line that a run covers (issue 19, docs/surveyed-line.md).

A survey (``LineParams.survey``) lists the supports of a real line by position x along it
(the line position, in the survey's own coordinates). A run covers a *stretch*: the
pantograph's reference point starts at ``LineParams.start_position`` S at t_r and travels
d = v_max (t_end − t_r). The stretch's mesh holds, like the built-in line (SPEC §2.2):

- ``lead_spans`` spans before the span that holds S (the survey's own supports; where the
  survey begins closer to S, spans of the survey's first span length are added before it,
  at the nominal height, stiffness and clamp mass);
- every support up to the first at or beyond S + d + reach (reach: the contacts' largest
  offset from the reference point), then ``trail_spans`` more (spans of the last span
  length are added where the survey ends);

so a stretch whose reference path [S, S + d] leaves the survey is refused. The mesh starts
at its first support: mesh coordinate x is line position ``origin + x``; the start is
s0 = S − origin in mesh coordinates. Every span gets at least ``elements_per_span``
elements, more in a span longer than the survey's median span
(:func:`~pantotaichi.model.line.span_element_counts`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import LineParams, linefiles
from .line import SupportLayout, span_element_counts


@dataclass(frozen=True)
class Stretch:
    """The supports of a stretch (mesh coordinates) and the survey's values at them."""

    layout: SupportLayout
    s0: float                  # the reference point at t_r, mesh coordinates [m]
    height_offsets: np.ndarray  # surveyed Δh of each mesh support [m] (0 on added spans)
    surveyed: np.ndarray       # (n_supports,) bool: the support is the survey's (not added)

    def describe(self, lp: LineParams) -> dict:
        """JSON-ready: the stretch's line positions and the survey it comes from."""
        x = self.layout.support_x + self.layout.origin
        return {"start_position_m": float(lp.start_position), "first_support_m": float(x[0]),
                "last_support_m": float(x[-1]), "n_spans": int(len(x) - 1),
                "added_spans": int(np.sum(~self.surveyed[1:] | ~self.surveyed[:-1])),
                "survey": lp.survey.path, "survey_sha256": lp.survey.sha256}


def survey_columns(lp: LineParams) -> dict:
    """The survey's columns (``params.linefiles.columns``)."""
    return linefiles.columns(lp.survey)


def _check_path(x: np.ndarray, start: float, travel: float, name: str) -> None:
    """The reference point's path [S, S + d] lies on the survey (one-line error otherwise);
    d: the travel of the fastest instance [m]."""
    if start < x[0] or start + travel > x[-1]:
        raise ValueError(f"the stretch from {start:g} m to {start + travel:g} m (start_position + travel of the "
                         f"fastest instance) lies outside the survey {name} ({x[0]:g}–{x[-1]:g} m)")


def _lead(x: np.ndarray, start: float, lead: int) -> tuple:
    """(index of the first surveyed support of the mesh, supports added before the survey)."""
    i_s = int(np.searchsorted(x, start, side="right")) - 1
    first = i_s - lead
    return max(first, 0), max(-first, 0)


def spans_needed(lp: LineParams, travel: float, reach: float, path: float | None = None) -> int:
    """Spans of the stretch's mesh for a line sized for reference-point travel ``travel`` [m]
    (at least ``min_line_speed``'s, as the built-in line) with contacts up to ``reach`` [m]
    from the reference point (module doc). ``path`` [m]: the travel of the fastest instance,
    which must stay on the survey (default ``travel``)."""
    x = survey_columns(lp)["x_m"]
    start = float(lp.start_position)
    _check_path(x, start, travel if path is None else path, lp.survey.name)
    check_joints(lp, x)
    first, added = _lead(x, start, lp.lead_spans)
    covered = start + travel + reach
    last = int(np.searchsorted(x, covered, side="left"))
    if last > len(x) - 1:       # the last contact beyond the last support: spans added after it
        last = len(x) - 1 + int(np.ceil((covered - x[-1]) / (x[-1] - x[-2])))
    return added + (last - first) + lp.trail_spans


def build_stretch(lp: LineParams, n_spans: int, elements_per_span: int) -> Stretch:
    """The stretch of ``n_spans`` spans from the lead spans before ``lp.start_position``
    (:func:`spans_needed` of them at least; module doc)."""
    cols = survey_columns(lp)
    x = cols["x_m"]
    first, added = _lead(x, float(lp.start_position), lp.lead_spans)
    n_after = max(first + (n_spans - added) - (len(x) - 1), 0)       # supports added after the survey
    ahead = x[0] - (x[1] - x[0]) * np.arange(added, 0, -1)
    behind = x[-1] + (x[-1] - x[-2]) * np.arange(1, n_after + 1)
    idx = np.arange(first, min(first + n_spans - added, len(x) - 1) + 1)
    pos = np.concatenate([ahead, x[idx], behind])
    surveyed = np.concatenate([np.zeros(added, bool), np.ones(len(idx), bool), np.zeros(n_after, bool)])
    origin = float(pos[0])
    support_x = pos - origin

    def per_support(column, default):
        if column not in cols:
            return None
        out = np.full(len(pos), float(default))
        out[surveyed] = cols[column][idx]
        return out

    heights = np.zeros(len(pos))
    heights[surveyed] = cols["height_offset_m"][idx]
    nominal = float(np.median(np.diff(x)))
    layout = SupportLayout(support_x, span_element_counts(np.diff(support_x), elements_per_span, nominal),
                           per_support("stiffness_n_per_m", lp.support_stiffness),
                           per_support("clamp_mass_kg", lp.support_mass), joint_positions(lp, origin, support_x[-1]),
                           origin)
    return Stretch(layout, float(lp.start_position) - origin, heights, surveyed)


def joint_positions(lp: LineParams, origin: float, length: float = np.inf):
    """Rail joints of the mesh [m, mesh coordinates] from ``lp.joints`` (line positions) on
    [0, length); None without a joints file (the ``joint_spacing`` rule)."""
    if lp.joints is None:
        return None
    xj = linefiles.columns(lp.joints)["x_m"] - origin
    return xj[(xj >= 0.0) & (xj < length)]


def check_joints(lp: LineParams, x: np.ndarray) -> None:
    """Every rail joint of ``lp.joints`` lies within the survey's extent ``x`` (a joint far
    beyond it is a unit mistake: positions in mm)."""
    if lp.joints is None:
        return
    xj = linefiles.columns(lp.joints)["x_m"]
    out = np.flatnonzero((xj < x[0] - (x[1] - x[0])) | (xj > x[-1] + (x[-1] - x[-2])))
    if len(out):
        raise ValueError(f"{lp.joints.name}: the rail joint at x_m = {xj[out[0]]:g} lies outside the survey "
                         f"{lp.survey.name} ({x[0]:g}–{x[-1]:g} m): positions in mm? The column is in m")
