"""The CCSDS messages of ``process --opm/--oem`` and ``ephem --oem`` (docs/ndm.md), read back by
an independent reader (the PyPI package ``ccsds-ndm``, which parses KVN into the standard's
object tree) and compared with the ``--json`` of the same run: every epoch (through pyerfa's
UTC -> TT), state and covariance, rotated from BRCS with pyerfa's bias-precession matrices."""

import os
import re
import subprocess

import erfa
import numpy as np
import pytest
from ccsds_ndm.ndm_io import NdmIo

from conftest import CLI, DECKS, REPO, cli_json, run_cli

NAVIGATION = DECKS / "apollo8-navigation.deck"
# The files' rounding: positions 1e-9 km, velocities 1e-12 km/s, epochs 1e-6 s, covariances 16
# significant digits; the rotations' own rounding is far below.
POSITION_KM, VELOCITY_KM_S, EPOCH_S = 2e-9, 2e-12, 2e-6


def tt_s(epoch):
    """TT seconds since J2000.0 of a message's UTC epoch "YYYY-MM-DDThh:mm:ss.ffffff"."""
    y, mo, d, h, mi, s = re.fullmatch(r"(\d{4})-(\d\d)-(\d\d)T(\d\d):(\d\d):(\d\d(?:\.\d*)?)", epoch).groups()
    u1, u2 = erfa.dtf2d("UTC", int(y), int(mo), int(d), int(h), int(mi), float(s))
    tt1, tt2 = erfa.taitt(*erfa.utctai(u1, u2))
    return ((tt1 - erfa.DJ00) + tt2) * erfa.DAYSEC


def frame_from_brcs(frame, year):
    """pyerfa: BRCS = pmat06(B year) GCRS; EME2000 = rb GCRS (the frame bias); ICRF = GCRS."""
    gcrs_from_brcs = erfa.pmat06(*erfa.epb2jd(year)).T
    if frame == "ICRF":
        return gcrs_from_brcs
    rb = erfa.bp06(erfa.DJ00, 0.0)[0]
    return rb @ gcrs_from_brcs


def rtn_from(r, v):
    """R = unit(r), N = unit(r x v), T = N x R, as rows."""
    radial = r / np.linalg.norm(r)
    normal = np.cross(r, v) / np.linalg.norm(np.cross(r, v))
    return np.array([radial, np.cross(normal, radial), normal])


def rotated(m, c):
    r6 = np.zeros((6, 6))
    r6[:3, :3] = r6[3:, 3:] = m
    return r6 @ c @ r6.T


def opm_covariance(data):
    names = ["x", "y", "z", "x_dot", "y_dot", "z_dot"]
    c = np.zeros((6, 6))
    for i in range(6):
        for j in range(i + 1):
            c[i, j] = c[j, i] = getattr(data.covariance_matrix, f"c{names[i]}_{names[j]}").value
    return c


def expect_covariance(read, expected):
    scale = np.sqrt(np.outer(np.diag(expected), np.diag(expected)))
    assert np.all(np.abs(read - expected) <= 1e-13 * scale)


def oem_samples(segment):
    rows = [(tt_s(p.epoch), [p.x.value, p.y.value, p.z.value], [p.x_dot.value, p.y_dot.value, p.z_dot.value])
            for p in segment.data.state_vector]
    return (np.array([t for t, _, _ in rows]), np.array([r for _, r, _ in rows]),
            np.array([v for _, _, v in rows]))


@pytest.mark.parametrize("frame, covariance", [("EME2000", "REF_FRAME"), ("ICRF", "REF_FRAME"),
                                               ("EME2000", "RTN")])
def test_opm_is_the_solution_of_the_json(tmp_path, frame, covariance):
    data = cli_json("process", str(NAVIGATION), "--opm", str(tmp_path / "nav.opm"), "--opm-frame", frame,
                    "--opm-covariance", covariance)
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == ["nav.TLCNAV1.m1.opm", "nav.TLCNAV2.m1.opm"]
    for batch in data["batches"]:
        solution = batch["solutions"][0]
        vector = solution["vector"]
        opm = NdmIo().from_path(tmp_path / f"nav.{batch['name']}.m1.opm")
        assert opm.header.originator == "STARHORIZON"
        assert any(f"batch {batch['name']}, method 1" in c for c in opm.header.comment)
        assert any("apollo8-navigation.deck" in c for c in opm.header.comment)
        meta, state = opm.body.segment.metadata, opm.body.segment.data.state_vector
        assert (meta.object_name, meta.center_name, meta.ref_frame, meta.time_system) == (
            "CSM", vector["central_body"], frame, "UTC")
        assert abs(tt_s(state.epoch) - vector["tt_s"]) < EPOCH_S
        m = frame_from_brcs(frame, batch["brcs_year"])
        r = m @ np.array(vector["r_brcs_km"])
        v = m @ np.array(vector["v_brcs_km_s"])
        np.testing.assert_allclose([state.x.value, state.y.value, state.z.value], r, rtol=0, atol=POSITION_KM)
        np.testing.assert_allclose([state.x_dot.value, state.y_dot.value, state.z_dot.value], v, rtol=0,
                                   atol=VELOCITY_KM_S)
        c = rotated(m, np.array(vector["covariance"]))
        if covariance == "RTN":
            c = rotated(rtn_from(r, v), c)
        assert opm.body.segment.data.covariance_matrix.cov_ref_frame == ("RTN" if covariance == "RTN" else frame)
        expect_covariance(opm_covariance(opm.body.segment.data), c)


def test_ephem_oem_passes_through_the_marks_and_interpolates_between(tmp_path):
    """ephem's OEM at the 60 s default passes through ephem's own states at the marks (which lie
    on its grid); at a 300 s step, Hermite interpolation of the samples (degree 7: four samples'
    positions and velocities) finds the marks between them within 5 mm, the epochs' rounding to
    the microsecond (0.5 us at 4 km/s is 2 mm; the interpolation's own error is below 0.5 mm)."""
    states = cli_json("ephem", str(NAVIGATION), "--oem", str(tmp_path / "a.oem"))
    coarse = tmp_path / "coarse.oem"
    assert run_cli("ephem", str(NAVIGATION), "--oem", str(coarse), "--oem-step", "300",
                   "--report", str(tmp_path / "r.txt")).returncode == 0
    for name, step in (("a.oem", 60), ("coarse.oem", 300)):
        oem = NdmIo().from_path(tmp_path / name)
        assert len(oem.body.segment) == len(states["batches"]) == 2
        for segment, batch in zip(oem.body.segment, states["batches"]):
            meta = segment.metadata
            assert (meta.center_name, meta.ref_frame, meta.time_system, meta.interpolation,
                    meta.interpolation_degree) == ("EARTH", "EME2000", "UTC", "HERMITE", 7)
            t, r, v = oem_samples(segment)
            marks = batch["states"]
            assert abs(tt_s(meta.useable_start_time) - marks[0]["tt_s"]) < EPOCH_S
            assert abs(tt_s(meta.stop_time) - marks[-1]["tt_s"]) < EPOCH_S
            assert np.all(np.diff(t) <= step + 1e-3) and np.all(np.diff(t) > 0)
            m = frame_from_brcs("EME2000", batch["brcs_year"])
            for mark in marks:
                r_mark, v_mark = m @ np.array(mark["r_km"]), m @ np.array(mark["v_km_s"])
                if step == 60:
                    j = int(np.argmin(np.abs(t - mark["tt_s"])))
                    assert abs(t[j] - mark["tt_s"]) < EPOCH_S
                    np.testing.assert_allclose(r[j], r_mark, rtol=0, atol=POSITION_KM + 1e-9)
                    np.testing.assert_allclose(v[j], v_mark, rtol=0, atol=VELOCITY_KM_S + 1e-12)
                else:
                    np.testing.assert_allclose(hermite(t, r, v, mark["tt_s"]), r_mark, rtol=0, atol=5e-6)


def hermite(t, r, v, at, points=4):
    """The position at ``at`` of the polynomial of degree 2 points - 1 through the positions and
    velocities of the ``points`` samples nearest it."""
    nearest = np.sort(np.argsort(np.abs(t - at))[:points])
    centre, scale = t[nearest].mean(), 1000.0
    tau = (t[nearest] - centre) / scale
    n = 2 * points
    rows = [tau_i ** np.arange(n) for tau_i in tau]
    rows += [np.concatenate([[0.0], np.arange(1, n) * tau_i ** np.arange(n - 1)]) / scale for tau_i in tau]
    coefficients = np.linalg.solve(np.array(rows), np.vstack([r[nearest], v[nearest]]))
    return ((at - centre) / scale) ** np.arange(n) @ coefficients


def test_process_oem_is_the_solved_vectors_trajectory(tmp_path):
    """The solved vector written back as the deck's VECTOR (the report's updated cards, here from
    the JSON) and predicted by ``ephem --oem`` gives the first segment of ``process --oem``."""
    data = cli_json("process", str(NAVIGATION), "--oem", str(tmp_path / "nav.oem"), "--oem-frame", "ICRF")
    oem = NdmIo().from_path(tmp_path / "nav.oem")
    assert [s.metadata.ref_frame for s in oem.body.segment] == ["ICRF", "ICRF"]
    vector = data["batches"][0]["solutions"][0]["vector"]
    er = data["deck"]["earth_radius_km"]
    r_er = np.array(vector["r_brcs_km"]) / er
    v_er_hr = np.array(vector["v_brcs_km_s"]) * 3600.0 / er
    lines = []
    for line in NAVIGATION.read_text().splitlines():
        if line.startswith("POSITION "):
            line = "POSITION " + " ".join(f"{x:.17g}" for x in r_er)
        elif line.startswith("VELOCITY "):
            line = "VELOCITY " + " ".join(f"{x:.17g}" for x in v_er_hr)
        lines.append(line)
    solved_deck = tmp_path / "solved.deck"
    solved_deck.write_text("\n".join(lines) + "\n")
    run = run_cli("ephem", str(solved_deck), "--oem", str(tmp_path / "solved.oem"), "--oem-frame", "ICRF",
                  "--report", str(tmp_path / "r.txt"))
    assert run.returncode == 0, run.stderr
    predicted = NdmIo().from_path(tmp_path / "solved.oem").body.segment[0]
    t, r, v = oem_samples(oem.body.segment[0])
    t2, r2, v2 = oem_samples(predicted)
    np.testing.assert_allclose(t, t2, rtol=0, atol=EPOCH_S)
    np.testing.assert_allclose(r, r2, rtol=0, atol=1e-7)  # the e.r. cards' rounding, grown along the arc
    np.testing.assert_allclose(v, v2, rtol=0, atol=1e-10)
    assert any("TLCNAV1, the trajectory of the vector method 1" in c for c in oem.body.segment[0].data.comment)


def test_ndm_of_a_deck_that_solves_no_vector_is_a_bad_command_line(tmp_path):
    run = run_cli("process", str(DECKS / "apollo8-translunar.deck"), "--opm", str(tmp_path / "x.opm"))
    assert run.returncode == 1
    assert "solves for no CSM vector" in run.stderr
    assert not any(tmp_path.iterdir())


def _documented_commands():
    """The example command lines of README.md and docs/ndm.md that write messages (those of a
    bundled deck: not the synopses)."""
    commands = []
    for doc in ("README.md", "docs/ndm.md"):
        for line in (REPO / doc).read_text().splitlines():
            stripped = line.strip()
            runnable = stripped.startswith("starhorizon ") and " data/decks/" in stripped
            if runnable and ("--opm " in stripped or "--oem " in stripped):
                commands.append(stripped.split()[1:])
    return commands


@pytest.mark.parametrize("command", _documented_commands(), ids=" ".join)
def test_documented_commands_write_what_the_docs_say(command, tmp_path):
    """Run in a folder of their own, where data/ is the repository's."""
    (tmp_path / "data").symlink_to(REPO / "data")
    if not os.path.isfile(CLI):
        pytest.skip(f"no starhorizon CLI at {CLI}")
    run = subprocess.run([CLI, *command, "--report", os.devnull], cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    written = {p.name for p in tmp_path.iterdir()} - {"data"}
    expected = {"nav.TLCNAV1.m1.opm", "nav.TLCNAV2.m1.opm", "nav.oem"} if command[0] == "process" else {
        "predicted.oem"}
    assert written == expected
    for name in written:
        NdmIo().from_path(tmp_path / name)  # each one reads


def test_the_docs_show_both_commands():
    assert {c[0] for c in _documented_commands()} == {"process", "ephem"}
