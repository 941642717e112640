// Aberration: the first-order displacement v/c, and agreement with ERFA's relativistic eraAb to
// the size of the second-order term.
#include <erfa.h>

#include "support.hpp"

namespace sh = starhorizon;
namespace g = sh::geometry;
using sh::test::Random;
namespace tol = sh::test::tol;

namespace {
// eraAb keeps the relativistic terms the first-order formula drops: (v/c)^2 = 2e-8 rad at the
// 42 km/s drawn, and a factor of 2.5.
constexpr double second_order_rad = 5e-8;
}  // namespace

TEST(Aberration, DisplacementIsVOverCToFirstOrder) {
    // 30 km/s across the line of sight: 1.0007e-4 rad (about 100 microrad, 20.6 arcsec).
    const Eigen::Vector3d u(1, 0, 0);
    const Eigen::Vector3d v(0, 30.0, 0);
    const Eigen::Vector3d apparent = g::apparent_direction(u, v);
    const double shift = std::atan2(apparent.cross(u).norm(), apparent.dot(u));
    EXPECT_NEAR(shift, std::atan(30.0 / sh::constants::speed_of_light_km_s), tol::one_rounding);
    EXPECT_NEAR(shift, 1.0007e-4, tol::last_decimal(8));
    EXPECT_GT(apparent.y(), 0.0);  // toward the direction of motion
    // Along the line of sight: no displacement.
    EXPECT_LE((g::apparent_direction(u, Eigen::Vector3d(30, 0, 0)) - u).norm(), tol::one_rounding);
}

TEST(Aberration, AgreesWithErfaToSecondOrder) {
    Random rng(99);
    double worst = 0.0;
    for (int i = 0; i < 2000; ++i) {
        const Eigen::Vector3d u = rng.unit_vector();
        const Eigen::Vector3d v_km_s = rng.unit_vector() * rng.uniform(0.0, 42.0);
        const Eigen::Vector3d ours = g::apparent_direction(u, v_km_s);
        double pnat[3] = {u.x(), u.y(), u.z()};
        const Eigen::Vector3d beta = v_km_s / sh::constants::speed_of_light_km_s;
        double v[3] = {beta.x(), beta.y(), beta.z()};
        const double bm1 = std::sqrt(1.0 - beta.squaredNorm());
        double ppr[3];
        eraAb(pnat, v, 1e6 /* au: no solar light deflection */, bm1, ppr);
        const Eigen::Vector3d erfa(ppr[0], ppr[1], ppr[2]);
        const double d = std::atan2(ours.cross(erfa).norm(), ours.dot(erfa));
        EXPECT_LE(d, second_order_rad) << "case " << i;
        worst = std::max(worst, d);
    }
    std::cout << "worst difference from eraAb: " << worst << " rad\n";
}

TEST(Aberration, StarAndHorizonFormulas) {
    const Eigen::Vector3d um = Eigen::Vector3d(0.3, -0.4, 0.5).normalized();
    const Eigen::Vector3d vsp(29.0, 3.0, -1.0), v(2.0, -1.0, 0.5);
    EXPECT_LE((g::apparent_star_direction(um, vsp, v) -
               (um + (vsp + v) / sh::constants::speed_of_light_km_s).normalized())
                  .norm(),
              tol::one_rounding);
    const Eigen::Vector3d los(-5000.0, 2000.0, 100.0);
    EXPECT_LE((g::apparent_horizon_los(los, v) -
               (los.normalized() + v / sh::constants::speed_of_light_km_s).normalized())
                  .norm(),
              tol::one_rounding);
}
