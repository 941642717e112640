"""The Python binding's overhead against the C++ figures (README, "Benchmarks").

    make bench-python        (or: build/venv/bin/python bench/bench_python.py --build build)

Two measurements, each the best of 7 repeats of a timed loop:

* a processed deck: ``starhorizon.process`` of data/decks/apollo8-translunar.deck (read, process,
  report and JSON formatted in C++, then the JSON parsed into the result object) against the C++
  benchmark of the same work, ``bench_processor --benchmark_filter=BM_ProcessTranslunarDeckReportAndJson``;
* a vectorised sighting: ``starhorizon.geometry.observations`` over 10,000 translunar Earth
  sightings (Fischer ellipsoid, 20,000-300,000 km, near and far; computed observation, dm/dh and
  the geometry partials) a call, per sighting, against ``bench_geometry
  --benchmark_filter=BM_Method1ObservationWithGeometryPartials``.

With ``--build DIR`` the two C++ benchmarks are run from DIR/bin and the overheads printed.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import time
from pathlib import Path

import numpy as np

import starhorizon
from starhorizon import geometry

REPO = Path(__file__).resolve().parents[1]
DECK = REPO / "data" / "decks" / "apollo8-translunar.deck"


def best_of(fn, loops: int, repeats: int = 7) -> float:
    """The best time of one call (s) over `repeats` timed loops of `loops` calls."""
    fn()  # warm: the ephemeris mapped, the catalog read
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(loops):
            fn()
        best = min(best, (time.perf_counter() - start) / loops)
    return best


def sightings(n: int, seed: int = 1969):
    """n translunar Earth sightings the model can compute (as bench_geometry draws them)."""
    rng = np.random.default_rng(seed)
    r_list, v_list, u_list, near_list = [], [], [], []
    while sum(len(r) for r in r_list) < n:
        m = 2 * n
        unit = lambda: (lambda x: x / np.linalg.norm(x, axis=1, keepdims=True))(
            rng.standard_normal((m, 3)))
        r = unit() * rng.uniform(20000.0, 300000.0, (m, 1))
        v = unit() * 3.0
        u = unit()
        near = np.arange(m) % 2 == 1
        ok = geometry.observations(r, v, u, near, h_km=24.0, errors="nan")["ok"]
        r_list.append(r[ok]), v_list.append(v[ok]), u_list.append(u[ok]), near_list.append(near[ok])
    cat = lambda xs: np.ascontiguousarray(np.concatenate(xs)[:n])
    return cat(r_list), cat(v_list), cat(u_list), cat(near_list)


def cpp_benchmark(build: Path, binary: str, name: str) -> float:
    """A C++ benchmark's real time a call (s)."""
    run = subprocess.run(
        [str(build / "bin" / binary), f"--benchmark_filter=^{name}$", "--benchmark_format=json",
         "--benchmark_min_time=0.5", "--benchmark_repetitions=3",
         "--benchmark_report_aggregates_only=true"],
        capture_output=True, text=True, check=True)
    row = next(b for b in json.loads(run.stdout)["benchmarks"] if b.get("aggregate_name") == "median")
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[row["time_unit"]]
    return row["real_time"] * scale


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--build", type=Path, help="the C++ build folder (its bin/bench_*)")
    args = parser.parse_args()

    deck_s = best_of(lambda: starhorizon.process(DECK), loops=20)
    n = 10_000
    r, v, u, near = sightings(n)
    geometry_s = best_of(lambda: geometry.observations(r, v, u, near, h_km=24.0), loops=5) / n

    print(f"starhorizon {starhorizon.__version__}, Python binding")
    print(f"  process(apollo8-translunar.deck), read to result object: {deck_s * 1e3:8.2f} ms")
    print(f"  geometry.observations, {n} sightings a call:            {geometry_s * 1e9:8.0f} ns a sighting")
    if args.build:
        cpp_deck = cpp_benchmark(args.build, "bench_processor", "BM_ProcessTranslunarDeckReportAndJson")
        cpp_geometry = cpp_benchmark(args.build, "bench_geometry", "BM_Method1ObservationWithGeometryPartials")
        print("C++ (the same work)")
        print(f"  read, process, report and JSON:                         {cpp_deck * 1e3:8.2f} ms"
              f"   binding overhead {1e3 * (deck_s - cpp_deck):+.2f} ms ({deck_s / cpp_deck:.2f}x)")
        print(f"  observation + dm/dh + geometry partials:                {cpp_geometry * 1e9:8.0f} ns"
              f"   binding overhead {1e9 * (geometry_s - cpp_geometry):+.0f} ns a sighting"
              f" ({geometry_s / cpp_geometry:.2f}x)")


if __name__ == "__main__":
    main()
