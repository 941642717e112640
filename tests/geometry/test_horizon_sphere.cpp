// Sphere: tangent points, angles and dm/dh against the closed forms
//   near: m' = alpha - rho, far: m' = alpha + rho, rho = asin((r + h)/|Rv|)
//   dm/dh = -/+ 1 / sqrt(|Rv|^2 - (r + h)^2)
// with alpha the star's angle from nadir (no aberration: V = 0).
#include "support.hpp"

namespace sh = starhorizon;
namespace g = sh::geometry;
using sh::test::Random;

namespace {

// m' from the solve against alpha -/+ asin((r + h) / |Rv|): angles up to pi (4.4e-16 in their
// last place) through asin, whose slope reaches 7 at 1.01 radii; a hundred times that rounding.
constexpr double angle_closed_form_rad = 1e-13;

struct SphereCase {
    double radius_km = 0.0, h_km = 0.0, range_km = 0.0, alpha_rad = 0.0;
    g::Horizon horizon = g::Horizon::near;
};

// Vehicle on +z; the star in the x-z plane at alpha from nadir (-z), on the +x side.
g::Sighting sphere_sighting(const SphereCase& c) {
    g::Sighting s;
    s.r_vehicle_km = Eigen::Vector3d(0, 0, c.range_km);
    s.v_vehicle_km_s = Eigen::Vector3d::Zero();
    s.u_star = Eigen::Vector3d(std::sin(c.alpha_rad), 0, -std::cos(c.alpha_rad));
    s.horizon = c.horizon;
    return s;
}

Eigen::Vector3d expected_tangent_point(const SphereCase& c) {
    const double r = c.radius_km + c.h_km;
    const double gamma = std::acos(r / c.range_km);  // from the vehicle's radius to the point
    const double side = c.horizon == g::Horizon::near ? 1.0 : -1.0;
    return r * Eigen::Vector3d(side * std::sin(gamma), 0, std::cos(gamma));
}

void check_sphere_case(const SphereCase& c) {
    const auto body = g::Ellipsoid::sphere(c.radius_km);
    const g::Sighting s = sphere_sighting(c);
    const double r = c.radius_km + c.h_km;
    const double rho = std::asin(r / c.range_km);
    const double side = c.horizon == g::Horizon::near ? 1.0 : -1.0;
    const double bias = 1e-4;

    const auto obs = g::computed_observation_method1(body, c.h_km, bias, s);
    EXPECT_REL_NEAR(obs.r_horizon_km, expected_tangent_point(c), sh::test::tol::closed_form);
    EXPECT_NEAR(obs.m_rad - bias, c.alpha_rad - side * rho, angle_closed_form_rad);
    const double dm_dh = -side / std::sqrt(c.range_km * c.range_km - r * r);
    EXPECT_REL_NEAR(obs.dm_dh_rad_per_km, dm_dh, sh::test::tol::closed_form);
    EXPECT_LE(obs.newton_iterations, 2);  // the initial solution is exact on a sphere

    // Method 2 with the landmark line pointed at the same limb point agrees.
    const Eigen::Vector3d u_landmark = (expected_tangent_point(c) - s.r_vehicle_km).normalized();
    const auto obs2 = g::computed_observation_method2(body, c.h_km, bias, s, u_landmark);
    EXPECT_REL_NEAR(obs2.r_horizon_km, expected_tangent_point(c), sh::test::tol::closed_form);
    EXPECT_NEAR(obs2.m_rad - bias, c.alpha_rad - side * rho, angle_closed_form_rad);
    EXPECT_REL_NEAR(obs2.dm_dh_rad_per_km, dm_dh, sh::test::tol::closed_form);
}

}  // namespace

TEST(HorizonSphere, NearAndFarAgainstClosedForm) {
    Random rng(20261212);
    for (int i = 0; i < 500; ++i) {
        SphereCase c;
        c.radius_km = rng.coin() ? sh::constants::moon_radius_km : 6378.166;
        c.h_km = rng.uniform(0.0, 60.0);
        c.range_km = (c.radius_km + c.h_km) * rng.uniform(1.01, 60.0);
        const double rho = std::asin((c.radius_km + c.h_km) / c.range_km);
        c.horizon = rng.coin() ? g::Horizon::near : g::Horizon::far;
        // visible star, away from the limb and the zenith: alpha in (rho + 0.02, pi - rho - 0.02)
        c.alpha_rad = rng.uniform(rho + 0.02, sh::constants::pi - rho - 0.02);
        SCOPED_TRACE(testing::Message()
                     << "case " << i << " range " << c.range_km << " alpha " << c.alpha_rad);
        check_sphere_case(c);
    }
}

TEST(HorizonSphere, NamedGeometries) {
    // Apollo-8-like: 6378 km Earth + 24 km horizon, at 20,000 and 300,000 km.
    for (const double range : {20000.0, 300000.0}) {
        for (const auto horizon : {g::Horizon::near, g::Horizon::far}) {
            check_sphere_case({6378.166, 24.0, range, 0.7, horizon});
        }
    }
}
