#!/usr/bin/env python3
"""CSM trajectories written by SPICE itself, and SPICE's own states from them, for
tests/astro/test_spk_trajectory.cpp: tests/data/spk/*.bsp and tests/data/spk-trajectory-fixture.json.

SPICE (CSPICE through spiceypy: spkopn, spkw02, spkw03, spkw09, spkw13, spkcls) writes four small
SPK files of a CSM, NAIF id -9, frame J2000, from two-body states (spiceypy's prop2b and conics;
the force model does not matter, the files are what they are):

    csm-earth-type13.bsp     one type-13 segment (Hermite, window 8: degree 15): a 2-hour arc of
                             a 185 km Earth parking orbit, 111 states at unequal steps (40-90 s),
                             so that the epoch directory has an entry (more than 100 states)
    csm-earth-type9.bsp      one type-9 segment (Lagrange, degree 8: a window of 9, odd) of the
                             same arc, 71 states at unequal steps (80-125 s)
    csm-earth-segments.bsp   four segments in this order: type 13 (window 4) over 0-40 min; a
                             gap to 60 min; type 9 (degree 7) over 60-120 min; type 3 (Chebyshev
                             position and velocity, degree 12, 5-minute records) over 90-100 min,
                             an updated trajectory (a 1 m/s burn at 90 min) that overrides the
                             type-9 segment there (the later segment in the file wins); type 2
                             (Chebyshev position, degree 12, 10-minute records) over 120-150 min
    csm-moon-type13.bsp      one type-13 segment (window 5: degree 9, odd) of a 110 km lunar
                             orbit, Moon-centred, 1.5 hours, 46 states at unequal steps (90-150 s)

Beside them, spk-trajectory-fixture.json holds for each file its target, center, coverage
(spkcov) and segments, and SPICE's state of the CSM relative to the center (spkgeo, J2000, km and
km/s) at 44-58 times each, 200 in all: at sample epochs, between samples, at and next to each
segment's ends, where segments meet or overlap, and about the 100th epoch (the directory's
entry). Times are TDB seconds since J2000.0 (the arcs start 1968-12-21 15:00:00 TDB), written
with 17 digits.

To regenerate (from the repository root; needs only spiceypy, which brings CSPICE and numpy):

    python3 -m venv /tmp/spk-venv && /tmp/spk-venv/bin/pip install spiceypy==8.3.0
    /tmp/spk-venv/bin/python tools/make_spk_fixtures.py

(or a venv with tools/requirements.txt). The output is the same bytes each time (tested with
spiceypy 8.3.0, CSPICE N0067). The committed files mean the tests need no Python.
"""

import json
import math
from datetime import datetime
from importlib.metadata import version
from pathlib import Path

import numpy as np
import spiceypy as sp

ROOT = Path(__file__).resolve().parent.parent
OUT_DIR = ROOT / "tests/data/spk"
JSON_OUT = ROOT / "tests/data/spk-trajectory-fixture.json"

CSM = -9
EARTH, MOON = 399, 301
GM_EARTH = 398600.4418  # km^3/s^2
GM_MOON = 4902.800066
EPOCH0 = (datetime(1968, 12, 21, 15, 0, 0) - datetime(2000, 1, 1, 12, 0, 0)).total_seconds()  # TDB
MINUTE = 60.0


def unequal_epochs(start, end, low, high, phase=0.0):
    """Epochs from start to end (both included) at steps between low and high seconds, unequal by
    a fixed formula (ms-rounded), the last step shortened to end exactly on end."""
    epochs = [start]
    k = 0
    while True:
        u = 0.5 + 0.3 * math.sin(1.3 * k + phase) + 0.2 * math.cos(0.37 * k + 2 * phase)
        step = round(low + (high - low) * u, 3)
        if epochs[-1] + step >= end - 0.5 * low:
            break
        epochs.append(round(epochs[-1] + step, 3))
        k += 1
    epochs.append(end)
    return np.array(epochs)


def states_at(gm, state0, t0, epochs):
    return np.array([sp.prop2b(gm, state0, t - t0) for t in epochs])


def earth_orbit():
    # A 185 km parking orbit, slightly eccentric, inclined 32.5 deg (Apollo 8's): perigee radius,
    # eccentricity, inclination, node, argument of perigee, mean anomaly at EPOCH0.
    rp, ecc = 6556.0, 0.001
    elts = [rp, ecc, math.radians(32.5), math.radians(40.0), math.radians(120.0), 0.3, EPOCH0, GM_EARTH]
    return np.array(sp.conics(elts, EPOCH0))


def moon_orbit():
    elts = [1848.0, 0.0005, math.radians(12.0), math.radians(200.0), math.radians(10.0), 1.1, EPOCH0, GM_MOON]
    return np.array(sp.conics(elts, EPOCH0))


def chebyshev_records(gm, state0, t0, start, intlen, count, degree, with_velocity):
    """Coefficients of `count` records of intlen s from start (SPICE's layout: x, y, z, then for
    type 3 vx, vy, vz, degree + 1 each), fitted at 4 (degree + 1) Chebyshev points a record."""
    records = []
    m = 4 * (degree + 1)
    s = np.cos(math.pi * (np.arange(m) + 0.5) / m)
    for i in range(count):
        mid, radius = start + (i + 0.5) * intlen, 0.5 * intlen
        st = states_at(gm, state0, t0, mid + radius * s)
        components = 6 if with_velocity else 3
        coeffs = [np.polynomial.chebyshev.chebfit(s, st[:, c], degree) for c in range(components)]
        records.append(np.concatenate(coeffs))
    return np.array(records)


def write_type13(handle, center, gm, state0, epochs, window, name):
    st = states_at(gm, state0, EPOCH0, epochs)
    sp.spkw13(handle, CSM, center, "J2000", epochs[0], epochs[-1], name, 2 * window - 1, len(epochs), st, epochs)
    return {"type": 13, "window": window, "states": len(epochs)}


def write_type9(handle, center, gm, state0, epochs, degree, name):
    st = states_at(gm, state0, EPOCH0, epochs)
    sp.spkw09(handle, CSM, center, "J2000", epochs[0], epochs[-1], name, degree, len(epochs), st, epochs)
    return {"type": 9, "degree": degree, "states": len(epochs)}


def new_file(name):
    path = OUT_DIR / name
    path.unlink(missing_ok=True)
    return path, sp.spkopn(str(path), "STARHORIZON CSM FIXTURE", 0)


def sample_times(epochs, picks):
    """Sample epochs and points between samples: the first and last two, each index in picks, and
    the points a third of the way from those samples to the next."""
    n = len(epochs)
    times = []
    for i in sorted({0, 1, n - 2, n - 1, *[p for p in picks if 0 <= p < n]}):
        times.append((epochs[i], f"sample {i + 1} of {n}"))
        if i + 1 < n:
            times.append((epochs[i] + (epochs[i + 1] - epochs[i]) / 3.0, f"between samples {i + 1} and {i + 2}"))
    return times


def ends(start, end, label):
    return [
        (start, f"{label} start"),
        (start + 1e-3, f"{label} start + 1 ms"),
        (end - 1e-3, f"{label} end - 1 ms"),
        (end, f"{label} end"),
    ]


def spread(start, end, count, label):
    """count times spread over (start, end) at irrational fractions: nowhere near a sample."""
    return [(start + (end - start) * ((k * 0.6180339887498949 + 0.1) % 1.0), f"{label} interior") for k in range(count)]


def reference(path, center, times):
    handle = sp.spklef(str(path))
    cases = []
    for t, note in sorted(times):
        state, _ = sp.spkgeo(CSM, float(t), "J2000", center)
        cases.append({"tdb_s": float(t), "note": note, "r_km": list(state[:3]), "v_km_s": list(state[3:])})
    coverage = sp.spkcov(str(path), CSM)
    spans = [[coverage[2 * i], coverage[2 * i + 1]] for i in range(sp.wncard(coverage))]
    sp.spkuef(handle)
    return cases, spans


def main():
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    entries = []
    earth0, moon0 = earth_orbit(), moon_orbit()

    # 1. Earth, type 13, window 8, 111 states (a directory entry at the 100th).
    path, h = new_file("csm-earth-type13.bsp")
    epochs = unequal_epochs(EPOCH0, EPOCH0 + 120 * MINUTE, 40.0, 90.0)
    assert len(epochs) > 100, len(epochs)
    seg = write_type13(h, EARTH, GM_EARTH, earth0, epochs, 8, "CSM EARTH TYPE 13")
    sp.spkcls(h)
    times = sample_times(epochs, [3, 4, 50, 98, 99, 100, 101, len(epochs) - 5]) + ends(epochs[0], epochs[-1], "segment")
    times += spread(epochs[0], epochs[-1], 23, "segment")
    entries.append(("csm-earth-type13.bsp", EARTH, [seg | {"start": epochs[0], "end": epochs[-1]}], times))

    # 2. Earth, type 9, degree 8 (a window of 9: the odd case).
    path, h = new_file("csm-earth-type9.bsp")
    epochs = unequal_epochs(EPOCH0, EPOCH0 + 120 * MINUTE, 80.0, 125.0, phase=0.4)
    seg = write_type9(h, EARTH, GM_EARTH, earth0, epochs, 8, "CSM EARTH TYPE 9")
    sp.spkcls(h)
    times = sample_times(epochs, [3, 4, 5, 30, 31, len(epochs) - 5]) + ends(epochs[0], epochs[-1], "segment")
    times += spread(epochs[0], epochs[-1], 25, "segment")
    entries.append(("csm-earth-type9.bsp", EARTH, [seg | {"start": epochs[0], "end": epochs[-1]}], times))

    # 3. Earth, four segments: 13 | gap | 9, overridden by 3 over 90-100 min | 2.
    path, h = new_file("csm-earth-segments.bsp")
    segs, times = [], []
    e1 = unequal_epochs(EPOCH0, EPOCH0 + 40 * MINUTE, 50.0, 100.0, phase=1.0)
    segs.append(write_type13(h, EARTH, GM_EARTH, earth0, e1, 4, "CSM ARC 1") | {"start": e1[0], "end": e1[-1]})
    times += sample_times(e1, [2, 10]) + ends(e1[0], e1[-1], "segment 1") + spread(e1[0], e1[-1], 5, "segment 1")
    e2 = unequal_epochs(EPOCH0 + 60 * MINUTE, EPOCH0 + 120 * MINUTE, 60.0, 110.0, phase=2.0)
    segs.append(write_type9(h, EARTH, GM_EARTH, earth0, e2, 7, "CSM ARC 2") | {"start": e2[0], "end": e2[-1]})
    times += sample_times(e2, [3, 12]) + ends(e2[0], e2[-1], "segment 2") + spread(e2[0], e2[-1], 5, "segment 2")
    # The update: the state at 90 min with 1 m/s more along the velocity, from there.
    t3, intlen3 = EPOCH0 + 90 * MINUTE, 5 * MINUTE
    burn = np.array(sp.prop2b(GM_EARTH, earth0, t3 - EPOCH0))
    burn[3:] += 1e-3 * burn[3:] / np.linalg.norm(burn[3:])
    cheb3 = chebyshev_records(GM_EARTH, burn, t3, t3, intlen3, 2, 12, True)
    sp.spkw03(h, CSM, EARTH, "J2000", t3, t3 + 2 * intlen3, "CSM UPDATE", intlen3, 2, 12, cheb3.ravel(), t3)
    segs.append({"type": 3, "degree": 12, "records": 2, "start": t3, "end": t3 + 2 * intlen3})
    times += ends(t3, t3 + 2 * intlen3, "segment 3 (over segment 2)") + [
        (t3 - 1e-3, "segment 2 just before segment 3"),
        (t3 + 2 * intlen3 + 1e-3, "segment 2 just after segment 3"),
        (t3 + intlen3, "segment 3 record boundary"),
    ] + spread(t3, t3 + 2 * intlen3, 4, "segment 3")
    t4, intlen4 = EPOCH0 + 120 * MINUTE, 10 * MINUTE
    state4 = np.array(sp.prop2b(GM_EARTH, earth0, t4 - EPOCH0))
    cheb4 = chebyshev_records(GM_EARTH, state4, t4, t4, intlen4, 3, 12, False)
    sp.spkw02(h, CSM, EARTH, "J2000", t4, t4 + 3 * intlen4, "CSM ARC 4", intlen4, 3, 12, cheb4.ravel(), t4)
    segs.append({"type": 2, "degree": 12, "records": 3, "start": t4, "end": t4 + 3 * intlen4})
    times += ends(t4, t4 + 3 * intlen4, "segment 4") + [
        (t4 + intlen4, "segment 4 record boundary")
    ] + spread(t4, t4 + 3 * intlen4, 4, "segment 4")
    # t4 is both segment 2's end and segment 4's start: the later, segment 4, gives it.
    times = [(t, n) for t, n in times if t != t4 or "segment 4" in n]
    sp.spkcls(h)
    entries.append(("csm-earth-segments.bsp", EARTH, segs, times))

    # 4. Moon, type 13, window 5 (odd).
    path, h = new_file("csm-moon-type13.bsp")
    epochs = unequal_epochs(EPOCH0, EPOCH0 + 90 * MINUTE, 90.0, 150.0, phase=0.7)
    seg = write_type13(h, MOON, GM_MOON, moon0, epochs, 5, "CSM MOON TYPE 13")
    sp.spkcls(h)
    times = sample_times(epochs, [2, 3, 20, 21, len(epochs) - 4]) + ends(epochs[0], epochs[-1], "segment")
    times += spread(epochs[0], epochs[-1], 23, "segment")
    entries.append(("csm-moon-type13.bsp", MOON, [seg | {"start": epochs[0], "end": epochs[-1]}], times))

    files = []
    for name, center, segs, times in entries:
        cases, spans = reference(OUT_DIR / name, center, times)
        files.append({
            "file": f"spk/{name}",
            "bytes": (OUT_DIR / name).stat().st_size,
            "target": CSM,
            "center": center,
            "frame": "J2000",
            "coverage": spans,
            "segments": [{k: (float(v) if isinstance(v, np.floating) else v) for k, v in s.items()} for s in segs],
            "states": cases,
        })
    doc = {
        "generator": "tools/make_spk_fixtures.py",
        "spiceypy": version("spiceypy"),
        "cspice": sp.tkvrsn("TOOLKIT"),
        "units": "TDB s since J2000.0; km; km/s; J2000 (ICRF) axes; the CSM relative to the center (spkgeo)",
        "files": files,
    }
    JSON_OUT.write_text(json.dumps(doc, indent=1) + "\n")
    for f in files:
        print(f"{f['file']}: {f['bytes']} bytes, {len(f['segments'])} segments, {len(f['states'])} states, coverage {f['coverage']}")


if __name__ == "__main__":
    main()
