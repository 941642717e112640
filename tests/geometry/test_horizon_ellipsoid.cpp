// Method 1 on ellipsoids: the three limb conditions on thousands of fixed-seed random geometries,
// the sphere limit, the Fischer Earth, strongly triaxial bodies against a dense scan of the limb,
// spin invariance, and method 1 = method 2 when U' lies in method 1's measurement plane.
#include <limits>
#include <vector>

#include "support.hpp"

namespace sh = starhorizon;
namespace g = sh::geometry;
using sh::test::Random;

namespace {

// The Newton point is the scan's extremum, not merely near it: its star-limb angle (up to pi) may
// pass the scan's by rounding only, about twenty units in the last place of pi.
constexpr double extremum_angle_rad = 1e-14;
// Where the scan puts the point, relative to the body's size: along the limb the angle is flat at
// the extremum, so the golden-section search pins the point only to about the square root of the
// angle's rounding, 1e-8 to 1e-6 of the radius; 1e-5.
constexpr double scan_point = 1e-5;
// A flattening f moves the limb point by O(f a): ten times f a.
constexpr double sphere_limit_factor = 10.0;
// Turning Rv, V and U by a rotation carries its rounding (1.1e-16, relative) into the Newton
// solve: the same iterations, the point and dm/dh to a hundred roundings of it.
constexpr double spin_invariance = 1e-13;  // relative
// Method 2 on method 1's own point: m is stationary along the limb, so what separates the two
// solves (each stopped within NewtonSettings' step tolerance) enters it only as rounding.
constexpr double methods_agree_rad = 1e-13;

struct RandomGeometry {
    g::Ellipsoid body;
    g::Sighting sighting;
    double h_km = 0.0;
};

// A body of mean size ~6378 km, flattening f in [0, 1/50] and equatorial ellipticity up to
// (1.2:1.1:1 at most), vehicle at 1.01..60 radii, a visible star, near or far at random.
RandomGeometry random_geometry(Random& rng, double max_triaxiality) {
    const double a = 6378.0;
    const double c = a * (1.0 - rng.uniform(0.0, 1.0 / 50.0));
    const double b = a * (1.0 + rng.uniform(0.0, max_triaxiality) * 0.1);
    const double a_big = a * (1.0 + rng.uniform(0.0, max_triaxiality) * 0.2);
    const g::Ellipsoid body(std::fmax(a_big, b), b, c);
    const double h = rng.uniform(0.0, 60.0);
    const g::Ellipsoid augmented = body.augmented(h);
    g::Sighting s;
    const double max_axis = augmented.semi_axes_km().maxCoeff();
    s.r_vehicle_km = rng.unit_vector() * max_axis * rng.uniform(1.01, 60.0);
    s.v_vehicle_km_s = rng.unit_vector() * rng.uniform(0.0, 11.0);
    do {
        s.u_star = rng.unit_vector();
    } while (!sh::test::star_visible(augmented, s.r_vehicle_km, s.u_star) ||
             std::fabs(s.u_star.dot(s.r_vehicle_km.normalized())) > 0.999);
    s.horizon = rng.coin() ? g::Horizon::near : g::Horizon::far;
    return {body, s, h};
}

// The star-limb angle scanned along the limb circle (scaled-sphere parametrisation, an algorithm
// independent of the Newton solve), then refined by golden-section search around the best
// sample: its global minimum (near) or maximum (far).
struct LimbScan {
    double angle_rad = 0.0;
    Eigen::Vector3d point_km = Eigen::Vector3d::Zero();
};
LimbScan scan_limb(const g::Ellipsoid& body, const Eigen::Vector3d& rv, const Eigen::Vector3d& u,
                   g::Horizon horizon, int samples = 720) {
    const Eigen::Vector3d& axes = body.semi_axes_km();
    const Eigen::Vector3d q = rv.cwiseQuotient(axes);
    const Eigen::Vector3d centre = q / q.squaredNorm();
    const double radius = std::sqrt(1.0 - 1.0 / q.squaredNorm());
    const Eigen::Vector3d e1 = q.unitOrthogonal();
    const Eigen::Vector3d e2 = q.normalized().cross(e1);
    const double sign = horizon == g::Horizon::near ? 1.0 : -1.0;  // minimise sign * angle
    const auto point = [&](double phi) {
        return Eigen::Vector3d(
            (centre + radius * (std::cos(phi) * e1 + std::sin(phi) * e2)).cwiseProduct(axes));
    };
    const auto cost = [&](double phi) { return sign * g::detail::limb_angle(point(phi), rv, u); };
    const double step = 2.0 * sh::constants::pi / samples;
    double best_phi = 0.0;
    for (int k = 1; k < samples; ++k) {
        if (cost(k * step) < cost(best_phi)) best_phi = k * step;
    }
    double lo = best_phi - step, hi = best_phi + step;
    const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
    for (int it = 0; it < 80; ++it) {
        const double x1 = hi - ratio * (hi - lo), x2 = lo + ratio * (hi - lo);
        if (cost(x1) < cost(x2))
            hi = x2;
        else
            lo = x1;
    }
    const double phi = 0.5 * (lo + hi);
    return {sign * cost(phi), point(phi)};
}

}  // namespace

TEST(HorizonEllipsoid, LimbConditionsHoldOnRandomGeometries) {
    Random rng(1970);
    int worst_iterations = 0;
    double worst_residual = 0.0;
    for (int i = 0; i < 5000; ++i) {
        const RandomGeometry geo = random_geometry(rng, 1.0);
        const g::Ellipsoid body = geo.body.augmented(geo.h_km);
        const g::HorizonPoint p = g::solve_horizon_method1(body, geo.sighting.r_vehicle_km,
                                                           geo.sighting.u_star, geo.sighting.horizon);
        ASSERT_TRUE(p.converged()) << "case " << i << ": " << g::to_string(p.status);
        const auto c = g::method1_conditions(body, p.r_km, geo.sighting.r_vehicle_km, geo.sighting.u_star);
        EXPECT_LE(c.max_abs(), sh::test::tol::limb_conditions) << "case " << i;
        worst_iterations = std::max(worst_iterations, p.iterations);
        worst_residual = std::max(worst_residual, c.max_abs());
    }
    std::cout << "worst normalised limb condition " << worst_residual << ", worst Newton steps "
              << worst_iterations << "\n";
}

TEST(HorizonEllipsoid, FischerEarthConvergesInAtMostFourSteps) {
    Random rng(1969);
    const g::Ellipsoid fischer(sh::constants::fischer1960_equatorial_km,
                               sh::constants::fischer1960_equatorial_km, sh::constants::fischer1960_polar_km);
    for (int i = 0; i < 2000; ++i) {
        const double h = rng.uniform(0.0, 60.0);
        const g::Ellipsoid body = fischer.augmented(h);
        const Eigen::Vector3d rv = rng.unit_vector() * rng.uniform(20000.0, 400000.0);
        Eigen::Vector3d u;
        do {
            u = rng.unit_vector();
        } while (!sh::test::star_visible(body, rv, u));
        const auto horizon = rng.coin() ? g::Horizon::near : g::Horizon::far;
        const g::HorizonPoint p = g::solve_horizon_method1(body, rv, u, horizon);
        ASSERT_TRUE(p.converged()) << g::to_string(p.status);
        EXPECT_LE(p.iterations, 4) << "case " << i;
        EXPECT_LE(g::method1_conditions(body, p.r_km, rv, u).max_abs(), sh::test::tol::limb_conditions);
        // The point is the global extremum of the star-limb angle along the limb.
        const LimbScan scan = scan_limb(body, rv, u, horizon);
        const double angle = g::detail::limb_angle(p.r_km, rv, u);
        if (horizon == g::Horizon::near) {
            EXPECT_LE(angle, scan.angle_rad + extremum_angle_rad);
        } else {
            EXPECT_GE(angle, scan.angle_rad - extremum_angle_rad);
        }
        EXPECT_LE((p.r_km - scan.point_km).norm(), scan_point * body.semi_axes_km().x());
    }
}

TEST(HorizonEllipsoid, SphereLimit) {
    // As the flattening goes to zero the point and angle go continuously to the sphere's.
    Random rng(7);
    for (int i = 0; i < 200; ++i) {
        const Eigen::Vector3d rv = rng.unit_vector() * rng.uniform(7000.0, 300000.0);
        const g::Ellipsoid sphere = g::Ellipsoid::sphere(6378.0);
        Eigen::Vector3d u;
        do {
            u = rng.unit_vector();
        } while (!sh::test::star_visible(sphere, rv, u) || std::fabs(u.dot(rv.normalized())) > 0.99);
        const auto horizon = rng.coin() ? g::Horizon::near : g::Horizon::far;
        const Eigen::Vector3d r_sphere =
            g::tangent_point_in_plane(sphere, rv, u, horizon == g::Horizon::near ? 1.0 : -1.0);
        const double f = 1e-9;  // flattening: moves the point by O(f a) = 6 micrometres
        const g::Ellipsoid nearly(6378.0, 6378.0, 6378.0 * (1.0 - f));
        const g::HorizonPoint p = g::solve_horizon_method1(nearly, rv, u, horizon);
        ASSERT_TRUE(p.converged());
        EXPECT_LE((p.r_km - r_sphere).norm(), sphere_limit_factor * f * nearly.semi_axes_km().x());
    }
}

TEST(HorizonEllipsoid, StronglyTriaxialConvergesToTheExtremumOrSaysSo) {
    // A 3:2:1 body has up to four stationary points of the star-limb angle on the limb. A
    // converged point must be the global minimum (near) or maximum (far) found by a dense scan.
    Random rng(321);
    const g::Ellipsoid body(3000.0, 2000.0, 1000.0);
    int converged = 0;
    int reported = 0;
    for (int i = 0; i < 2000; ++i) {
        const Eigen::Vector3d rv = rng.unit_vector() * 3000.0 * rng.uniform(1.05, 20.0);
        if (body.F(rv) <= 1.0 + 1e-3) continue;
        Eigen::Vector3d u;
        do {
            u = rng.unit_vector();
        } while (!sh::test::star_visible(body, rv, u) || std::fabs(u.dot(rv.normalized())) > 0.999);
        const auto horizon = rng.coin() ? g::Horizon::near : g::Horizon::far;
        const g::HorizonPoint p = g::solve_horizon_method1(body, rv, u, horizon);
        if (!p.converged()) {
            ++reported;
            std::cout << "case " << i << ": " << g::to_string(p.status) << " after " << p.iterations
                      << " steps\n";
            continue;
        }
        ++converged;
        EXPECT_LE(g::method1_conditions(body, p.r_km, rv, u).max_abs(), sh::test::tol::limb_conditions);
        const LimbScan scan = scan_limb(body, rv, u, horizon);
        const double angle = g::detail::limb_angle(p.r_km, rv, u);
        if (horizon == g::Horizon::near) {
            EXPECT_LE(angle, scan.angle_rad + extremum_angle_rad)
                << "case " << i << " not the global minimum";
        } else {
            EXPECT_GE(angle, scan.angle_rad - extremum_angle_rad)
                << "case " << i << " not the global maximum";
        }
        EXPECT_LE((p.r_km - scan.point_km).norm(), scan_point * body.semi_axes_km().x()) << "case " << i;
    }
    std::cout << "3:2:1 body: " << converged << " converged, " << reported << " reported as not converged\n";
    EXPECT_GT(converged, 1000);
}

TEST(HorizonEllipsoid, ObservationInvariantUnderSpinAboutThePole) {
    // On an ellipsoid of revolution m depends only on the pole: turning Rv, V and U together
    // about z leaves it unchanged.
    Random rng(42);
    const g::Ellipsoid fischer(6378.166, 6378.166, 6356.784);
    for (int i = 0; i < 200; ++i) {
        const RandomGeometry geo = random_geometry(rng, 0.0);  // its sighting, on the Fischer body
        if (!sh::test::star_visible(fischer.augmented(geo.h_km), geo.sighting.r_vehicle_km,
                                    geo.sighting.u_star)) {
            continue;
        }
        const auto obs = g::computed_observation_method1(fischer, geo.h_km, 1e-5, geo.sighting);
        const double spin = rng.uniform(0.0, 2.0 * sh::constants::pi);
        const Eigen::Matrix3d rz = Eigen::AngleAxisd(spin, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        g::Sighting turned = geo.sighting;
        turned.r_vehicle_km = rz * turned.r_vehicle_km;
        turned.v_vehicle_km_s = rz * turned.v_vehicle_km_s;
        turned.u_star = rz * turned.u_star;
        const auto obs_turned = g::computed_observation_method1(fischer, geo.h_km, 1e-5, turned);
        EXPECT_NEAR(obs_turned.m_rad, obs.m_rad, sh::test::tol::rotation_matrix);
        EXPECT_REL_NEAR(obs_turned.dm_dh_rad_per_km, obs.dm_dh_rad_per_km, spin_invariance);
        EXPECT_REL_NEAR(obs_turned.r_horizon_km, rz * obs.r_horizon_km, spin_invariance);
    }
}

TEST(HorizonEllipsoid, MethodsAgreeWhenLandmarkLineLiesInTheMeasurementPlane) {
    // U' = unit(Rs1 - Rv) puts method 1's point in method 2's plane (Rv, U'): same point, same m.
    Random rng(2);
    for (int i = 0; i < 1000; ++i) {
        const RandomGeometry geo = random_geometry(rng, 1.0);
        const auto obs1 = g::computed_observation_method1(geo.body, geo.h_km, 0.0, geo.sighting);
        const Eigen::Vector3d u_landmark = (obs1.r_horizon_km - geo.sighting.r_vehicle_km).normalized();
        const auto obs2 = g::computed_observation_method2(geo.body, geo.h_km, 0.0, geo.sighting, u_landmark);
        EXPECT_REL_NEAR(obs2.r_horizon_km, obs1.r_horizon_km, g::NewtonSettings{}.step_tolerance)
            << "case " << i;
        EXPECT_NEAR(obs2.m_rad, obs1.m_rad, methods_agree_rad) << "case " << i;
    }
}

TEST(HorizonEllipsoid, ExtremumCheckTellsNearFromFar) {
    // On a sphere the in-plane tangent points are exact: the near one is the minimum of the
    // star-limb angle, the far one the maximum, and neither passes for the other.
    const g::Ellipsoid sphere = g::Ellipsoid::sphere(1738.09);
    const Eigen::Vector3d rv(0, 0, 5000.0);
    const Eigen::Vector3d u = Eigen::Vector3d(1, 0.2, -1).normalized();
    for (const double sign : {1.0, -1.0}) {
        const g::detail::LimbCircle limb(sphere, rv, u, sign);
        const auto at_root = limb.at(1.0, 0.0, true);
        EXPECT_NEAR(at_root.g_km3 / at_root.scale_km3(), 0.0, sh::test::tol::limb_conditions);
        EXPECT_REL_NEAR(limb.point_km(1.0, 0.0), g::tangent_point_in_plane(sphere, rv, u, sign),
                        sh::test::tol::limb_conditions);
        const bool near = sign > 0.0;
        EXPECT_EQ(g::detail::is_requested_extremum(at_root, g::Horizon::near), near);
        EXPECT_EQ(g::detail::is_requested_extremum(at_root, g::Horizon::far), !near);
    }
}

TEST(HorizonEllipsoid, LimbCircleStationarityMatchesFiniteDifferences) {
    // G = |L|^3 d(cos alpha)/d theta and dG/d theta against central differences of the star-limb
    // angle along the circle, and every circle point on the surface with a tangent line of sight.
    Random rng(1971);
    for (int i = 0; i < 500; ++i) {
        const RandomGeometry geo = random_geometry(rng, 1.0);
        const g::Ellipsoid body = geo.body.augmented(geo.h_km);
        const Eigen::Vector3d& rv = geo.sighting.r_vehicle_km;
        const Eigen::Vector3d u = geo.sighting.u_star.normalized();
        const g::detail::LimbCircle limb(body, rv, u, rng.coin() ? 1.0 : -1.0);
        const double theta = rng.uniform(-3.0, 3.0);
        const auto point = [&](double t) { return limb.point_km(std::cos(t), std::sin(t)); };
        const auto cos_alpha = [&](double t) { return std::cos(g::detail::limb_angle(point(t), rv, u)); };
        const auto g_of = [&](double t) { return limb.at(std::cos(t), std::sin(t), false).g_km3; };
        const auto at = limb.at(std::cos(theta), std::sin(theta), true);
        const double l_norm = (point(theta) - rv).norm();
        // Central differences: truncation (d theta)^2 and rounding 1e-16 / d theta, both ~1e-8.
        constexpr double d_theta = 1e-5;
        const double fd_g = l_norm * l_norm * l_norm *
                            (cos_alpha(theta + d_theta) - cos_alpha(theta - d_theta)) / (2.0 * d_theta);
        const double fd_dg = (g_of(theta + d_theta) - g_of(theta - d_theta)) / (2.0 * d_theta);
        EXPECT_NEAR(at.g_km3 / at.scale_km3(), fd_g / at.scale_km3(), sh::test::tol::finite_difference)
            << "case " << i;
        EXPECT_NEAR(at.dg_km3 / at.scale_km3(), fd_dg / at.scale_km3(), sh::test::tol::finite_difference)
            << "case " << i;
        const auto c = g::method1_conditions(body, point(theta), rv, u);
        EXPECT_LE(std::fmax(std::fabs(c.on_surface), std::fabs(c.tangent)), sh::test::tol::limb_conditions)
            << "case " << i;
    }
}

TEST(HorizonEllipsoid, SmallRotationSeriesIsCosAndSinToRounding) {
    // The series of a Newton step's cos and sin against libm, up to the switch at 0.05 rad and
    // past it: within two units in the last place.
    // A unit in the last place of x is at most 2 eps |x|.
    const auto two_ulps = [](double x) {
        return 4.0 * std::numeric_limits<double>::epsilon() * std::fabs(x);
    };
    for (double d = -0.06; d <= 0.06; d += 1.3e-4) {
        const g::detail::SmallRotation r(d);
        EXPECT_LE(std::fabs(r.cos - std::cos(d)), two_ulps(std::cos(d))) << d;
        EXPECT_LE(std::fabs(r.sin - std::sin(d)), two_ulps(std::sin(d))) << d;
    }
}
