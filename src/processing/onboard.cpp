// The replay of the Apollo 11 CMC's P23 measurement incorporation (onboard.hpp): HORIZ and R23.55
// of Comanche055 P20-P25.agc, INCORP1/INCORP2 of MEASUREMENT_INCORPORATION.agc, carried as a
// linearized deviation at the reference vector's epoch.

#include "starhorizon/processing/onboard.hpp"

#include <cmath>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "starhorizon/error.hpp"
#include "starhorizon/geometry/validate.hpp"

namespace starhorizon::processing {

namespace {

using astro::Matrix6;
using astro::Vector6;
using geometry::detail::require_direction;
using geometry::detail::require_finite;

void validate(const OnboardSettings& s) {
    const double values[] = {s.horizon_altitude_km, s.w_position_km, s.w_velocity_km_s,
                             s.earth_a_km,          s.earth_b_km,    s.moon_radius_km};
    for (const double v : values) {
        if (!std::isfinite(v)) throw Error(ErrorCode::non_finite_input, "onboard settings must be finite");
    }
    if (!(s.w_position_km > 0.0 && s.w_velocity_km_s > 0.0)) {
        throw Error(ErrorCode::invalid_argument, "onboard settings: WMIDPOS and WMIDVEL must be > 0");
    }
    if (!(s.earth_b_km > 0.0 && s.earth_b_km <= s.earth_a_km && s.moon_radius_km > 0.0)) {
        throw Error(ErrorCode::invalid_argument,
                    "onboard settings: the Earth's axes must satisfy 0 < b <= a, the Moon's radius > 0");
    }
    if (!(s.earth_b_km + s.horizon_altitude_km > 0.0)) {
        throw Error(ErrorCode::invalid_argument,
                    "onboard settings: HORIZALT puts the horizon below the centre");
    }
}

std::string card_name(const OnboardMark& m) {
    return "card " + std::to_string(m.card);
}

}  // namespace

double onboard_variance_m2(double range_m) {
    return range_m * range_m * constants::cmc_trunnion_variance_rad2 + constants::cmc_variance_floor_m2;
}

OnboardObservation onboard_observation(astro::Body body, const Eigen::Vector3d& r_csm_km,
                                       const Eigen::Vector3d& v_csm_km_s, const Eigen::Vector3d& u_star,
                                       const Eigen::Vector3d& v_sun_wrt_earth_km_s,
                                       const Eigen::Vector3d& pole, geometry::Horizon horizon,
                                       const OnboardSettings& settings) {
    require_finite(r_csm_km, "CSM position");
    require_finite(v_csm_km_s, "CSM velocity");
    require_finite(v_sun_wrt_earth_km_s, "Sun's velocity relative to the Earth");
    const Eigen::Vector3d us = require_direction(u_star, "star direction");
    const Eigen::Vector3d uz = require_direction(pole, "Earth's pole");
    OnboardObservation o;
    // HORIZ (p. 627): the frame of the plane through the body's centre, the CSM and the star.
    const Eigen::Vector3d normal = us.cross(r_csm_km);
    if (!(normal.norm() > 1e-12 * r_csm_km.norm())) {
        throw Error(ErrorCode::star_along_radius,
                    "star direction " + geometry::detail::format_vector(us) +
                        " is parallel to the CSM radius vector: the sighting plane is undefined");
    }
    o.u_bar2 = normal.normalized();
    const Eigen::Vector3d in_equator = uz.cross(o.u_bar2);
    if (!(in_equator.norm() > 1e-12)) {
        throw Error(ErrorCode::degenerate_geometry,
                    "the sighting plane is normal to the Earth's pole: UBAR0 is undefined");
    }
    o.u_bar0 = in_equator.normalized();
    o.u_bar1 = o.u_bar2.cross(o.u_bar0).normalized();
    if (body == astro::Body::earth) {
        // GETERAD (LATITUDE_LONGITUDE_SUBROUTINES p. 1239) at sin L = UBAR1 . UZ, the plane's
        // highest latitude: the Fischer ellipsoid's radius there; HORIZALT on both axes.
        const double sin_l = o.u_bar1.dot(uz);
        const double cos2_l = 1.0 - sin_l * sin_l;
        const double a = settings.earth_a_km, b = settings.earth_b_km;
        const double e2 = 1.0 - (b * b) / (a * a);
        o.ah_km = a + settings.horizon_altitude_km;
        o.bh_km = b / std::sqrt(1.0 - e2 * cos2_l) + settings.horizon_altitude_km;
    } else {
        o.ah_km = o.bh_km = settings.moon_radius_km;  // HORIZ.6 (p. 629): no HORIZALT
    }
    // HORIZ.1 (pp. 627-629): the two tangent points in the plane's axes (x, y) = (UBAR0, UBAR1).
    const double xh = o.u_bar0.dot(r_csm_km), yh = o.u_bar1.dot(r_csm_km);
    const double big_a = (xh / o.ah_km) * (xh / o.ah_km) + (yh / o.bh_km) * (yh / o.bh_km);
    if (!(big_a > 1.0)) {
        std::ostringstream os;
        os.precision(17);
        os << "CSM position " << geometry::detail::format_vector(r_csm_km)
           << " km is on or inside the horizon section (A = " << big_a << ")";
        throw Error(ErrorCode::vehicle_inside_body, os.str());
    }
    const double f = std::sqrt(big_a - 1.0) / big_a;
    const double alpha = (o.ah_km / o.bh_km) * f * yh, beta = (o.bh_km / o.ah_km) * f * xh;
    const Eigen::Vector2d rh(xh, yh), ush(o.u_bar0.dot(us), o.u_bar1.dot(us));
    const Eigen::Vector2d t0(xh / big_a + alpha, yh / big_a - beta);
    const Eigen::Vector2d t1(xh / big_a - alpha, yh / big_a + beta);
    const double a0 = (t0 - rh).normalized().dot(ush), a1 = (t1 - rh).normalized().dot(ush);
    // p. 629: A0 - A1 < 0 -> HORIZ.3 (near T1, far T0); else near T0, far T1.
    const bool near = horizon == geometry::Horizon::near;
    const Eigen::Vector2d& t = (a0 - a1 < 0.0) == near ? t1 : t0;
    o.r_horizon_km = t.x() * o.u_bar0 + t.y() * o.u_bar1;  // HORIZ.5
    // R23.5 (p. 624) and R23.55 (p. 625).
    o.rcll_km = o.r_horizon_km - r_csm_km;
    o.range_km = o.rcll_km.norm();
    constexpr double inverse_c = 1.0 / constants::speed_of_light_km_s;
    o.u_los_apparent = (o.rcll_km / o.range_km + v_csm_km_s * inverse_c).normalized();
    o.u_star_apparent = (us + (v_csm_km_s - v_sun_wrt_earth_km_s) * inverse_c).normalized();
    const double cos_q = o.u_star_apparent.dot(o.u_los_apparent);
    const Eigen::Vector3d toward_star = o.u_star_apparent - cos_q * o.u_los_apparent;
    const double sin_q = toward_star.norm();
    if (!(sin_q > 1e-12)) {
        throw Error(ErrorCode::degenerate_geometry,
                    "the star lies on the horizon line of sight (Q = 0): the b-vector is undefined");
    }
    o.q_rad = std::atan2(sin_q, cos_q);
    o.b = toward_star / sin_q;
    return o;
}

double OnboardReplay::largest_normalized_residual() const {
    double largest = 0.0;
    for (const OnboardUpdate& u : updates) {
        if (u.incorporated) largest = std::fmax(largest, std::fabs(u.delta_q_m) / u.predicted_sigma_m);
    }
    return largest;
}

std::optional<std::string> OnboardReplay::suspect() const {
    if (!(final_at_epoch.r_km.allFinite() && final_at_epoch.v_km_s.allFinite()))
        return std::string("the replay's final vector is not finite");
    std::vector<int> cards;
    for (const OnboardUpdate& u : updates) {
        if (u.incorporated && !(std::fabs(u.delta_q_m) <= onboard_suspect_sigmas * u.predicted_sigma_m))
            cards.push_back(u.card);
    }
    if (cards.empty()) return std::nullopt;
    std::string list;
    for (std::size_t k = 0; k < cards.size() && k < 5; ++k)
        list += (k ? ", " : "") + std::to_string(cards[k]);
    if (cards.size() > 5) list += " and " + std::to_string(cards.size() - 5) + " more";
    return fmt::format(
        "{} {} with |DELTAQ| above {:g} sigma of the scatter the update predicted ({} {}; largest "
        "{:.1f} sigma): the state and W the replay started from do not explain the marks",
        cards.size(), cards.size() == 1 ? "mark" : "marks", onboard_suspect_sigmas,
        cards.size() == 1 ? "card" : "cards", list, largest_normalized_residual());
}

OnboardReplay replay_onboard(const astro::CsmEphemeris& reference, astro::Body horizon_body,
                             const std::vector<OnboardMark>& marks, const OnboardSettings& settings) {
    validate(settings);
    if (marks.empty()) throw Error(ErrorCode::invalid_argument, "onboard replay: no marks");
    for (std::size_t k = 0; k < marks.size(); ++k) {
        const OnboardMark& m = marks[k];
        if (!(std::isfinite(m.tt_s) && std::isfinite(m.measured_rad) && std::isfinite(m.weight_k) &&
              m.u_star_brcs.allFinite() && m.v_sun_wrt_earth_brcs_km_s.allFinite())) {
            throw Error(ErrorCode::non_finite_input,
                        "onboard replay, " + card_name(m) + ": non-finite mark data");
        }
        if (!(m.u_star_brcs.norm() > 0.0)) {
            throw Error(ErrorCode::invalid_argument,
                        "onboard replay, " + card_name(m) + ": the star direction is zero");
        }
        if (!(m.weight_k >= 0.0)) {
            throw Error(ErrorCode::invalid_argument, "onboard replay, " + card_name(m) + ": K must be >= 0");
        }
        if (!(m.tt_s >= reference.start_tt_s() && m.tt_s <= reference.end_tt_s())) {
            throw Error(ErrorCode::invalid_argument, "onboard replay, " + card_name(m) +
                                                         ": mark time outside the reference ephemeris' span");
        }
        if (k > 0 && !(m.tt_s >= marks[k - 1].tt_s)) {
            throw Error(ErrorCode::invalid_argument,
                        "onboard replay, " + card_name(m) + ": marks out of time order");
        }
    }

    OnboardReplay out;
    out.settings = settings;
    const double t1 = marks.front().tt_s;
    const Eigen::Vector3d pole =
        astro::body_pole_brcs(astro::Body::earth, reference.environment().brcs_from_gcrs, t1);
    // W created at the first mark (INITIALW from POINTAXS, p. 623), mapped to the epoch.
    Vector6 w_diagonal;
    w_diagonal << Eigen::Vector3d::Constant(settings.w_position_km),
        Eigen::Vector3d::Constant(settings.w_velocity_km_s);
    const Matrix6 phi1 = reference.state_transition(t1);  // throws without the STM
    Matrix6 w0 = phi1.partialPivLu().solve(Matrix6(w_diagonal.asDiagonal()));
    Vector6 dx0 = Vector6::Zero();

    out.updates.reserve(marks.size());
    for (const OnboardMark& m : marks) {
        OnboardUpdate u;
        u.card = m.card;
        u.tt_s = m.tt_s;
        u.measured_rad = m.measured_rad;
        const Matrix6 phi = reference.state_transition(m.tt_s);
        const Vector6 deviation = phi * dx0;
        // RZC relative to the sighted body (RECT.1 and the ZMEASURE shift, p. 624); VZC relative
        // to the central body, uncorrected (RECT.5, p. 630).
        const Eigen::Vector3d r_km = reference.state_brcs(horizon_body, m.tt_s).r_km + deviation.head<3>();
        const Eigen::Vector3d v_km_s = reference.central_state_brcs(m.tt_s).v_km_s + deviation.tail<3>();
        // A mark whose geometry fails is reported and left out (the CMC would have shown an
        // overflow or nonsense in N49, and the crew rejected it).
        std::optional<OnboardObservation> o;
        try {
            o = onboard_observation(horizon_body, r_km, v_km_s, m.u_star_brcs, m.v_sun_wrt_earth_brcs_km_s,
                                    pole, m.horizon, settings);
        } catch (const Error& e) {
            u.skipped = e.what();
        }
        if (o) {
            u.computed_rad = o->q_rad;
            u.range_m = 1e3 * o->range_km;
            const double delta_q_km = o->range_km * (m.measured_rad - o->q_rad);  // R23.51, p. 626
            u.delta_q_m = 1e3 * delta_q_km;
            u.variance_m2 = onboard_variance_m2(u.range_m);
            u.b.head<3>() = o->b;
            if (m.weight_k > 0.0) {
                // The Potter update in epoch coordinates: b0 = Phi' b, W0 and dx0 at t0.
                const Vector6 b0 = phi.transpose() * u.b;
                u.predicted_sigma_m =
                    1e3 * std::sqrt((w0.transpose() * b0).squaredNorm() + 1e-6 * u.variance_m2);
                const Vector6 step0 = estimation::potter_update(w0, b0, delta_q_km, 1e-6 * u.variance_m2);
                dx0 += step0;
                u.correction = phi * step0;
                u.incorporated = true;
            } else {
                u.skipped = "K = 0";
            }
        }
        const Matrix6 w = phi * w0;
        u.sigmas_after = (w * w.transpose()).diagonal().cwiseSqrt();
        out.updates.push_back(std::move(u));
    }

    out.final_tt_s = marks.back().tt_s;
    const Vector6 final_deviation = reference.state_transition(out.final_tt_s) * dx0;
    out.final_at_last_mark = reference.central_state_brcs(out.final_tt_s);
    out.final_at_last_mark.r_km += final_deviation.head<3>();
    out.final_at_last_mark.v_km_s += final_deviation.tail<3>();
    out.final_at_epoch = reference.vector().brcs;
    out.final_at_epoch.r_km += dx0.head<3>();
    out.final_at_epoch.v_km_s += dx0.tail<3>();
    out.covariance_at_epoch = w0 * w0.transpose();
    return out;
}

}  // namespace starhorizon::processing
