// The square-root (Potter) measurement update (square_root_update.hpp).

#include "starhorizon/estimation/square_root_update.hpp"

#include <cmath>
#include <sstream>

#include "starhorizon/error.hpp"

namespace starhorizon::estimation {

namespace {
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
}  // namespace

Vector6 potter_update(Matrix6& w, const Vector6& b, double residual, double variance) {
    if (!(std::isfinite(variance) && variance > 0.0)) {
        std::ostringstream os;
        os.precision(17);
        os << "measurement variance must be finite and > 0, got " << variance;
        throw Error(std::isfinite(variance) ? ErrorCode::invalid_argument : ErrorCode::non_finite_input,
                    os.str());
    }
    if (!(std::isfinite(residual) && b.allFinite())) {
        throw Error(ErrorCode::non_finite_input, "Potter update: residual and b-vector must be finite");
    }
    const Vector6 z = w.transpose() * b;                       // ZI (INCORP1, p. 1252)
    const double a = z.squaredNorm() + variance;               // TRIPA
    const double gamma = 1.0 / (a + std::sqrt(a * variance));  // GAMMA (INCOR1C)
    const Vector6 omega = w * z;                               // OMEGA (INCOR2)
    w.noalias() -= (gamma * omega) * z.transpose();            // INCORP2, p. 1256-1258
    return omega * (residual / a);                             // DELTAX (INCOR3)
}

}  // namespace starhorizon::estimation
