// CDU counts: the flight-software constants and round trips.
#include "support.hpp"

namespace sh = starhorizon;
namespace cdu = sh::geometry::cdu;
using sh::test::tol::half_last_decimal;  // the flight software's constants, as quoted

TEST(Cdu, FlightSoftwareConstants) {
    // 7200 trunnion counts = 19.775 deg (the trunnion CDU zero).
    EXPECT_NEAR(7200 * sh::constants::trunnion_rad_per_count * sh::constants::rad_to_deg, 19.775,
                half_last_decimal(3));
    EXPECT_DOUBLE_EQ(cdu::trunnion_rad(-7200), 0.0);
    EXPECT_NEAR(cdu::trunnion_rad(0) * sh::constants::rad_to_deg, 19.775, half_last_decimal(3));
    // 20.861 trunnion counts per mrad, 0.047937 mrad a count.
    EXPECT_NEAR(cdu::trunnion_counts_per_mrad, 20.861, half_last_decimal(3));
    EXPECT_NEAR(sh::constants::trunnion_rad_per_count * 1e3, 0.047937, half_last_decimal(6));
    // Shaft and gimbals: 2^15 counts a turn, 8192 counts = 90 deg.
    EXPECT_DOUBLE_EQ(cdu::shaft_rad(8192), sh::constants::pi / 2);
    EXPECT_DOUBLE_EQ(cdu::gimbal_rad(-16384), -sh::constants::pi);
}

TEST(Cdu, RoundTripsAndRanges) {
    for (long n = -7200; n < 32768 - 7200; n += 37) {
        EXPECT_EQ(cdu::trunnion_counts(cdu::trunnion_rad(n)), n);
    }
    for (long n = 0; n < 32768; n += 41) {
        EXPECT_EQ(cdu::angle_counts(cdu::shaft_rad(n)), n);
        EXPECT_EQ(cdu::angle_counts(cdu::gimbal_rad(n - 32768)), n);  // signed reading, same angle
    }
    EXPECT_THROW((void)cdu::trunnion_rad(-7201), sh::Error);         // TA < 0
    EXPECT_THROW((void)cdu::trunnion_rad(32768 - 7200), sh::Error);  // TA = 90 deg
    EXPECT_THROW((void)cdu::shaft_rad(32768), sh::Error);
    EXPECT_THROW((void)cdu::gimbal_rad(-32769), sh::Error);
}
