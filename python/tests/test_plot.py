"""starhorizon.plot: the plotted data are the JSON's numbers (docs/json-schema.md)."""

import copy
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse, Rectangle

from starhorizon import plot

# Tolerances: the plotted values are the JSON's doubles, passed through matplotlib as float64.
EXACT = dict(rtol=0, atol=0)
FLOAT = dict(rtol=1e-12, atol=1e-15)


class Wrapped:
    """An object with to_dict(), as the package's result objects."""

    def __init__(self, data):
        self._data = data

    def to_dict(self):
        return self._data


def marks(ax):
    """The points drawn as marks (lines without a line) of an axes, as {label: Line2D}."""
    return {ln.get_label(): ln for ln in ax.get_lines()
            if ln.get_linestyle() == "None" and ln.get_marker() not in (None, "None", "")}


def points(ax):
    """All mark points of an axes, sorted: an (n, 2) array."""
    xy = [np.column_stack([ln.get_xdata(), ln.get_ydata()]) for ln in marks(ax).values()]
    xy = np.vstack(xy) if xy else np.zeros((0, 2))
    return xy[np.lexsort((xy[:, 1], xy[:, 0]))]


def sorted_xy(x, y):
    xy = np.column_stack([np.asarray(x, float), np.asarray(y, float)])
    return xy[np.lexsort((xy[:, 1], xy[:, 0]))]


def get_hours(time):
    """GET hours of a card time 'GET hhh:mm:ss.sss' (the test's own reading)."""
    h, m, s = time.split()[1].split(":")
    return int(h) + int(m) / 60 + float(s) / 3600


def data_axes(fig):
    return [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]


# --- input forms ---------------------------------------------------------------------------

def test_a_dict_and_an_object_with_to_dict_give_the_same_plot(process_json):
    result = process_json("apollo8-translunar")
    a = plot.residuals(result)
    b = plot.residuals(Wrapped(result))
    assert isinstance(a, Figure) and isinstance(b, Figure)
    for ax_a, ax_b in zip(a.axes, b.axes):
        np.testing.assert_array_equal(points(ax_a), points(ax_b))


def test_anything_else_is_refused():
    with pytest.raises(TypeError, match="to_dict"):
        plot.residuals([1, 2, 3])


def test_a_batch_is_chosen_by_index_or_name(process_json):
    result = process_json("apollo8-navigation")
    by_name = plot.residuals(result, batch="TLCNAV2")
    by_index = plot.residuals(result, batch=1)
    np.testing.assert_array_equal(points(by_name.axes[0]), points(by_index.axes[0]))
    with pytest.raises(ValueError, match="no batch named 'NOPE'.*TLCNAV1, TLCNAV2"):
        plot.residuals(result, batch="NOPE")
    with pytest.raises(IndexError, match="batch 2 does not exist: the deck has 2 batches"):
        plot.residuals(result, batch=2)


def test_a_batch_not_processed_has_nothing_to_plot(process_json, unprocessed_deck):
    result = process_json(unprocessed_deck)
    for function in (plot.residuals, plot.effective_height):
        with pytest.raises(ValueError, match="batch TLC1 has no solution to plot.*ephemeris"):
            function(result)


def test_the_module_does_not_use_pyplot():
    # pyplot's global state (and its choice of a backend) stays untouched by importing plot.
    code = "import sys, starhorizon.plot; print('matplotlib.pyplot' in sys.modules)"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True)
    assert run.stdout.strip() == "False"


# --- residuals -----------------------------------------------------------------------------

def test_residuals_plot_the_json_residuals_against_get(process_json):
    result = process_json("apollo8-translunar")
    batch = result["batches"][0]
    fig = plot.residuals(result)
    axes = data_axes(fig)
    assert len(axes) == len(batch["solutions"]) == 2
    for ax, s in zip(axes, batch["solutions"]):
        obs = s["observations"]
        expected = sorted_xy([get_hours(o["time"]) for o in obs], [o["residual_mrad"] for o in obs])
        np.testing.assert_allclose(points(ax), expected, **FLOAT)
        assert ax.get_xlabel() == "GET (h)"
        assert "(mrad)" in ax.get_ylabel()
        assert f"method {s['method']}" in ax.get_title()
        # near circles, far triangles; every mark used: all filled
        groups = marks(ax)
        assert set(groups) == {"near", "far"}
        assert groups["near"].get_marker() == "o" and groups["far"].get_marker() == "^"
        n_near = sum(o["horizon"] == "N" for o in obs)
        assert len(groups["near"].get_xdata()) == n_near
        assert all(ln.get_markerfacecolor() != "none" for ln in groups.values())


def test_residuals_without_get_count_hours_from_the_first_mark(process_json):
    result = copy.deepcopy(process_json("apollo8-translunar"))
    for s in result["batches"][0]["solutions"]:
        for o in s["observations"]:
            o["time"] = "GMT" + o["time"][3:]
    obs = result["batches"][0]["solutions"][0]["observations"]
    tt = np.array([o["tt_s"] for o in obs])
    fig = plot.residuals(result)
    ax = data_axes(fig)[0]
    assert ax.get_xlabel() == "time from the first mark (h)"
    expected = sorted_xy((tt - tt.min()) / 3600, [o["residual_mrad"] for o in obs])
    np.testing.assert_allclose(points(ax), expected, **FLOAT)


def test_edited_marks_are_hollow_and_k_zero_marks_grey(process_json, edited_deck):
    result = process_json(edited_deck)
    batch = result["batches"][0]
    fig = plot.residuals(result)
    for ax, s in zip(data_axes(fig), batch["solutions"]):
        obs = s["observations"]
        left_out = [o for o in obs if o["edit"] is not None or not o["used"]]
        # the deck's blunder (edited by EDIT 4) and its K = 0 mark
        assert {o["card"] for o in left_out} == {28, 36}
        assert any(o["edit"] for o in left_out) and any(o["weight_k"] == 0 for o in left_out)
        hollow = [ln for ln in marks(ax).values() if ln.get_markerfacecolor() == "none"]
        hollow_xy = sorted_xy(np.concatenate([ln.get_xdata() for ln in hollow]),
                              np.concatenate([ln.get_ydata() for ln in hollow]))
        expected = sorted_xy([get_hours(o["time"]) for o in left_out],
                             [o["residual_mrad"] for o in left_out])
        np.testing.assert_allclose(hollow_xy, expected, **FLOAT)
        grey = [ln for ln in marks(ax).values() if ln.get_color() == "0.6"]
        assert [len(ln.get_xdata()) for ln in grey] == [1]
        k0 = next(o for o in obs if o["weight_k"] == 0)
        assert grey[0].get_ydata()[0] == k0["residual_mrad"]
        assert grey[0].get_markerfacecolor() == "none"
        # every mark is drawn once
        assert len(points(ax)) == len(obs)


# --- effective height ----------------------------------------------------------------------

def test_effective_height_against_range_with_the_solved_h(process_json):
    result = process_json("apollo10-lunar-approach")
    batch = result["batches"][0]
    fig = plot.effective_height(result)
    axes = data_axes(fig)
    assert len(axes) == len(batch["solutions"]) == 1
    s = batch["solutions"][0]
    ax = axes[0]
    obs = s["observations"]
    expected = sorted_xy([o["range_km"] for o in obs], [o["effective_height_km"] for o in obs])
    np.testing.assert_allclose(points(ax), expected, **EXACT)
    h = s["iterations"][-1]["h_km"]
    reference = [ln for ln in ax.get_lines() if ln.get_label().startswith("h = ")]
    assert len(reference) == 1
    assert set(reference[0].get_ydata()) == {h}
    assert ax.get_xlabel().endswith("(km)") and ax.get_ylabel().endswith("(km)")


# --- covariance ellipses -------------------------------------------------------------------

def ellipses(ax):
    return {p.get_label(): p for p in ax.patches if isinstance(p, Ellipse)}


def on_ellipse(patch, covariance, k=1.0):
    """k-sigma Mahalanobis distances of the ellipse's outline points from its centre (the
    end points of its Bezier segments, which lie on the curve: the control points do not)."""
    ends = [bezier.control_points[-1] for bezier, _ in patch.get_path().iter_bezier()]
    assert len(ends) >= 8
    outline = patch.get_patch_transform().transform(np.array(ends))
    d = outline - np.asarray(patch.center)
    return np.sqrt(np.einsum("ij,jk,ik->i", d, np.linalg.inv(covariance), d)) / k


def check_ellipse(patch, centre, covariance, k=1.0):
    c = np.asarray(covariance, float)
    eig = np.linalg.eigvalsh(c)
    assert patch.width / 2 == pytest.approx(k * math.sqrt(eig[1]), rel=1e-12)
    assert patch.height / 2 == pytest.approx(k * math.sqrt(eig[0]), rel=1e-12)
    assert tuple(patch.center) == pytest.approx(tuple(centre), rel=1e-15, abs=0)
    np.testing.assert_allclose(on_ellipse(patch, c, k), 1.0, rtol=1e-9)


def test_covariance_ellipses_of_the_a_priori_and_each_iteration(process_json):
    result = process_json("apollo8-translunar")
    s = result["batches"][0]["solutions"][1]
    fig = plot.covariance_ellipses(result, 0, method=2)
    full, zoom = data_axes(fig)
    drawn = ellipses(full)
    iterations = [it for it in s["iterations"] if it["iteration"] > 0]
    assert set(drawn) == {"a priori"} | {f"iteration {it['iteration']}" for it in iterations}
    a = s["apriori"]
    check_ellipse(drawn["a priori"], (a["h_km"], a["bias_mrad"]), a["covariance"])
    for it in iterations:
        check_ellipse(drawn[f"iteration {it['iteration']}"], (it["h_km"], it["bias_mrad"]),
                      it["covariance"])
    assert set(ellipses(zoom)) == set(drawn) - {"a priori"}
    assert full.get_xlabel() == "h (km)" and full.get_ylabel() == "bT (mrad)"


def test_a_correlated_covariance_gives_a_tilted_ellipse(process_json):
    result = copy.deepcopy(process_json("apollo8-translunar"))
    s = result["batches"][0]["solutions"][0]
    s["apriori"]["covariance"] = [[4.0, 0.18], [0.18, 0.01]]  # rho 0.9 (km, mrad)
    fig = plot.covariance_ellipses(result, 0, method=1)
    patch = ellipses(data_axes(fig)[0])["a priori"]
    check_ellipse(patch, (s["apriori"]["h_km"], s["apriori"]["bias_mrad"]),
                  s["apriori"]["covariance"])
    assert 0 < patch.angle < 90  # positive correlation: the major axis rises


def test_a_stopped_estimate_draws_the_a_priori_only(process_json, unsolved_deck):
    result = process_json(unsolved_deck)
    fig = plot.covariance_ellipses(result, 0, method=1)
    assert len(data_axes(fig)) == 1
    assert set(ellipses(fig.axes[0])) == {"a priori"}
    assert "no solution" in fig.get_suptitle()


def test_covariance_ellipses_of_a_missing_method_is_an_error(process_json):
    with pytest.raises(ValueError, match="batch LUNAR1 has no method 2 solution"):
        plot.covariance_ellipses(process_json("apollo10-lunar-approach"), 0, method=2)


# --- SFOV and NROT -------------------------------------------------------------------------

def test_sfov_and_nrot_of_method_2(process_json):
    result = process_json("apollo8-translunar")
    s = result["batches"][0]["solutions"][1]
    assert s["method"] == 2
    fig = plot.sfov_nrot(result)
    sfov_ax, nrot_ax = data_axes(fig)
    obs = s["observations"]
    hours = [get_hours(o["time"]) for o in obs]
    np.testing.assert_allclose(points(sfov_ax), sorted_xy(hours, [o["sfov_deg"] for o in obs]),
                               **FLOAT)
    np.testing.assert_allclose(points(nrot_ax), sorted_xy(hours, [o["nrot_deg"] for o in obs]),
                               **FLOAT)
    assert sfov_ax.get_ylabel() == "SFOV (deg)" and nrot_ax.get_ylabel() == "NROT (deg)"
    flags = [ln for ln in nrot_ax.get_lines() if ln.get_linestyle() == ":"]
    assert sorted(ln.get_ydata()[0] for ln in flags) == [-0.3, 0.3]


def test_sfov_and_nrot_without_method_2_is_a_clear_error(process_json):
    with pytest.raises(ValueError, match="no method 2 solution.*SFOV and NROT are plotted for "
                                         "method 2 only"):
        plot.sfov_nrot(process_json("apollo10-lunar-approach"))


# --- Monte Carlo ---------------------------------------------------------------------------

def check_mc_ellipses(ax, formal):
    drawn = {k: p for k, p in ellipses(ax).items() if "sigma (formal)" in k}
    assert len(drawn) == 3
    for k in (1, 2, 3):
        (patch,) = [p for label, p in drawn.items() if label.startswith(f"{k} sigma")]
        check_ellipse(patch, (0.0, 0.0), formal, k)
        assert f"expected {100 * (1 - math.exp(-k * k / 2)):.1f} %" in patch.get_label()


@pytest.mark.parametrize("scenario", ["apollo8-translunar", "apollo8-navigation"])
def test_monte_carlo_errors_scatter_the_runs(monte_carlo_result, scenario):
    mc = monte_carlo_result(scenario, 40)
    data = mc.to_dict()
    for index, s in enumerate(data["solutions"]):
        errors = np.asarray(mc.run_errors[index])
        params = s["parameters"]
        assert errors.shape == (s["runs"], len(params))
        fig = plot.monte_carlo_errors(mc, index)
        ax = data_axes(fig)[0]
        runs = marks(ax)["runs"]
        np.testing.assert_array_equal(runs.get_xdata(), errors[:, params.index("h")])
        np.testing.assert_array_equal(runs.get_ydata(), errors[:, params.index("bias")])
        check_mc_ellipses(ax, s["formal_covariance"])
        # the share of runs inside the 1-sigma ellipse, counted in (h, bT)
        e = errors[:, [params.index("h"), params.index("bias")]]
        nees = np.einsum("ij,jk,ik->i", e, np.linalg.inv(s["formal_covariance"]), e)
        one = next(p for label, p in ellipses(ax).items() if label.startswith("1 sigma"))
        assert f"{100 * np.mean(nees <= 1):.1f} % of runs inside" in one.get_label()


def test_monte_carlo_json_alone_draws_the_ellipses_and_the_mean(monte_carlo_json):
    data = monte_carlo_json("apollo8-translunar", 20)
    s = data["solutions"][0]
    fig = plot.monte_carlo_errors(data, 0)
    ax = data_axes(fig)[0]
    assert "runs" not in marks(ax)
    check_mc_ellipses(ax, s["formal_covariance"])
    mean = [ln for label, ln in marks(ax).items() if label.startswith("mean error")]
    assert len(mean) == 1
    assert (mean[0].get_xdata()[0], mean[0].get_ydata()[0]) == (s["mean_error_h_km"],
                                                                s["mean_error_bias_mrad"])
    assert ax.get_xlabel().endswith("(km)") and ax.get_ylabel().endswith("(mrad)")
    with pytest.raises(ValueError, match=r"run_errors has shape \(5, 3\)"):
        plot.monte_carlo_errors(data, 0, run_errors=np.zeros((5, 3)))


def test_monte_carlo_without_run_errors_draws_the_ellipses():
    import starhorizon

    mc = starhorizon.monte_carlo(os.path.join(starhorizon.data_dir(), "scenarios", "apollo8-translunar.json"), runs=5,
                                 threads=1, keep_run_errors=False)
    assert mc.run_errors == []
    ax = data_axes(plot.monte_carlo_errors(mc, 0))[0]
    assert "runs" not in marks(ax)
    check_mc_ellipses(ax, mc.to_dict()["solutions"][0]["formal_covariance"])


# --- plan ----------------------------------------------------------------------------------

def test_information_shares_are_the_plan_fractions(plan_json):
    plan = plan_json("apollo8-translunar")
    s = plan["solutions"][0]
    fig = plot.information_shares(plan, 0)
    ax = data_axes(fig)[0]
    tt = np.array([m["tt_s"] for m in s["marks"]])
    hours = (tt - tt.min()) / 3600
    bars = [p for p in ax.patches if isinstance(p, Rectangle)]
    assert len(bars) == len(s["marks"])
    drawn = sorted_xy([b.get_x() + b.get_width() / 2 for b in bars],
                      [b.get_height() for b in bars])
    expected = sorted_xy(hours, [m["information_fraction"] for m in s["marks"]])
    np.testing.assert_allclose(drawn, expected, rtol=1e-12, atol=1e-12)
    # near and far: two bar groups, told apart by colour and hatch
    containers = {c.get_label(): c for c in ax.containers}
    assert set(containers) == {"near", "far"}
    assert len(containers["near"]) == sum(m["horizon"] == "N" for m in s["marks"])
    assert containers["far"][0].get_hatch() and not containers["near"][0].get_hatch()
    assert ax.get_xlabel() == "time from the first mark (h)"


# --- vector sigmas -------------------------------------------------------------------------

def test_vector_sigmas_before_and_after(process_json):
    result = process_json("apollo8-navigation")
    v = result["batches"][0]["solutions"][0]["vector"]
    fig = plot.vector_sigmas(result, 0, method=1)
    pos_ax, vel_ax = data_axes(fig)
    before = np.sqrt(np.diag(np.asarray(v["apriori"]["covariance"])))
    after = np.sqrt(np.diag(np.asarray(v["covariance"])))
    for ax, part, scale in ((pos_ax, slice(0, 3), 1.0), (vel_ax, slice(3, 6), 1000.0)):
        containers = {c.get_label(): c for c in ax.containers if hasattr(c, "patches")}
        np.testing.assert_allclose([b.get_height() for b in containers["a priori"]],
                                   before[part] * scale, **FLOAT)
        np.testing.assert_allclose([b.get_height() for b in containers["solution"]],
                                   after[part] * scale, **FLOAT)
    assert pos_ax.get_ylabel() == "position sigma (km)"
    assert vel_ax.get_ylabel() == "velocity sigma (m/s)"


def test_vector_sigmas_without_a_vector_solution_is_a_clear_error(process_json):
    with pytest.raises(ValueError, match="did not solve for the CSM vector.*SOLVE ... VECTOR"):
        plot.vector_sigmas(process_json("apollo8-translunar"), 0, method=1)
