"""The self-contained HTML report of a ``process`` result.

``render(result)`` returns one HTML page holding everything it shows: inline CSS, the plots as
inline SVG (``starhorizon.plot``), no script, no reference to any other file or to the network.
It carries what the line-printer report's analyst reads (docs/model.md §8, §9): the deck
summary, the summary of solutions, and for each batch and method the verdict, the a priori and
every iteration, the quality checks, the final residual table and the plots; then the deck's
cards as read. Every value comes from the JSON keys of docs/json-schema.md.

``write_html(path, text, inputs)`` writes the page whole or not at all, and never over an input:
through the C++ library's writer, the CLI's (``starhorizon/frontend/outputs.hpp``).
"""

from collections.abc import Mapping
import html
import io
import math
import os
import re

import matplotlib
import numpy as np

from . import _core, plot
from ._errors import OutputIsInputError

__all__ = ["render", "write_html", "check_not_input", "OutputIsInputError", "figure_svg"]


def __dir__():  # the API, not the modules it imports
    return sorted(__all__)


# --- formatting -----------------------------------------------------------------------------

_NA = "n/a"


def _e(text):
    """Escaped text for HTML content and attribute values."""
    return html.escape(str(text), quote=True)


def _num(value, digits):
    """A number with fixed decimals, or n/a for a value that does not exist (JSON null)."""
    if value is None:
        return _NA
    return f"{value:.{digits}f}"


def _cell(value, digits):
    """A right-aligned numeric table cell."""
    return f'<td class="num">{_num(value, digits)}</td>'


def _text_cell(text, cls=None):
    attr = f' class="{cls}"' if cls else ""
    return f"<td{attr}>{_e(text)}</td>"


def _table(headers, rows, cls="data", caption=None):
    """A table in a horizontally scrolling box; ``rows`` are lists of ready ``<td>`` strings,
    or (row class, cells) pairs."""
    out = ['<div class="scroll">', f'<table class="{cls}">']
    if caption:
        out.append(f"<caption>{_e(caption)}</caption>")
    out.append("<thead><tr>" + "".join(f'<th scope="col">{h}</th>' for h in headers)
               + "</tr></thead><tbody>")
    for row in rows:
        row_cls, cells = row if isinstance(row, tuple) else (None, row)
        attr = f' class="{row_cls}"' if row_cls else ""
        out.append(f"<tr{attr}>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


# --- plots ----------------------------------------------------------------------------------

_SVG_PROLOG = re.compile(r"^\s*<\?xml[^>]*\?>\s*(<!DOCTYPE[^>]*>\s*)?", re.S)
_SVG_METADATA = re.compile(r"<metadata>.*?</metadata>\s*", re.S)


def figure_svg(fig, salt):
    """A figure as an inline ``<svg>`` element: no XML prolog, no DOCTYPE, no metadata.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    salt : str
        Seeds the SVG's element ids (matplotlib's ``svg.hashsalt``): a different salt for each
        figure of a page keeps their ids apart, and the same salt gives the same bytes.

    Returns
    -------
    str
        The ``<svg ...>...</svg>`` text; text is drawn as paths (``svg.fonttype`` "path"), so
        the page needs no font.
    """
    buf = io.StringIO()
    with matplotlib.rc_context({"svg.hashsalt": salt, "svg.fonttype": "path"}):
        fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None,
                                                 "Format": None, "Type": None})
    text = _SVG_METADATA.sub("", _SVG_PROLOG.sub("", buf.getvalue()))
    if not text.startswith("<svg"):
        raise RuntimeError("matplotlib's SVG output does not start with <svg after its prolog")
    return text


class _Figures:
    """The page's figures, numbered in page order."""

    def __init__(self):
        self.count = 0

    def figure(self, fig, caption):
        self.count += 1
        svg = figure_svg(fig, f"starhorizon-figure-{self.count}")
        label = f"Figure {self.count}. {caption}"
        svg = svg.replace("<svg ", f'<svg role="img" aria-label="{_e(label)}" ', 1)
        return (f'<figure id="figure-{self.count}">\n{svg}\n'
                f"<figcaption>{_e(label)}</figcaption>\n</figure>")


# --- the page's parts -----------------------------------------------------------------------

_METHOD_NAME = {1: "trunnion only (horizon point from the limb conditions)",
                2: "sextant line of sight (horizon point in the plane of Rv and the landmark line)"}


def _status_class(solution):
    if solution["failure"] is not None:
        return "failed"
    return "suspect" if solution["suspect"] else "converged"


def _overall(data):
    """The page's verdict line, by the CLI's exit statuses (README, Exit status)."""
    unsolved = any(b["error"] is not None or any(s["failure"] is not None for s in b["solutions"])
                   for b in data["batches"])
    suspect = any(s["suspect"] for b in data["batches"] for s in b["solutions"])
    onboard = any(_onboard_suspect(b.get("onboard")) for b in data["batches"])
    if unsolved:
        return "failed", "A batch could not be solved (the CLI's exit status 3): see its verdict."
    if suspect:
        return "suspect", ("Solved, but a solution is suspect (the CLI's exit status 5): "
                           "see the failed quality checks.")
    if onboard:
        return "suspect", ("Solved, but an ONBOARD replay is suspect (the CLI's exit status 5): "
                           "see its marks.")
    return "converged", "Every solution converged and passed its quality checks."


def _deck_summary(data):
    deck = data["deck"]
    vec = deck.get("vector") or {}
    rows = [
        ("Title", deck.get("title")),
        ("Source", deck.get("source")),
        ("Date (time zero)", deck.get("date_zero")),
        ("Times", deck.get("times")),
        ("Liftoff", (deck.get("liftoff") or {}).get("time_utc")),
        ("CSM vector", f"card {vec.get('card')}, {vec.get('time')} ({vec.get('time_utc')}), "
                       f"{vec.get('body')}" if vec else None),
        ("Batches", ", ".join(f"{b['name']} ({b['body']})" for b in data["batches"])),
        ("Ephemeris", data.get("ephemeris")),
        ("starhorizon", data.get("version")),
    ]
    body = "".join(f'<tr><th scope="row">{_e(k)}</th><td>{_e(v if v is not None else _NA)}</td></tr>'
                   for k, v in rows)
    return f'<div class="scroll"><table class="deck-summary">{body}</table></div>'


def _summary_of_solutions(data):
    rows = []
    for i, b in enumerate(data["batches"]):
        if b["error"] is not None and not b["solutions"]:
            rows.append(("failed", [f'<td><a href="#batch-{i}">{_e(b["name"])}</a></td>']
                         + ["<td></td>"] * 7 + ['<td class="status failed">NOT PROCESSED</td>']))
            continue
        for s in b["solutions"]:
            last = s["iterations"][-1] if s["iterations"] else None
            solved = s["failure"] is None and last is not None
            anchor = f'<a href="#batch-{i}-method-{s["method"]}">{_e(b["name"])}</a>'
            nums = ([_cell(last["h_km"], 4), _cell(last["sigma_h_km"], 4),
                     _cell(last["bias_mrad"], 6), _cell(last["sigma_bias_mrad"], 6),
                     _cell(last["rho"], 4)] if solved else ['<td class="num">-</td>'] * 5)
            rows.append((_status_class(s),
                         [f"<td>{anchor}</td>", f'<td class="num">{s["method"]}</td>'] + nums
                         + [f'<td class="num">{last["iteration"] if last else _NA}</td>',
                            f'<td class="status {_status_class(s)}">{_e(s["status"])}</td>']))
    headers = ["Batch", "Method", "h (km)", "&sigma; h (km)", "bT (mrad)", "&sigma; bT (mrad)",
               "&rho;", "Iter", "Status"]
    return _table(headers, rows, cls="data summary")


def _verdict(solution):
    cls = _status_class(solution)
    out = [f'<div class="verdict {cls}"><p class="status-line"><strong>{_e(solution["status"])}</strong>']
    if solution["failure"] is not None:
        out.append(f": the estimate stopped, no solution. {_e(solution['failure'])}</p>")
    elif solution["suspect"]:
        out.append(": solved, but a quality check failed.</p>")
        out.append("<ul>" + "".join(f"<li>{_e(r)}</li>" for r in solution["suspect_reasons"])
                   + "</ul>")
    else:
        out.append(": the last correction is below the tolerance and every quality check "
                   "passed.</p>")
    out.append("</div>")
    return "".join(out)


def _iterations(solution):
    a = solution["apriori"]
    rows = [("apriori", ["<td>a priori</td>", _cell(a["h_km"], 4), _cell(a["sigma_h_km"], 4),
                         _cell(a["bias_mrad"], 6), _cell(a["sigma_bias_mrad"], 6),
                         _cell(a["rho"], 5)] + ["<td></td>"] * 4)]
    for it in solution["iterations"]:
        rows.append([f'<td>iteration {it["iteration"]}</td>', _cell(it["h_km"], 4),
                     _cell(it["sigma_h_km"], 4), _cell(it["bias_mrad"], 6),
                     _cell(it["sigma_bias_mrad"], 6), _cell(it["rho"], 5), _cell(it["S"], 4),
                     _cell(it["mu_mrad"], 6), _cell(it["sigma_mrad"], 6),
                     f'<td class="num">{it["used"]}</td>'])
    headers = ["", "h (km)", "&sigma; h (km)", "bT (mrad)", "&sigma; bT (mrad)", "&rho;", "S",
               "&mu; (mrad)", "&sigma; (mrad)", "used"]
    return _table(headers, rows, cls="data iterations",
                  caption="A priori, then each iteration: iteration 0 gives the prefit "
                          "statistics at the a priori x0, iteration i those at its solution x_i")


def _pass_fail(check):
    if not check.get("tested", True):
        return '<td class="status">not tested</td>'
    return ('<td class="status converged">PASS</td>' if check["passed"]
            else '<td class="status failed">FAIL</td>')


def _checks(solution):
    c = solution["checks"]
    if c is None:
        return ""
    rs, loo, bd = c["residual_scale"], c["leave_one_out"], c["bounds"]
    lo, hi = bd["h_range_km"]
    last = solution["iterations"][-1]
    rows = [
        [_text_cell("Residual scale"),
         _text_cell(f"S {_num(rs['S'], 4)} for {rs['dof']} degrees of freedom: chi-square p "
                    f"{_num(rs['p'], 3)} above, {_num(rs['p_lower'], 3)} below, fails under 0.001"),
         _pass_fail(rs)],
        [_text_cell("Leave-one-out"),
         _text_cell(f"largest |t| {_num(loo['largest_t'], 2)} sigma (card {loo['card']}), "
                    f"limit {_num(loo['limit'], 2)} sigma"), _pass_fail(loo)],
        [_text_cell("Horizon altitude"),
         _text_cell(f"h {_num(last['h_km'], 4)} km, within {lo:g} to {hi:g} km"),
         _pass_fail({"passed": bd["h_passed"]})],
        [_text_cell("Trunnion bias"),
         _text_cell(f"|bT| {_num(abs(last['bias_mrad']), 6)} mrad, at most "
                    f"{bd['max_abs_bias_mrad']:g} mrad"), _pass_fail({"passed": bd["bias_passed"]})],
        [_text_cell("CSM range"),
         _text_cell(f"farthest {_num(bd['farthest_km'], 0)} km from the body (card "
                    f"{bd['farthest_card']}), at most {bd['max_range_km']:.0f} km"),
         _pass_fail({"passed": bd["range_passed"]})],
    ]
    ob, fv = c["observability"], c["field_of_view"]
    if ob["tested"]:
        shares = ", ".join(f"{name} {100 * max(share, 0):.1f} %" for name, share in ob["mark_shares"].items())
        rows.append([_text_cell("Observability"),
                     _text_cell(f"from the marks: {shares} (at least {100 * ob['min_share']:g} %); "
                                f"|rho| {_num(abs(ob['largest_correlation']['rho']), 4)} (at most "
                                f"{ob['max_correlation']:g}); {ob['marks_with_weight']} of "
                                f"{ob['marks_used']} marks carry weight"), _pass_fail(ob)])
    if fv["tested"]:
        rows.append([_text_cell("Field of view"),
                     _text_cell(f"largest |SFOV| {_num(fv['worst_abs_sfov_deg'], 4)} deg (card "
                                f"{fv['worst_card']}), at most {fv['max_abs_sfov_deg']:g} deg"),
                     _pass_fail(fv)])
    return _table(["Check", "Value", ""], rows, cls="data checks",
                  caption="Quality checks (docs/model.md §9): a solution that fails one is suspect")


def _editing(solution):
    ed = solution["editing"]
    if ed is None:
        return ""
    rows = [[f'<td class="num">{p["pass"]}</td>', _text_cell(p["test"]),
             _cell(p["centre_mrad"], 6), _cell(p["scale_mrad"], 6), _cell(p["largest_t"], 2),
             _text_cell(", ".join(str(c) for c in p["edited_cards"]) or "none")]
            for p in ed["passes"]]
    return _table(["Pass", "Test", "Centre (mrad)", "Scale (mrad)", "Largest |t|",
                   "Edited cards"], rows, cls="data editing",
                  caption=f"Residual editing (EDIT {ed['k']:g}): each pass a full estimate; "
                          "the iterations above are the last pass's")


def _consider(solution):
    c = solution["consider"]
    if c is None:
        return ""
    rows = []
    for name, sol in (("noise only (P)", c["noise_only"]),
                      ("with the vector's uncertainty (P + S P_X S')", c["with_vector"])):
        rows.append([_text_cell(name), _cell(sol["sigma_h_km"], 4),
                     _cell(sol["sigma_bias_mrad"], 6), _cell(sol["rho"], 4)])
    return _table(["Covariance", "&sigma; h (km)", "&sigma; bT (mrad)", "&rho;"], rows,
                  cls="data consider",
                  caption="Consider covariance: the CSM vector's uncertainty (VECSIGMA/VECCOV)")


def _vector(solution):
    v = solution["vector"]
    if v is None:
        return ""
    sig = np.sqrt(np.clip(np.diag(np.asarray(v["covariance"], float)), 0, None))
    sig0 = np.sqrt(np.clip(np.diag(np.asarray(v["apriori"]["covariance"], float)), 0, None))
    values = list(v["r_brcs_km"]) + list(v["v_brcs_km_s"])
    values0 = list(v["apriori"]["r_brcs_km"]) + list(v["apriori"]["v_brcs_km_s"])
    rows = []
    for i, name in enumerate(("x (km)", "y (km)", "z (km)", "vx (km/s)", "vy (km/s)",
                              "vz (km/s)")):
        d = 3 if i < 3 else 6
        rows.append([_text_cell(name), _cell(values0[i], d), _cell(sig0[i], d),
                     _cell(values[i], d), _cell(sig[i], d), _cell(values[i] - values0[i], d)])
    rsw0, rsw = v["apriori"]["rsw"], v["rsw"]
    for i, name in enumerate(("radial (km)", "along-track (km)", "cross-track (km)")):
        rows.append([_text_cell(name), "<td></td>", _cell(rsw0["sigma_position_km"][i], 3), "<td></td>",
                     _cell(rsw["sigma_position_km"][i], 3), "<td></td>"])
    for i, name in enumerate(("v radial (km/s)", "v along-track (km/s)", "v cross-track (km/s)")):
        rows.append([_text_cell(name), "<td></td>", _cell(rsw0["sigma_velocity_km_s"][i], 6), "<td></td>",
                     _cell(rsw["sigma_velocity_km_s"][i], 6), "<td></td>"])
    return _table(["Component", "A priori", "&sigma; a priori", "Solved", "&sigma; solved",
                   "Correction"], rows, cls="data vector",
                  caption=f"The CSM vector at its epoch, relative to {v['central_body']}: BRCS, then "
                          "the sigmas radial, along-track, cross-track (each vector's own axes)")


def _vector_at(solution):
    v = solution["vector"]
    at = v.get("at") if v is not None else None
    if at is None:
        return ""
    sig = np.sqrt(np.clip(np.diag(np.asarray(at["covariance"], float)), 0, None))
    values = list(at["r_brcs_km"]) + list(at["v_brcs_km_s"])
    rows = []
    for i, name in enumerate(("x (km)", "y (km)", "z (km)", "vx (km/s)", "vy (km/s)",
                              "vz (km/s)")):
        d = 3 if i < 3 else 6
        rows.append([_text_cell(name), _cell(values[i], d), _cell(sig[i], d)])
    rsw = at["rsw"]
    for i, name in enumerate(("radial (km)", "along-track (km)", "cross-track (km)")):
        rows.append([_text_cell(name), "<td></td>", _cell(rsw["sigma_position_km"][i], 3)])
    for i, name in enumerate(("v radial (km/s)", "v along-track (km/s)", "v cross-track (km/s)")):
        rows.append([_text_cell(name), "<td></td>", _cell(rsw["sigma_velocity_km_s"][i], 6)])
    why = ("the SOLVE card's VECTOR AT" if at["source"] == "solve_card"
           else "the batch's last mark: the batch carries a solved vector")
    return _table(["Component", "Predicted", "&sigma;"], rows, cls="data vector-at",
                  caption=f"The solved vector predicted to {at['time']} ({at['time_utc']}; {why}), "
                          "with its covariance \u03a6 P \u03a6'")


def _residual_table(solution):
    last = solution["iterations"][-1]
    if solution["failure"] is None:
        caption = (f"Final residuals at iteration {last['iteration']} (h {_num(last['h_km'], 4)} "
                   f"km, bT {_num(last['bias_mrad'], 6)} mrad)")
    else:
        caption = (f"Residuals at iteration {last['iteration']}, the last before the estimate "
                   f"stopped (h {_num(last['h_km'], 4)} km, bT {_num(last['bias_mrad'], 6)} "
                   "mrad): not a solution")
    rows = []
    for o in solution["observations"]:
        notes = []
        if o["edit"] is not None:
            notes.append(o["edit"])
        if o["rejection"] is not None:
            notes.append(f"rejected by the model: {o['rejection']}")
        if o["weight_k"] == 0:
            notes.append("K = 0: carried, not used")
        elif not o["used"] and o["edit"] is None and o["rejection"] is None:
            notes.append("not used")
        if o.get("nrot_flag"):
            notes.append("|NROT| > 0.3 deg: method 2 is the better model")
        row_cls = "left-out" if (o["edit"] is not None or not o["used"]) else None
        if o["weight_k"] == 0:
            row_cls = "left-out k-zero"
        rows.append((row_cls, [
            f'<td class="num">{o["card"]}</td>', _text_cell(o["time"], "nowrap"),
            _text_cell(f"{o['star']} {o['star_name']}", "nowrap"), _text_cell(o["horizon"]),
            _cell(o["trunnion_deg"], 6), _cell(o["residual_mrad"], 6),
            _cell(o["effective_height_km"], 4), _cell(o["range_km"], 1),
            f'<td class="num">{o["weight_k"]:g}</td>', _text_cell("; ".join(notes), "note"),
        ]))
    return _table(["Card", "Time", "Star", "N/F", "Tr (deg)", "Residual (mrad)", "H_j (km)",
                   "Range (km)", "K", "Edit"], rows, cls="data residuals", caption=caption)


def _solution_section(figures, data, b_index, batch, solution):
    m = solution["method"]
    out = [f'<section class="solution" id="batch-{b_index}-method-{m}">',
           f"<h3>Method {m}: {_e(_METHOD_NAME.get(m, ''))}</h3>",
           _verdict(solution), _iterations(solution), _checks(solution), _editing(solution),
           _consider(solution), _vector(solution), _vector_at(solution)]
    if any(it["iteration"] > 0 for it in solution["iterations"]):
        out.append(figures.figure(plot.covariance_ellipses(data, b_index, m),
                                  f"{batch['name']}, method {m}: 1-sigma covariance ellipses of "
                                  "h and bT, the a priori and each iteration."))
    if solution["vector"] is not None:
        out.append(figures.figure(plot.vector_sigmas(data, b_index, m),
                                  f"{batch['name']}, method {m}: the CSM vector's sigmas before "
                                  "and after the marks."))
    if m == 2 and any(o.get("sfov_deg") is not None for o in solution["observations"]):
        out.append(figures.figure(plot.sfov_nrot(data, b_index),
                                  f"{batch['name']}, method 2: SFOV and NROT of each mark."))
    out.append(_residual_table(solution))
    out.append("</section>")
    return "\n".join(out)


def _onboard_suspect(onboard):
    """Why an ONBOARD replay is suspect (the loaded one's first), or None."""
    if onboard is None:
        return None
    for name in ("loaded", "ground"):
        replay = onboard.get(name)
        if replay is not None and replay.get("suspect") is not None:
            return replay["suspect"]
    return None


def _onboard_replay_table(replay, label):
    rows = []
    for u in replay["updates"]:
        corr = u["correction_km_km_s"]
        sig = u["sigmas_after_km_km_s"]
        dr = float(np.linalg.norm(corr[:3])) if u["incorporated"] else None
        dv = float(np.linalg.norm(corr[3:])) * 1e3 if u["incorporated"] else None
        sig_r = float(np.linalg.norm(sig[:3]))
        sig_v = float(np.linalg.norm(sig[3:])) * 1e3
        cells = [_cell(u["card"], 0), _cell(u["computed_deg"], 6), _cell(u["measured_deg"], 6),
                 _cell(None if u["range_m"] is None else u["range_m"] / 1e3, 1),
                 _cell(None if u["delta_q_m"] is None else u["delta_q_m"] / 1e3, 4),
                 _cell(None if u["variance_m2"] is None else math.sqrt(u["variance_m2"]) / 1e3, 4),
                 _cell(u["delta_q_m"] / u["predicted_sigma_m"] if u["incorporated"] else None, 1),
                 _cell(dr, 4), _cell(dv, 4), _cell(sig_r, 4), _cell(sig_v, 4),
                 _text_cell("incorporated" if u["incorporated"] else f"skipped: {u['skipped']}")]
        rows.append(("left-out" if not u["incorporated"] else None, cells))
    table = _table(["Card", "Q (deg)", "&theta; (deg)", "Range (km)", "DELTAQ (km)", "&radic;var (km)",
                   "DELTAQ/&sigma;", "|&Delta;r| (km)", "|&Delta;v| (m/s)", "&sigma;r (km)", "&sigma;v (m/s)", "Mark"],
                  rows, cls="data onboard",
                  caption=f"{label}: horizon altitude {replay['h_km']:.4f} km, W "
                          f"{replay['w_position_km'] * 1e3:.1f} m and {replay['w_velocity_km_s'] * 1e3:.3f} m/s")
    if replay["suspect"] is not None:
        return table + (f'\n<div class="verdict suspect"><p class="status-line"><strong>SUSPECT</strong>: '
                        f"{_e(replay['suspect'])}</p></div>")
    return table + (f'\n<p class="note">Every incorporated mark\'s |DELTAQ| within 5 &sigma; of the scatter '
                    f"the update predicted (&sigma; = &radic;(|W&prime; b|&sup2; + var); largest "
                    f"{replay['largest_normalized_residual']:.1f}).</p>")


def _onboard(batch):
    """The ONBOARD replay (docs/json-schema.md, ``onboard``): each replay's marks, then the
    onboard vectors beside the ground's at the VECTOR epoch, as differences from the start."""
    o = batch["onboard"]
    out = [f'<section class="onboard" id="onboard-{_e(batch["name"])}">',
           f"<h3>Onboard replay (ONBOARD card {o['card']}): the CMC's P23 incorporation, mark by mark</h3>"]
    if o["error"] is not None:
        out.append(f'<div class="verdict failed"><p class="status-line"><strong>NO REPLAY</strong>: '
                   f"{_e(o['error'])}</p></div></section>")
        return "\n".join(out)
    if o["ground_method"] is not None:
        out.append(f"<p>&theta; = Tr &minus; bT, bT {o['ground_bias_mrad']:.6f} mrad from the method-"
                   f"{o['ground_method']} solution (as the CMC's R57 TRUNBIAS).</p>")
    start = np.asarray(list(o["start"]["r_brcs_km"]) + list(o["start"]["v_brcs_km_s"]), float)
    vectors = [("Onboard, loaded altitude", o["loaded"])]
    out.append(_onboard_replay_table(o["loaded"], "With the loaded altitude"))
    if o["ground"] is not None:
        out.append(_onboard_replay_table(o["ground"], "With the ground's h"))
        vectors.append(("Onboard, ground h", o["ground"]))
    rows = []
    for label, replay in vectors:
        f = replay["final_at_epoch"]
        rows.append((label, np.asarray(list(f["r_brcs_km"]) + list(f["v_brcs_km_s"]), float)))
    if o["ground_vector"] is not None:
        g = o["ground_vector"]
        rows.append(("Ground solution (SOLVE ... VECTOR)",
                     np.asarray(list(g["r_brcs_km"]) + list(g["v_brcs_km_s"]), float)))
    table = []
    for label, x in rows:
        d = x - start
        table.append([_text_cell(label)] + [_cell(d[i], 4) for i in range(3)]
                     + [_cell(d[i] * 1e3, 4) for i in range(3, 6)] + [_cell(float(np.linalg.norm(d[:3])), 4)])
    out.append(_table(["Vector", "&Delta;x (km)", "&Delta;y (km)", "&Delta;z (km)", "&Delta;vx (m/s)",
                       "&Delta;vy (m/s)", "&Delta;vz (m/s)", "|&Delta;r| (km)"], table, cls="data onboard-vectors",
                      caption="The vectors at the VECTOR epoch (BRCS), each as its difference from the "
                              "batch's a priori vector"))
    out.append("</section>")
    return "\n".join(out)


def _batch_section(figures, data, b_index, batch):
    e = batch["ellipsoid"]
    facts = [
        ("Body", batch["body"]),
        ("Ellipsoid", f"{e['name']}: a0 {e['a_km']:.3f}, b0 {e['b_km']:.3f}, c0 {e['c_km']:.3f} km"),
        ("Trunnion sigma SC", f"{batch['trunnion_sigma_mrad']:g} mrad"),
        ("Solved for", ", ".join(batch["solve"])),
        ("A priori", "the previous batch's solution" if batch["apriori_from_previous"]
         else "from the deck"),
        ("Iterations requested", batch["iterations_requested"]),
        ("Marks", len(batch.get("marks", []))),
    ]
    out = [f'<section class="batch" id="batch-{b_index}">',
           f"<h2>Batch {_e(batch['name'])} <span class=\"card-ref\">(card {batch['card']})</span></h2>",
           '<dl class="facts">' + "".join(f"<dt>{_e(k)}</dt><dd>{_e(v)}</dd>" for k, v in facts)
           + "</dl>"]
    if batch["error"] is not None:
        out.append(f'<div class="verdict failed"><p class="status-line"><strong>NOT PROCESSED'
                   f"</strong>: {_e(batch['error'])}</p></div>")
    if batch["solutions"]:
        out.append(figures.figure(plot.residuals(data, b_index),
                                  f"{batch['name']}: final residuals against time, each method. "
                                  "Circles near horizon, triangles far; hollow: left out of the "
                                  "final sums; grey: K = 0."))
        out.append(figures.figure(plot.effective_height(data, b_index),
                                  f"{batch['name']}: effective height H_j against range, each "
                                  "method, with the solved h."))
    for s in batch["solutions"]:
        out.append(_solution_section(figures, data, b_index, batch, s))
    if batch.get("onboard") is not None:
        out.append(_onboard(batch))
    out.append("</section>")
    return "\n".join(out)


def _cards_block(cards):
    width = len(str(len(cards))) if cards else 1
    lines = [f'<span class="card-no">{c["number"]:>{width}}</span>  {_e(c["text"])}' for c in cards]
    return '<pre class="cards">' + "\n".join(lines) + "</pre>"


def _normalise_cards(deck_cards, data):
    if deck_cards is None:
        return list(data["deck"].get("cards", []))
    cards = []
    for n, c in enumerate(deck_cards, start=1):
        cards.append(dict(c) if isinstance(c, Mapping) else {"number": n, "text": str(c)})
    return cards


_CSS = """
:root { --fg: #1b1f24; --muted: #57606a; --line: #d0d7de; --band: #f6f8fa;
        --ok: #1a7f37; --ok-bg: #dafbe1; --warn: #9a6700; --warn-bg: #fff8c5;
        --bad: #cf222e; --bad-bg: #ffebe9; }
* { box-sizing: border-box; }
html { font-size: 15px; }
body { margin: 0 auto; max-width: 72rem; padding: 1.5rem 1.5rem 3rem; color: var(--fg);
       background: #fff; line-height: 1.45;
       font-family: system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; }
h1 { font-size: 1.6rem; margin: 0 0 .3rem; }
h2 { font-size: 1.3rem; margin: 2.2rem 0 .6rem; padding-top: .6rem; border-top: 2px solid var(--line); }
h3 { font-size: 1.1rem; margin: 1.8rem 0 .5rem; }
.subtitle { color: var(--muted); margin: 0 0 1rem; }
.card-ref { color: var(--muted); font-weight: normal; font-size: .9rem; }
nav ul { margin: .3rem 0; padding-left: 1.2rem; }
a { color: #0969da; }
.scroll { overflow-x: auto; margin: .6rem 0 1rem; }
table { border-collapse: collapse; font-size: .88rem; }
caption { caption-side: top; text-align: left; color: var(--muted); padding: .2rem 0 .4rem;
          font-size: .85rem; }
th, td { padding: .22rem .6rem; border-bottom: 1px solid var(--line); text-align: left;
         vertical-align: top; }
thead th { background: var(--band); border-bottom: 2px solid var(--line); white-space: nowrap; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap;
         font-family: ui-monospace, "DejaVu Sans Mono", monospace; font-size: .84rem; }
td.nowrap { white-space: nowrap; }
td.note { color: var(--muted); font-size: .8rem; min-width: 16rem; }
tr.left-out td { color: var(--muted); font-style: italic; }
tr.apriori td { background: var(--band); }
table.deck-summary th { background: var(--band); width: 11rem; white-space: nowrap; }
table.deck-summary td { word-break: break-word; }
.status { font-weight: 600; white-space: nowrap; }
.status.converged { color: var(--ok); } .status.suspect { color: var(--warn); }
.status.failed { color: var(--bad); }
.verdict { border-left: 5px solid; padding: .5rem .9rem; margin: .6rem 0 1rem; border-radius: 3px; }
.verdict p { margin: .2rem 0; } .verdict ul { margin: .3rem 0; padding-left: 1.3rem; }
.verdict.converged { border-color: var(--ok); background: var(--ok-bg); }
.verdict.suspect { border-color: var(--warn); background: var(--warn-bg); }
.verdict.failed { border-color: var(--bad); background: var(--bad-bg); }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: .15rem 1rem; margin: .5rem 0 1rem; }
dl.facts dt { color: var(--muted); } dl.facts dd { margin: 0; }
figure { margin: 1rem 0 1.4rem; }
figure svg { display: block; max-width: 100%; height: auto; }
figcaption { color: var(--muted); font-size: .85rem; margin-top: .3rem; }
pre.cards { background: var(--band); border: 1px solid var(--line); padding: .7rem .9rem;
            overflow-x: auto; font-size: .8rem; line-height: 1.35;
            font-family: ui-monospace, "DejaVu Sans Mono", monospace; }
.card-no { color: var(--muted); user-select: none; }
.note { color: var(--muted); }
footer { margin-top: 2.5rem; color: var(--muted); font-size: .8rem; border-top: 1px solid var(--line);
         padding-top: .6rem; }
@page { margin: 14mm; }
@media print {
  html { font-size: 10pt; }
  body { max-width: none; padding: 0; }
  nav { display: none; }
  a { color: inherit; text-decoration: none; }
  .scroll { overflow: visible; }
  table { font-size: 8pt; }
  td.num { font-size: 7.5pt; }
  tr, figure, .verdict, dl.facts, caption { break-inside: avoid; page-break-inside: avoid; }
  h2, h3 { break-after: avoid; page-break-after: avoid; }
  section.batch { break-before: page; page-break-before: always; }
  figure svg { max-width: 100%; max-height: 24cm; height: auto; }
  pre.cards { overflow: visible; white-space: pre-wrap; font-size: 7.5pt; }
}
"""


def render(result, deck_cards=None):
    """The HTML report of a ``process`` result: one self-contained page.

    Parameters
    ----------
    result : Mapping or object with ``to_dict()``
        A ``process`` result (docs/json-schema.md): the CLI's ``--json`` output, or
        ``starhorizon.process(...)``.
    deck_cards : sequence, optional
        The deck's cards to print, each a ``{"number", "text"}`` mapping or a line of text
        (numbered from 1). Default: ``result["deck"]["cards"]``.

    Returns
    -------
    str
        An HTML5 document: inline CSS, the plots as inline SVG, no script and no reference to
        any other file or URL (only ``#`` links within the page). Every text that comes from
        the deck or the result is escaped (``html.escape``).
    """
    data = plot._as_dict(result)
    cards = _normalise_cards(deck_cards, data)
    deck = data["deck"]
    figures = _Figures()
    status_cls, status_text = _overall(data)
    title = deck.get("title") or deck.get("source") or "starhorizon report"
    nav = ["<nav><strong>Contents</strong><ul>",
           '<li><a href="#summary">Summary of solutions</a></li>']
    for i, b in enumerate(data["batches"]):
        nav.append(f'<li><a href="#batch-{i}">Batch {_e(b["name"])}</a>: '
                   + ", ".join(f'<a href="#batch-{i}-method-{s["method"]}">method {s["method"]}</a>'
                               f' <span class="status {_status_class(s)}">{_e(s["status"])}</span>'
                               for s in b["solutions"]) + "</li>")
    nav.append('<li><a href="#cards">The deck\'s cards</a></li></ul></nav>')
    notes = deck.get("notes") or []
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{_e(title)}: starhorizon report</title>",
        f"<style>{_CSS}</style>",
        "</head>",
        "<body>",
        "<header>",
        f"<h1>{_e(title)}</h1>",
        f'<p class="subtitle">Star-horizon observation processing: {_e(deck.get("source", ""))}, '
        f'{_e(deck.get("date_zero", ""))}</p>',
        f'<div class="verdict {status_cls}" id="verdict"><p class="status-line">{_e(status_text)}</p></div>',
        "</header>",
        "\n".join(nav),
        '<section id="deck"><h2>The deck</h2>',
        _deck_summary(data),
    ]
    if notes:
        parts.append("<ul class=\"note\">" + "".join(f"<li>card {_e(n['card'])}: {_e(n['text'])}</li>"
                                                  for n in notes) + "</ul>")
    parts += ["</section>",
              '<section id="summary"><h2>Summary of solutions</h2>',
              _summary_of_solutions(data), "</section>"]
    for i, b in enumerate(data["batches"]):
        parts.append(_batch_section(figures, data, i, b))
    parts += [
        f'<section id="cards"><h2>The deck\'s cards <span class="card-ref">({len(cards)} cards, '
        "numbered as read)</span></h2>",
        _cards_block(cards),
        "</section>",
        f"<footer>Written by starhorizon {_e(data.get('version', ''))}. Every number is the "
        "JSON output's (docs/json-schema.md); the line-printer report (docs/model.md §8) has "
        "the same numbers and its legend.</footer>",
        "</body>",
        "</html>",
        "",
    ]
    return "\n".join(parts)


# --- writing --------------------------------------------------------------------------------

def _outputs(path, inputs, writer):
    """The library's outputs of one page: ``path`` (``-``: standard output) as ``--html``, never
    over one of ``inputs`` or the bundled data."""
    outputs = _core.Outputs()
    for source in inputs:
        outputs.input("the file", os.fspath(source))
    outputs.bundled()
    outputs.output("--html", os.fspath(path), writer)
    return outputs


def check_not_input(path, inputs):
    """Refuse an output that is one of the inputs.

    Parameters
    ----------
    path : str or os.PathLike
        The output file (``-``: standard output, whatever it is: a shell's ``>> deck`` too).
    inputs : iterable of str or os.PathLike
        The command's input files; the bundled data (the package's star catalog, SPK file and
        its provenance) always are.

    Raises
    ------
    OutputIsInputError
        ``path`` is one of ``inputs``: the same file (device and inode, so a symbolic link or
        another spelling of the path is caught) when both exist, else the same absolute path.
    """
    _outputs(path, inputs, lambda: "").check()


def write_html(path, text, inputs=()):
    """Write the page whole or not at all, never over one of the inputs.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write, or ``-`` for standard output. An existing regular file is replaced
        (through a symbolic link, the file it points to); a device or a pipe (``/dev/null``) is
        written as it is.
    text : str or callable
        The page, or a function of no argument that returns it (called after the check, before
        anything is written: when it raises, nothing is).
    inputs : iterable of str or os.PathLike
        Files the page must not overwrite (the deck, ...), besides the bundled data.

    Raises
    ------
    OutputIsInputError
        ``path`` is one of ``inputs`` or of the bundled data (checked before ``text`` is
        rendered).
    StarhorizonError
        ``io``: the file could not be written (``cannot write --html 'x.html': No space left on
        device``); a temporary file it left is removed, and an existing file at ``path`` is as
        it was.

    Notes
    -----
    The C++ library's writer, the CLI's: the page goes to a temporary file in the destination's
    folder, flushed to the disk (fsync) and renamed over the destination (atomic on one file
    system), with the folder locked; a termination signal that has its default action (SIGTERM)
    removes the temporary file. The new file gets the mode a new file would (0666 less the
    umask), or keeps the old file's.
    """
    render_page = text if callable(text) else (lambda: text)
    if path == "-":
        import sys

        sys.stdout.flush()  # the page goes to the descriptor itself, after what Python wrote
    _outputs(path, inputs, render_page).write_all()
