#pragma once
/// @file ellipsoid.hpp
/// The triaxial reference ellipsoid of a horizon body and its altitude-augmented copy.

#include <cmath>
#include <sstream>

#include <Eigen/Core>

#include "starhorizon/error.hpp"

namespace starhorizon::geometry {

/// A triaxial ellipsoid centred at the origin of body-fixed axes, semi-axes a, b, c (km) along
/// x, y, z. With M = diag(1/a^2, 1/b^2, 1/c^2):
///     F(R) = R' M R      (= 1 on the surface, > 1 outside)
///     N(R) = M R         (outward normal direction at a surface point, 1/km)
///
/// Notes: the horizon the crew sights is the ellipsoid (a0 + h, b0 + h, c0 + h) (69-FM-326
/// eq. 2); augmented(h) builds it. The constructor throws unless every axis is finite and > 0.
class Ellipsoid {
public:
    /// @param[in] a_km semi-axis along body-fixed x (km)
    /// @param[in] b_km semi-axis along body-fixed y (km)
    /// @param[in] c_km semi-axis along body-fixed z, the polar axis of a body of revolution (km)
    Ellipsoid(double a_km, double b_km, double c_km) : axes_km_(a_km, b_km, c_km) {
        for (int i = 0; i < 3; ++i) {
            if (!(std::isfinite(axes_km_[i]) && axes_km_[i] > 0.0)) {
                std::ostringstream os;
                os.precision(17);
                os << "ellipsoid semi-axis "
                   << "abc"[i] << " must be finite and > 0 km, got " << axes_km_[i];
                throw Error(
                    std::isfinite(axes_km_[i]) ? ErrorCode::invalid_argument : ErrorCode::non_finite_input,
                    os.str());
            }
        }
        inverse_axes_ = axes_km_.cwiseInverse();
        m_diag_ = inverse_axes_.cwiseProduct(inverse_axes_);
    }

    /// A sphere of radius r_km (km).
    static Ellipsoid sphere(double r_km) { return {r_km, r_km, r_km}; }

    /// The horizon ellipsoid (a + h, b + h, c + h); h_km (km) may be negative as long as every
    /// augmented axis stays > 0.
    [[nodiscard]] Ellipsoid augmented(double h_km) const {
        if (!std::isfinite(h_km)) {
            throw Error(ErrorCode::non_finite_input, "horizon altitude h must be finite");
        }
        return {axes_km_.x() + h_km, axes_km_.y() + h_km, axes_km_.z() + h_km};
    }

    /// Semi-axes (a, b, c), km.
    [[nodiscard]] const Eigen::Vector3d& semi_axes_km() const { return axes_km_; }
    /// (1/a, 1/b, 1/c), 1/km: R .* this is the scaled space in which the ellipsoid is the unit sphere.
    [[nodiscard]] const Eigen::Vector3d& inverse_semi_axes_per_km() const { return inverse_axes_; }
    /// Diagonal of M: (1/a^2, 1/b^2, 1/c^2), 1/km^2.
    [[nodiscard]] const Eigen::Vector3d& m_diagonal() const { return m_diag_; }

    /// F(R) = R' M R (dimensionless). @param[in] r_km point in body-fixed axes (km)
    [[nodiscard]] double F(const Eigen::Vector3d& r_km) const { return r_km.dot(m_diag_.cwiseProduct(r_km)); }
    /// N(R) = M R (1/km), the outward normal direction (not unit). @param[in] r_km (km)
    [[nodiscard]] Eigen::Vector3d N(const Eigen::Vector3d& r_km) const { return m_diag_.cwiseProduct(r_km); }
    /// x' M y (dimensionless) for two body-fixed vectors in km.
    [[nodiscard]] double bilinear(const Eigen::Vector3d& x, const Eigen::Vector3d& y) const {
        return x.dot(m_diag_.cwiseProduct(y));
    }
    /// Diagonal of dM/dh for the augmented family (a0 + h, ...): (-2/a^3, -2/b^3, -2/c^3),
    /// 1/km^3, evaluated at this ellipsoid's axes.
    [[nodiscard]] Eigen::Vector3d dm_dh_diagonal() const {
        return -2.0 * m_diag_.cwiseProduct(inverse_axes_);
    }

private:
    Eigen::Vector3d axes_km_;
    Eigen::Vector3d inverse_axes_;
    Eigen::Vector3d m_diag_;
};

}  // namespace starhorizon::geometry
