"""Plots of starhorizon's results, each a matplotlib ``Figure``.

Every function takes the result of a command either as the plain dict of its ``--json`` output
(``json.load``-ed; the keys are those of docs/json-schema.md) or as an object with a
``to_dict()`` method returning that dict (``starhorizon.process(...)``,
``starhorizon.plan(...)``, ``starhorizon.monte_carlo(...)``).

The figures are built with the object API (``matplotlib.figure.Figure``): no pyplot state, no
backend chosen. Save one with ``fig.savefig(...)``; show one in a notebook by leaving it as the
cell's value.

Units: lengths in km (the vector's velocity sigmas in m/s), angles in mrad (the trunnion
residuals and bias) or deg (SFOV, NROT), times in hours.
"""

from collections.abc import Mapping
import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse

__all__ = [
    "residuals",
    "effective_height",
    "covariance_ellipses",
    "sfov_nrot",
    "monte_carlo_errors",
    "information_shares",
    "vector_sigmas",
]


def __dir__():  # the API, not the modules it imports
    return sorted(__all__)

# Near and far horizons: colour and marker, the same in every plot.
_HORIZON_STYLE = {
    "N": {"color": "tab:blue", "marker": "o", "name": "near"},
    "F": {"color": "tab:orange", "marker": "^", "name": "far"},
}
_GREY = "0.6"  # marks with K = 0: carried on the deck, never used
_METHOD_NAME = {1: "trunnion only", 2: "sextant line of sight"}
_NROT_FLAG_DEG = 0.3  # docs/model.md §8: |NROT| above this flags a mark (method 2 is better)


def _as_dict(result):
    """The plain dict of a result: ``result`` itself if it is a mapping, else ``result.to_dict()``.

    Parameters
    ----------
    result : Mapping or object with ``to_dict()``
        A command's JSON output (docs/json-schema.md), or starhorizon's result object.

    Returns
    -------
    Mapping
        The dict with the keys of docs/json-schema.md.

    Raises
    ------
    TypeError
        ``result`` is neither a mapping nor has a ``to_dict()`` method.
    """
    if isinstance(result, Mapping):
        return result
    to_dict = getattr(result, "to_dict", None)
    if callable(to_dict):
        return to_dict()
    raise TypeError(
        f"expected a starhorizon result (a dict of its JSON output, or an object with "
        f"to_dict()), got {type(result).__name__}"
    )


def _batch_of(result, batch=0):
    """One batch of a ``process`` result, by index (deck order) or by BATCH name.

    Parameters
    ----------
    result : Mapping or object with ``to_dict()``
        A ``process`` result.
    batch : int or str
        The batch's index in ``result["batches"]``, or its name (the BATCH card's).

    Returns
    -------
    Mapping
        ``result["batches"][batch]`` (docs/json-schema.md, ``batches[]``).
    """
    batches = _as_dict(result)["batches"]
    if isinstance(batch, str):
        for b in batches:
            if b["name"] == batch:
                return b
        names = ", ".join(b["name"] for b in batches)
        raise ValueError(f"no batch named {batch!r} (the deck's batches: {names})")
    if not -len(batches) <= batch < len(batches):
        raise IndexError(f"batch {batch} does not exist: the deck has {len(batches)} batches")
    return batches[batch]


def _solution_of(batch, method):
    """The solution of ``batch`` (a ``batches[]`` dict) by one method (1 or 2)."""
    for s in batch["solutions"]:
        if s["method"] == method:
            return s
    present = ", ".join(str(s["method"]) for s in batch["solutions"]) or "none"
    raise ValueError(
        f"batch {batch['name']} has no method {method} solution (methods solved: {present})"
    )


def _mark_hours(times, tt_s):
    """Hours of marks for a time axis: GET when every card time is GET, else from the first mark.

    Parameters
    ----------
    times : sequence of str or None
        The card times as the JSON gives them (``"GET 004:16:00.000"``, ``"GMT 012:51:00.000"``);
        None when the source has none (a plan's marks).
    tt_s : sequence of float
        The marks' TT seconds since J2000.0.

    Returns
    -------
    hours : numpy.ndarray
        One value a mark (h).
    label : str
        The axis label, with its unit.
    """
    if times and all(isinstance(t, str) and t.startswith("GET ") for t in times):
        return np.array([_clock_hours(t[4:]) for t in times]), "GET (h)"
    tt = np.asarray(tt_s, dtype=float)
    return (tt - tt.min()) / 3600.0, "time from the first mark (h)"


def _clock_hours(clock):
    """Hours of a card clock reading ``[-]hhh:mm:ss.sss``."""
    sign = -1.0 if clock.startswith("-") else 1.0
    h, m, s = clock.lstrip("-").split(":")
    return sign * (int(h) + int(m) / 60.0 + float(s) / 3600.0)


def _left_out(obs):
    """The mark is not in the final sums: edited out, K = 0 or rejected by the model."""
    return obs["edit"] is not None or not obs["used"]


def _mark_groups(observations):
    """The marks split by how they are drawn: {(horizon, state): [indices]}.

    state is ``"used"`` (filled), ``"left out"`` (edited or otherwise not used: hollow) or
    ``"K = 0"`` (hollow and grey).
    """
    groups = {}
    for i, o in enumerate(observations):
        if o["weight_k"] == 0:
            state = "K = 0"
        elif _left_out(o):
            state = "left out"
        else:
            state = "used"
        groups.setdefault((o["horizon"], state), []).append(i)
    order = [(hz, st) for st in ("used", "left out", "K = 0") for hz in ("N", "F")]
    return {key: groups[key] for key in order if key in groups}


def _plot_marks(ax, x, y, observations):
    """Draw marks as points: near/far by colour and marker, left out hollow, K = 0 grey.

    Each (horizon, state) group is one Line2D whose label names it; marks without a value
    (None: a mark the model could not evaluate) are not drawn.
    """
    for (horizon, state), idx in _mark_groups(observations).items():
        style = _HORIZON_STYLE[horizon]
        keep = [i for i in idx if x[i] is not None and y[i] is not None]
        if not keep:
            continue
        color = _GREY if state == "K = 0" else style["color"]
        label = style["name"] if state == "used" else f"{style['name']}, {state}"
        ax.plot(
            [x[i] for i in keep],
            [y[i] for i in keep],
            linestyle="none",
            marker=style["marker"],
            markersize=6,
            color=color,
            markeredgecolor=color,
            markerfacecolor=color if state == "used" else "none",
            label=label,
        )


def _solution_title(batch, solution):
    method = solution["method"]
    title = f"{batch['name']}, method {method} ({_METHOD_NAME.get(method, '?')}): {solution['status']}"
    if solution["failure"] is not None:
        title += " (no solution)"
    return title


def _figure(n_rows, n_cols=1, width=7.5, row_height=3.2):
    fig = Figure(figsize=(width, row_height * n_rows), layout="constrained")
    axes = fig.subplots(n_rows, n_cols, squeeze=False)
    return fig, axes


def residuals(result, batch=0):
    """The final residuals against time, one axes a method.

    Parameters
    ----------
    result : Mapping or object with ``to_dict()``
        A ``process`` result (docs/json-schema.md).
    batch : int or str
        The batch: index in deck order, or BATCH name.

    Returns
    -------
    matplotlib.figure.Figure
        One axes a solution (method 1 first). y: ``residual_mrad`` (Tr - m at the final
        iterate, mrad); x: GET (h) when the cards give GET, else hours from the first mark.
        Near marks are circles, far marks triangles; marks left out of the final sums
        (``edit`` not null, or ``used`` false) are hollow, marks with K = 0 grey and hollow.
        Dotted lines at +-SC (the batch's ``trunnion_sigma_mrad``).

    Notes
    -----
    For a solution that stopped (``failure`` not null) the residuals are those of the last
    iterate before it stopped: not a solution (the title says so).
    """
    b = _batch_of(result, batch)
    solutions = b["solutions"]
    if not solutions:
        raise ValueError(f"batch {b['name']} has no solution to plot ({b['error']})")
    fig, axes = _figure(len(solutions))
    sc = b["trunnion_sigma_mrad"]
    for ax, s in zip(axes[:, 0], solutions):
        obs = s["observations"]
        x, xlabel = _mark_hours([o["time"] for o in obs], [o["tt_s"] for o in obs])
        y = [o["residual_mrad"] for o in obs]
        ax.axhline(0.0, color="0.3", linewidth=0.8)
        for level in (sc, -sc):
            ax.axhline(level, color="0.5", linewidth=0.8, linestyle=":")
        _plot_marks(ax, list(x), y, obs)
        ax.set_title(_solution_title(b, s), fontsize="medium")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("residual Tr - m (mrad)")
        ax.legend(fontsize="small", loc="best", title=f"dotted: +-SC = {sc:g} mrad",
                  title_fontsize="small")
    return fig


def effective_height(result, batch=0):
    """Each mark's effective height H_j against the CSM's range, one axes a method.

    Parameters
    ----------
    result : Mapping or object with ``to_dict()``
        A ``process`` result (docs/json-schema.md).
    batch : int or str
        The batch: index in deck order, or BATCH name.

    Returns
    -------
    matplotlib.figure.Figure
        One axes a solution. y: ``effective_height_km`` (H_j = h + dm_j / (dm_j/dh), km);
        x: ``range_km`` (the CSM's distance from the horizon body's centre, km). Marks drawn
        as in :func:`residuals`. The solved h is a horizontal line (its label ``"h = ..."``)
        with its 1-sigma band.

    Notes
    -----
    A trunnion bias the solution does not absorb (a held or wrong bT) shows as a trend of
    H_j in range, of opposite signs for near and far horizons: 0.05 mrad moves H_j by 1 km
    at 20,000 km (docs/model.md §8). The scatter of H_j grows with range, as dm/dh falls.
    """
    b = _batch_of(result, batch)
    solutions = b["solutions"]
    if not solutions:
        raise ValueError(f"batch {b['name']} has no solution to plot ({b['error']})")
    fig, axes = _figure(len(solutions))
    for ax, s in zip(axes[:, 0], solutions):
        obs = s["observations"]
        x = [o["range_km"] for o in obs]
        y = [o["effective_height_km"] for o in obs]
        last = s["iterations"][-1]
        solved = s["failure"] is None
        h_label = (f"h = {last['h_km']:.4f} km" if solved
                   else f"h = {last['h_km']:.4f} km at iteration {last['iteration']} (not a solution)")
        ax.axhline(last["h_km"], color="0.2", linewidth=1.0, label=h_label)
        if solved and last["sigma_h_km"]:
            ax.axhspan(last["h_km"] - last["sigma_h_km"], last["h_km"] + last["sigma_h_km"],
                       color="0.85", zorder=0, label="h +- 1 sigma")
        _plot_marks(ax, x, y, obs)
        ax.set_title(_solution_title(b, s), fontsize="medium")
        ax.set_xlabel("range from the body's centre (km)")
        ax.set_ylabel("effective height H_j (km)")
        ax.legend(fontsize="small", loc="best")
    return fig


def _ellipse_axes(covariance, k=1.0):
    """The semi-axes and orientation of the k-sigma ellipse of a 2 x 2 covariance.

    Parameters
    ----------
    covariance : array_like, shape (2, 2)
        Symmetric positive semi-definite (units u^2, uv, v^2).
    k : float
        How many sigmas.

    Returns
    -------
    major, minor : float
        Semi-axes, k sqrt of the eigenvalues (in the mixed units of the plot's data axes).
    angle_deg : float
        The major axis' angle from the x axis, in data coordinates, in (-90, 90] (deg).
    """
    c = np.asarray(covariance, dtype=float)
    values, vectors = np.linalg.eigh(0.5 * (c + c.T))
    values = np.clip(values, 0.0, None)  # a held parameter: zero, not -1e-30
    major_vec = vectors[:, 1]
    angle = math.degrees(math.atan2(major_vec[1], major_vec[0]))
    if angle <= -90.0:  # the eigenvector's sign is arbitrary: the axis' angle in (-90, 90]
        angle += 180.0
    elif angle > 90.0:
        angle -= 180.0
    return k * math.sqrt(values[1]), k * math.sqrt(values[0]), angle


def _add_ellipse(ax, centre, covariance, k=1.0, **style):
    major, minor, angle = _ellipse_axes(covariance, k)
    patch = Ellipse(centre, 2.0 * major, 2.0 * minor, angle=angle, fill=False, **style)
    ax.add_patch(patch)
    return patch


def covariance_ellipses(result, batch=0, method=1):
    """The 1-sigma (h, bT) covariance ellipses of the a priori and of each iteration.

    Parameters
    ----------
    result : Mapping or object with ``to_dict()``
        A ``process`` result (docs/json-schema.md).
    batch : int or str
        The batch: index in deck order, or BATCH name.
    method : int
        1 or 2.

    Returns
    -------
    matplotlib.figure.Figure
        Left: the a priori ellipse (``apriori.covariance``, B0: km^2, km mrad, mrad^2) centred
        at (h0, bT0) and every iteration's (``iterations[k].covariance``, P_k) centred at its
        estimate; right (when there are iterations after the a priori): the iterations alone,
        zoomed. Each ellipse is a ``matplotlib.patches.Ellipse`` whose label names it
        (``"a priori"``, ``"iteration k"``); its semi-axes are the square roots of the
        covariance's eigenvalues. x: h (km); y: bT (mrad).

    Notes
    -----
    Iteration 0 is the a priori x0 with the prefit statistics (docs/json-schema.md): its
    covariance is B0, drawn once as the a priori. A held parameter has zero variance: its
    ellipse is a line.
    """
    b = _batch_of(result, batch)
    s = _solution_of(b, method)
    iterations = [it for it in s["iterations"] if it["iteration"] > 0]
    n_cols = 2 if iterations else 1
    fig, axes = _figure(1, n_cols, width=10.0 if iterations else 6.0, row_height=4.2)
    colours = [f"C{(i % 8) + 2}" for i in range(len(iterations))]

    def draw(ax, with_apriori):
        if with_apriori:
            a = s["apriori"]
            _add_ellipse(ax, (a["h_km"], a["bias_mrad"]), a["covariance"], color="0.3",
                         linewidth=1.5, linestyle="--", label="a priori")
            ax.plot([a["h_km"]], [a["bias_mrad"]], marker="+", color="0.3", linestyle="none")
        for it, colour in zip(iterations, colours):
            _add_ellipse(ax, (it["h_km"], it["bias_mrad"]), it["covariance"], color=colour,
                         linewidth=1.2, label=f"iteration {it['iteration']}")
            ax.plot([it["h_km"]], [it["bias_mrad"]], marker="x", color=colour, linestyle="none")
        ax.autoscale_view()
        ax.set_xlabel("h (km)")
        ax.set_ylabel("bT (mrad)")
        ax.legend(fontsize="small", loc="best")

    draw(axes[0, 0], True)
    axes[0, 0].set_title("a priori and iterations, 1 sigma", fontsize="medium")
    if iterations:
        draw(axes[0, 1], False)
        axes[0, 1].set_title("iterations, 1 sigma (zoomed)", fontsize="medium")
    fig.suptitle(_solution_title(b, s), fontsize="medium")
    return fig


def sfov_nrot(result, batch=0):
    """SFOV and NROT of method 2's marks against time.

    Parameters
    ----------
    result : Mapping or object with ``to_dict()``
        A ``process`` result (docs/json-schema.md).
    batch : int or str
        The batch: index in deck order, or BATCH name.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: ``sfov_deg`` (the star's angle out of the measurement plane, deg) and
        ``nrot_deg`` (the measurement plane's rotation about the star from the vertical, deg)
        against time, marks drawn as in :func:`residuals`; dotted lines at +-0.3 deg, the
        NROT flag threshold (docs/model.md §8).

    Raises
    ------
    ValueError
        The batch has no method 2 solution (SFOV and NROT need the shaft and gimbal angles of
        method 2), or none of its marks has SFOV and NROT.
    """
    b = _batch_of(result, batch)
    try:
        s = _solution_of(b, 2)
    except ValueError as e:
        raise ValueError(f"{e}: SFOV and NROT are plotted for method 2 only") from None
    obs = s["observations"]
    if all(o.get("sfov_deg") is None and o.get("nrot_deg") is None for o in obs):
        raise ValueError(f"batch {b['name']}, method 2: no mark has SFOV and NROT")
    x, xlabel = _mark_hours([o["time"] for o in obs], [o["tt_s"] for o in obs])
    fig, axes = _figure(2, row_height=2.8)
    for ax, key, label in ((axes[0, 0], "sfov_deg", "SFOV (deg)"),
                           (axes[1, 0], "nrot_deg", "NROT (deg)")):
        ax.axhline(0.0, color="0.3", linewidth=0.8)
        if key == "nrot_deg":
            for level in (_NROT_FLAG_DEG, -_NROT_FLAG_DEG):
                ax.axhline(level, color="0.5", linewidth=0.8, linestyle=":")
        _plot_marks(ax, list(x), [o.get(key) for o in obs], obs)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
        ax.legend(fontsize="small", loc="best")
    axes[0, 0].set_title(_solution_title(b, s), fontsize="medium")
    axes[1, 0].set_title(f"dotted: NROT flag threshold +-{_NROT_FLAG_DEG} deg",
                         fontsize="small")
    return fig


def monte_carlo_errors(mc, index=0, run_errors=None):
    """The Monte Carlo errors of h and bT, with the formal 1-, 2-, 3-sigma ellipses.

    Parameters
    ----------
    mc : Mapping or object with ``to_dict()``
        A ``montecarlo`` result (docs/json-schema.md). Its per-run errors are
        ``mc.run_errors[index]`` when the object has them.
    index : int
        The solution: index in ``solutions[]`` (one a batch and method).
    run_errors : array_like, shape (runs, d), optional
        The per-run errors (estimate - truth), columns in ``solutions[index].parameters``
        order (km, mrad, km, km/s). Default: ``mc.run_errors[index]``; without either, only
        the ellipses and the mean error are drawn (the CLI's JSON has no per-run errors).

    Returns
    -------
    matplotlib.figure.Figure
        x: error of h (km); y: error of bT (mrad). The runs as points (one Line2D labelled
        ``"runs"``), the mean error, and the ``formal_covariance`` k-sigma ellipses (patches
        labelled ``"1 sigma ..."``, ...) centred at zero, each labelled with the share of runs
        inside it and the 1 - exp(-k^2/2) expected in two dimensions; with a dispersed vector
        that is not solved for, the ``consider_covariance`` 1-sigma ellipse, dashed.
    """
    data = _as_dict(mc)
    solutions = data["solutions"]
    if not -len(solutions) <= index < len(solutions):
        raise IndexError(f"Monte Carlo solution {index} does not exist: there are {len(solutions)}")
    s = solutions[index]
    params = list(s["parameters"])
    for name in ("h", "bias"):
        if name not in params:
            raise ValueError(f"{s['batch']}, method {s['method']} does not solve for {name!r} "
                             f"(parameters {params})")
    if run_errors is None:
        all_errors = getattr(mc, "run_errors", None)  # empty with keep_run_errors=False
        run_errors = all_errors[index] if all_errors else None
    formal = np.asarray(s["formal_covariance"], dtype=float)
    fig, axes = _figure(1, width=7.0, row_height=6.0)
    ax = axes[0, 0]
    errors = None
    if run_errors is not None:
        run_errors = np.asarray(run_errors, dtype=float)
        if run_errors.ndim != 2 or run_errors.shape[1] != len(params):
            raise ValueError(f"run_errors has shape {run_errors.shape}: expected (runs, "
                             f"{len(params)}), columns {params}")
        errors = run_errors[:, [params.index("h"), params.index("bias")]]
        ax.plot(errors[:, 0], errors[:, 1], linestyle="none", marker=".", markersize=3,
                color="tab:blue", alpha=0.6, label="runs")
    inverse = np.linalg.pinv(formal)
    for k, colour in zip((1, 2, 3), ("tab:green", "tab:orange", "tab:red")):
        expected = 1.0 - math.exp(-0.5 * k * k)
        label = f"{k} sigma (formal): expected {100 * expected:.1f} %"
        if errors is not None and len(errors):
            nees = np.einsum("ij,jk,ik->i", errors, inverse, errors)
            label += f", {100 * np.mean(nees <= k * k):.1f} % of runs inside"
        _add_ellipse(ax, (0.0, 0.0), formal, k, color=colour, linewidth=1.3, label=label)
    if s.get("consider_covariance") is not None:
        _add_ellipse(ax, (0.0, 0.0), s["consider_covariance"], 1.0, color="0.3",
                     linewidth=1.2, linestyle="--", label="1 sigma (consider)")
    ax.plot([s["mean_error_h_km"]], [s["mean_error_bias_mrad"]], marker="X", markersize=9,
            color="black", linestyle="none",
            label=(f"mean error ({s['mean_error_h_km']:+.4f} km, "
                   f"{s['mean_error_bias_mrad']:+.6f} mrad)"))
    ax.autoscale_view()
    ax.set_xlabel("error of h, estimate - truth (km)")
    ax.set_ylabel("error of bT, estimate - truth (mrad)")
    ax.set_title(f"{s['batch']}, method {s['method']}: {s['runs']} runs, {s['failed']} failed",
                 fontsize="medium")
    ax.legend(fontsize="small", loc="upper center", bbox_to_anchor=(0.5, -0.14))
    return fig


def information_shares(plan, index=0):
    """Each planned mark's share of the information, as bars against time.

    Parameters
    ----------
    plan : Mapping or object with ``to_dict()``
        A ``plan`` result (docs/json-schema.md).
    index : int
        The solution: index in ``solutions[]`` (one a batch and method).

    Returns
    -------
    matplotlib.figure.Figure
        One bar a mark (patches labelled ``"near"`` / ``"far"`` by group, near blue, far
        orange and hatched): height ``information_fraction`` (1 - det P / det P without the
        mark, dimensionless), x the hours from the plan's first mark. A mark the geometry
        rejected (``rejection`` not null) is an ``x`` at zero.
    """
    data = _as_dict(plan)
    solutions = data["solutions"]
    if not -len(solutions) <= index < len(solutions):
        raise IndexError(f"plan solution {index} does not exist: there are {len(solutions)}")
    s = solutions[index]
    marks = s["marks"]
    if not marks:
        raise ValueError(f"{s['batch']}, method {s['method']}: the plan has no marks")
    x, xlabel = _mark_hours(None, [m["tt_s"] for m in marks])
    width = 0.8 * (float(np.min(np.diff(np.sort(x)))) if len(x) > 1 else 1.0)
    width = width if width > 0 else 0.1
    fig, axes = _figure(1, width=8.0, row_height=3.6)
    ax = axes[0, 0]
    for horizon, style in _HORIZON_STYLE.items():
        idx = [i for i, m in enumerate(marks)
               if m["horizon"] == horizon and m["information_fraction"] is not None]
        if idx:
            ax.bar([x[i] for i in idx], [marks[i]["information_fraction"] for i in idx],
                   width=width, color=style["color"], edgecolor="0.2", linewidth=0.5,
                   hatch=None if horizon == "N" else "//", label=style["name"])
    rejected = [i for i, m in enumerate(marks)
                if m["rejection"] is not None or m["information_fraction"] is None]
    if rejected:
        ax.plot([x[i] for i in rejected], [0.0] * len(rejected), linestyle="none", marker="x",
                color="tab:red", label="rejected by the geometry")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("share of the information\n1 - det P / det P without it")
    planned = s.get("planned")
    title = f"{s['batch']}, method {s['method']}: {len(marks)} planned marks"
    if planned:
        title += (f", sigma h {planned['sigma_h_km']:.4f} km, "
                  f"sigma bT {planned['sigma_bias_mrad']:.6f} mrad")
    ax.set_title(title, fontsize="medium")
    ax.legend(fontsize="small", loc="best")
    return fig


def vector_sigmas(result, batch=0, method=1):
    """The CSM vector's sigmas before and after the marks, per axis, as grouped bars.

    Parameters
    ----------
    result : Mapping or object with ``to_dict()``
        A ``process`` result of a batch with ``SOLVE ... VECTOR`` (docs/json-schema.md,
        ``solutions[].vector``).
    batch : int or str
        The batch: index in deck order, or BATCH name.
    method : int
        1 or 2.

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: position sigmas x, y, z (km) and velocity sigmas vx, vy, vz (m/s), BRCS;
        for each, a bar ``"a priori"`` (sqrt diag of ``vector.apriori.covariance``) and a bar
        ``"solution"`` (sqrt diag of ``vector.covariance``), with the values written on them.

    Raises
    ------
    ValueError
        The solution did not solve for the CSM vector (``vector`` is null: no
        ``SOLVE ... VECTOR`` card).
    """
    b = _batch_of(result, batch)
    s = _solution_of(b, method)
    v = s["vector"]
    if v is None:
        raise ValueError(
            f"batch {b['name']}, method {method} did not solve for the CSM vector (its "
            f"solution's 'vector' is null: the batch has no SOLVE ... VECTOR card; solved "
            f"parameters {s['parameters']})"
        )
    before = np.sqrt(np.clip(np.diag(np.asarray(v["apriori"]["covariance"], float)), 0, None))
    after = np.sqrt(np.clip(np.diag(np.asarray(v["covariance"], float)), 0, None))
    fig, axes = _figure(1, 2, width=9.0, row_height=3.6)
    groups = ((axes[0, 0], slice(0, 3), ("x", "y", "z"), 1.0, "position sigma (km)"),
              (axes[0, 1], slice(3, 6), ("vx", "vy", "vz"), 1000.0, "velocity sigma (m/s)"))
    for ax, part, names, scale, ylabel in groups:
        pos = np.arange(3)
        for offset, values, label, colour in ((-0.2, before, "a priori", "0.65"),
                                              (0.2, after, "solution", "tab:blue")):
            bars = ax.bar(pos + offset, values[part] * scale, width=0.4, color=colour,
                          label=label)
            ax.bar_label(bars, fmt="%.3g", fontsize="x-small", padding=2)
        ax.set_xticks(pos, names)
        ax.set_xlabel("BRCS axis")
        ax.set_ylabel(ylabel)
        ax.margins(y=0.15)
        ax.legend(fontsize="small", loc="best")
    fig.suptitle(f"{_solution_title(b, s)}: CSM vector sigmas ({v['central_body']}-centred)",
                 fontsize="medium")
    return fig
