#pragma once
/// @file force_model.hpp
/// The cislunar-coast force model of the predictor (docs/model.md §4): the central body's point mass and
/// zonal harmonics, and the Sun and the other of Earth/Moon as point-mass third bodies (with the
/// indirect term: the acceleration is that of the CSM relative to the central body).
///
/// Positions km, accelerations km/s^2, BRCS axes, times TT seconds since J2000.0.
/// @see share/doc/starhorizon/model.md §4

#include <array>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/astro/frames.hpp"

namespace starhorizon::astro {

/// What the force model includes.
struct ForceModelOptions {
    /// Highest zonal degree of the central body: Earth up to 4 (J2, J3, J4), Moon up to 2 (J2);
    /// 0 or 1 = point mass only. -1 = the body's full set.
    int zonal_degree = -1;
    bool sun = true;         ///< the Sun as a third body
    bool other_body = true;  ///< the Moon (Earth-centred) or the Earth (Moon-centred)

    /// Point mass only: the Kepler problem.
    static ForceModelOptions two_body() { return {0, false, false}; }
};

/// Gravity field of a central body: GM, reference radius and zonal coefficients J_2..J_n.
struct ZonalField {
    double gm_km3_s2 = 0.0;
    double radius_km = 0.0;
    std::vector<double> j;  ///< j[n] = J_n for n >= 2 (j[0] = j[1] = 0)
    /// The field of constants.hpp for the Earth (J2-J4) or the Moon (J2).
    static ZonalField of(Body body);
};

/// Acceleration of a zonal field, a = grad[ -(GM/r) sum_n J_n (R/r)^n P_n(s) ], s = r.k / r:
///     a_n = GM J_n R^n / r^(n+2) [ ((n+1) P_n(s) + s P_n'(s)) r/r - P_n'(s) k ]
/// @param[in] r_km  position relative to the body centre (km), any axes
/// @param[in] pole  the body's pole (unit) in the same axes
/// @return km/s^2, the zonal part only (without the point mass)
Eigen::Vector3d zonal_acceleration(const ZonalField& field, int max_degree, const Eigen::Vector3d& r_km,
                                   const Eigen::Vector3d& pole);

/// d(zonal_acceleration)/dr (1/s^2): the same expression differentiated exactly (forward-mode
/// automatic differentiation, Eigen's AutoDiff), for the variational equations.
Eigen::Matrix3d zonal_gradient(const ZonalField& field, int max_degree, const Eigen::Vector3d& r_km,
                               const Eigen::Vector3d& pole);

/// The predictor's force model for one arc.
class ForceModel {
public:
    /// @param[in] central  central body of the CSM vector
    /// @param[in] options  what to include
    /// @param[in] pole_brcs  the central body's pole in BRCS (unit), held fixed over the arc
    /// @param[in] ephemeris  Sun/Earth/Moon; may be null only when no third body is included
    /// @param[in] brcs_from_gcrs  v_brcs = brcs_from_gcrs * v_icrf (the ephemeris' axes are ICRF)
    /// @throws Error(invalid_argument) for a zonal degree the body does not have, or a missing
    ///     ephemeris.
    ForceModel(Body central, const ForceModelOptions& options, const Eigen::Vector3d& pole_brcs,
               std::shared_ptr<const SolarSystemEphemeris> ephemeris, const Eigen::Matrix3d& brcs_from_gcrs);

    /// Acceleration of the CSM relative to the central body (km/s^2, BRCS).
    /// @param[in] tt_s  TT seconds since J2000.0; @param[in] r_brcs_km  CSM position relative to
    ///     the central body (km, BRCS)
    [[nodiscard]] Eigen::Vector3d acceleration(double tt_s, const Eigen::Vector3d& r_brcs_km) const;

    /// G = d(acceleration)/dr (1/s^2, BRCS), the gravity gradient of the variational equations
    /// dPhi/dt = [[0, I], [G, 0]] Phi: the point mass GM (3 r r' - r^2 I) / r^5, the zonals'
    /// exact derivative (zonal_gradient), each third body GM_k (3 d d' - d^2 I) / d^5,
    /// d = r_k - r (the indirect term does not depend on r).
    [[nodiscard]] Eigen::Matrix3d gravity_gradient(double tt_s, const Eigen::Vector3d& r_brcs_km) const;

    /// acceleration and gravity_gradient at once, the third bodies looked up once (the
    /// variational equations' right-hand side); each the same to the bit as alone.
    [[nodiscard]] std::pair<Eigen::Vector3d, Eigen::Matrix3d> acceleration_and_gradient(
        double tt_s, const Eigen::Vector3d& r_brcs_km) const;

    /// The third bodies included (the Sun, the other of Earth and Moon) at a time: GM and position
    /// relative to the central body, BRCS (km), in that order. All that the acceleration and the
    /// gradient read of the time: an integrator that evaluates them again at the same instant
    /// (the Bulirsch-Stoer midpoint sequences meet at many) may keep these (third_bodies) and pass
    /// them, with the same results to the bit.
    struct ThirdBody {
        double gm_km3_s2;
        Eigen::Vector3d r_brcs_km;
    };
    struct ThirdBodies {
        std::array<ThirdBody, 2> body{};
        std::size_t size = 0;
        void push(const ThirdBody& b) { body[size++] = b; }
        [[nodiscard]] const ThirdBody* begin() const { return body.data(); }
        [[nodiscard]] const ThirdBody* end() const { return body.data() + size; }
    };
    /// @param[in] tt_s  TT seconds since J2000.0 @throws as the ephemeris' position.
    [[nodiscard]] ThirdBodies third_bodies(double tt_s) const;
    /// acceleration(tt_s, r) and acceleration_and_gradient(tt_s, r) from third_bodies(tt_s).
    [[nodiscard]] Eigen::Vector3d acceleration(const ThirdBodies& bodies,
                                               const Eigen::Vector3d& r_brcs_km) const;
    [[nodiscard]] std::pair<Eigen::Vector3d, Eigen::Matrix3d> acceleration_and_gradient(
        const ThirdBodies& bodies, const Eigen::Vector3d& r_brcs_km) const;

    [[nodiscard]] Body central_body() const { return central_; }
    [[nodiscard]] const ZonalField& field() const { return field_; }

private:
    [[nodiscard]] Eigen::Matrix3d gravity_gradient(const ThirdBodies& bodies,
                                                   const Eigen::Vector3d& r_brcs_km) const;

    Body central_;
    ForceModelOptions options_;
    ZonalField field_;
    int zonal_degree_;
    Eigen::Vector3d pole_brcs_;
    std::shared_ptr<const SolarSystemEphemeris> ephemeris_;
    SolarSystemEphemeris::TwoTargets sun_and_other_;  // with both third bodies
    Eigen::Matrix3d brcs_from_gcrs_;
};

}  // namespace starhorizon::astro
