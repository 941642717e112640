#pragma once
/// @file square_root_update.hpp
/// The square-root (Potter) update of a state's covariance by one scalar measurement, as the
/// Apollo CMC's INCORP1 and INCORP2 make it (MEASUREMENT_INCORPORATION.agc pp. 1252-1260): the
/// onboard replay's incorporation (processing/onboard.hpp).

#include <Eigen/Core>

namespace starhorizon::estimation {

/// INCORP1 + INCORP2 (MEASUREMENT_INCORPORATION.agc pp. 1252-1260), the Potter square-root
/// update of one scalar measurement y = b' x + noise:
///     z = W' b,  a = z'z + alpha,  gamma = 1 / (a + sqrt(a alpha)),  omega = W z,
///     delta x = omega residual / a,  W <- W - gamma omega z',
/// so that W W' becomes E - (E b)(E b)' / (b' E b + alpha), E = W W' (the Kalman update of the
/// covariance).
/// @param[in,out] w  the square root W of the covariance (E = W W'), in the units of x
/// @param[in] b  the measurement's gradient (units of y per unit of x)
/// @param[in] residual  y - b' x (units of y)
/// @param[in] variance  alpha, the measurement's variance (units of y squared), > 0
/// @return delta x (units of x), to be added to the state.
Eigen::Matrix<double, 6, 1> potter_update(Eigen::Matrix<double, 6, 6>& w,
                                          const Eigen::Matrix<double, 6, 1>& b, double residual,
                                          double variance);

}  // namespace starhorizon::estimation
