"""Rerun streaming: the .rrd read back holds the logged entities, values and blueprint."""
from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.io.rerun_io import RerunLogger, deflection_bounds, parse_instances
from pantotaichi.model import InstanceSpec, Timeline, build_model

CONFIG = EngineConfig(dt=2e-4, snapshot_every=10, steps_per_launch=500)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Three instances simulated, instances 0 and 2 streamed chunk by chunk to an .rrd."""
    specs = [InstanceSpec(scenario="adverse"), InstanceSpec(kb=3000.0), InstanceSpec(speed=100 / 3.6)]
    model = build_model(specs, timeline=Timeline(t_end=3.3, window_start=3.1))
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    logger = RerunLogger(model, "save", rrd_path=path, keys=[0, 2], recording_id="test-recording")
    results = simulate(model, engine="numpy", config=CONFIG, on_chunk=logger)
    logger.close()
    return model, results, path


def columns(path, entity_path, component):
    """(sim_time ns, values) of one entity's temporal rows, chunks joined and sorted by time."""
    times, values = [], []
    for chunk in RrdReader(path).stream():
        if chunk.entity_path == entity_path and not chunk.is_static:
            batch = chunk.to_record_batch()
            if component in batch.schema.names:
                times.append(batch.column("sim_time").cast(pa.int64()).to_numpy())
                values += batch.column(component).to_pylist()
    times = np.concatenate(times)
    order = np.argsort(times, kind="stable")
    return times[order], [values[i] for i in order]


def test_recording_has_its_id_and_the_chosen_instances(recorded):
    _, _, path = recorded
    reader = RrdReader(path)
    assert [r.recording_id for r in reader.recordings()] == ["test-recording"]
    entities = {c.entity_path for c in reader.stream()}
    for key in ("0000", "0002"):
        for name in ("forces", "pitch", "friction", "line/deflection", "line/strips", "parameters"):
            assert f"/instance_{key}/{name}" in entities
    assert not any(e.startswith("/instance_0001") for e in entities)


def test_time_series_equal_the_simulated_values(recorded):
    _, results, path = recorded
    r = results[2]
    t_ns, forces = columns(path, "/instance_0002/forces", "Scalars:scalars")
    assert np.array_equal(t_ns, np.round(r.t * 1e9).astype(np.int64))
    expected = np.column_stack([r.strip_force, r.total_force])
    assert np.array_equal(np.array(forces), expected)   # scalars are stored as f64
    _, pitch = columns(path, "/instance_0002/pitch", "Scalars:scalars")
    assert np.array_equal(np.array(pitch).ravel(), np.degrees(r.pitch))
    _, mu = columns(path, "/instance_0002/friction", "Scalars:scalars")
    assert np.array_equal(np.array(mu), r.friction)


def test_deflection_strip_and_contact_points(recorded):
    model, results, path = recorded
    r = results[0]
    t_ns, strips = columns(path, "/instance_0000/line/deflection", "LineStrips2D:strips")
    assert np.array_equal(t_ns, np.round(r.deflection_t * 1e9).astype(np.int64))
    pts = np.array([s[0] for s in strips])          # (n_snap, n_nodes, 2), stored as float32
    assert pts.shape == (len(r.deflection_t), len(r.node_x), 2)
    assert np.allclose(pts[..., 0], r.node_x, rtol=1e-6)
    assert np.allclose(pts[..., 1], -r.deflection * 1e3, rtol=1e-6, atol=1e-5)   # mm, y down
    _, strip_pts = columns(path, "/instance_0000/line/strips", "Points2D:positions")
    assert all(len(p) == 2 for p in strip_pts)      # rear and front strip per snapshot
    first = np.array(strip_pts[0])
    assert np.allclose(first[:, 0], r.contact_position[0], rtol=1e-6)


def test_parameters_are_static(recorded):
    model, _, path = recorded
    static = [c.to_record_batch() for c in RrdReader(path).stream()
              if c.entity_path == "/instance_0000/parameters" and c.is_static]
    batch = next(b for b in static if "kb" in b.schema.names)
    assert batch.column("kb").to_pylist()[0] == [model.specs[0].kb]
    assert batch.column("scenario").to_pylist()[0] == ["adverse"]


def test_default_blueprint_is_stored(recorded):
    model, _, path = recorded
    reader = RrdReader(path)
    (entry,) = reader.blueprints()
    names, bounds = set(), []
    for chunk in reader.store(store=entry).stream():
        batch = chunk.to_record_batch()
        if "ViewBlueprint:display_name" in batch.schema.names:
            names.update(v[0] for v in batch.column("ViewBlueprint:display_name").to_pylist())
        if "VisualBounds2D:range" in batch.schema.names:
            bounds += batch.column("VisualBounds2D:range").to_pylist()
    assert {"strip forces [N]", "pitch φ4 [deg]", "friction μ", "deflection [mm] along the line [m]"} <= names
    (range_,) = [b[0] for b in bounds]
    x_range, y_range = range_["x_range"], range_["y_range"]
    assert tuple(x_range) == pytest.approx(deflection_bounds(model)[0])
    assert tuple(y_range) == pytest.approx(deflection_bounds(model)[1])


def test_parse_instances():
    assert parse_instances("0,3, 7", 8) == [0, 3, 7]
    assert parse_instances(None, 8) == [0] and parse_instances("all", 3) == [0, 1, 2]
    with pytest.raises(ValueError, match="0..7"):
        parse_instances("0,8", 8)
    with pytest.raises(ValueError, match="integers"):
        parse_instances("a,b", 8)


def test_serve_mode_gives_a_grpc_url():
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    model = build_model([InstanceSpec()], timeline=Timeline(t_end=3.2, window_start=3.1))
    logger = RerunLogger(model, "serve", grpc_port=port, recording_id="test-serve")
    try:
        assert logger.url == f"rerun+http://127.0.0.1:{port}/proxy" and logger.rrd_path is None
    finally:
        logger.stop()
    with pytest.raises(ValueError, match="unknown viewer mode"):
        RerunLogger(model, "window")
