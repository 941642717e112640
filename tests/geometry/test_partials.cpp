// dm/dh: the exact (implicit-differentiation) partial against central differences of m for both
// methods, against docs/model.md §5's closed form for method 1, and its sign (near < 0 < far).
#include "support.hpp"

namespace sh = starhorizon;
namespace g = sh::geometry;
using sh::test::Random;

namespace {

struct Geometry {
    g::Ellipsoid reference;
    double h_km = 0.0;
    g::Sighting sighting;
};

Geometry random_geometry(Random& rng) {
    const double a = 6378.166;
    const g::Ellipsoid reference(a * rng.uniform(1.0, 1.2), a * rng.uniform(1.0, 1.1),
                                 a * (1.0 - rng.uniform(0.0, 1.0 / 50.0)));
    const double h = rng.uniform(5.0, 60.0);
    const g::Ellipsoid body = reference.augmented(h);
    g::Sighting s;
    s.r_vehicle_km = rng.unit_vector() * body.semi_axes_km().maxCoeff() * rng.uniform(1.3, 60.0);
    s.v_vehicle_km_s = rng.unit_vector() * rng.uniform(0.5, 10.0);
    s.horizon = rng.coin() ? g::Horizon::near : g::Horizon::far;
    // A sighting the sextant can make: star visible, star-horizon angle inside [0.5, 89] deg.
    for (;;) {
        s.u_star = rng.unit_vector();
        if (!sh::test::star_visible(body, s.r_vehicle_km, s.u_star) ||
            std::fabs(s.u_star.dot(s.r_vehicle_km.normalized())) > 0.99) {
            continue;
        }
        const double m = g::computed_observation_method1(reference, h, 0.0, s).m_rad;
        if (m > 0.5 * sh::constants::deg_to_rad && m < 89.0 * sh::constants::deg_to_rad) break;
    }
    return {reference, h, s};
}

// A landmark line of sight near method 1's limb point, turned out of the vertical plane by about
// a milliradian so that method 2's plane is generic.
Eigen::Vector3d landmark_near_limb(const Geometry& geo, Random& rng) {
    const auto obs1 = g::computed_observation_method1(geo.reference, geo.h_km, 0.0, geo.sighting);
    const Eigen::Vector3d los = (obs1.r_horizon_km - geo.sighting.r_vehicle_km).normalized();
    const Eigen::Vector3d tilt = los.cross(rng.unit_vector()).normalized() * 1e-3;
    return (los + tilt).normalized();
}

constexpr double dh_km = 0.05;  // central-difference step
// With aberration the closed form is off by (v/c) / sin m' times a factor of order one (one, at
// worst, over these geometries): three.
constexpr double aberration_factor = 3.0;
// The limb point and the angle method 1 recovers from a sighting built backwards from them:
// rounding of a 6400 km vector and of an angle of 0.5 rad, up to a thousand roundings.
constexpr double constructed_point = 1e-13;  // relative
constexpr double constructed_angle_rad = 1e-14;
constexpr double micro = 1e-6;

}  // namespace

TEST(Partials, Method1ExactAgainstCentralDifferences) {
    Random rng(11);
    for (int i = 0; i < 1000; ++i) {
        const Geometry geo = random_geometry(rng);
        const auto m_at = [&](double h) {
            return g::computed_observation_method1(geo.reference, h, 0.0, geo.sighting).m_rad;
        };
        const double fd = (m_at(geo.h_km + dh_km) - m_at(geo.h_km - dh_km)) / (2.0 * dh_km);
        const auto obs = g::computed_observation_method1(geo.reference, geo.h_km, 0.0, geo.sighting);
        EXPECT_REL_NEAR(obs.dm_dh_rad_per_km, fd, sh::test::tol::finite_difference) << "case " << i;
        EXPECT_EQ(obs.dm_dh_rad_per_km < 0.0, geo.sighting.horizon == g::Horizon::near) << "case " << i;
    }
}

TEST(Partials, Method2ExactAgainstCentralDifferences) {
    Random rng(12);
    for (int i = 0; i < 1000; ++i) {
        const Geometry geo = random_geometry(rng);
        const Eigen::Vector3d u_landmark = landmark_near_limb(geo, rng);
        const auto m_at = [&](double h) {
            return g::computed_observation_method2(geo.reference, h, 0.0, geo.sighting, u_landmark).m_rad;
        };
        const double fd = (m_at(geo.h_km + dh_km) - m_at(geo.h_km - dh_km)) / (2.0 * dh_km);
        const auto obs =
            g::computed_observation_method2(geo.reference, geo.h_km, 0.0, geo.sighting, u_landmark);
        EXPECT_REL_NEAR(obs.dm_dh_rad_per_km, fd, sh::test::tol::finite_difference) << "case " << i;
        EXPECT_EQ(obs.dm_dh_rad_per_km < 0.0, geo.sighting.horizon == g::Horizon::near) << "case " << i;
    }
}

namespace {
// docs/model.md §5: dm/dh = -(U.n)(dp/dh) / (|L| sin m'),  n = unit(N(Rs)),
//         dp/dh = (a nx^2 + b ny^2 + c nz^2) / sqrt(a^2 nx^2 + b^2 ny^2 + c^2 nz^2)
double closed_form_dm_dh(const g::Ellipsoid& body, const Eigen::Vector3d& rs, const g::Sighting& s,
                         double m_prime) {
    const Eigen::Vector3d n = body.N(rs).normalized();
    const Eigen::Vector3d& abc = body.semi_axes_km();
    const Eigen::Vector3d n2 = n.cwiseProduct(n);
    const double dp_dh = abc.dot(n2) / std::sqrt(abc.cwiseProduct(abc).dot(n2));
    const double los = (rs - s.r_vehicle_km).norm();
    return -s.u_star.normalized().dot(n) * dp_dh / (los * std::sin(m_prime));
}
}  // namespace

TEST(Partials, Method1AgainstClosedForm) {
    Random rng(13);
    double worst_without_aberration = 0.0;
    for (int i = 0; i < 1000; ++i) {
        Geometry geo = random_geometry(rng);
        const g::Ellipsoid body = geo.reference.augmented(geo.h_km);
        // Without aberration the closed form is exact.
        g::Sighting still = geo.sighting;
        still.v_vehicle_km_s.setZero();
        const auto obs = g::computed_observation_method1(geo.reference, geo.h_km, 0.0, still);
        const double closed = closed_form_dm_dh(body, obs.r_horizon_km, still, obs.m_rad);
        EXPECT_REL_NEAR(obs.dm_dh_rad_per_km, closed, sh::test::tol::closed_form) << "case " << i;
        worst_without_aberration =
            std::max(worst_without_aberration, sh::test::relative_difference(obs.dm_dh_rad_per_km, closed));
        // With aberration (which the closed form leaves out) they differ by O((v/c) / sin m').
        const auto moving = g::computed_observation_method1(geo.reference, geo.h_km, 0.0, geo.sighting);
        const double closed_moving = closed_form_dm_dh(body, moving.r_horizon_km, geo.sighting, moving.m_rad);
        const double v_over_c = geo.sighting.v_vehicle_km_s.norm() / sh::constants::speed_of_light_km_s;
        EXPECT_REL_NEAR(moving.dm_dh_rad_per_km, closed_moving,
                        aberration_factor * v_over_c / std::sin(moving.m_rad))
            << "case " << i;
    }
    std::cout << "worst relative difference from the closed form (V = 0): " << worst_without_aberration
              << "\n";
}

TEST(Partials, EarthLimbAt45DegreesLatitude) {
    // docs/model.md §5: 1 - |dm/dh| |L| is about 1.4e-6 for an Earth limb at 45 deg latitude. Build the
    // sighting backwards from a limb point Rs at geodetic latitude 45 deg on the Fischer
    // ellipsoid + 24 km: L tangent there, the star in the plane of L and the normal, above the
    // horizon by m'. Method 1 must recover Rs, and then 1 - |dm/dh||L| = 1 - dp/dh.
    const g::Ellipsoid fischer(6378.166, 6378.166, 6356.784);
    const double h = 24.0;
    const g::Ellipsoid body = fischer.augmented(h);
    const double a = body.semi_axes_km().x(), c = body.semi_axes_km().z();
    const double lat = 45.0 * sh::constants::deg_to_rad;
    const Eigen::Vector3d n(std::cos(lat), 0.0, std::sin(lat));  // unit normal
    const double p = std::sqrt(a * a * n.x() * n.x() + c * c * n.z() * n.z());
    const Eigen::Vector3d rs(a * a * n.x() / p, 0.0, c * c * n.z() / p);  // point with normal n
    const Eigen::Vector3d tangent = Eigen::Vector3d(0, 1, 0).cross(n);    // east-west: along y
    for (const Eigen::Vector3d& los_dir : {Eigen::Vector3d(0, 1, 0), tangent.normalized()}) {
        g::Sighting s;
        s.r_vehicle_km = rs - 100000.0 * los_dir;
        s.v_vehicle_km_s.setZero();
        const double m_prime = 0.5;
        s.u_star = std::cos(m_prime) * los_dir + std::sin(m_prime) * n;
        s.horizon = g::Horizon::near;
        const auto obs = g::computed_observation_method1(fischer, h, 0.0, s);
        EXPECT_REL_NEAR(obs.r_horizon_km, rs, constructed_point);
        EXPECT_NEAR(obs.m_rad, m_prime, constructed_angle_rad);
        const double los = (rs - s.r_vehicle_km).norm();
        const double deficit = 1.0 - std::fabs(obs.dm_dh_rad_per_km) * los;
        const double dp_dh = (a + c) / std::sqrt(2.0 * (a * a + c * c));  // nx^2 = nz^2 = 1/2
        EXPECT_NEAR(deficit, 1.0 - dp_dh, sh::test::tol::closed_form);    // relative to |dm/dh| |L| ~ 1
        EXPECT_NEAR(deficit, 1.4 * micro,
                    sh::test::tol::half_last_decimal(1) * micro);  // as docs/model.md quotes it
    }
}

// The geometry partials (dm/dRv, dm/dV, dm/dU, dm/dU') against central differences of m along
// each axis, for both methods: U and U' move in their tangent planes (the sighting's directions
// are normalised).
TEST(Partials, GeometryPartialsAgainstCentralDifferences) {
    Random rng(13);
    double worst = 0.0;
    for (int i = 0; i < 300; ++i) {
        const Geometry geo = random_geometry(rng);
        const Eigen::Vector3d u_landmark = landmark_near_limb(geo, rng);
        for (const bool method2 : {false, true}) {
            const auto m_of = [&](const g::Sighting& s, const Eigen::Vector3d& u_l) {
                return method2 ? g::computed_observation_method2(geo.reference, geo.h_km, 0.0, s, u_l).m_rad
                               : g::computed_observation_method1(geo.reference, geo.h_km, 0.0, s).m_rad;
            };
            const g::Sighting& s0 = geo.sighting;
            const auto obs =
                method2 ? g::computed_observation_method2(geo.reference, geo.h_km, 0.0, s0, u_landmark)
                        : g::computed_observation_method1(geo.reference, geo.h_km, 0.0, s0);
            const g::GeometryPartials p =
                method2 ? g::geometry_partials_method2(geo.reference, geo.h_km, s0, u_landmark, obs)
                        : g::geometry_partials_method1(geo.reference, geo.h_km, s0, obs);
            const double range_km = (obs.r_horizon_km - s0.r_vehicle_km).norm();
            for (int k = 0; k < 3; ++k) {
                const Eigen::Vector3d axis = Eigen::Vector3d::Unit(k);
                // Rv: a step of 1e-4 of the range to the horizon.
                const double dr = 1e-6 * range_km;
                g::Sighting plus = s0, minus = s0;
                plus.r_vehicle_km += dr * axis;
                minus.r_vehicle_km -= dr * axis;
                const double fd_r = (m_of(plus, u_landmark) - m_of(minus, u_landmark)) / (2.0 * dr);
                const double scale_r = p.dm_dr_vehicle_rad_per_km.norm();
                EXPECT_NEAR(p.dm_dr_vehicle_rad_per_km(k), fd_r, 1e-6 * scale_r)
                    << "case " << i << " axis " << k;
                worst = std::fmax(worst, std::fabs(p.dm_dr_vehicle_rad_per_km(k) - fd_r) / scale_r);
                // V: 10 km/s steps (the partial is 1/c-small and linear to (v/c)^2).
                const double dv = 10.0;
                plus = s0;
                minus = s0;
                plus.v_vehicle_km_s += dv * axis;
                minus.v_vehicle_km_s -= dv * axis;
                const double fd_v = (m_of(plus, u_landmark) - m_of(minus, u_landmark)) / (2.0 * dv);
                EXPECT_NEAR(p.dm_dv_vehicle_rad_per_km_s(k), fd_v, 1e-4 * p.dm_dv_vehicle_rad_per_km_s.norm())
                    << "case " << i << " axis " << k;
                // U and U': steps of 1e-6 in the tangent plane.
                const double du = 1e-6;
                const Eigen::Vector3d u = s0.u_star.normalized();
                const Eigen::Vector3d tu = (axis - axis.dot(u) * u);
                plus = s0;
                minus = s0;
                plus.u_star = (u + du * tu).normalized();
                minus.u_star = (u - du * tu).normalized();
                const double fd_u = (m_of(plus, u_landmark) - m_of(minus, u_landmark)) / (2.0 * du);
                EXPECT_NEAR(p.dm_du_star.dot(tu), fd_u, 1e-6 * p.dm_du_star.norm() + 1e-9)
                    << "case " << i << " axis " << k << (method2 ? " method 2" : " method 1");
                if (method2) {
                    const Eigen::Vector3d tl = axis - axis.dot(u_landmark) * u_landmark;
                    const double fd_l = (m_of(s0, (u_landmark + du * tl).normalized()) -
                                         m_of(s0, (u_landmark - du * tl).normalized())) /
                                        (2.0 * du);
                    EXPECT_NEAR(p.dm_du_landmark.dot(tl), fd_l, 1e-6 * p.dm_du_landmark.norm() + 1e-9)
                        << "case " << i << " axis " << k;
                } else {
                    EXPECT_EQ(p.dm_du_landmark.norm(), 0.0);
                }
            }
        }
    }
    RecordProperty("worst_relative_rv", std::to_string(worst));
}
