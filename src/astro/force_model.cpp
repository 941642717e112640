#include "starhorizon/astro/force_model.hpp"

#include <cmath>
#include <string>

#include <unsupported/Eigen/AutoDiff>

#include "starhorizon/constants.hpp"
#include "starhorizon/error.hpp"

namespace starhorizon::astro {

ZonalField ZonalField::of(Body body) {
    if (body == Body::earth) {
        return {constants::gm_earth_km3_s2,
                constants::earth_gravity_radius_km,
                {0.0, 0.0, constants::earth_j2, constants::earth_j3, constants::earth_j4}};
    }
    return {constants::gm_moon_km3_s2, constants::moon_gravity_radius_km, {0.0, 0.0, constants::moon_j2}};
}

namespace {

// The zonal acceleration for a scalar T: double, or an AutoDiffScalar for its gradient.
template <typename T>
Eigen::Matrix<T, 3, 1> zonal_acceleration_of(const ZonalField& field, int max_degree,
                                             const Eigen::Matrix<T, 3, 1>& r_km,
                                             const Eigen::Vector3d& pole) {
    using std::sqrt;
    const T r = sqrt(r_km.squaredNorm());
    const Eigen::Matrix<T, 3, 1> r_unit = r_km / r;
    const T s = r_unit.dot(pole.cast<T>());
    // Legendre P_n(s) and P_n'(s) by the upward recurrences
    //   n P_n = (2n - 1) s P_{n-1} - (n - 1) P_{n-2},   P_n' = n P_{n-1} + s P_{n-1}'
    T p_prev = T(1.0), p = s;           // P_0, P_1
    T dp = T(1.0);                      // P_1'
    T radial = T(0.0), polar = T(0.0);  // coefficients of r_unit and pole
    T ratio = field.radius_km / r;      // (R/r)^n, built up
    for (int n = 2; n <= max_degree; ++n) {
        const T p_next = ((2.0 * n - 1.0) * s * p - (n - 1.0) * p_prev) / static_cast<double>(n);
        const T dp_next = static_cast<double>(n) * p + s * dp;
        p_prev = p;
        p = p_next;
        dp = dp_next;
        ratio *= field.radius_km / r;
        const double jn = field.j[static_cast<std::size_t>(n)];
        radial += jn * ratio * ((n + 1.0) * p + s * dp);
        polar -= jn * ratio * dp;
    }
    return field.gm_km3_s2 / (r * r) * (radial * r_unit + polar * pole.cast<T>());
}

}  // namespace

Eigen::Vector3d zonal_acceleration(const ZonalField& field, int max_degree, const Eigen::Vector3d& r_km,
                                   const Eigen::Vector3d& pole) {
    return zonal_acceleration_of<double>(field, max_degree, r_km, pole);
}

Eigen::Matrix3d zonal_gradient(const ZonalField& field, int max_degree, const Eigen::Vector3d& r_km,
                               const Eigen::Vector3d& pole) {
    using Dual = Eigen::AutoDiffScalar<Eigen::Vector3d>;
    Eigen::Matrix<Dual, 3, 1> r;
    for (int i = 0; i < 3; ++i) r(i) = Dual(r_km(i), 3, i);
    const Eigen::Matrix<Dual, 3, 1> a = zonal_acceleration_of<Dual>(field, max_degree, r, pole);
    Eigen::Matrix3d g;
    for (int i = 0; i < 3; ++i) g.row(i) = a(i).derivatives().transpose();
    return g;
}

ForceModel::ForceModel(Body central, const ForceModelOptions& options, const Eigen::Vector3d& pole_brcs,
                       std::shared_ptr<const SolarSystemEphemeris> ephemeris,
                       const Eigen::Matrix3d& brcs_from_gcrs)
    : central_(central),
      options_(options),
      field_(ZonalField::of(central)),
      zonal_degree_(options.zonal_degree < 0 ? static_cast<int>(field_.j.size()) - 1 : options.zonal_degree),
      pole_brcs_(pole_brcs.normalized()),
      ephemeris_(std::move(ephemeris)),
      brcs_from_gcrs_(brcs_from_gcrs) {
    if (zonal_degree_ >= static_cast<int>(field_.j.size())) {
        throw Error(ErrorCode::invalid_argument,
                    std::string("zonal degree ") + std::to_string(options.zonal_degree) + " exceeds the " +
                        to_string(central) + " field's " + std::to_string(field_.j.size() - 1));
    }
    if ((options.sun || options.other_body) && !ephemeris_) {
        throw Error(ErrorCode::invalid_argument, "third-body perturbations need a solar-system ephemeris");
    }
    if (!pole_brcs.allFinite() || !(pole_brcs.norm() > 0.0)) {
        throw Error(ErrorCode::invalid_argument, "central-body pole must be a finite, non-zero vector");
    }
    if (options.sun && options.other_body) {
        sun_and_other_ = ephemeris_->two_targets(
            SolarBody::sun, central == Body::earth ? SolarBody::moon : SolarBody::earth, solar_body(central));
    }
}

namespace {
// mu [ (d)/|d|^3 - r_k/|r_k|^3 ],  d = r_k - r: direct attraction on the CSM less that on the
// central body (the indirect term).
Eigen::Vector3d third_body(double gm, const Eigen::Vector3d& r_body_km, const Eigen::Vector3d& r_km) {
    const Eigen::Vector3d d = r_body_km - r_km;
    const double d2 = d.squaredNorm(), b2 = r_body_km.squaredNorm();
    const double d3 = d2 * std::sqrt(d2);  // |d|^3 (a square root, not pow: a tenth of the time)
    const double b3 = b2 * std::sqrt(b2);
    return gm * (d / d3 - r_body_km / b3);
}
}  // namespace

namespace {
// GM (3 x x' - |x|^2 I) / |x|^5: the gradient in r of the central body's -GM r/|r|^3 (x = r) and
// of a third body's direct term GM d/|d|^3 (x = d = r_k - r, whose sign changes twice).
Eigen::Matrix3d point_mass_gradient(double gm, const Eigen::Vector3d& x) {
    const double x2 = x.squaredNorm();
    const double x5 = x2 * x2 * std::sqrt(x2);
    return gm / x5 * (3.0 * x * x.transpose() - x2 * Eigen::Matrix3d::Identity());
}
}  // namespace

ForceModel::ThirdBodies ForceModel::third_bodies(double tt_s) const {
    ThirdBodies bodies;
    const SolarBody centre = solar_body(central_);
    const bool earth = central_ == Body::earth;
    if (options_.sun && options_.other_body) {
        // Both at once: the segments they share (the central body's) evaluated once.
        const auto [sun, other] = ephemeris_->positions(sun_and_other_, tt_s);
        bodies.push({constants::gm_sun_km3_s2, brcs_from_gcrs_ * sun});
        bodies.push(
            {earth ? constants::gm_moon_km3_s2 : constants::gm_earth_km3_s2, brcs_from_gcrs_ * other});
        return bodies;
    }
    if (options_.sun) {
        bodies.push(
            {constants::gm_sun_km3_s2, brcs_from_gcrs_ * ephemeris_->position(SolarBody::sun, centre, tt_s)});
    }
    if (options_.other_body) {
        bodies.push({earth ? constants::gm_moon_km3_s2 : constants::gm_earth_km3_s2,
                     brcs_from_gcrs_ *
                         ephemeris_->position(earth ? SolarBody::moon : SolarBody::earth, centre, tt_s)});
    }
    return bodies;
}

Eigen::Vector3d ForceModel::acceleration(const ThirdBodies& bodies, const Eigen::Vector3d& r_brcs_km) const {
    const double r2 = r_brcs_km.squaredNorm();
    Eigen::Vector3d a = -field_.gm_km3_s2 / (r2 * std::sqrt(r2)) * r_brcs_km;
    if (zonal_degree_ >= 2) {
        a += zonal_acceleration(field_, zonal_degree_, r_brcs_km, pole_brcs_);
    }
    for (const ThirdBody& body : bodies) a += third_body(body.gm_km3_s2, body.r_brcs_km, r_brcs_km);
    return a;
}

Eigen::Matrix3d ForceModel::gravity_gradient(const ThirdBodies& bodies,
                                             const Eigen::Vector3d& r_brcs_km) const {
    Eigen::Matrix3d g = point_mass_gradient(field_.gm_km3_s2, r_brcs_km);
    if (zonal_degree_ >= 2) g += zonal_gradient(field_, zonal_degree_, r_brcs_km, pole_brcs_);
    for (const ThirdBody& body : bodies) g += point_mass_gradient(body.gm_km3_s2, body.r_brcs_km - r_brcs_km);
    return g;
}

Eigen::Vector3d ForceModel::acceleration(double tt_s, const Eigen::Vector3d& r_brcs_km) const {
    return acceleration(third_bodies(tt_s), r_brcs_km);
}

Eigen::Matrix3d ForceModel::gravity_gradient(double tt_s, const Eigen::Vector3d& r_brcs_km) const {
    return gravity_gradient(third_bodies(tt_s), r_brcs_km);
}

std::pair<Eigen::Vector3d, Eigen::Matrix3d> ForceModel::acceleration_and_gradient(
    double tt_s, const Eigen::Vector3d& r_brcs_km) const {
    return acceleration_and_gradient(third_bodies(tt_s), r_brcs_km);
}

std::pair<Eigen::Vector3d, Eigen::Matrix3d> ForceModel::acceleration_and_gradient(
    const ThirdBodies& bodies, const Eigen::Vector3d& r_brcs_km) const {
    return {acceleration(bodies, r_brcs_km), gravity_gradient(bodies, r_brcs_km)};
}

}  // namespace starhorizon::astro
