// Ellipsoid: construction rules and F, N, M against hand values.
#include <limits>

#include "support.hpp"

namespace sh = starhorizon;
using sh::geometry::Ellipsoid;

TEST(Ellipsoid, RejectsNonPositiveAndNonFiniteAxes) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    for (const double bad : {0.0, -1.0, nan, inf, -inf}) {
        EXPECT_THROW(Ellipsoid(bad, 1.0, 1.0), sh::Error);
        EXPECT_THROW(Ellipsoid(1.0, bad, 1.0), sh::Error);
        EXPECT_THROW(Ellipsoid(1.0, 1.0, bad), sh::Error);
    }
    try {
        Ellipsoid(6378.0, 6378.0, nan);
        FAIL() << "NaN axis accepted";
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::non_finite_input);
        EXPECT_NE(std::string(e.what()).find("semi-axis c"), std::string::npos) << e.what();
    }
}

TEST(Ellipsoid, AugmentedAddsAltitudeToEveryAxis) {
    const Ellipsoid fischer(6378.166, 6378.166, 6356.784);
    const Ellipsoid h = fischer.augmented(24.0);
    EXPECT_DOUBLE_EQ(h.semi_axes_km().x(), 6402.166);
    EXPECT_DOUBLE_EQ(h.semi_axes_km().y(), 6402.166);
    EXPECT_DOUBLE_EQ(h.semi_axes_km().z(), 6380.784);
    EXPECT_THROW((void)fischer.augmented(-7000.0), sh::Error);
    EXPECT_THROW((void)fischer.augmented(std::numeric_limits<double>::quiet_NaN()), sh::Error);
}

TEST(Ellipsoid, FAndNByHand) {
    const Ellipsoid e(2.0, 3.0, 4.0);
    const Eigen::Vector3d r(2.0, 3.0, 4.0);
    EXPECT_DOUBLE_EQ(e.F(r), 3.0);                       // 4/4 + 9/9 + 16/16
    EXPECT_DOUBLE_EQ(e.F(Eigen::Vector3d(0, 0, 4)), 1);  // a surface point
    const Eigen::Vector3d n = e.N(r);
    EXPECT_DOUBLE_EQ(n.x(), 0.5);
    EXPECT_DOUBLE_EQ(n.y(), 1.0 / 3.0);
    EXPECT_DOUBLE_EQ(n.z(), 0.25);
    // dM/dh = diag(-2/a^3, ...) against a central difference of 1/(a+h)^2: with a step of 1e-6
    // the difference's rounding, 1.1e-16 |f| / dh = 3e-11, is far above its truncation,
    // dh^2 |f'''| / 6 = 1e-13; 1e-8 holds it.
    const double dh = 1e-6;
    constexpr double central_difference = 1e-8;
    const double fd = (1.0 / std::pow(2.0 + dh, 2) - 1.0 / std::pow(2.0 - dh, 2)) / (2 * dh);
    EXPECT_NEAR(e.dm_dh_diagonal().x(), fd, central_difference);
    EXPECT_DOUBLE_EQ(e.dm_dh_diagonal().z(), -2.0 / 64.0);
}
