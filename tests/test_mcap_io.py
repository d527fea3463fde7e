"""MCAP archive: bit-exact round trip, third-party decoders, damage, interruption, resume."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.io import mcap_io
from pantotaichi.ensemble import EnsembleSetup, run_archived
from pantotaichi.io.mcap_io import ArchiveWriter, jsonable, write_results
from pantotaichi.io.replay import ArchiveError, finished_instances, read_archive
from pantotaichi.model import InstanceSpec, Timeline, build_model

CHANNELS = ("t", "strip_force", "pitch", "strip_height", "contact_position", "friction")
CONFIG = EngineConfig(dt=2e-4, snapshot_every=10, steps_per_launch=500)
TIMELINE = Timeline(t_end=3.3, window_start=3.1)
SPECS = [InstanceSpec(speed=120 / 3.6, scenario="adverse", friction_seed=7), InstanceSpec(kb=3000.0)]


class JsonDecoderFactory:
    """mcap 1.6 ships no JSON decoder (NOTES-API)."""

    def decoder_for(self, message_encoding, schema):
        return json.loads if message_encoding == "json" else None


@pytest.fixture(scope="module", params=["samples", "blocks"])
def streamed(request, tmp_path_factory):
    """Two instances archived chunk by chunk while the engine runs (every 2nd snapshot)."""
    model = build_model(SPECS, timeline=TIMELINE)
    path = tmp_path_factory.mktemp("mcap") / "run.mcap"
    with ArchiveWriter.for_model(path, model, "numpy", CONFIG, deflection_every=2, layout=request.param) as w:
        results = simulate(model, engine="numpy", config=CONFIG, on_chunk=w.chunk_sink(model))
        for i, r in enumerate(results):
            w.mark_done(i, r)
    return model, results, path


def assert_same_histories(a, b, deflection_step=1):
    for name in CHANNELS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(a.deflection_t[::deflection_step], b.deflection_t)
    assert np.array_equal(a.deflection[::deflection_step], b.deflection)
    assert np.array_equal(a.node_x, b.node_x)


def test_round_trip_is_bit_exact(streamed):
    model, results, path = streamed
    meta, back = read_archive(path, strict=True)
    assert meta["archive"]["complete"] and meta["archive"]["finished"] == [0, 1]
    assert len(back) == 2
    for a, b in zip(results, back):
        assert_same_histories(a, b, deflection_step=2)
        assert b.indices == a.indices   # as stored
        tl = model.timeline
        assert b.compute_indices(tl.window_start, tl.sample_rate) == a.indices   # as recomputed


def test_metadata_holds_parameters_seeds_and_run_settings(streamed):
    model, results, path = streamed
    meta, back = read_archive(path)
    assert meta["params"] == jsonable(dataclasses.asdict(model.params))
    assert meta["timeline"] == jsonable(model.timeline)
    assert (meta["engine"], meta["dt"], meta["precision"]) == ("numpy", 2e-4, "f64")
    assert meta["version"] == mcap_io.package_version() and meta["backends_used"] == ["numpy"]
    assert meta["instances"][0]["friction_seed"] == 7 and meta["instances"][1]["kb"] == 3000.0
    assert back[0].meta["spec"] == jsonable(model.specs[0].as_dict())


def test_archive_decodes_with_mcap_and_ros2_decoders(streamed):
    model, results, path = streamed
    r1, n_chunks = results[1], 3              # 1500 steps in launches of 500
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), JsonDecoderFactory()])
        summary = reader.get_summary()
        layout = read_archive(path)[0]["layout"]
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
        per_instance = (len(r1.t) + len(r1.deflection_t[::2]) if layout == "samples" else 2 * n_chunks) + 1
        assert summary.statistics.message_count == 2 * per_instance
        msgs = list(reader.iter_decoded_messages(topics=["/instance_0001/contact"]))
        assert all(isinstance(m.log_time, int) for _, _, m, _ in msgs)
        if layout == "samples":
            assert [m.log_time for _, _, m, _ in msgs] == np.round(r1.t * 1e9).astype(np.int64).tolist()
            _, _, _, last = msgs[-1]
            assert last.t == r1.t[-1] and list(last.strip_force) == r1.strip_force[-1].tolist()
            assert last.total_force == r1.total_force[-1] and last.pitch == r1.pitch[-1]
        else:
            decoded = [d for _, _, _, d in msgs]
            assert np.array_equal(np.concatenate([d.t for d in decoded]), r1.t)
            assert np.array_equal(np.concatenate([d.strip_force for d in decoded]), r1.strip_force.ravel())
            assert np.array_equal(np.concatenate([d.total_force for d in decoded]), r1.total_force)
        _, _, _, snap = next(iter(reader.iter_decoded_messages(topics=["/instance_0000/deflection"])))
        assert list(snap.deflection[:len(results[0].node_x)]) == results[0].deflection[0].tolist()
        _, _, _, done = next(iter(reader.iter_decoded_messages(topics=["/instance_0000/done"])))
        assert done["status"] == "ok" and done["indices"]["eta_sigma"] == results[0].indices["eta_sigma"]
        assert {m.name for m in reader.iter_metadata()} == {"pantotaichi", "instance", "summary"}


def test_write_results_equals_the_streamed_archive(streamed, tmp_path):
    model, results, _ = streamed
    path = write_results(tmp_path / "whole.mcap", model, results, config=CONFIG)
    _, back = read_archive(path, strict=True)
    for a, b in zip(results, back):
        assert_same_histories(a, b)
        assert b.indices == a.indices


@pytest.fixture(scope="module")
def small_chunks(tmp_path_factory):
    """The streamed run again with 4 KiB MCAP chunks, so damage hits one chunk of many."""
    model = build_model(SPECS, timeline=TIMELINE)
    results = simulate(model, engine="numpy", config=CONFIG)
    path = tmp_path_factory.mktemp("small") / "small.mcap"
    old, mcap_io.CHUNK_SIZE = mcap_io.CHUNK_SIZE, 4096
    try:
        write_results(path, model, results, config=CONFIG)
    finally:
        mcap_io.CHUNK_SIZE = old
    return results, path.read_bytes()


def test_truncated_archive_reports_and_recovers(small_chunks, tmp_path):
    results, data = small_chunks
    path = tmp_path / "cut.mcap"
    path.write_bytes(data[: int(0.8 * len(data))])   # instance 0 is in the first ~half
    with pytest.raises(ArchiveError, match="truncated after .* 1 finished instance"):
        read_archive(path, strict=True)
    meta, back = read_archive(path, include_partial=True)
    assert not meta["archive"]["complete"] and meta["archive"]["finished"] == [0]
    assert_same_histories(results[0], back[0])
    partial = back[1]
    assert partial.status == "partial" and 0 < len(partial.t) < len(results[1].t)
    n = len(partial.t)
    assert np.array_equal(partial.strip_force, results[1].strip_force[:n])


def test_corrupted_chunk_is_skipped_and_the_rest_recovered(small_chunks, tmp_path):
    results, data = small_chunks
    damaged = bytearray(data)
    at = int(0.25 * len(data))                 # inside instance 0's samples
    damaged[at: at + 8] = b"\xff" * 8
    path = tmp_path / "bad.mcap"
    path.write_bytes(bytes(damaged))
    meta, back = read_archive(path, include_partial=True)
    assert meta["archive"]["problem"].startswith(f"{path}: corrupted, 1 damaged chunk(s) skipped")
    assert meta["archive"]["finished"] == [1] and meta["archive"]["unfinished"] == [0]
    (partial,) = [r for r in back if r.status == "partial"]
    assert len(partial.t) < len(results[0].t)   # the samples of the skipped chunk are gone
    assert_same_histories(results[1], next(r for r in back if r.status == "ok"))
    with pytest.raises(ArchiveError, match="1 finished instance"):
        read_archive(path, strict=True)


def test_foreign_file_is_a_clear_error(tmp_path):
    path = tmp_path / "x.mcap"
    path.write_bytes(b"not an archive at all" * 4)
    with pytest.raises(ArchiveError, match="not an MCAP file"):
        read_archive(path)
    with pytest.raises(ArchiveError, match="no such file"):
        read_archive(tmp_path / "missing.mcap")


class Interrupt:
    """on_chunk that raises KeyboardInterrupt at its n-th call (a SIGINT mid-run)."""

    def __init__(self, at_call):
        self.calls, self.at_call = 0, at_call

    def __call__(self, chunk):
        self.calls += 1
        if self.calls == self.at_call:
            raise KeyboardInterrupt


def test_interrupted_sweep_keeps_finished_instances_and_resumes(tmp_path):
    model = build_model(SPECS, timeline=Timeline(t_end=3.2, window_start=3.1))
    path = tmp_path / "sweep.mcap"
    # chunk_size 1: instance 0 finishes in 2 chunks, the interrupt hits instance 1's first chunk
    one_per_batch = EnsembleSetup.for_model(model, "numpy", dataclasses.replace(CONFIG, chunk_size=1))
    with pytest.raises(KeyboardInterrupt):
        run_archived(one_per_batch, model, path, on_chunk=Interrupt(3))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.mcap"]   # no temp file left
    meta, back = read_archive(path, strict=True)                           # a valid, finished MCAP
    assert meta["archive"]["interrupted"] and meta["archive"]["finished"] == [0]
    assert meta["archive"]["unfinished"] == [1]
    assert list(finished_instances(path)) == [0]
    calls = Interrupt(at_call=0)
    resumed = run_archived(one_per_batch, model, path, resume=True, on_chunk=calls)
    assert calls.calls == 2                          # only instance 1 was simulated again
    meta, again = read_archive(path, strict=True)
    assert meta["archive"]["finished"] == [0, 1] and not meta["archive"]["interrupted"]
    assert_same_histories(back[0], again[0])
    fresh = simulate(model.subset([1]), engine="numpy", config=CONFIG)[0]
    assert_same_histories(fresh, again[1])
    assert resumed[1].indices == fresh.indices


def test_other_errors_leave_no_file(tmp_path):
    model = build_model(SPECS[:1], timeline=Timeline(t_end=3.2, window_start=3.1))

    def boom(chunk):
        raise RuntimeError("engine failed")

    with pytest.raises(RuntimeError):
        run_archived(EnsembleSetup.for_model(model, "numpy", CONFIG), model, tmp_path / "x.mcap", on_chunk=boom)
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(TypeError):   # a header value JSON cannot hold
        ArchiveWriter.for_model(tmp_path / "y.mcap", model, "numpy", CONFIG, extra={"sweep": object()})
    assert list(tmp_path.iterdir()) == []


def test_unwritable_path_fails_before_simulating(tmp_path, monkeypatch):
    import pantotaichi.engines as engines
    monkeypatch.setattr(engines, "simulate", lambda *a, **k: pytest.fail("simulated anyway"))
    model = build_model(SPECS[:1], timeline=TIMELINE)
    with pytest.raises(OSError, match="does not exist"):
        run_archived(EnsembleSetup.for_model(model, "numpy", CONFIG), model, tmp_path / "no" / "x.mcap")
    with pytest.raises(OSError, match="is a directory"):
        run_archived(EnsembleSetup.for_model(model, "numpy", CONFIG), model, tmp_path)


def test_diverged_instance_replays_as_diverged(tmp_path):
    # a 1 N divergence threshold flags the instance at its first step (static force ≈ 110 N)
    config = EngineConfig(dt=2e-4, snapshot_every=10, steps_per_launch=500, divergence_force=1.0)
    model = build_model(SPECS[:1], timeline=Timeline(t_end=3.1, window_start=3.05))
    (result,) = run_archived(EnsembleSetup.for_model(model, "numpy", config), model, tmp_path / "d.mcap")
    assert result.status == "diverged"
    meta, (back,) = read_archive(tmp_path / "d.mcap", strict=True)
    assert back.status == "diverged" and back.meta["divergence"] == result.meta["divergence"]
    assert np.isnan(back.indices["eta_sigma"]) and len(back.t) == 0


@pytest.mark.parametrize("layout", ["samples", "blocks"])
def test_lumped_variant_round_trip(tmp_path, layout):
    """One contact (k = 1): fixed arrays of length 1, NaN η_φ and η_U survive as NaN."""
    model = build_model(SPECS[:1], variant="lumped", timeline=Timeline(t_end=3.2, window_start=3.1))
    results = simulate(model, engine="numpy", config=CONFIG)
    write_results(tmp_path / "l.mcap", model, results, config=CONFIG, layout=layout)
    meta, (back,) = read_archive(tmp_path / "l.mcap", strict=True)
    assert meta["variant"] == "lumped" and back.strip_force.shape[1] == 1
    assert_same_histories(results[0], back)
    assert np.isnan(back.indices["eta_phi"]) and back.indices["eta_sigma"] == results[0].indices["eta_sigma"]
