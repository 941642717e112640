"""Decks whose CSM trajectory is a file (the TRAJECTORY card; docs/trajectory-files.md): the
bundled OEM and SPK decks, and an OEM rewritten by an independent writer (the PyPI package
``ccsds-ndm``'s KVN writer, which lays a message out its own way), process to the h and bT of the
same marks with the integrated VECTOR (data/decks/apollo8-translunar.deck), as README says."""


import pytest
from ccsds_ndm.ndm_io import NdmIo, NDMFileFormats

from conftest import DECKS, REPO, cli_json, run_cli

TRAJECTORIES = REPO / "data" / "trajectories"
# The files hold the deck's own predicted states every 60 s (Hermite of degree 7, a window of 4
# states, in both): h and bT agree to far better than this (measured: 1.4e-7 km, 5e-10 mrad).
SAME_KM, SAME_MRAD = 1e-6, 1e-6


def solutions(doc):
    return [(b["name"], s["method"], *s["state"][:2]) for b in doc["batches"] for s in b["solutions"]]


def expect_same(doc, reference):
    assert doc["ok"] and reference["ok"]
    for (name, method, h, bias), (name0, method0, h0, bias0) in zip(solutions(doc), solutions(reference),
                                                                     strict=True):
        assert (name, method) == (name0, method0)
        assert abs(h - h0) < SAME_KM and abs(bias - bias0) < SAME_MRAD


@pytest.fixture(scope="module")
def integrated():
    return cli_json("process", str(DECKS / "apollo8-translunar.deck"))


@pytest.mark.parametrize("deck", ["apollo8-translunar-oem.deck", "apollo8-translunar-spk.deck"])
def test_bundled_trajectory_decks_give_the_integrated_solutions(deck, integrated):
    doc = cli_json("process", str(DECKS / deck))
    assert doc["trajectory"]["file"].startswith("apollo8-translunar.")
    assert all(b["trajectory_drift"]["position_km"] < 1e-4 for b in doc["batches"])
    expect_same(doc, integrated)


def test_an_oem_from_another_writer_reads_the_same(tmp_path, integrated):
    message = NdmIo().from_path(TRAJECTORIES / "apollo8-translunar.oem")
    NdmIo().to_file(message, NDMFileFormats.KVN, str(tmp_path / "other.oem"))
    text = (tmp_path / "other.oem").read_text()
    assert text != (TRAJECTORIES / "apollo8-translunar.oem").read_text()  # laid out its own way
    deck = (DECKS / "apollo8-translunar-oem.deck").read_text().replace(
        "TRAJECTORY ../trajectories/apollo8-translunar.oem", "TRAJECTORY other.oem")
    (tmp_path / "other.deck").write_text(deck)
    expect_same(cli_json("process", str(tmp_path / "other.deck")), integrated)


def test_readme_shows_the_trajectory_decks():
    readme = (REPO / "README.md").read_text()
    for deck in ["apollo8-translunar-oem.deck", "apollo8-translunar-spk.deck"]:
        assert f"starhorizon process data/decks/{deck}" in readme


def test_a_mark_outside_the_file_is_bad_input(tmp_path):
    # The OEM cut after its first 30 states: the later marks are outside it (exit status 2).
    lines = (TRAJECTORIES / "apollo8-translunar.oem").read_text().splitlines()
    stop = [i for i, line in enumerate(lines) if line[:4].isdigit()][29]
    cut = lines[:stop + 1]
    end_epoch = cut[-1].split()[0]
    cut = [f"{line.split()[0]} = {end_epoch}" if line.startswith(("STOP_TIME", "USEABLE_STOP_TIME")) else line
           for line in cut]
    (tmp_path / "short.oem").write_text("\n".join(cut) + "\n")
    deck = (DECKS / "apollo8-translunar-oem.deck").read_text().replace(
        "TRAJECTORY ../trajectories/apollo8-translunar.oem", "TRAJECTORY short.oem")
    (tmp_path / "short.deck").write_text(deck)
    run = run_cli("process", str(tmp_path / "short.deck"))
    assert run.returncode == 2, run.stderr
    assert "is outside the trajectory file" in run.stderr and "short.oem" in run.stderr
    assert "nothing is extrapolated" in run.stderr
