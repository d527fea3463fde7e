"""Make the SYNTHETIC surveyed-line example: a survey, rail joints, a wire profile and a
recorded force (examples/surveyed_line/README.md; docs/surveyed-line.md).

Nothing here was measured: the survey, joints and profile are drawn from seeded random numbers
to look like a metro rigid line (8 m spans, a stretch of unequal spans, mm-level installation
heights), and the "recorded" force is a model run of ``line.toml`` with one known parameter
changed (``KNOWN``), so that ``pantotaichi calibrate targets.toml --params line.toml`` has a
known answer.

    python examples/surveyed_line/make_example.py            # rewrites the four CSV files
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SEED = 19
LENGTH = 1904.0           # m of surveyed line
KNOWN = {"line": {"wire_irregularity_rms": 1.0e-3}}
"""The parameter the recording was made with (line.toml leaves the default 2.5 mm)."""
RECORD_SPEED_KMH = 80.0
RECORD_T_END = 6.0        # s: 3 s of running from start_position (≈ 67 m at 80 km/h)


def spans(rng) -> np.ndarray:
    """8 m spans, but 7.5/8.5 m alternating over 1000–1300 m and three 6 m spans at 1500 m."""
    out, x = [], 0.0
    while x < LENGTH:
        s = 8.0
        if 1000.0 <= x < 1300.0:
            s = 7.5 if len(out) % 2 else 8.5
        elif 1500.0 <= x < 1518.0:
            s = 6.0
        out.append(s)
        x += s
    return np.array(out)


def write(path: Path, header: str, columns, fmt: str) -> None:
    rows = zip(*columns)
    path.write_text(header + "\n" + "\n".join(",".join(fmt.format(v) for v in r) for r in rows) + "\n")


def make_line_files(rng) -> None:
    x = np.concatenate([[0.0], np.cumsum(spans(rng))])
    height = 2e-3 * np.sin(2 * np.pi * x / 380.0) + 0.8e-3 * np.sin(2 * np.pi * x / 57.0 + 1.0) \
        + rng.uniform(-0.5e-3, 0.5e-3, len(x))
    stiffness = 5e6 * rng.uniform(0.8, 1.2, len(x))
    clamp = np.where(rng.uniform(size=len(x)) < 0.05, 9.5, 7.0)   # a few heavier clamps (section insulators)
    write(HERE / "supports.csv", "x_m,height_offset_m,stiffness_n_per_m,clamp_mass_kg",
          (x, height, stiffness, clamp), "{:.6g}")
    joints = np.cumsum(np.concatenate([[6.0], rng.uniform(11.0, 13.0, int(LENGTH / 12))]))
    write(HERE / "joints.csv", "x_m", (joints[joints < x[-1]],), "{:.4f}")
    s = np.arange(0.0, x[-1] + 0.1, 0.2)      # 0.2 m: finer than the 0.25 m grid (cell means)
    dz = sum(a * np.sin(2 * np.pi * s / lam + rng.uniform(0, 2 * np.pi))
             for a, lam in ((0.6e-3, 23.0), (0.4e-3, 9.7), (0.3e-3, 4.1), (0.2e-3, 1.7)))
    for centre in rng.uniform(0.0, x[-1], 12):       # local wear: 1 mm deep, 2 m long
        dz = dz - 1e-3 * np.exp(-0.5 * ((s - centre) / 0.5) ** 2)
    write(HERE / "profile.csv", "x_m,dz_m", (s, dz), "{:.6g}")


def make_record(engine: str) -> None:
    """The 'recorded' force: line.toml with KNOWN, 80 km/h, seed 2026, per strip at 1 kHz."""
    from pantotaichi import simulate
    from pantotaichi.config import EngineConfig
    from pantotaichi.model import InstanceSpec, Timeline, build_model
    from pantotaichi.params import KMH, load
    eff = load(str(HERE / "line.toml")).with_overrides(KNOWN, "make_example.py")
    model = build_model([InstanceSpec(speed=RECORD_SPEED_KMH * KMH)], eff.params,
                        timeline=Timeline(t_end=RECORD_T_END))
    r = simulate(model, engine, EngineConfig(snapshot_every=0))[0]
    rows = "\n".join(f"{float(t)!r},{float(a)!r},{float(b)!r}" for t, (a, b) in zip(r.t, r.strip_force))
    (HERE / "force.csv").write_text("t_s,f1_n,f2_n\n" + rows + "\n")
    print(f"force.csv: {len(r.t)} samples; model std {r.indices['std']:.3f} N, mean {r.indices['mean']:.3f} N "
          f"(parameter hash {eff.hash})")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", default="taichi", help="engine of the recorded run (taichi | numpy)")
    args = ap.parse_args(argv)
    make_line_files(np.random.default_rng(SEED))
    make_record(args.engine)


if __name__ == "__main__":
    main()
