"""starhorizon.html_report and ``python -m starhorizon report``: the page holds the JSON's
numbers, references nothing outside itself, and is written whole or not at all."""

import html
import json
import os
from pathlib import Path
import re
import shutil
import stat
import struct
import subprocess
import sys

import numpy as np
import pytest

import starhorizon
from starhorizon import html_report

CHROMIUM = "/usr/bin/chromium"


@pytest.fixture(scope="module")
def pages(process_json):
    """``pages(deck)``: (result, rendered page) of a deck, rendered once a module."""
    cache = {}

    def get(deck):
        key = str(deck)
        if key not in cache:
            result = process_json(deck)
            cache[key] = (result, html_report.render(result))
        return cache[key]

    return get


# --- reading the page back -----------------------------------------------------------------

def tables(page, cls):
    """The body rows of every table of a class: a list (a table) of lists (a row) of cell
    texts, unescaped, tags removed."""
    out = []
    for body in re.findall(rf'<table class="{cls}">.*?<tbody>(.*?)</tbody>', page, re.S):
        rows = []
        for row in re.findall(r"<tr[^>]*>(.*?)</tr>", body, re.S):
            cells = re.findall(r"<td[^>]*>(.*?)</td>", row, re.S)
            rows.append([html.unescape(re.sub(r"<[^>]+>", "", c)).strip() for c in cells])
        out.append(rows)
    return out


def external_references(page):
    """Every src=, href= or url( value that is not a fragment (#...) or a data: URI."""
    values = re.findall(r"""(?:\bsrc|\bhref)\s*=\s*["']?\s*([^"'\s>]*)""", page, re.I)
    values += re.findall(r"""url\(\s*["']?\s*([^"')\s]*)""", page, re.I)
    return [v for v in values if not (v.startswith("#") or v.lower().startswith("data:"))]


# --- content -------------------------------------------------------------------------------

# The plots a page has: residuals and effective height a batch; a solution's covariance
# ellipses (when it has an iteration after the a priori); method 2's SFOV and NROT; a vector
# solution's sigmas.
PLOTS = [
    ("apollo8-translunar", 2 + 2 + 1),  # one batch, methods 1 and 2
    ("apollo8-navigation", 2 * (2 + 1 + 1)),  # two batches, method 1, SOLVE VECTOR
    ("apollo10-lunar-approach", 2 + 1),  # method 1
]


@pytest.mark.parametrize("deck, n_plots", PLOTS)
def test_one_inline_svg_per_plot(pages, deck, n_plots):
    _, page = pages(deck)
    assert page.count("<svg") == n_plots
    assert page.count("<figure") == n_plots
    assert page.count("<figcaption>") == n_plots
    assert "<?xml" not in page and "<!DOCTYPE svg" not in page
    assert page.startswith("<!DOCTYPE html>")


@pytest.mark.parametrize("deck", [d for d, _ in PLOTS])
def test_nothing_outside_the_page_is_referenced(pages, deck):
    _, page = pages(deck)
    assert external_references(page) == []
    for tag in ("<script", "<link", "<img", "<iframe", "<object", "<embed", "@import",
                "@font-face"):
        assert tag not in page.lower()
    # the SVG namespaces name the W3C's URLs; nothing else in the page does
    without_namespaces = re.sub(r'\sxmlns(:\w+)?="[^"]*"', "", page)
    assert "http://" not in without_namespaces and "https://" not in without_namespaces


def test_the_reference_finder_finds_references():
    page = ('<img src="https://x.org/a.png"><a href="#top">t</a><a href=http://y.org>y</a>'
            '<div style="background:url( \'//cdn.org/b.png\')"></div><img src="data:image/png;base64,AA">')
    assert external_references(page) == ["https://x.org/a.png", "http://y.org", "//cdn.org/b.png"]


def test_the_onboard_replay_is_on_the_page(pages):
    result, page = pages("apollo8-onboard")
    o = result["batches"][0]["onboard"]
    assert f"Onboard replay (ONBOARD card {o['card']})" in page
    replays = tables(page, "data onboard")
    assert len(replays) == 2  # the loaded altitude, the ground's h
    for rows, replay in zip(replays, (o["loaded"], o["ground"])):
        assert [int(r[0]) for r in rows] == [u["card"] for u in replay["updates"]]
        for r, u in zip(rows, replay["updates"]):
            assert float(r[4]) == pytest.approx(u["delta_q_m"] / 1e3, abs=5e-5)
            assert float(r[6]) == pytest.approx(u["delta_q_m"] / u["predicted_sigma_m"], abs=0.05)
            assert float(r[7]) == pytest.approx(np.linalg.norm(u["correction_km_km_s"][:3]), abs=5e-5)
        assert replay["suspect"] is None
    assert page.count("within 5 &sigma; of the scatter the update predicted") == 2
    (vectors,) = tables(page, "data onboard-vectors")
    start = np.array(o["start"]["r_brcs_km"])
    expected = [o["loaded"]["final_at_epoch"], o["ground"]["final_at_epoch"], o["ground_vector"]]
    assert [r[0] for r in vectors] == ["Onboard, loaded altitude", "Onboard, ground h",
                                       "Ground solution (SOLVE ... VECTOR)"]
    for r, v in zip(vectors, expected):
        assert float(r[7]) == pytest.approx(np.linalg.norm(np.array(v["r_brcs_km"]) - start), abs=5e-5)
    # The loaded 18 km against a 26 km horizon: the onboard vector far off, the ground's h near.
    assert float(vectors[0][7]) > 10 * float(vectors[1][7])


def test_the_vector_at_the_last_mark_is_on_the_page(pages):
    """The navigation deck's second batch carries the first one's solved vector: its vector is
    also given at its last mark, and the page shows that state and its sigmas; the radial,
    along-track, cross-track sigmas are those of the BRCS covariance rotated here."""
    result, page = pages("apollo8-navigation")
    first, second = (b["solutions"][0] for b in result["batches"])
    assert first["vector"]["at"] is None
    at = second["vector"]["at"]
    assert at["source"] == "last_mark" and at["time"] == "GET 018:45:00.000"
    (rows,) = tables(page, "data vector-at")
    values = at["r_brcs_km"] + at["v_brcs_km_s"]
    for i in range(6):
        assert float(rows[i][1]) == pytest.approx(values[i], abs=5e-4 if i < 3 else 5e-7)
    r, v = np.array(at["r_brcs_km"]), np.array(at["v_brcs_km_s"])
    radial = r / np.linalg.norm(r)
    cross = np.cross(r, v) / np.linalg.norm(np.cross(r, v))
    axes = np.array([radial, np.cross(cross, radial), cross])
    cov = np.asarray(at["covariance"])
    sigma = np.sqrt(np.diag(axes @ cov[:3, :3] @ axes.T))
    assert at["rsw"]["sigma_position_km"] == pytest.approx(sigma, rel=1e-9)
    for i in range(3):
        assert float(rows[6 + i][2]) == pytest.approx(sigma[i], abs=5e-4)
    assert "The solved vector predicted to GET 018:45:00.000" in page


def test_a_suspect_onboard_replay_is_the_pages_verdict(pages):
    import copy

    result, _ = pages("apollo8-onboard")
    data = copy.deepcopy(result)
    data["batches"][0]["onboard"]["loaded"]["suspect"] = "1 mark with |DELTAQ| above 5 sigma (card 25)"
    page = html_report.render(data)
    assert '<div class="verdict suspect" id="verdict">' in page
    assert "an ONBOARD replay is suspect" in page
    assert "<strong>SUSPECT</strong>: 1 mark with |DELTAQ| above 5 sigma (card 25)" in page


def test_every_card_is_printed(pages):
    result, page = pages("apollo8-translunar")
    cards = result["deck"]["cards"]
    block = re.search(r'<pre class="cards">(.*?)</pre>', page, re.S).group(1)
    lines = [html.unescape(re.sub(r"<[^>]+>", "", line)) for line in block.split("\n")]
    assert len(lines) == len(cards)
    for line, card in zip(lines, cards):
        number, text = line.split(None, 1)
        assert (int(number), text) == (card["number"], card["text"])


def test_deck_cards_can_be_given(pages, process_json):
    result = process_json("apollo8-translunar")
    page = html_report.render(result, deck_cards=["TITLE GIVEN", "END"])
    block = re.search(r'<pre class="cards">(.*?)</pre>', page, re.S).group(1)
    assert [html.unescape(re.sub(r"<[^>]+>", "", ln)) for ln in block.split("\n")] == [
        "1  TITLE GIVEN", "2  END"]


@pytest.mark.parametrize("deck", ["apollo8-translunar", "apollo8-navigation"])
def test_the_residual_tables_hold_every_observation(pages, deck):
    result, page = pages(deck)
    solutions = [s for b in result["batches"] for s in b["solutions"]]
    drawn = tables(page, "data residuals")
    assert len(drawn) == len(solutions)
    for rows, s in zip(drawn, solutions):
        assert len(rows) == len(s["observations"])
        for cells, o in zip(rows, s["observations"]):
            card, time, star, nf, tr, residual, hj, rng, k, _ = cells
            assert (int(card), time, nf) == (o["card"], o["time"], o["horizon"])
            assert star == f"{o['star']} {o['star_name']}"
            assert tr == f"{o['trunnion_deg']:.6f}"
            assert residual == f"{o['residual_mrad']:.6f}"
            assert hj == f"{o['effective_height_km']:.4f}"
            assert rng == f"{o['range_km']:.1f}"
            assert float(k) == o["weight_k"]


def test_the_iteration_tables_hold_the_a_priori_and_every_iteration(pages):
    result, page = pages("apollo8-translunar")
    solutions = result["batches"][0]["solutions"]
    drawn = tables(page, "data iterations")
    assert len(drawn) == len(solutions)
    for rows, s in zip(drawn, solutions):
        a = s["apriori"]
        assert rows[0][:5] == ["a priori", f"{a['h_km']:.4f}", f"{a['sigma_h_km']:.4f}",
                               f"{a['bias_mrad']:.6f}", f"{a['sigma_bias_mrad']:.6f}"]
        assert len(rows) == 1 + len(s["iterations"])
        for cells, it in zip(rows[1:], s["iterations"]):
            assert cells == [f"iteration {it['iteration']}", f"{it['h_km']:.4f}",
                             f"{it['sigma_h_km']:.4f}", f"{it['bias_mrad']:.6f}",
                             f"{it['sigma_bias_mrad']:.6f}", f"{it['rho']:.5f}",
                             f"{it['S']:.4f}", f"{it['mu_mrad']:.6f}",
                             f"{it['sigma_mrad']:.6f}", str(it["used"])]


def test_the_summary_and_the_deck(pages):
    result, page = pages("apollo8-translunar")
    deck = result["deck"]
    (summary,) = tables(page, "data summary")
    assert [(row[0], int(row[1]), row[-1]) for row in summary] == [
        ("TLC1", 1, "CONVERGED"), ("TLC1", 2, "CONVERGED")]
    last = result["batches"][0]["solutions"][0]["iterations"][-1]
    assert summary[0][2:4] == [f"{last['h_km']:.4f}", f"{last['sigma_h_km']:.4f}"]
    for text in (deck["title"], deck["source"], deck["date_zero"]):
        assert html.escape(text) in page
    assert '<div class="verdict converged" id="verdict">' in page


def test_a_suspect_solution_shows_why(process_json, suspect_deck):
    result = process_json(suspect_deck)
    page = html_report.render(result)
    assert '<div class="verdict suspect" id="verdict">' in page
    for s in result["batches"][0]["solutions"]:
        assert s["status"] == "SUSPECT" and s["suspect_reasons"]
        for reason in s["suspect_reasons"]:
            assert f"<li>{html.escape(reason)}</li>" in page
    assert [row[-1] for row in tables(page, "data summary")[0]] == ["SUSPECT", "SUSPECT"]
    assert "FAIL" in page


def test_a_stopped_estimate_shows_no_solution(process_json, unsolved_deck):
    result = process_json(unsolved_deck)
    page = html_report.render(result)
    assert '<div class="verdict failed" id="verdict">' in page
    for s in result["batches"][0]["solutions"]:
        assert html.escape(s["failure"]) in page
    # no numbers that look like results in the summary; the residual table says what it is
    for row in tables(page, "data summary")[0]:
        assert row[2:7] == ["-"] * 5 and row[-1] == "NO MARKS USED"
    assert page.count("the last before the estimate stopped") == 2
    assert page.count("<svg") == 3  # residuals, effective height, method 2's SFOV/NROT


def test_a_batch_not_processed_shows_why(process_json, unprocessed_deck):
    result = process_json(unprocessed_deck)
    (batch,) = result["batches"]
    assert batch["error"] and batch["solutions"] == []
    page = html_report.render(result)
    assert '<div class="verdict failed" id="verdict">' in page
    assert f"<strong>NOT PROCESSED</strong>: {html.escape(batch['error'])}" in page
    assert [row[-1] for row in tables(page, "data summary")[0]] == ["NOT PROCESSED"]
    assert "<svg" not in page


def test_edited_marks_are_marked_in_the_table(process_json, edited_deck):
    result = process_json(edited_deck)
    page = html_report.render(result)
    obs = result["batches"][0]["solutions"][0]["observations"]
    rows = tables(page, "data residuals")[0]
    for cells, o in zip(rows, obs):
        if o["edit"] is not None:
            assert cells[-1] == o["edit"]
        elif o["weight_k"] == 0:
            assert cells[-1] == "K = 0: carried, not used"
        else:
            assert cells[-1] == ""
    assert page.count('<tr class="left-out') == 2 * 2  # two marks, two methods


def test_text_from_the_deck_is_escaped(process_json, tmp_path):
    title = '<script>alert("x")</script> & <b>BOLD</b>'
    source = Path(__file__).resolve().parents[2] / "data" / "decks" / "apollo8-translunar.deck"
    lines = source.read_text().splitlines()
    lines[0] = f"TITLE {title}"
    deck = tmp_path / "escape.deck"
    deck.write_text("\n".join(lines) + "\n")
    result = process_json(deck)
    assert result["deck"]["title"] == title
    page = html_report.render(result)
    assert title not in page and "<script" not in page and "<b>" not in page
    assert page.count(html.escape(title)) >= 3  # <title>, <h1>, the deck summary; the card
    assert f"TITLE {html.escape(title)}" in page


# --- write_html ----------------------------------------------------------------------------

def leftovers(folder, name):
    return [p for p in os.listdir(folder) if p.startswith(f".{name}.")]


def test_write_html_writes_the_page(tmp_path):
    out = tmp_path / "page.html"
    html_report.write_html(out, "<p>é</p>")
    assert out.read_bytes() == "<p>é</p>".encode("utf-8")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~umask
    out.chmod(0o640)
    html_report.write_html(out, "<p>2</p>")
    assert out.read_text() == "<p>2</p>" and stat.S_IMODE(out.stat().st_mode) == 0o640
    assert leftovers(tmp_path, "page.html") == []


def test_write_html_refuses_to_overwrite_an_input(tmp_path):
    deck = tmp_path / "x.deck"
    deck.write_text("TITLE KEEP\n")
    link = tmp_path / "link.html"
    link.symlink_to(deck)
    (tmp_path / "sub").mkdir()
    for path in (deck, link, tmp_path / "sub" / ".." / "x.deck", str(deck)):
        with pytest.raises(html_report.OutputIsInputError, match="an input: refusing to overwrite it") as info:
            html_report.write_html(path, "<p>no</p>", inputs=[deck])
        assert info.value.exit_status == 1 and info.value.code == "usage"
    assert deck.read_text() == "TITLE KEEP\n"
    assert leftovers(tmp_path, "x.deck") == []


def test_write_html_writes_nothing_when_rendering_fails(tmp_path, process_json):
    out = tmp_path / "page.html"
    broken = json.loads(json.dumps(process_json("apollo8-translunar")))
    del broken["batches"][0]["solutions"][0]["observations"][3]["residual_mrad"]
    with pytest.raises(KeyError):
        html_report.write_html(out, lambda: html_report.render(broken))
    assert os.listdir(tmp_path) == []
    out.write_text("old page")
    with pytest.raises(KeyError):
        html_report.write_html(out, lambda: html_report.render(broken))
    assert out.read_text() == "old page" and os.listdir(tmp_path) == ["page.html"]


def test_write_html_that_fails_is_an_io_error_and_leaves_nothing(tmp_path):
    """A write that fails (the library's writer: the CLI's message and code); the old file of
    another name stays as it was."""
    out = tmp_path / "page.html"
    out.write_text("old page")
    link = tmp_path / "full.html"
    link.symlink_to("/dev/full")
    with pytest.raises(starhorizon.StarhorizonError, match="No space left on device") as info:
        html_report.write_html(link, "<p>new</p>" * 10000)
    assert info.value.code == "io"
    assert out.read_text() == "old page"
    assert leftovers(tmp_path, "page.html") == []


# --- python -m starhorizon report ----------------------------------------------------------

@pytest.fixture(scope="module")
def run_report():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))

    def run(*args):
        return subprocess.run([sys.executable, "-m", "starhorizon", *map(str, args)],
                              capture_output=True, text=True, env=env, check=False)

    return run


DECKS = Path(__file__).resolve().parents[2] / "data" / "decks"


def test_report_of_a_good_deck_exits_0(run_report, tmp_path):
    out = tmp_path / "translunar.html"
    run = run_report("report", DECKS / "apollo8-translunar.deck", "--html", out)
    assert run.returncode == 0, run.stderr
    page = out.read_text()
    assert "APOLLO 8 STYLE TRANSLUNAR EARTH-HORIZON MARKS (SIMULATED)" in page
    assert page.count("<svg") == 5


@pytest.mark.parametrize("fixture, status, verdict", [("suspect_deck", 5, "suspect"),
                                                      ("unsolved_deck", 3, "failed"),
                                                      ("unprocessed_deck", 3, "failed")])
def test_report_of_a_suspect_or_unsolved_deck_is_written(run_report, tmp_path, request,
                                                         fixture, status, verdict):
    out = tmp_path / "page.html"
    run = run_report("report", request.getfixturevalue(fixture), "--html", out)
    assert run.returncode == status, run.stderr
    assert f'<div class="verdict {verdict}" id="verdict">' in out.read_text()


def test_report_of_a_bad_deck_exits_2_and_writes_nothing(run_report, tmp_path):
    deck = tmp_path / "bad.deck"
    deck.write_text("GARBAGE\n")
    run = run_report("report", deck, "--html", tmp_path / "bad.html")
    assert run.returncode == 2
    assert "card 1" in run.stderr
    assert sorted(os.listdir(tmp_path)) == ["bad.deck"]


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_report_to_a_full_standard_output_exits_2():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    with open("/dev/full", "w") as full:
        run = subprocess.run([sys.executable, "-m", "starhorizon", "report",
                              str(DECKS / "apollo8-translunar.deck"), "--html", "-"],
                             stdout=full, stderr=subprocess.PIPE, text=True, env=env, check=False)
    assert run.returncode == 2, run.stderr
    assert "cannot write --html - (standard output): No space left on device" in run.stderr
    assert "internal error" not in run.stderr


def test_report_over_its_deck_exits_1(run_report, tmp_path):
    deck = tmp_path / "x.deck"
    shutil.copy(DECKS / "apollo8-translunar.deck", deck)
    before = deck.read_bytes()
    run = run_report("report", deck, "--html", deck)
    assert run.returncode == 1 and "is the deck" in run.stderr and "refusing to overwrite it" in run.stderr
    assert deck.read_bytes() == before
    assert run_report("report", deck).returncode == 1  # no --html: a bad command line


# --- in a browser --------------------------------------------------------------------------

def chromium(tmp_path, url, name):
    """Load ``url`` in headless Chromium: (DOM text, screenshot PNG path, net log dict)."""
    png, netlog = tmp_path / f"{name}.png", tmp_path / f"{name}.netlog.json"
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
           "--force-device-scale-factor=1", "--window-size=1280,2400",
           f"--screenshot={png}", f"--log-net-log={netlog}",
           f"--user-data-dir={tmp_path / (name + '-profile')}",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", "--disable-dev-shm-usage", "--dump-dom", url]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=False)
    assert run.returncode == 0, run.stderr[-2000:]
    return run.stdout, png, json.loads(netlog.read_text())


def page_requests(netlog):
    """The URLs of the network requests a page made, from a Chromium net log.

    Each request is a URL_REQUEST source; the browser's own (update checks, ...) have the
    initiator "not an origin" and an isolation key that is not the file:// page's.
    """
    source_types = {v: k for k, v in netlog["constants"]["logSourceType"].items()}
    requests = {}
    for event in netlog["events"]:
        params = event.get("params") or {}
        if source_types.get(event["source"]["type"]) != "URL_REQUEST" or "url" not in params:
            continue
        r = requests.setdefault(event["source"]["id"], {"url": params["url"]})
        for key in ("initiator", "network_isolation_key"):
            if key in params:
                r[key] = params[key]
    return [r["url"] for r in requests.values()
            if r.get("initiator") != "not an origin"
            or "file://" in r.get("network_isolation_key", "")]


def png_size(path):
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


# make test sets STARHORIZON_REQUIRE_BROWSER=1: there a missing chromium fails the test.
needs_chromium = pytest.mark.skipif(
    not os.access(CHROMIUM, os.X_OK) and not os.environ.get("STARHORIZON_REQUIRE_BROWSER"),
    reason=f"no chromium binary at {CHROMIUM}: the browser test needs Debian's chromium package "
           "(apt-get install chromium)")


@needs_chromium
def test_the_net_log_check_sees_a_page_that_fetches(tmp_path):
    page = tmp_path / "fetches.html"
    page.write_text('<!DOCTYPE html><html><head><link rel="stylesheet" '
                    'href="https://cdn.example.invalid/a.css"></head><body>'
                    '<img src="http://img.example.invalid/x.png">'
                    '<img src="data:image/gif;base64,R0lGODlhAQABAAAAACw=">'
                    "</body></html>")
    _, _, netlog = chromium(tmp_path, page.as_uri(), "fetches")
    assert sorted(page_requests(netlog)) == ["http://img.example.invalid/x.png",
                                             "https://cdn.example.invalid/a.css"]


@needs_chromium
def test_the_page_in_headless_chromium(tmp_path, pages):
    result, text = pages("apollo8-translunar")
    page = tmp_path / "report.html"
    html_report.write_html(page, text)
    url = page.as_uri()
    dom, png, netlog = chromium(tmp_path, url, "report")
    # no request to anything but the page itself
    assert [u for u in page_requests(netlog) if u != url and not u.startswith("data:")] == []
    # the elements the page was made of, as the browser built them
    assert dom.count('<table class="data summary">') == 1
    assert dom.count("<svg") == 5
    solutions = result["batches"][0]["solutions"]
    rows = tables(dom, "data residuals")
    assert [len(r) for r in rows] == [len(s["observations"]) for s in solutions]
    assert rows[0][0][5] == f"{solutions[0]['observations'][0]['residual_mrad']:.6f}"
    # the screenshot: the window's size, and not blank
    assert png_size(png) == (1280, 2400)
    from matplotlib.image import imread

    pixels = imread(png)[:, :, :3]
    assert pixels.std() > 0.05
    colours = np.unique((pixels * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 100
    # the top of the page shows the verdict banner (green on white), not the browser's error
    top = pixels[:400]
    green = (top[:, :, 1] > top[:, :, 0] + 0.05) & (top[:, :, 1] > top[:, :, 2] + 0.02)
    assert green.sum() > 1000
    if os.environ.get("STARHORIZON_KEEP_SCREENSHOT"):
        shutil.copy(png, os.environ["STARHORIZON_KEEP_SCREENSHOT"])
