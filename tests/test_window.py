"""The sliding window of spans (issue 19 item 4, docs/scheme.md "Sliding window"): the
ensemble engines integrate a window of whole spans around the pantograph; spans ahead join at
rest in the start state, spans behind are dropped. Its size is an accuracy setting: the indices
converge to the whole line's as it grows, and at the default size they are within 1e-6."""
from dataclasses import replace

import numpy as np
import pytest

from pantotaichi.config import WINDOW_AHEAD, WINDOW_BEHIND, WINDOW_SHIFT, EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.engines.common import step_plan
from pantotaichi.indices import INDEX_KEYS
from pantotaichi.model import InstanceSpec, Timeline, build_model
from pantotaichi.model.window import WindowSize, carve, move_state, plan_segments
from pantotaichi.params import KMH, Parameters

CFG = EngineConfig(snapshot_every=0, check_stability=False)
SHORT = Timeline(t_end=3.4, window_start=3.2)


def windowed(behind, ahead, shift=1, config=CFG):
    return replace(config, window=True, window_behind=behind, window_ahead=ahead, window_shift=shift)


def long_lead(lead: int) -> Parameters:
    """The default parameters with ``lead`` spans of line behind the start (so the window's
    rear cut acts from the first spans of travel on)."""
    p = Parameters()
    return replace(p, line=replace(p.line, lead_spans=lead))


def relative_changes(a, b) -> dict:
    return {k: abs(a.indices[k] - b.indices[k]) / abs(b.indices[k]) for k in INDEX_KEYS}


def test_a_window_as_long_as_the_line_is_the_whole_line():
    """A window that holds the whole line for the whole run is one segment on the line's own
    model: bitwise the run without a window."""
    m = build_model([InstanceSpec(scenario="adverse")], elements_per_span=2, timeline=SHORT)
    full = simulate(m, "taichi", CFG)[0]
    w = simulate(m, "taichi", windowed(100, 100))[0]
    assert w.meta["window"]["segments"] == 1 and w.meta["window"]["max_dofs"] == m.line.n_dof
    assert np.array_equal(w.strip_force, full.strip_force)
    assert np.array_equal(w.contact_position, full.contact_position)
    assert all(w.indices[k] == full.indices[k] for k in INDEX_KEYS)


def test_segments_hold_the_contacts_with_the_window_around_them():
    """Every step of the run lies in one segment; each segment ends on a sample boundary; its
    window holds ≥ ``behind`` whole spans behind the rear contact (at its start) and ≥ ``ahead``
    beyond the front one (at its end), unless cut by the line's ends; it moves by ``shift``."""
    m = build_model([InstanceSpec(), InstanceSpec(l0=0.3)], long_lead(12), elements_per_span=2,
                    timeline=Timeline(t_end=5.0, window_start=3.2), n_spans=60)
    plan = step_plan(m.timeline, 1e-4)
    size = WindowSize(6, 5, 2)
    segs = plan_segments(m, plan, size)
    assert segs[0].step0 == 0 and sum(s.n_steps for s in segs) == plan.n_steps
    assert all(a.step0 + a.n_steps == b.step0 for a, b in zip(segs, segs[1:]))
    assert all(s.step0 % plan.rec_every == 0 for s in segs)
    x = m.line.support_x
    for s in segs:
        t0, t1 = plan.time(s.step0), plan.time(s.step0 + s.n_steps)
        rear = np.min(m.s0 + m.speed[:, None] * max(t0 - m.timeline.t_run, 0) + m.offsets)
        front = np.max(m.s0 + m.speed[:, None] * max(t1 - m.timeline.t_run, 0) + m.offsets)
        assert x[s.first] <= rear - size.behind * 8.0 + 1e-9 or s.first == 0
        assert x[s.last] >= front + size.ahead * 8.0 - 1e-9 or s.last == len(x) - 1
    assert [b.first - a.first for a, b in zip(segs, segs[1:])] == [2] * (len(segs) - 1)


def test_a_carved_window_is_the_lines_own_spans():
    """The window's mesh is assembled from the whole line's elements, supports and rail joints:
    away from its two cut ends its M_c and K_c rows are the whole line's; its rest state,
    profiles and start are the whole line's over its dofs, supports and samples."""
    m = build_model([InstanceSpec(scenario="adverse")], elements_per_span=4, n_spans=30)
    sub, xa = carve(m, 5, 17)
    assert xa == 40.0 and sub.line.n_supports == 13 and sub.line.origin == 40.0
    d0 = int(m.line.support_dof[5])
    inner = slice(4, sub.line.n_dof - 4)
    whole = slice(d0 + 4, d0 + sub.line.n_dof - 4)
    assert np.allclose(sub.line.mass_band[:, inner], m.line.mass_band[:, whole], rtol=1e-14, atol=0)
    assert np.array_equal(sub.line.beam_stiffness_band[:, inner], m.line.beam_stiffness_band[:, whole])
    assert np.array_equal(sub.line.joint_x + xa, m.line.joint_x[(m.line.joint_x >= 40) & (m.line.joint_x <= 136)])
    assert np.array_equal(sub.qc0, m.qc0[:, d0:d0 + sub.line.n_dof])
    assert sub.s0 == m.s0 - 40.0 and np.array_equal(sub.mu[:, :10], m.mu[:, 160:170])
    # at rest in the start state, the window is in the whole line's equilibrium: K_w (q_c0 − q_c0) = 0
    # by construction, and the start state's dofs are the whole line's
    assert np.array_equal(sub.qc_start, m.qc_start[:, d0:d0 + sub.line.n_dof])


def test_moving_on_carries_kept_dofs_and_adds_spans_at_rest():
    m = build_model([InstanceSpec()], elements_per_span=2, n_spans=20)
    rng = np.random.default_rng(1)
    old, new = (2, 10), (4, 13)
    d = 2 * 2 * (10 - 2) + 2
    state = (m.q_start, m.q_start * 0, rng.normal(size=(1, d)), rng.normal(size=(1, d)))
    qp, vp, qc, vc = move_state(m, state, old, new)
    assert qc.shape == (1, 2 * 2 * 9 + 2)
    kept = slice(0, 2 * 2 * 6 + 2)          # supports 4..10 of the old window
    assert np.array_equal(qc[:, kept], state[2][:, 8:8 + 26]) and np.array_equal(vc[:, kept], state[3][:, 8:8 + 26])
    assert np.array_equal(qc[:, 26:], m.qc_start[:, 16 + 26:16 + qc.shape[1]]) and not vc[:, 26:].any()   # dof 16: support 4


@pytest.fixture(scope="module")
def convergence():
    """The default protocol (2 s of running at 120 km/h, adverse), coarse mesh, on a line with
    80 spans behind the start and ~90 beyond the end: both cuts of the window act."""
    m = build_model([InstanceSpec(scenario="adverse")], long_lead(80), elements_per_span=2, n_spans=170)
    full = simulate(m, "taichi", CFG)[0]
    sizes = (16, 32, None)
    out = {}
    for n in sizes:
        cfg = replace(CFG, window=True) if n is None else windowed(n, n)     # None: the default size
        w = simulate(m, "taichi", cfg)[0]
        out[n] = (max(relative_changes(w, full).values()), w.meta["window"])
    print({n: f"{v[0]:.2e}" for n, v in out.items()})
    return out


def test_indices_converge_with_the_window_size(convergence):
    # measured (docs/scheme.md "Sliding window"): worst relative change of the indices vs the
    # whole line 1.1e-3 at 16 + 16 spans, 1.7e-5 at 32 + 32, 5.9e-9 at the default 48 + 48 (shift 2)
    worst = {n: v[0] for n, v in convergence.items()}
    assert worst[16] > worst[32] > worst[None]
    assert worst[None] <= 1e-6
    assert convergence[None][1]["segments"] > 1 and convergence[None][1]["max_dofs"] < convergence[None][1]["line_dofs"]


def test_numpy_engine_runs_the_same_windows():
    """The numpy engine steps the same window models: its histories equal the Taichi engine's
    to the step-parity tolerance (docs/scheme.md: 1e-12 of the largest entry per step)."""
    m = build_model([InstanceSpec(scenario="adverse")], long_lead(4), elements_per_span=1,
                    timeline=Timeline(t_end=3.3, window_start=3.2), n_spans=16)
    cfg = windowed(2, 2, config=replace(CFG, dt=5e-4))
    a, b = simulate(m, "taichi", cfg)[0], simulate(m, "numpy", cfg)[0]
    assert a.meta["window"]["segments"] >= 2
    assert np.max(np.abs(a.strip_force - b.strip_force)) <= 1e-9 * np.max(np.abs(a.strip_force))
    assert np.array_equal(a.contact_position, b.contact_position) or \
        np.max(np.abs(a.contact_position - b.contact_position)) < 1e-12


def test_instances_at_other_speeds_get_their_own_windows():
    """Each speed runs its own windows: an ensemble of two speeds gives each instance its
    results alone, bitwise."""
    specs = [InstanceSpec(speed=120 * KMH, scenario="adverse"), InstanceSpec(speed=80 * KMH, scenario="adverse")]
    m = build_model(specs, long_lead(6), elements_per_span=1, timeline=SHORT, n_spans=24)
    cfg = windowed(3, 3)
    both = simulate(m, "taichi", cfg)
    for i in range(2):
        alone = simulate(m.subset([i]), "taichi", cfg)[0]
        assert np.array_equal(both[i].strip_force, alone.strip_force)
        assert all(both[i].indices[k] == alone.indices[k] for k in INDEX_KEYS)


def test_per_step_work_does_not_grow_with_the_line():
    """The dofs a step integrates are the window's: the same on a 200 m, a 2 km and a 20 km
    line (a window that fits in 200 m: 6 spans behind, 12 ahead), and on 2 km and 20 km at
    the default size; without the window they grow with the line."""
    tl = Timeline(t_end=6.0, window_start=3.2)

    def window_dofs(n_spans, size):
        m = build_model([InstanceSpec()], elements_per_span=4, timeline=tl, n_spans=n_spans)
        segs = plan_segments(m, step_plan(tl, 1e-4), size)
        return m.line.n_dof, max(carve(m, s.first, s.last)[0].line.n_dof for s in segs)

    small = WindowSize(6, 12)
    lines = {n: window_dofs(n, small) for n in (25, 250, 2500)}
    assert lines[25][1] == lines[250][1] == lines[2500][1] < lines[25][0] < lines[250][0] < lines[2500][0]
    default = WindowSize(WINDOW_BEHIND, WINDOW_AHEAD, WINDOW_SHIFT)
    assert window_dofs(250, default)[1] == window_dofs(2500, default)[1] < 2002


def test_a_window_off_the_sample_grid_starts_its_nodes_on_it():
    """Supports off the 0.25 m grid of μ and r(s) (8.1 m spans): the window's coordinates start
    at the grid point below its first support, its nodes δ after it; the contacts read the
    same mesh positions and profile values as on the whole line, and the numpy engine gives
    the Taichi one's forces."""
    p = Parameters()
    p = replace(p, line=replace(p.line, span=8.1, lead_spans=4))
    m = build_model([InstanceSpec(scenario="adverse")], p, elements_per_span=1, n_spans=24,
                    timeline=Timeline(t_end=3.3, window_start=3.1))
    sub, x0 = carve(m, 1, m.line.n_supports - 1)
    assert x0 == 8.0 and np.isclose(sub.line.node_x[0], 0.1) and not sub.line.uniform
    e, xi, _ = sub.line.locate(m.s0 - x0 + 3.0)
    e_full, xi_full, _ = m.line.locate(m.s0 + 3.0)
    assert e == e_full - 1 and abs(xi - xi_full) < 1e-12
    cfg = replace(CFG, dt=5e-4)
    full = simulate(m, "taichi", cfg)[0]
    # behind 2: the first span is dropped once the rear strip has run 1 span, ahead 50: never cut
    w = simulate(m, "taichi", windowed(2, 50, config=cfg))[0]
    assert w.meta["window"]["segments"] >= 2
    assert np.max(np.abs(w.contact_position - full.contact_position)) < 1e-12
    assert np.max(np.abs(w.friction - full.friction)) < 1e-12
    wn = simulate(m, "numpy", windowed(2, 50, config=cfg))[0]
    assert np.max(np.abs(wn.strip_force - w.strip_force)) <= 1e-9 * np.max(np.abs(w.strip_force))


def test_a_stretch_of_a_survey_runs_in_a_window(tmp_path):
    """A surveyed line (unequal spans off the sample grid, per-support heights and stiffnesses,
    rail joints from the rule) run from ``start_position`` in a window: the stretch's own spans
    move through the window, the contact positions are the whole stretch's, and the forces stay
    near the whole stretch's (a 6 + 6 window on a 0.6 s run: the minimum force within 9 %, the
    other indices within 0.3 %; docs/scheme.md)."""
    from pantotaichi.params import load
    from pantotaichi.params.overrides import apply_overrides
    rng = np.random.default_rng(3)
    x = np.concatenate([[0.0], np.cumsum(rng.uniform(7.5, 8.5, 59))])     # unequal spans, off the grid
    rows = [f"{float(xi)!r},{rng.normal(0, 2e-3)!r},{5e6 * (1 + 0.2 * rng.uniform(-1, 1))!r}" for xi in x]
    path = tmp_path / "supports.csv"
    path.write_text("x_m,height_offset_m,stiffness_n_per_m\n" + "\n".join(rows) + "\n")
    params = apply_overrides(load().params, {"line": {"survey": str(path), "start_position": 200.0}})
    m = build_model([InstanceSpec(scenario="adverse")], params, elements_per_span=1,
                    timeline=Timeline(t_end=3.8, window_start=3.2), n_spans=40)
    assert m.line.origin > 0 and m.line.support_stiffness is not None and not m.line.uniform
    full = simulate(m, "taichi", CFG)[0]
    w = simulate(m, "taichi", windowed(6, 6))[0]
    assert w.meta["window"]["segments"] >= 3 and w.meta["window"]["max_dofs"] < m.line.n_dof
    assert np.max(np.abs(w.contact_position - full.contact_position)) < 1e-9
    # measured: largest force difference 2.5 N (mean force 107 N), the mean within 1.6e-4
    assert 0 < np.max(np.abs(w.strip_force - full.strip_force)) < 4.0
    assert abs(w.indices["mean"] - full.indices["mean"]) < 1e-3 * full.indices["mean"]


def test_run_takes_the_window_from_the_command_line():
    """``pantotaichi run --window`` runs the window (its size in the JSON meta), and a window as
    long as the line gives the whole line's indices."""
    import json
    from typer.testing import CliRunner
    from pantotaichi_cli.main import app
    args = ["run", "--t-end", "3.4", "--elements-per-span", "2", "--scenario", "adverse", "--json"]
    whole = json.loads(CliRunner().invoke(app, args).stdout)["instances"][0]
    res = CliRunner().invoke(app, args + ["--window", "--window-behind", "2", "--window-ahead", "3"])
    assert res.exit_code == 0, res.output
    w = json.loads(res.stdout)["instances"][0]
    assert w["meta"]["window"]["behind"] == 2 and w["meta"]["window"]["ahead"] == 3
    long = json.loads(CliRunner().invoke(app, args + ["--window", "--window-behind", "99"]).stdout)["instances"][0]
    assert long["meta"]["window"]["segments"] == 1 and long["indices"] == whole["indices"]


@pytest.mark.parametrize("args, match", [
    (["--window-ahead", "5"], "--window-ahead needs --window"),
    (["--window", "--engine", "reference"], "--window needs an ensemble engine"),
])
def test_window_options_that_would_be_ignored_are_refused(args, match):
    from typer.testing import CliRunner
    from pantotaichi_cli.main import app
    res = CliRunner().invoke(app, ["run", "--t-end", "3.4", *args])
    assert res.exit_code == 2 and match in res.output


@pytest.mark.parametrize("engine", ["taichi", "numpy"])
def test_a_diverging_instance_is_flagged_and_isolated_in_a_window(engine):
    """An instance made to diverge (cb = 1e4 N s/m at dt = 1 ms, as in
    tests/test_taichi_engine.py) is flagged at the whole line's step and stays stopped across
    the window's moves; its neighbour's results are those of a run without it."""
    specs = [InstanceSpec(), InstanceSpec(cb=1e4)]
    m = build_model(specs, long_lead(4), elements_per_span=1, timeline=SHORT, n_spans=16)
    cfg = windowed(2, 2, config=replace(CFG, dt=1e-3))
    res = simulate(m, engine, cfg)
    whole = simulate(m, engine, replace(CFG, dt=1e-3))
    assert [r.status for r in res] == ["ok", "diverged"] and res[0].meta["window"]["segments"] >= 2
    assert res[1].meta["divergence"] == whole[1].meta["divergence"]
    alone = simulate(m.subset([0]), engine, cfg)[0]
    assert np.array_equal(res[0].strip_force, alone.strip_force)


def test_lane_groups_run_the_same_windows():
    """In the lanes layout (W = 2, a padded lane group, two support groups) a windowed run
    gives the scalar layout's results bitwise (fast math off, docs/scheme.md)."""
    specs = [InstanceSpec(scenario="adverse"), InstanceSpec(kb=3000.0), InstanceSpec(support_factor=1.2)]
    m = build_model(specs, long_lead(4), elements_per_span=1, timeline=SHORT, n_spans=16)
    scalar = simulate(m, "taichi", windowed(2, 2, config=replace(CFG, layout="scalar")))
    lanes = simulate(m, "taichi", windowed(2, 2, config=replace(CFG, layout="lanes", lanes=2)))
    assert lanes[0].meta["lanes"] == 2 and lanes[0].meta["window"]["segments"] >= 2
    for a, b in zip(scalar, lanes):
        assert np.array_equal(a.strip_force, b.strip_force)


def test_the_raise_runs_on_one_window():
    """With ``start = "raise"`` the contacts stand still until t_r: the first segment holds the
    whole raise (0 … t_r) and the window moves on only once the pantograph runs."""
    tl = Timeline(t_end=4.0, window_start=3.2, start="raise")
    m = build_model([InstanceSpec()], long_lead(10), elements_per_span=1, timeline=tl, n_spans=40)
    plan = step_plan(tl, 1e-4)
    segs = plan_segments(m, plan, WindowSize(4, 4, 1))
    assert plan.time(segs[0].step0 + segs[0].n_steps) > tl.t_run and len(segs) > 2
    assert segs[0].first == 5     # the rear strip at s0 − l0 = 79.85 m: span 9, 4 spans behind it


def test_a_sweep_runs_the_window_over_stretches_of_a_survey(tmp_path):
    """``sweep --window`` over ``start_position_m`` of the surveyed example: each stretch's
    indices are bit for bit those of ``run --window`` at that start, the sweep records the
    window's settings, and its MCAP archive (no beam snapshots in a window) replays."""
    import json
    from typer.testing import CliRunner
    from pantotaichi_cli.main import app
    base = ["--params", "examples/surveyed_line/line.toml", "--t-end", "3.5", "--window", "--window-behind", "6",
            "--window-ahead", "12"]
    res = CliRunner().invoke(app, ["sweep", "--set", "start_position_m=0,40", "--json", "--no-progress",
                                   "--mcap", str(tmp_path / "s.mcap"), *base])
    assert res.exit_code == 0, res.output
    sweep = json.loads(res.stdout)
    settings = sweep["sweep"]["settings"]
    assert (settings["window"], settings["window_behind"], settings["window_ahead"]) == (True, 6, 12)
    for pos, row in zip((0, 40), sweep["instances"]):
        one = json.loads(CliRunner().invoke(app, ["run", "--start-position", str(pos), "--json", *base]).stdout)
        indices = one["instances"][0]["indices"]
        assert one["instances"][0]["meta"]["window"]["behind"] == 6
        assert all(row[k] == indices[k] for k in indices if k in row) and "eta_sigma" in row
    replay = CliRunner().invoke(app, ["replay", str(tmp_path / "s.mcap")])
    assert replay.exit_code == 0, replay.output


def test_a_sweep_file_turns_the_window_on(tmp_path):
    """``[run] window = true`` in a sweep file is the same as ``--window``."""
    import json
    from typer.testing import CliRunner
    from pantotaichi_cli.main import app
    path = tmp_path / "w.toml"
    path.write_text("[sweep]\nspeed = [120]\n[run]\nt_end = 3.4\nwindow = true\nwindow_behind = 2\nwindow_ahead = 3\n")
    res = CliRunner().invoke(app, ["sweep", "--file", str(path), "--json", "--no-progress"])
    assert res.exit_code == 0, res.output
    settings = json.loads(res.stdout)["sweep"]["settings"]
    assert (settings["window"], settings["window_behind"], settings["window_ahead"]) == (True, 2, 3)


@pytest.mark.parametrize("args, match", [
    (["--window-ahead", "5"], "--window-ahead needs --window"),
    (["--window", "--engine", "reference"], "--window needs an ensemble engine"),
    (["--window", "--window-behind", "-1"], "window_behind"),
])
def test_sweep_window_options_that_would_be_ignored_are_refused(args, match):
    from typer.testing import CliRunner
    from pantotaichi_cli.main import app
    res = CliRunner().invoke(app, ["sweep", "--t-end", "3.4", *args])
    assert res.exit_code == 2 and match in res.output, res.output


@pytest.mark.parametrize("engine", ["taichi", "numpy"])
def test_live_chunks_come_segment_by_segment(engine):
    """One speed: ``on_chunk`` gets each segment's samples as it finishes, and the chunks put
    together are the results' histories and times; two speeds: the whole run once."""
    m = build_model([InstanceSpec(scenario="adverse"), InstanceSpec(friction_seed=5)], elements_per_span=1,
                    timeline=SHORT)
    chunks = []
    cfg = windowed(2, 3, config=replace(CFG, dt=5e-4))       # a coarse step: the segments are what is tested
    res = simulate(m, engine, cfg, on_chunk=chunks.append)
    assert len(chunks) == res[0].meta["window"]["segments"] > 2
    assert np.array_equal(np.concatenate([c["t"] for c in chunks]), res[0].t)
    for key in ("strip_force", "pitch", "contact_position"):
        joined = np.concatenate([c[key] for c in chunks], axis=1)
        assert np.array_equal(joined, np.stack([getattr(r, key) for r in res]))
    assert all("deflection" not in c and not c["diverged"].any() for c in chunks)
    two = build_model([InstanceSpec(speed=100 * KMH), InstanceSpec()], elements_per_span=1, timeline=SHORT)
    chunks = []
    simulate(two, engine, cfg, on_chunk=chunks.append)
    assert len(chunks) == 1


@pytest.mark.parametrize("engine", ["taichi", "numpy"])
def test_snapshots_hold_the_windows_nodes(engine):
    """Beam snapshots of a windowed run: the whole line's nodes at the whole run's snapshot
    times, finite exactly on the nodes of the window of their time (NaN elsewhere), and from a
    window as long as the line bit for bit the whole run's."""
    m = build_model([InstanceSpec(scenario="adverse")], long_lead(6), elements_per_span=1, timeline=SHORT)
    cfg = replace(CFG, snapshot_every=7, dt=5e-4)             # a coarse step keeps the numpy runs short
    whole = simulate(m, engine, cfg)[0]
    long = simulate(m, engine, windowed(99, 99, config=cfg))[0]
    assert long.meta["window"]["segments"] == 1
    assert np.array_equal(long.deflection, whole.deflection) and np.array_equal(long.deflection_t, whole.deflection_t)
    w = simulate(m, engine, windowed(2, 3, config=cfg))[0]
    assert w.deflection.shape == whole.deflection.shape and np.array_equal(w.deflection_t, whole.deflection_t)
    held = np.isfinite(w.deflection)
    assert held[0].all()                                  # the start: the whole line at rest
    later = held[1:]
    assert later.any(axis=1).all() and not later[-1].all()     # the rear cut has dropped nodes
    for row in later:                                     # one contiguous run of nodes: a window
        idx = np.flatnonzero(row)
        assert np.array_equal(idx, np.arange(idx[0], idx[-1] + 1))
    # each window node is the whole line's node: measured 9.0 µm apart here at dt 0.1 ms and at
    # 0.5 ms (the cuts' reflections on a 2 + 3 window; at 0.1 ms the wire moved 29 µm about its
    # sag), while one node off would be 3.4 mm off (the static sag between neighbouring
    # supports) in every snapshot
    near = np.abs(w.deflection[held] - whole.deflection[held])
    assert np.max(near) < 1e-4


def test_a_windowed_run_archives_and_streams_its_snapshots(tmp_path):
    """``run --window --mcap --rrd``: the archive replays with the window's snapshots, and
    the .rrd is written (its strips drop the nodes off the window)."""
    from typer.testing import CliRunner
    from pantotaichi_cli.main import app
    args = ["run", "--t-end", "3.4", "--elements-per-span", "2", "--window", "--window-behind", "2",
            "--window-ahead", "3", "--mcap", str(tmp_path / "w.mcap"), "--rrd", str(tmp_path / "w.rrd")]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    assert (tmp_path / "w.rrd").stat().st_size > 0
    from pantotaichi.io.replay import read_archive
    meta, results = read_archive(tmp_path / "w.mcap", strict=True)
    r = results[0]
    assert r.deflection.shape[0] == len(r.deflection_t) > 1 and np.isnan(r.deflection[-1]).any()
