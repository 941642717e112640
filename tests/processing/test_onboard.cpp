// The replay of the CMC's P23 incorporation (processing/onboard.hpp) against independent
// references: the Potter update against the batch weighted least squares with a priori; P23's
// horizon section against the library's ellipsoid limb where the two must agree (a meridian
// sighting plane on the Earth, any on the Moon); the b-vector against central differences of Q;
// and a simulated translunar batch (truth by the predictor, marks by the onboard model at a true
// horizon altitude), replayed with the right and with a wrong HORIZALT.
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/geometry/observation.hpp"
#include "starhorizon/processing/onboard.hpp"

#include "support.hpp"

namespace sh = starhorizon;
namespace a = sh::astro;
namespace g = sh::geometry;
using sh::astro::Matrix6;
using sh::astro::Vector6;

namespace {

namespace tol = sh::test::tol;
constexpr double hour = 3600.0;

// The recursive Potter updates against the batch solution, relative: 12 updates of an O(1),
// well-conditioned problem, each a few roundings of its 6 x 6 products; the batch's own inverse
// (condition number 26) as much. 1.3e-15 seen; the bar leaves room for other compilers' rounding.
constexpr double potter_against_batch = 1e-10;
// P23's section against the library's limb where they must agree (rad and relative positions):
// both are closed forms or a converged Newton iteration (1e-12 conditions) of the same point;
// positions of 1e5 km round at 1e-11 km, over lines of sight of 1e4 km. Seen: 6e-16 rad, 2e-15.
constexpr double same_limb_rad = 1e-12;

// Fixed-seed random geometry, one generator a test (so that each test's cases do not depend on
// which tests ran before it), portable: 53-bit uniforms, StandardNormal's normal deviates.
class Random {
public:
    explicit Random(std::uint64_t seed) : engine_(seed) {}
    double uniform(double lo, double hi) {
        return lo + (hi - lo) * static_cast<double>(engine_() >> 11) * 0x1.0p-53;
    }
    Eigen::Vector3d unit() {
        sh::detail::StandardNormal normal(engine_());
        return Eigen::Vector3d(normal(), normal(), normal()).normalized();
    }
    Eigen::Matrix3d rotation() {
        return Eigen::AngleAxisd(uniform(0.0, 2.0 * sh::constants::pi), unit()).toRotationMatrix();
    }

private:
    std::mt19937_64 engine_;
};

// ---------------------------------------------------------------------------------------------
// 1. The Potter update is the Kalman update: recursive = batch least squares with a priori.

TEST(OnboardPotter, RecursiveUpdatesEqualTheBatchLeastSquaresWithApriori) {
    sh::detail::StandardNormal normal(7);
    Matrix6 w0;
    for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) w0(i, j) = (i == j ? 1.0 : 0.0) + 0.3 * normal();
    }
    Vector6 x0, x_true;
    for (int i = 0; i < 6; ++i) {
        x0(i) = normal();
        x_true(i) = x0(i) + normal();
    }
    const int n = 12;
    Matrix6 w = w0;
    Vector6 x = x0;
    const Matrix6 p0 = w0 * w0.transpose();
    Matrix6 information = p0.inverse();
    Vector6 rhs = information * x0;
    for (int j = 0; j < n; ++j) {
        Vector6 b;
        for (int i = 0; i < 6; ++i) b(i) = normal();
        const double alpha = 0.5 + 0.1 * j;
        const double y = b.dot(x_true) + std::sqrt(alpha) * normal();
        x += sh::estimation::potter_update(w, b, y - b.dot(x), alpha);
        information += b * b.transpose() / alpha;
        rhs += b * y / alpha;
    }
    const Matrix6 p_batch = information.inverse();
    const Vector6 x_batch = p_batch * rhs;
    EXPECT_LE((x - x_batch).norm() / x_batch.norm(), potter_against_batch);
    EXPECT_LE((w * w.transpose() - p_batch).norm() / p_batch.norm(), potter_against_batch);
}

TEST(OnboardPotter, OneUpdateIsTheKalmanCovarianceUpdate) {
    // The Apollo 11 load's W (km, km/s) and a P23-like b-vector and variance (km^2).
    Matrix6 w = Matrix6::Zero();
    w.diagonal() << 9.152, 9.152, 9.152, 9.144e-3, 9.144e-3, 9.144e-3;
    const Matrix6 e = w * w.transpose();
    Vector6 b = Vector6::Zero();
    b.head<3>() = Eigen::Vector3d(0.3, -0.8, 0.52).normalized();
    const double alpha = 1e-6 * sh::processing::onboard_variance_m2(4.0e7);  // 40,000 km
    const double residual = 2.5;                                             // km
    const Vector6 dx = sh::estimation::potter_update(w, b, residual, alpha);
    const double s = b.dot(e * b) + alpha;
    const Matrix6 e_kalman = e - (e * b) * (e * b).transpose() / s;
    EXPECT_LE((w * w.transpose() - e_kalman).norm() / e_kalman.norm(), tol::closed_form);
    EXPECT_LE((dx - e * b * residual / s).norm() / dx.norm(), tol::closed_form);
    sh::test::expect_error([&] { sh::estimation::potter_update(w, b, 1.0, 0.0); },
                           sh::ErrorCode::invalid_argument, "variance");
}

TEST(OnboardVariance, IsTheFlightProgramsTrunvarAndOneNauticalMileSquared) {
    // P20-P25.agc p. 631: TRUNVAR 2.5E-9, VARSUBL3 3.4299040E+6 (= 1852^2).
    EXPECT_DOUBLE_EQ(sh::processing::onboard_variance_m2(0.0), 1852.0 * 1852.0);
    EXPECT_DOUBLE_EQ(sh::processing::onboard_variance_m2(4.0e7), 1.6e15 * 2.5e-9 + 1852.0 * 1852.0);
}

// ---------------------------------------------------------------------------------------------
// 2. P23's horizon against the library's limb.

// A star at `angle_from_nadir` from the direction to the body centre, turned about the axis
// `axis` (normal to r).
Eigen::Vector3d star_from_nadir(const Eigen::Vector3d& r, const Eigen::Vector3d& axis,
                                double angle_from_nadir) {
    return Eigen::AngleAxisd(angle_from_nadir, axis.normalized()) * (-r.normalized());
}

TEST(OnboardGeometry, EarthSectionIsTheLibrarysSpheroidLimbInAMeridianPlane) {
    Random rnd(101);
    // The sighting plane holds the pole: the CMC's section (a + h, GETERAD(1) + h = b + h) is the
    // spheroid (a + h, a + h, b + h)'s meridian, and the limb point of the star's plane is, by the
    // symmetry, the library's method-1 point. Velocities equal (V - VESO = 0: the star
    // unaberrated, as the Sighting's U; the horizon aberrated by V in both).
    const sh::processing::OnboardSettings base;
    const g::Ellipsoid fischer(base.earth_a_km, base.earth_a_km, base.earth_b_km);
    int cases = 0;
    for (const double h : {0.0, 18.0, 28.0, 40.0}) {
        for (const double latitude_deg : {0.0, 23.0, -41.0, 67.0}) {
            for (const double distance_km : {12000.0, 45000.0, 180000.0}) {
                for (const double side : {1.0, -1.0}) {
                    for (const g::Horizon horizon : {g::Horizon::near, g::Horizon::far}) {
                        const double lat = latitude_deg * sh::constants::deg_to_rad,
                                     lon = rnd.uniform(-3.0, 3.0);
                        const Eigen::Vector3d r_bf =
                            distance_km * Eigen::Vector3d(std::cos(lat) * std::cos(lon),
                                                          std::cos(lat) * std::sin(lon), std::sin(lat));
                        const Eigen::Vector3d east(-std::sin(lon), std::cos(lon), 0.0);
                        // Turned about the east axis: the star stays in the meridian plane.
                        const double angular_radius = std::asin(base.earth_a_km / distance_km);
                        const Eigen::Vector3d u_bf =
                            star_from_nadir(r_bf, side * east, angular_radius + rnd.uniform(0.1, 0.9));
                        const Eigen::Vector3d v_bf(rnd.uniform(-3, 3), rnd.uniform(-3, 3),
                                                   rnd.uniform(-3, 3));
                        const Eigen::Matrix3d brcs_from_bf = rnd.rotation();
                        sh::processing::OnboardSettings settings = base;
                        settings.horizon_altitude_km = h;
                        const sh::processing::OnboardObservation o = sh::processing::onboard_observation(
                            a::Body::earth, brcs_from_bf * r_bf, brcs_from_bf * v_bf, brcs_from_bf * u_bf,
                            brcs_from_bf * v_bf, brcs_from_bf * Eigen::Vector3d::UnitZ(), horizon, settings);
                        const g::ComputedObservation lib =
                            g::computed_observation_method1(fischer, h, 0.0, {r_bf, v_bf, u_bf, horizon});
                        EXPECT_NEAR(o.q_rad, lib.m_rad, same_limb_rad)
                            << h << " " << latitude_deg << " " << distance_km;
                        EXPECT_LE(sh::test::relative_difference(brcs_from_bf.transpose() * o.r_horizon_km,
                                                                lib.r_horizon_km),
                                  same_limb_rad);
                        EXPECT_NEAR(o.bh_km, base.earth_b_km + h, 1e-9);
                        ++cases;
                    }
                }
            }
        }
    }
    EXPECT_EQ(cases, 192);
}

TEST(OnboardGeometry, MoonCircleIsTheLibrarysSphereLimbInAnyOrientation) {
    Random rnd(102);
    const sh::processing::OnboardSettings settings;  // HORIZALT 28 km: not used for the Moon
    const g::Ellipsoid moon = g::Ellipsoid::sphere(settings.moon_radius_km);
    double worst = 0.0;
    for (int k = 0; k < 200; ++k) {
        const Eigen::Vector3d r = rnd.uniform(2000.0, 80000.0) * rnd.unit();
        const Eigen::Vector3d axis = r.cross(rnd.unit());
        const double angular_radius = std::asin(settings.moon_radius_km / r.norm());
        const Eigen::Vector3d u = star_from_nadir(r, axis, rnd.uniform(angular_radius + 0.02, 3.0));
        const Eigen::Vector3d v(rnd.uniform(-2, 2), rnd.uniform(-2, 2), rnd.uniform(-2, 2));
        const Eigen::Vector3d v_sun(rnd.uniform(-30, 30), rnd.uniform(-30, 30), rnd.uniform(-30, 30));
        const g::Horizon horizon = k % 2 ? g::Horizon::far : g::Horizon::near;
        const sh::processing::OnboardObservation o =
            sh::processing::onboard_observation(a::Body::moon, r, v, u, v_sun, rnd.unit(), horizon, settings);
        // Both limb points from the unaberrated star (the library's U, the CMC's US): the same point.
        // Q against the library's m with VESO = V (USSTAR = US, the library's U), and USSTAR's
        // formula with any VESO.
        const g::ComputedObservation lib =
            g::computed_observation_method1(moon, 0.0, 0.0, {r, v, u, horizon});
        const sh::processing::OnboardObservation o_plain =
            sh::processing::onboard_observation(a::Body::moon, r, v, u, v, rnd.unit(), horizon, settings);
        worst = std::fmax(worst, std::fabs(o_plain.q_rad - lib.m_rad));
        EXPECT_LE(sh::test::relative_difference(o.r_horizon_km, lib.r_horizon_km), same_limb_rad);
        EXPECT_NEAR(o.ah_km, settings.moon_radius_km, 0.0);
        // USSTAR = unit(US + (V - VESO)/c).
        EXPECT_LE(
            (o.u_star_apparent - (u + (v - v_sun) / sh::constants::speed_of_light_km_s).normalized()).norm(),
            tol::few_roundings);
    }
    EXPECT_LE(worst, same_limb_rad);
}

TEST(OnboardGeometry, EarthSectionAgainstTheSpheroidLimbInObliquePlanes) {
    Random rnd(103);
    // Out of the meridian the two differ, by the CMC's choice of limb point: the tangent point in
    // the plane of the star and the centre, where the library takes the point of the limb at
    // which the star-limb angle is stationary (its minimum for a near horizon, its maximum for a
    // far one). Both points are on the limb, so the CMC's Q is above the library's for a near
    // horizon and below for a far one, up to the other difference, HORIZALT added to GETERAD's
    // radius rather than the augmented spheroid's section (section_km below, 0.12 m at 28 km).
    const sh::processing::OnboardSettings settings;
    const double a0 = settings.earth_a_km, b0 = settings.earth_b_km, h = settings.horizon_altitude_km;
    const double e2 = 1.0 - (b0 * b0) / (a0 * a0), e2_h = 1.0 - std::pow((b0 + h) / (a0 + h), 2);
    double section_km = 0.0;
    for (int i = 0; i <= 1000; ++i) {
        const double c2 = std::pow(std::cos(i * sh::constants::pi / 2000.0), 2);
        section_km = std::fmax(section_km, std::fabs((b0 + h) / std::sqrt(1.0 - e2_h * c2) -
                                                     (b0 / std::sqrt(1.0 - e2 * c2) + h)));
    }
    EXPECT_LT(section_km, 2e-4);
    const g::Ellipsoid fischer(a0, a0, b0);
    double worst_km = 0.0;
    for (int k = 0; k < 300; ++k) {
        const Eigen::Vector3d r = rnd.uniform(10000.0, 150000.0) * rnd.unit();
        const Eigen::Vector3d axis = r.cross(rnd.unit());
        const Eigen::Vector3d u = star_from_nadir(r, axis, std::asin(a0 / r.norm()) + rnd.uniform(0.05, 1.0));
        const g::Horizon horizon = k % 2 ? g::Horizon::far : g::Horizon::near;
        const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
        const sh::processing::OnboardObservation o = sh::processing::onboard_observation(
            a::Body::earth, r, zero, u, zero, Eigen::Vector3d::UnitZ(), horizon, settings);
        const g::ComputedObservation lib =
            g::computed_observation_method1(fischer, h, 0.0, {r, zero, u, horizon});
        const double above = horizon == g::Horizon::near ? o.q_rad - lib.m_rad : lib.m_rad - o.q_rad;
        EXPECT_GE(above, -(section_km / o.range_km + same_limb_rad));
        worst_km = std::fmax(worst_km, std::fabs(o.q_rad - lib.m_rad) * o.range_km);
    }
    // Measured: 49 m at the limb (|RCLL| |dQ|), some microradians at 10,000 km.
    EXPECT_LE(worst_km, 0.1);
}

// Q at a displaced CSM position, everything else held.
double q_at(a::Body body, const Eigen::Vector3d& r, const Eigen::Vector3d& v, const Eigen::Vector3d& u,
            const Eigen::Vector3d& v_sun, const Eigen::Vector3d& pole, g::Horizon horizon,
            const sh::processing::OnboardSettings& s) {
    return sh::processing::onboard_observation(body, r, v, u, v_sun, pole, horizon, s).q_rad;
}
Eigen::Vector3d range_times_dq_dr(a::Body body, const Eigen::Vector3d& r, const Eigen::Vector3d& v,
                                  const Eigen::Vector3d& u, const Eigen::Vector3d& v_sun,
                                  const Eigen::Vector3d& pole, g::Horizon horizon,
                                  const sh::processing::OnboardSettings& s, double step_km) {
    const double range = sh::processing::onboard_observation(body, r, v, u, v_sun, pole, horizon, s).range_km;
    Eigen::Vector3d grad;
    for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d d = step_km * Eigen::Vector3d::Unit(i);
        grad(i) = (q_at(body, r + d, v, u, v_sun, pole, horizon, s) -
                   q_at(body, r - d, v, u, v_sun, pole, horizon, s)) /
                  (2.0 * step_km);
    }
    return range * grad;
}

TEST(OnboardGeometry, BVectorIsRangeTimesDqDrOfTheCsmPosition) {
    Random rnd(104);
    // b = |RCLL| dQ/dr (not d(|RCLL| Q)/dr): without aberration exactly so in the sighting plane,
    // the tangent point sliding along the line of sight; normal to the plane b is 0, where dQ/dr
    // is 0 for the Moon's circle and, for the Earth, the turn of BH with the plane's tilt.
    const sh::processing::OnboardSettings settings;
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    for (int k = 0; k < 40; ++k) {
        for (const a::Body body : {a::Body::moon, a::Body::earth}) {
            const double radius = body == a::Body::moon ? settings.moon_radius_km : settings.earth_a_km;
            const Eigen::Vector3d r = rnd.uniform(4.0, 40.0) * radius * rnd.unit();
            const double angular_radius = std::asin(radius / r.norm());
            const Eigen::Vector3d u =
                star_from_nadir(r, r.cross(rnd.unit()), angular_radius + rnd.uniform(0.05, 1.0));
            const g::Horizon horizon = k % 2 ? g::Horizon::far : g::Horizon::near;
            const Eigen::Vector3d pole = Eigen::Vector3d::UnitZ();
            const sh::processing::OnboardObservation o =
                sh::processing::onboard_observation(body, r, zero, u, zero, pole, horizon, settings);
            const Eigen::Vector3d fd =
                range_times_dq_dr(body, r, zero, u, zero, pole, horizon, settings, 1e-2);
            const Eigen::Vector3d in_plane_fd = fd - fd.dot(o.u_bar2) * o.u_bar2;
            EXPECT_LE((o.b - in_plane_fd).norm(), tol::finite_difference) << to_string(body);
            EXPECT_NEAR(o.b.dot(o.u_bar2), 0.0, tol::few_roundings);
            EXPECT_NEAR(o.b.norm(), 1.0, tol::few_roundings);
            // Q increases along +b: the sign DELTAQ = |RCLL| (theta - Q) needs.
            EXPECT_GT(q_at(body, r + 1.0 * o.b, zero, u, zero, pole, horizon, settings), o.q_rad);
            if (body == a::Body::moon) {
                EXPECT_LE(std::fabs(fd.dot(o.u_bar2)), tol::finite_difference);
            } else {
                // A km normal to the plane turns it about US by 1/(|r| sin(US, r)) rad, and L by
                // at most as much; GETERAD's BH turns by at most max |dr/dL| = 21.3821 km a
                // radian ((a - b) to 6e-6), and the tangent line by at most dBH / |RCLL|. 0.96 of
                // this first-order bound is reached.
                EXPECT_LE(std::fabs(fd.dot(o.u_bar2)),
                          1.0001 * (settings.earth_a_km - settings.earth_b_km) / r.cross(u).norm());
            }
        }
    }
}

TEST(OnboardGeometry, BVectorWithAberrationIsWithinVOverCOfRangeTimesDqDr) {
    Random rnd(105);
    const sh::processing::OnboardSettings settings;
    // b neglects the aberration's partials: |b - |RCLL| dQ/dr| is of order v/c, over sin Q (the
    // star's aberration, normal to the line of sight, against its angle) and sin(US, r) (the
    // plane's turn, about US, for a km normal to it). In units of that bound:
    double worst = 0.0;
    for (int k = 0; k < 40; ++k) {
        const Eigen::Vector3d r = rnd.uniform(4.0, 40.0) * settings.moon_radius_km * rnd.unit();
        const double angular_radius = std::asin(settings.moon_radius_km / r.norm());
        const Eigen::Vector3d u =
            star_from_nadir(r, r.cross(rnd.unit()), angular_radius + rnd.uniform(0.05, 1.0));
        const Eigen::Vector3d v = 10.0 * rnd.unit();  // km/s
        const Eigen::Vector3d v_sun = 30.0 * rnd.unit();
        const g::Horizon horizon = k % 2 ? g::Horizon::far : g::Horizon::near;
        const Eigen::Vector3d pole = Eigen::Vector3d::UnitZ();
        const sh::processing::OnboardObservation o =
            sh::processing::onboard_observation(a::Body::moon, r, v, u, v_sun, pole, horizon, settings);
        const Eigen::Vector3d fd =
            range_times_dq_dr(a::Body::moon, r, v, u, v_sun, pole, horizon, settings, 1e-2);
        const double v_over_c = (v.norm() + (v - v_sun).norm()) / sh::constants::speed_of_light_km_s;
        const double geometry = std::sin(o.q_rad) * r.normalized().cross(u).norm();
        worst = std::fmax(worst, (o.b - fd).norm() / v_over_c * geometry);
    }
    EXPECT_LE(worst, 1.0);  // 0.2 measured
}

TEST(OnboardGeometry, OneIncorporationReducesTheResidualByAlphaOverA) {
    Random rnd(106);
    // DELTAQ's sign against b's: from a CSM 5 km off, one update moves the state so that the
    // residual at the corrected position is the first-order prediction, DELTAQ alpha / a.
    const sh::processing::OnboardSettings settings;
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero(), pole = Eigen::Vector3d::UnitZ();
    for (int k = 0; k < 20; ++k) {
        const a::Body body = k % 2 ? a::Body::earth : a::Body::moon;
        const double radius = body == a::Body::moon ? settings.moon_radius_km : settings.earth_a_km;
        const Eigen::Vector3d r_true = rnd.uniform(4.0, 20.0) * radius * rnd.unit();
        const Eigen::Vector3d u = star_from_nadir(r_true, r_true.cross(rnd.unit()),
                                                  std::asin(radius / r_true.norm()) + rnd.uniform(0.1, 1.0));
        const g::Horizon horizon = k % 4 < 2 ? g::Horizon::near : g::Horizon::far;
        const double theta = q_at(body, r_true, zero, u, zero, pole, horizon, settings);
        const Eigen::Vector3d r = r_true + 5.0 * rnd.unit();
        const sh::processing::OnboardObservation o =
            sh::processing::onboard_observation(body, r, zero, u, zero, pole, horizon, settings);
        const double delta_q_km = o.range_km * (theta - o.q_rad);
        const double alpha = 1e-6 * sh::processing::onboard_variance_m2(1e3 * o.range_km);
        Matrix6 w = Matrix6::Zero();
        w.diagonal() << 9.152, 9.152, 9.152, 9.144e-3, 9.144e-3, 9.144e-3;
        Vector6 b = Vector6::Zero();
        b.head<3>() = o.b;
        const double a_term = b.dot(w * w.transpose() * b) + alpha;
        const Vector6 dx = sh::estimation::potter_update(w, b, delta_q_km, alpha);
        const sh::processing::OnboardObservation after = sh::processing::onboard_observation(
            body, r + dx.head<3>(), zero, u, zero, pole, horizon, settings);
        const double residual_after_km = after.range_km * (theta - after.q_rad);
        EXPECT_LT(std::fabs(residual_after_km), 0.5 * std::fabs(delta_q_km));
        // Up to the second-order terms, |dx|^2 / |RCLL|.
        EXPECT_NEAR(residual_after_km, delta_q_km * alpha / a_term, dx.head<3>().squaredNorm() / o.range_km);
    }
}

TEST(OnboardGeometry, DegenerateSightingsAreNamed) {
    const sh::processing::OnboardSettings s;
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero(), z = Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d r(40000.0, 0.0, 0.0);
    sh::test::expect_error(
        [&] {
            sh::processing::onboard_observation(a::Body::earth, r, zero, -r, zero, z, g::Horizon::near, s);
        },
        sh::ErrorCode::star_along_radius, "parallel to the CSM radius");
    // The star and the CSM in the equator: the plane normal to the pole.
    sh::test::expect_error(
        [&] {
            sh::processing::onboard_observation(a::Body::earth, r, zero, Eigen::Vector3d(-0.9, 0.3, 0.0),
                                                zero, z, g::Horizon::near, s);
        },
        sh::ErrorCode::degenerate_geometry, "normal to the Earth's pole");
    sh::test::expect_error(
        [&] {
            sh::processing::onboard_observation(a::Body::earth, Eigen::Vector3d(6000.0, 0.0, 1000.0), zero,
                                                Eigen::Vector3d(0.0, 0.6, 0.8), zero, z, g::Horizon::near, s);
        },
        sh::ErrorCode::vehicle_inside_body, "inside the horizon section");
}

// ---------------------------------------------------------------------------------------------
// 3. A simulated translunar batch.

struct Batch {
    std::shared_ptr<const a::CsmEphemeris> truth, reference;
    std::vector<sh::processing::OnboardMark> marks;
    a::CsmVector true_vector;
};

// The truth: a translunar coast from an injection-like perigee; the onboard vector two hours
// later, off by a few km and tenths of m/s; 20 marks from 2.5 to 9.2 h (46,000 to 112,000 km),
// alternately near and far, their sighting planes turned about the vertical mark by mark.
// Measured angles from the onboard model at the true state, with h = 24 km and 20 microrad of
// fixed-seed noise.
Batch simulated_batch(double true_h_km) {
    const a::PredictorEnvironment& env = sh::test::bundled_environment();
    Batch batch;
    const double perigee_tt = a::tt_from_utc({{1968, 12, 21}, 15 * hour + 47 * 60.0});
    a::CsmVector perigee;
    perigee.epoch_tt_s = perigee_tt;
    perigee.brcs.r_km = Eigen::Vector3d(6700.0, 0.0, 0.0);
    perigee.brcs.v_km_s = Eigen::Vector3d(0.0, 10.83 * std::cos(0.5), 10.83 * std::sin(0.5));
    const double epoch = perigee_tt + 2.0 * hour;
    const a::CsmEphemeris from_perigee(perigee, perigee_tt, perigee_tt + 10.0 * hour, env);
    batch.true_vector.epoch_tt_s = epoch;
    batch.true_vector.brcs = from_perigee.central_state_brcs(epoch);
    a::PredictorSettings stm;
    stm.state_transition = true;
    const double end = epoch + 8.0 * hour;
    batch.truth = std::make_shared<const a::CsmEphemeris>(batch.true_vector, epoch, end, env);
    a::CsmVector onboard = batch.true_vector;
    onboard.brcs.r_km += Eigen::Vector3d(3.0, -4.0, 2.0);
    onboard.brcs.v_km_s += Eigen::Vector3d(0.3e-3, 0.2e-3, -0.4e-3);
    batch.reference = std::make_shared<const a::CsmEphemeris>(onboard, epoch, end, env, stm);

    sh::processing::OnboardSettings truth_settings;
    truth_settings.horizon_altitude_km = true_h_km;
    sh::detail::StandardNormal noise(23);
    const Eigen::Vector3d pole = a::body_pole_brcs(a::Body::earth, env.brcs_from_gcrs, epoch + 0.5 * hour);
    for (int k = 0; k < 20; ++k) {
        sh::processing::OnboardMark m;
        m.card = 10 + k;
        m.tt_s = epoch + 0.5 * hour + k * 0.35 * hour;
        const a::StateVector x = batch.truth->central_state_brcs(m.tt_s);
        const a::StateVector sun = env.ephemeris->state(a::SolarBody::sun, a::SolarBody::earth, m.tt_s);
        m.v_sun_wrt_earth_brcs_km_s = env.brcs_from_gcrs * sun.v_km_s;
        // The plane turned by 67 deg a mark about the vertical, the star 0.15-0.55 rad above the
        // limb.
        const Eigen::Vector3d across = x.r_km.cross(pole).normalized();
        const Eigen::Vector3d axis =
            Eigen::AngleAxisd(67.0 * sh::constants::deg_to_rad * k, x.r_km.normalized()) * across;
        const double angular_radius = std::asin(truth_settings.earth_a_km / x.r_km.norm());
        m.u_star_brcs = star_from_nadir(x.r_km, axis, angular_radius + 0.15 + 0.02 * k);
        m.horizon = k % 2 ? g::Horizon::far : g::Horizon::near;
        const sh::processing::OnboardObservation o =
            sh::processing::onboard_observation(a::Body::earth, x.r_km, x.v_km_s, m.u_star_brcs,
                                                m.v_sun_wrt_earth_brcs_km_s, pole, m.horizon, truth_settings);
        m.measured_rad = o.q_rad + 20e-6 * noise();
        batch.marks.push_back(m);
    }
    return batch;
}

double position_error_km(const Batch& batch, const sh::processing::OnboardReplay& replay) {
    return (replay.final_at_last_mark.r_km - batch.truth->central_state_brcs(replay.final_tt_s).r_km).norm();
}

// RMS of DELTAQ (m) of every mark at the vector `v` (no incorporation: K = 0 throughout).
double rms_residual_m(const Batch& batch, const a::CsmVector& v, double h_km) {
    a::PredictorSettings stm;
    stm.state_transition = true;
    const a::CsmEphemeris eph(v, batch.reference->start_tt_s(), batch.reference->end_tt_s(),
                              sh::test::bundled_environment(), stm);
    std::vector<sh::processing::OnboardMark> marks = batch.marks;
    for (sh::processing::OnboardMark& m : marks) m.weight_k = 0.0;
    sh::processing::OnboardSettings s;
    s.horizon_altitude_km = h_km;
    const sh::processing::OnboardReplay r = sh::processing::replay_onboard(eph, a::Body::earth, marks, s);
    double sum = 0.0;
    for (const sh::processing::OnboardUpdate& u : r.updates) sum += u.delta_q_m * u.delta_q_m;
    return std::sqrt(sum / static_cast<double>(r.updates.size()));
}

TEST(OnboardReplay, RightHorizonAltitudeShrinksTheErrorAndTheResiduals) {
    const Batch batch = simulated_batch(24.0);
    sh::processing::OnboardSettings right;
    right.horizon_altitude_km = 24.0;
    const sh::processing::OnboardReplay good =
        sh::processing::replay_onboard(*batch.reference, a::Body::earth, batch.marks, right);
    ASSERT_EQ(good.updates.size(), batch.marks.size());
    for (const sh::processing::OnboardUpdate& u : good.updates) EXPECT_TRUE(u.incorporated) << u.skipped;
    EXPECT_EQ(good.final_tt_s, batch.marks.back().tt_s);
    // The vector's error at the last mark: 20.5 km before (mostly the 0.54 m/s over 8.5 h), 13.2 km
    // after, within the replay's own sigmas there (RSS 30 km: 20 marks of 3-6 km sigma each, the
    // CMC's variance).
    const double before_km = (batch.reference->central_state_brcs(good.final_tt_s).r_km -
                              batch.truth->central_state_brcs(good.final_tt_s).r_km)
                                 .norm();
    const double after_km = position_error_km(batch, good);
    EXPECT_LT(after_km, 0.8 * before_km);
    EXPECT_LT(after_km, 2.0 * good.updates.back().sigmas_after.head<3>().norm());
    // The residuals of every mark at the replay's final vector against those at the first
    // (RMS 3.9 km before, 1.0 km after; the noise is 20 microrad, 0.9-2.2 km).
    a::CsmVector after = batch.reference->vector();
    after.brcs = good.final_at_epoch;
    EXPECT_LT(rms_residual_m(batch, after, 24.0),
              0.5 * rms_residual_m(batch, batch.reference->vector(), 24.0));
    // The sigmas at the last mark against W0 (9.15 km and 9.1 m/s an axis) mapped there without
    // any mark: the marks have brought each position sigma down.
    std::vector<sh::processing::OnboardMark> none = batch.marks;
    for (sh::processing::OnboardMark& m : none) m.weight_k = 0.0;
    const sh::processing::OnboardReplay prior =
        sh::processing::replay_onboard(*batch.reference, a::Body::earth, none, right);
    for (int i = 0; i < 3; ++i) {
        EXPECT_LT(good.updates.back().sigmas_after(i), 0.5 * prior.updates.back().sigmas_after(i)) << i;
    }
}

TEST(OnboardReplay, WrongHorizonAltitudeBiasesTheRange) {
    // HORIZALT 6 km low makes the Earth look too small for its angles: the CMC puts the CSM
    // closer, by about r dh / R (104 km at 111,000 km; 139 km measured, W and the arc sharing it
    // out), ten times the error with the right altitude.
    const Batch batch = simulated_batch(24.0);
    sh::processing::OnboardSettings right, wrong;
    right.horizon_altitude_km = 24.0;
    wrong.horizon_altitude_km = 18.0;
    const sh::processing::OnboardReplay good =
        sh::processing::replay_onboard(*batch.reference, a::Body::earth, batch.marks, right);
    const sh::processing::OnboardReplay bad =
        sh::processing::replay_onboard(*batch.reference, a::Body::earth, batch.marks, wrong);
    const double err_good = position_error_km(batch, good), err_bad = position_error_km(batch, bad);
    EXPECT_GT(err_bad, 5.0 * err_good);  // 152 km against 13 km
    const Eigen::Vector3d shift = bad.final_at_last_mark.r_km - good.final_at_last_mark.r_km;
    const Eigen::Vector3d up = good.final_at_last_mark.r_km.normalized();
    const double r_dh_over_r = good.final_at_last_mark.r_km.norm() * 6.0 / (right.earth_a_km + 24.0);
    EXPECT_LT(shift.dot(up), -0.5 * r_dh_over_r);
    EXPECT_GT(shift.dot(up), -2.0 * r_dh_over_r);
    EXPECT_GT(std::fabs(shift.dot(up)), 0.9 * shift.norm());
}

TEST(OnboardReplay, LinearizedReplayAgreesWithTheRepredictedVector) {
    // The replay's vector at the last mark, x_ref + Phi dx0, against the predictor's trajectory
    // of the corrected vector: the second-order terms of a correction of a few km and tenths of
    // m/s over 8.5 h (0.08 m and 5e-9 km/s measured).
    const Batch batch = simulated_batch(24.0);
    sh::processing::OnboardSettings right;
    right.horizon_altitude_km = 24.0;
    const sh::processing::OnboardReplay good =
        sh::processing::replay_onboard(*batch.reference, a::Body::earth, batch.marks, right);
    a::CsmVector after = batch.reference->vector();
    after.brcs = good.final_at_epoch;
    EXPECT_GT((after.brcs.r_km - batch.reference->vector().brcs.r_km).norm(), 1.0);  // a real correction
    const a::CsmEphemeris repredicted(after, after.epoch_tt_s, good.final_tt_s,
                                      sh::test::bundled_environment());
    const a::StateVector x = repredicted.central_state_brcs(good.final_tt_s);
    EXPECT_LT((x.r_km - good.final_at_last_mark.r_km).norm(), 1e-3);
    EXPECT_LT((x.v_km_s - good.final_at_last_mark.v_km_s).norm(), 1e-7);
    // The covariance at the epoch is W0 W0' mapped back: Phi P0 Phi' is the last mark's.
    const Matrix6 phi = batch.reference->state_transition(good.final_tt_s);
    const Vector6 sigmas = (phi * good.covariance_at_epoch * phi.transpose()).diagonal().cwiseSqrt();
    EXPECT_LE((sigmas - good.updates.back().sigmas_after).norm() / sigmas.norm(), 1e-10);
}

TEST(OnboardReplay, WIsCreatedAtTheFirstMark) {
    // P23's first POINTAXS (ORBWFLAG clear) creates W = diag(WMIDPOS, WMIDVEL) at the mark's time.
    Batch batch = simulated_batch(24.0);
    batch.marks.front().weight_k = 0.0;
    const sh::processing::OnboardSettings settings;
    const sh::processing::OnboardReplay r =
        sh::processing::replay_onboard(*batch.reference, a::Body::earth, batch.marks, settings);
    Vector6 expected;
    expected << 9.152, 9.152, 9.152, 9.144e-3, 9.144e-3, 9.144e-3;
    // Phi (Phi^-1 W): the rounding of Phi's condition number (1e3 over the arc).
    EXPECT_LE((r.updates.front().sigmas_after - expected).norm() / expected.norm(), 1e-10);
    EXPECT_FALSE(r.updates.front().incorporated);
    EXPECT_EQ(r.updates.front().skipped, "K = 0");
    EXPECT_EQ(r.updates.front().correction, Vector6::Zero());
}

// The scatter each update expects of DELTAQ, sqrt(|W' b|^2 + VARIANCE): at the first mark W is
// diag(WMIDPOS, WMIDVEL) and b a unit position vector, so WMIDPOS^2 + VARIANCE exactly; over a
// replay with the right altitude the normalized residuals are those of a consistent filter (the
// CMC's variance is above the marks' 20 microrad, so below 1 in RMS), and the replay passes.
TEST(OnboardReplay, PredictedScatterOfAConsistentReplay) {
    const Batch batch = simulated_batch(24.0);
    sh::processing::OnboardSettings right;
    right.horizon_altitude_km = 24.0;
    const sh::processing::OnboardReplay r =
        sh::processing::replay_onboard(*batch.reference, a::Body::earth, batch.marks, right);
    const sh::processing::OnboardUpdate& first = r.updates.front();
    ASSERT_TRUE(first.incorporated);
    EXPECT_NEAR(first.predicted_sigma_m, std::sqrt(9152.0 * 9152.0 + first.variance_m2), 1e-9 * 9152.0);
    double sum = 0.0;
    for (const sh::processing::OnboardUpdate& u : r.updates) {
        ASSERT_TRUE(u.incorporated);
        EXPECT_GT(u.predicted_sigma_m, std::sqrt(u.variance_m2));  // W adds to the sextant's variance
        sum += std::pow(u.delta_q_m / u.predicted_sigma_m, 2);
    }
    EXPECT_LT(std::sqrt(sum / static_cast<double>(r.updates.size())), 1.5);
    EXPECT_LT(r.largest_normalized_residual(), sh::processing::onboard_suspect_sigmas);
    EXPECT_FALSE(r.suspect());
}

// A replay that starts 500 km off: the first mark's DELTAQ is tens of sigma of the 9 km W, and
// the replay is suspect, naming the marks.
TEST(OnboardReplay, AStartFarOffIsSuspect) {
    const Batch batch = simulated_batch(24.0);
    a::CsmVector off = batch.true_vector;
    off.brcs.r_km += 500.0 * off.brcs.r_km.normalized();
    a::PredictorSettings stm;
    stm.state_transition = true;
    const a::CsmEphemeris reference(off, batch.reference->start_tt_s(), batch.reference->end_tt_s(),
                                    sh::test::bundled_environment(), stm);
    sh::processing::OnboardSettings right;
    right.horizon_altitude_km = 24.0;
    const sh::processing::OnboardReplay r =
        sh::processing::replay_onboard(reference, a::Body::earth, batch.marks, right);
    EXPECT_GT(r.largest_normalized_residual(), 10.0);
    const std::optional<std::string> why = r.suspect();
    ASSERT_TRUE(why);
    EXPECT_NE(why->find("card"), std::string::npos) << *why;
    EXPECT_NE(why->find(std::to_string(batch.marks.front().card)), std::string::npos) << *why;
}

TEST(OnboardReplay, SkippedMarksLeaveTheStateAsIfAbsent) {
    Batch batch = simulated_batch(24.0);
    const sh::processing::OnboardSettings settings;
    std::vector<sh::processing::OnboardMark> kept;
    for (std::size_t k = 0; k < batch.marks.size(); ++k) {
        if (k == 3 || k == 11) {
            batch.marks[k].weight_k = 0.0;
        } else {
            kept.push_back(batch.marks[k]);
        }
    }
    // The first mark's geometry fails (the star along the radius): reported, W created all the same.
    const Eigen::Vector3d r0 = batch.reference->state_brcs(a::Body::earth, batch.marks.front().tt_s).r_km;
    batch.marks.front().u_star_brcs = -r0;
    kept.front().u_star_brcs = -r0;
    const sh::processing::OnboardReplay with =
        sh::processing::replay_onboard(*batch.reference, a::Body::earth, batch.marks, settings);
    const sh::processing::OnboardReplay without =
        sh::processing::replay_onboard(*batch.reference, a::Body::earth, kept, settings);
    EXPECT_FALSE(with.updates[0].incorporated);
    EXPECT_NE(with.updates[0].skipped.find("parallel to the CSM radius"), std::string::npos)
        << with.updates[0].skipped;
    for (const std::size_t k : {3, 11}) {
        EXPECT_FALSE(with.updates[k].incorporated);
        EXPECT_EQ(with.updates[k].skipped, "K = 0");
        EXPECT_GT(with.updates[k].range_m, 0.0);  // computed and reported, as the CMC's N49
        EXPECT_EQ(with.updates[k].correction, Vector6::Zero());
    }
    EXPECT_LE((with.final_at_epoch.r_km - without.final_at_epoch.r_km).norm(), 1e-9);
    EXPECT_LE((with.final_at_epoch.v_km_s - without.final_at_epoch.v_km_s).norm(), 1e-12);
    EXPECT_LE((with.covariance_at_epoch - without.covariance_at_epoch).norm(),
              1e-12 * without.covariance_at_epoch.norm());
}

TEST(OnboardReplay, MoonMarksFromTheEarthsSphereTakeRzcFromTheMoonAndVzcFromTheEarth) {
    // ZMEASURE (p. 624): RZC = r - R_moon; VZC stays the Earth-relative velocity (RECT.5,
    // p. 630). The Moon-relative velocity would move Q by 4-8e-8 rad here (the Moon's 1 km/s,
    // 3.4e-6 rad of aberration, turns both lines of sight nearly alike): enough to tell.
    const Batch batch = simulated_batch(24.0);
    const sh::processing::OnboardSettings s;
    std::vector<sh::processing::OnboardMark> marks;
    for (const std::size_t k : {0, 5, 10}) {
        sh::processing::OnboardMark m;
        m.card = static_cast<int>(k) + 1;
        m.tt_s = batch.marks[k].tt_s;
        const Eigen::Vector3d r = batch.reference->state_brcs(a::Body::moon, m.tt_s).r_km;
        m.u_star_brcs = star_from_nadir(r, r.cross(Eigen::Vector3d::UnitZ()), 0.2);
        m.weight_k = 0.0;
        marks.push_back(m);
    }
    const sh::processing::OnboardReplay replay =
        sh::processing::replay_onboard(*batch.reference, a::Body::moon, marks, s);
    const Eigen::Vector3d pole =
        a::body_pole_brcs(a::Body::earth, sh::test::bundled_environment().brcs_from_gcrs, marks.front().tt_s);
    for (std::size_t k = 0; k < marks.size(); ++k) {
        const a::StateVector moon = batch.reference->state_brcs(a::Body::moon, marks[k].tt_s);
        const a::StateVector earth = batch.reference->central_state_brcs(marks[k].tt_s);
        const sh::processing::OnboardObservation cmc =
            sh::processing::onboard_observation(a::Body::moon, moon.r_km, earth.v_km_s, marks[k].u_star_brcs,
                                                Eigen::Vector3d::Zero(), pole, marks[k].horizon, s);
        const sh::processing::OnboardObservation moon_relative =
            sh::processing::onboard_observation(a::Body::moon, moon.r_km, moon.v_km_s, marks[k].u_star_brcs,
                                                Eigen::Vector3d::Zero(), pole, marks[k].horizon, s);
        EXPECT_EQ(replay.updates[k].computed_rad, cmc.q_rad);
        EXPECT_GT(std::fabs(replay.updates[k].computed_rad - moon_relative.q_rad), 1e-8);
        EXPECT_NEAR(replay.updates[k].range_m, 1e3 * cmc.range_km, 1e-6);
    }
}

TEST(OnboardReplay, BadInputIsRefused) {
    const Batch batch = simulated_batch(24.0);
    const sh::processing::OnboardSettings s;
    const auto replay = [&](const std::vector<sh::processing::OnboardMark>& marks,
                            const sh::processing::OnboardSettings& settings) {
        return sh::processing::replay_onboard(*batch.reference, a::Body::earth, marks, settings);
    };
    sh::test::expect_error([&] { replay({}, s); }, sh::ErrorCode::invalid_argument, "no marks");
    std::vector<sh::processing::OnboardMark> swapped = batch.marks;
    std::swap(swapped[4], swapped[5]);
    sh::test::expect_error([&] { replay(swapped, s); }, sh::ErrorCode::invalid_argument,
                           "card 14: marks out of time order");
    std::vector<sh::processing::OnboardMark> late = batch.marks;
    late.back().tt_s = batch.reference->end_tt_s() + 60.0;
    sh::test::expect_error([&] { replay(late, s); }, sh::ErrorCode::invalid_argument,
                           "outside the reference");
    std::vector<sh::processing::OnboardMark> negative = batch.marks;
    negative[2].weight_k = -1.0;
    sh::test::expect_error([&] { replay(negative, s); }, sh::ErrorCode::invalid_argument, "K must be >= 0");
    std::vector<sh::processing::OnboardMark> nan = batch.marks;
    nan[2].measured_rad = std::nan("");
    sh::test::expect_error([&] { replay(nan, s); }, sh::ErrorCode::non_finite_input, "card 12");
    sh::processing::OnboardSettings no_w = s;
    no_w.w_velocity_km_s = 0.0;
    sh::test::expect_error([&] { replay(batch.marks, no_w); }, sh::ErrorCode::invalid_argument, "WMIDVEL");
    // A reference predicted without its state transition matrix.
    const a::CsmEphemeris plain(batch.reference->vector(), batch.reference->start_tt_s(),
                                batch.reference->end_tt_s(), sh::test::bundled_environment());
    sh::test::expect_error([&] { sh::processing::replay_onboard(plain, a::Body::earth, batch.marks, s); },
                           sh::ErrorCode::invalid_argument, "state transition");
}

}  // namespace
