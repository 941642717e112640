#!/usr/bin/env python3
"""The bundled decks that read their CSM trajectory from a file (the TRAJECTORY card), and the
files: data/trajectories/apollo8-translunar.oem and .bsp, data/decks/apollo8-translunar-oem.deck
and apollo8-translunar-spk.deck.

- The OEM (CCSDS 502.0-B-3, KVN, EME2000, UTC, Hermite of degree 7, a state every 60 s over each
  batch's marks) is what `starhorizon ephem data/decks/apollo8-translunar.deck --oem FILE` writes:
  the deck's own VECTOR predicted by starhorizon.
- The SPK is written by SPICE itself (spiceypy's spkopn, spkw13, spkcls): one type-13 segment a
  batch (Hermite, window 4: degree 7), NAIF id -908 relative to the Earth (399), frame J2000, from
  the same predicted states in ICRF (`--oem-frame ICRF`), their UTC epochs turned to TDB here
  with pyerfa (dtf2d with the pre-1972 UTC, utctai, taitt, and TDB - TT from dtdb): SPICE's own
  UTC has no rubber seconds before 1972.
- The decks are data/decks/apollo8-translunar.deck with VECTOR, POSITION and VELOCITY replaced by
  a TRAJECTORY card (and their TITLE saying so). Processed, they give the same h and bT as the
  deck itself to the interpolation's error (tests/processing/test_trajectory_file.cpp).

Run from the repository root after building the CLI (`make build`), in a virtual environment with
spiceypy and pyerfa (tools/requirements.txt):

    python3 -m venv /tmp/traj-venv && /tmp/traj-venv/bin/pip install spiceypy==8.3.0 pyerfa==2.0.1.5
    /tmp/traj-venv/bin/python tools/make_trajectory_examples.py [--cli build/bin/starhorizon]

The SPK's bytes depend only on the states; the OEM's CREATION_DATE is the time of the run, which
the script sets to a fixed date so that the files are reproducible.
"""

import argparse
import re
import subprocess
import tempfile
from pathlib import Path

import erfa
import spiceypy as sp

ROOT = Path(__file__).resolve().parent.parent
DECK = ROOT / "data/decks/apollo8-translunar.deck"
OUT = ROOT / "data/trajectories"
CSM, EARTH = -908, 399
CREATION = "2026-12-23T00:00:00"


def tdb_seconds(utc_epoch):
    """TDB seconds since J2000.0 of a UTC 'YYYY-MM-DDThh:mm:ss.ssssss' epoch (pyerfa)."""
    date, clock = utc_epoch.split("T")
    y, mo, d = (int(x) for x in date.split("-"))
    h, mi, s = clock.split(":")
    u1, u2 = erfa.dtf2d("UTC", y, mo, d, int(h), int(mi), float(s))
    a1, a2 = erfa.utctai(u1, u2)
    t1, t2 = erfa.taitt(a1, a2)
    tt_s = ((t1 - 2451545.0) + t2) * 86400.0
    return tt_s + erfa.dtdb(t1, t2, 0.0, 0.0, 0.0, 0.0)


def read_oem_segments(text):
    """Each segment's (epochs, states) of a KVN OEM as `ephem --oem` writes it."""
    segments = []
    for block in text.split("META_START")[1:]:
        data = block.split("META_STOP", 1)[1]
        epochs, states = [], []
        for line in data.splitlines():
            fields = line.split()
            if len(fields) == 7 and re.match(r"\d{4}-\d\d-\d\dT", fields[0]):
                epochs.append(fields[0])
                states.append([float(x) for x in fields[1:]])
        segments.append((epochs, states))
    return segments


def ephem_oem(cli, frame):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "out.oem"
        subprocess.run([cli, "ephem", str(DECK), "--oem", str(path), "--oem-frame", frame], check=True,
                       stdout=subprocess.DEVNULL)
        text = path.read_text()
    return re.sub(r"CREATION_DATE\s*=.*", f"CREATION_DATE = {CREATION}", text)


def deck_on(file_name, what):
    lines = []
    for line in DECK.read_text().splitlines():
        if line.startswith(("POSITION", "VELOCITY")):
            continue
        if line.startswith("VECTOR"):
            lines.append(f"TRAJECTORY ../trajectories/{file_name}")
            continue
        if line.startswith("TITLE"):
            line = f"TITLE APOLLO 8 STYLE TRANSLUNAR MARKS, THE CSM FROM {what} (SIMULATED)"
        lines.append(line)
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cli", default=str(ROOT / "build/bin/starhorizon"))
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)

    oem = ephem_oem(args.cli, "EME2000")
    (OUT / "apollo8-translunar.oem").write_text(oem)

    icrf = read_oem_segments(ephem_oem(args.cli, "ICRF"))
    spk = OUT / "apollo8-translunar.bsp"
    spk.unlink(missing_ok=True)
    handle = sp.spkopn(str(spk), "STARHORIZON EXAMPLE", 0)
    for k, (epochs, states) in enumerate(icrf):
        et = [tdb_seconds(e) for e in epochs]
        sp.spkw13(handle, CSM, EARTH, "J2000", et[0], et[-1], f"APOLLO 8 TLC BATCH {k + 1}", 7, len(et),
                  states, et)
    sp.spkcls(handle)

    (ROOT / "data/decks/apollo8-translunar-oem.deck").write_text(
        deck_on("apollo8-translunar.oem", "A CCSDS OEM"))
    (ROOT / "data/decks/apollo8-translunar-spk.deck").write_text(
        deck_on("apollo8-translunar.bsp", "A SPICE SPK"))
    print(f"wrote {OUT.relative_to(ROOT)}/apollo8-translunar.oem, .bsp and the two decks")


if __name__ == "__main__":
    main()
