"""The geometry core vectorised over NumPy arrays: N sightings in, N computed observations and
their partials out (docs/model.md §3-§5), for users who bring their own trajectories.

Each sighting is the CSM position relative to the horizon body's centre and its velocity (km,
km/s, in the body's axes: the frame the ellipsoid's axes are given in), the apparent star
direction (unit), near or far horizon, and for method 2 the sextant's landmark line of sight.
At (h, bT) the model gives m = bT + angle(Uc, U), with Uc the line to the horizon point Rs on the
ellipsoid raised by h, aberrated by V. The loop over sightings runs in C++ with the GIL released.
"""

from __future__ import annotations

import numbers
import operator
from typing import Optional, Union

import numpy as np

from . import _core
from ._errors import StarhorizonValueError, bad_input

__all__ = ["FISCHER_1960_KM", "MOON_SPHERE_KM", "SPEED_OF_LIGHT_KM_S", "observations"]


def __dir__() -> list[str]:  # the API, not the modules it imports
    return sorted(__all__)


#: The Fischer 1960 ellipsoid, the flight software's Earth horizon model (km): a, b, c.
FISCHER_1960_KM = (6378.166, 6378.166, 6356.784)
#: The Moon's mean radius used by the flight program (km; Comanche055 RADMOON).
MOON_SPHERE_KM = (1738.09, 1738.09, 1738.09)


#: The speed of light (km/s): a CSM velocity must be below it (the aberration's v/c).
SPEED_OF_LIGHT_KM_S = 299792.458


def _bad(message: str) -> StarhorizonValueError:
    return bad_input(message)


def _real_array(name: str, a) -> np.ndarray:
    """`a` as a float64 array, if it holds real numbers: integers or floats, not bools, strings or
    complex numbers (whose imaginary parts a conversion would drop)."""
    try:
        arr = np.asarray(a)
    except (TypeError, ValueError) as e:
        raise _bad(f"{name}: not an array of numbers ({e})") from None
    if arr.dtype.kind not in "iuf":
        raise _bad(f"{name}: not an array of real numbers (its elements are {arr.dtype})")
    return np.ascontiguousarray(arr, dtype=np.float64)


def _real(name: str, value) -> float:
    """A real number: an int or a float (Python's or NumPy's), not a bool, a string or a complex."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise _bad(f"{name} must be a real number, got {value!r}")
    return float(value)


def _rows(name: str, a, n: Optional[int]) -> np.ndarray:
    arr = _real_array(name, a)
    if arr.ndim == 1 and arr.shape == (3,):
        arr = arr.reshape(1, 3) if n is None else np.ascontiguousarray(np.broadcast_to(arr, (n, 3)))
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise _bad(f"{name} must be an (N, 3) array, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise _bad(f"{name} has {arr.shape[0]} rows, r_vehicle_km {n}: one a sighting (or one (3,) for all)")
    return arr


def observations(
    r_vehicle_km,
    v_vehicle_km_s,
    u_star,
    near: Union[bool, np.ndarray] = True,
    h_km: float = 0.0,
    bias_mrad: float = 0.0,
    ellipsoid_km=FISCHER_1960_KM,
    method: int = 1,
    u_landmark=None,
    errors: str = "raise",
) -> dict:
    """Computed observations and partials of N sightings.

    Parameters
    ----------
    r_vehicle_km : (N, 3) array_like
        Rv, the CSM position relative to the body centre (km), body axes.
    v_vehicle_km_s : (N, 3) or (3,) array_like
        V, the CSM velocity relative to the body (km/s), same axes (for the horizon line's
        aberration).
    u_star : (N, 3) or (3,) array_like
        U, the apparent star direction, same axes: unit vectors, | |U| - 1 | at most 1e-6 (a
        STARVEC card's tolerance; another vector is bad input, not normalised).
    near : bool or (N,) array_like of bool
        Near horizon (True) or far (False), a sighting or all.
    h_km : float
        Horizon altitude above the ellipsoid (km): a real number (an int or a float, not a string).
    bias_mrad : float
        Trunnion bias bT (mrad), the same.
    ellipsoid_km : (3,) array_like
        The body's semi-axes a, b, c (km): default the Fischer 1960 Earth.
    method : {1, 2}
        1: the trunnion-angle model; 2: the sextant's landmark line ``u_landmark`` fixes the
        sighting plane.
    u_landmark : (N, 3) array_like, optional
        Method 2's landmark line of sight (unit vectors, as ``u_star``).
    errors : {"raise", "nan"}
        A sighting the model cannot compute (vehicle inside the body, star occulted, ...):
        raise :class:`starhorizon.StarhorizonError` naming its index, or give NaN in its row,
        ``ok`` False and its message in ``errors``. Bad arguments (arrays of other than real
        numbers, wrong shapes, a line that is not a unit vector) raise in both cases, a
        :class:`starhorizon.StarhorizonValueError` (also a ``ValueError``).

    Returns
    -------
    dict of NumPy arrays
        ``m_rad`` (N,): the computed observation m (rad); ``dm_dh_rad_per_km`` (N,): dm/dh
        (dm/dbT = 1); ``r_horizon_km`` (N, 3): the horizon point Rs; ``dm_dr_vehicle_rad_per_km``,
        ``dm_dv_vehicle_rad_per_km_s``, ``dm_du_star``, ``dm_du_landmark`` (N, 3): the partials
        of m (docs/model.md §6; U and U' moving in their tangent planes; dm/dU' zero for method
        1); ``ok`` (N,) bool; ``errors``: a list of N messages ("" where ok).
    """
    if errors not in ("raise", "nan"):
        raise _bad(f"errors must be 'raise' or 'nan', got {errors!r}")
    if isinstance(method, bool):
        raise _bad(f"method must be 1 or 2, got {method!r}")
    try:
        method_number = operator.index(method)
    except TypeError:
        raise _bad(f"method must be 1 or 2, got {method!r}") from None
    if method_number not in (1, 2):
        raise _bad(f"method must be 1 or 2, got {method!r}")
    r = _rows("r_vehicle_km", r_vehicle_km, None)
    n = r.shape[0]
    v = _rows("v_vehicle_km_s", v_vehicle_km_s, n)
    u = _rows("u_star", u_star, n)
    near_in = np.asarray(near)
    if near_in.dtype != np.bool_ or near_in.shape not in ((), (n,)):
        raise _bad(f"near must be True, False or an ({n},) array of bool, got {near!r}")
    near_arr = np.ascontiguousarray(np.broadcast_to(near_in, (n,)))
    try:
        axes = _real_array("ellipsoid_km", ellipsoid_km)
    except StarhorizonValueError:
        axes = np.zeros(0)
    if axes.shape != (3,) or not (np.all(np.isfinite(axes)) and np.all(axes > 0.0)):
        raise _bad(f"ellipsoid_km must be three finite semi-axes > 0 (km), got {ellipsoid_km!r}")
    ul = None if u_landmark is None else _rows("u_landmark", u_landmark, n)
    speed = np.linalg.norm(v, axis=1)
    fast = np.flatnonzero(~(speed < SPEED_OF_LIGHT_KM_S) & np.isfinite(speed))
    if fast.size:
        k = int(fast[0])
        raise _bad(f"sighting {k}: the CSM velocity {speed[k]:.6g} km/s is not slower than light")
    h, bias = _real("h_km", h_km), _real("bias_mrad", bias_mrad)
    return _core.observations(
        r, v, u, near_arr, h, bias, float(axes[0]), float(axes[1]), float(axes[2]), method_number, ul,
        errors == "raise",
    )
