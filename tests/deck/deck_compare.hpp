#pragma once
// Field-by-field comparison of two decks (cards, notes and source aside), for the writer's
// round trips: numbers within tolerances (0 = exactly equal).

#include <cmath>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "starhorizon/deck/deck.hpp"
#include "support.hpp"

namespace starhorizon::test {

/// How close two decks must be. All zero (the default): equal.
struct DeckTolerances {
    double rel = 0.0;              ///< every number not named below, relative
    double long_card_rel = 0.0;    ///< STAR astrometry and APRIORI values, relative
    double trunnion_rel = 0.0;     ///< mark trunnion angles, relative
    double optics_abs_rad = 0.0;   ///< mark shaft and gimbal angles, rad
    double mark_time_abs_s = 0.0;  ///< mark times, s (clock and TT)
    double weight_rel = 0.0;       ///< mark weights K, relative
};

/// Whether two numbers agree to `rel` relative (of the larger magnitude); rel = 0: equal.
inline bool close(double a, double b, double rel) {
    if (a == b) return true;
    return std::fabs(a - b) <= rel * std::fmax(std::fabs(a), std::fabs(b));
}

#define SH_EXPECT_CLOSE(a, b, rel, what) \
    EXPECT_TRUE(::starhorizon::test::close((a), (b), (rel))) << (what) << ": " << (a) << " vs " << (b)

inline void expect_equal_times(const deck::CardTime& a, const deck::CardTime& b, double rel,
                               const std::string& what, double abs_s = 0.0) {
    if (abs_s > 0.0) {
        EXPECT_NEAR(a.clock_s, b.clock_s, abs_s) << what << " clock";
        EXPECT_NEAR(a.tt_s, b.tt_s, abs_s) << what << " TT";
    } else {
        SH_EXPECT_CLOSE(a.clock_s, b.clock_s, rel, what + " clock");
        SH_EXPECT_CLOSE(a.tt_s, b.tt_s, rel, what + " TT");
    }
    EXPECT_EQ(a.base, b.base) << what;
}

inline void expect_equal_vectors(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double rel,
                                 const std::string& what) {
    for (int i = 0; i < 3; ++i) {
        SH_EXPECT_CLOSE(a[i], b[i], rel, what + "[" + std::to_string(i) + "]");
    }
}

inline void expect_equal_stars(const astro::Star& a, const astro::Star& b, double vector_rel, double rel) {
    const std::string what = "star " + a.name;
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.code, b.code) << what;
    ASSERT_EQ(a.u_brcs.has_value(), b.u_brcs.has_value()) << what;
    if (a.u_brcs) {
        expect_equal_vectors(*a.u_brcs, *b.u_brcs, vector_rel, what + " u_brcs");
        return;
    }
    SH_EXPECT_CLOSE(a.ra_rad, b.ra_rad, rel, what + " RA");
    SH_EXPECT_CLOSE(a.dec_rad, b.dec_rad, rel, what + " Dec");
    SH_EXPECT_CLOSE(a.pm_ra_rad_per_year, b.pm_ra_rad_per_year, rel, what + " pmRA");
    SH_EXPECT_CLOSE(a.pm_dec_rad_per_year, b.pm_dec_rad_per_year, rel, what + " pmDec");
    SH_EXPECT_CLOSE(a.parallax_arcsec, b.parallax_arcsec, rel, what + " parallax");
}

inline void expect_equal_marks(const deck::Mark& a, const deck::Mark& b, const DeckTolerances& tol) {
    const std::string what = "mark of card " + std::to_string(a.card);
    expect_equal_times(a.time, b.time, tol.rel, what + " time", tol.mark_time_abs_s);
    EXPECT_EQ(a.star, b.star) << what;
    EXPECT_EQ(a.horizon, b.horizon) << what;
    SH_EXPECT_CLOSE(a.trunnion_rad, b.trunnion_rad, std::fmax(tol.rel, tol.trunnion_rel), what + " trunnion");
    SH_EXPECT_CLOSE(a.weight, b.weight, std::fmax(tol.rel, tol.weight_rel), what + " K");
    ASSERT_EQ(a.optics.has_value(), b.optics.has_value()) << what;
    if (a.optics) {
        const auto angle = [&](double x, double y, const char* name) {
            if (tol.optics_abs_rad > 0.0) {
                EXPECT_NEAR(x, y, tol.optics_abs_rad) << what << " " << name;
            } else {
                SH_EXPECT_CLOSE(x, y, tol.rel, what + " " + name);
            }
        };
        angle(a.optics->shaft_rad, b.optics->shaft_rad, "shaft");
        angle(a.optics->gimbals.inner_rad, b.optics->gimbals.inner_rad, "IG");
        angle(a.optics->gimbals.middle_rad, b.optics->gimbals.middle_rad, "MG");
        angle(a.optics->gimbals.outer_rad, b.optics->gimbals.outer_rad, "OG");
    }
    ASSERT_EQ(a.counts.has_value(), b.counts.has_value()) << what;
    if (a.counts) {
        EXPECT_EQ(a.counts->trunnion, b.counts->trunnion) << what;
        EXPECT_EQ(a.counts->shaft, b.counts->shaft) << what;
        EXPECT_EQ(a.counts->inner, b.counts->inner) << what;
        EXPECT_EQ(a.counts->middle, b.counts->middle) << what;
        EXPECT_EQ(a.counts->outer, b.counts->outer) << what;
    }
}

inline void expect_equal_batches(const deck::Batch& a, const deck::Batch& b, const DeckTolerances& tol) {
    const double rel = tol.rel;
    const std::string what = "batch " + a.name;
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.body, b.body) << what;
    EXPECT_EQ(a.ellipsoid.name, b.ellipsoid.name) << what;
    SH_EXPECT_CLOSE(a.ellipsoid.a_km, b.ellipsoid.a_km, rel, what + " a");
    SH_EXPECT_CLOSE(a.ellipsoid.b_km, b.ellipsoid.b_km, rel, what + " b");
    SH_EXPECT_CLOSE(a.ellipsoid.c_km, b.ellipsoid.c_km, rel, what + " c");
    EXPECT_EQ(a.apriori.from_previous, b.apriori.from_previous) << what;
    EXPECT_EQ(a.apriori.previous_method, b.apriori.previous_method) << what;
    const double arel = std::fmax(rel, tol.long_card_rel);
    SH_EXPECT_CLOSE(a.apriori.h_km, b.apriori.h_km, arel, what + " h0");
    SH_EXPECT_CLOSE(a.apriori.bias_mrad, b.apriori.bias_mrad, arel, what + " bT0");
    SH_EXPECT_CLOSE(a.apriori.sigma_h_km, b.apriori.sigma_h_km, arel, what + " sigma h");
    SH_EXPECT_CLOSE(a.apriori.sigma_bias_mrad, b.apriori.sigma_bias_mrad, arel, what + " sigma bT");
    SH_EXPECT_CLOSE(a.apriori.rho, b.apriori.rho, arel, what + " rho");
    SH_EXPECT_CLOSE(a.trunnion_sigma_mrad, b.trunnion_sigma_mrad, rel, what + " SC");
    EXPECT_EQ(a.iterations, b.iterations) << what;
    EXPECT_EQ(a.methods, b.methods) << what;
    EXPECT_EQ(a.max_observations, b.max_observations) << what;
    SH_EXPECT_CLOSE(a.max_span_hours, b.max_span_hours, rel, what + " span limit");
    EXPECT_TRUE(a.solve == b.solve) << what << " SOLVE";
    EXPECT_EQ(a.onboard.has_value(), b.onboard.has_value()) << what << " ONBOARD";
    if (a.onboard && b.onboard) {
        SH_EXPECT_CLOSE(a.onboard->h_km, b.onboard->h_km, rel, what + " ONBOARD h");
        SH_EXPECT_CLOSE(a.onboard->w_position_km, b.onboard->w_position_km, rel,
                        what + " ONBOARD W position");
        SH_EXPECT_CLOSE(a.onboard->w_velocity_km_s, b.onboard->w_velocity_km_s, rel,
                        what + " ONBOARD W velocity");
    }
    EXPECT_EQ(a.edit_k.has_value(), b.edit_k.has_value()) << what;
    if (a.edit_k && b.edit_k) {
        SH_EXPECT_CLOSE(*a.edit_k, *b.edit_k, rel, what + " EDIT k");
    }
    ASSERT_EQ(a.marks.size(), b.marks.size()) << what;
    for (std::size_t i = 0; i < a.marks.size(); ++i) expect_equal_marks(a.marks[i], b.marks[i], tol);
}

/// Every field of two decks but cards, notes and source.
inline void expect_equal_decks(const deck::Deck& a, const deck::Deck& b, const DeckTolerances& tol = {}) {
    const double rel = tol.rel;
    EXPECT_EQ(a.title, b.title);
    EXPECT_EQ(a.vector_covariance.has_value(), b.vector_covariance.has_value());
    if (a.vector_covariance && b.vector_covariance) {
        // Through its VECCOV cards: a round trip, whatever the other tolerances.
        EXPECT_LE((*a.vector_covariance - *b.vector_covariance).cwiseAbs().maxCoeff(),
                  test::tol::round_trip * a.vector_covariance->cwiseAbs().maxCoeff())
            << "vector covariance";
    }
    EXPECT_EQ(a.date_zero.year, b.date_zero.year);
    EXPECT_EQ(a.date_zero.month, b.date_zero.month);
    EXPECT_EQ(a.date_zero.day, b.date_zero.day);
    ASSERT_EQ(a.liftoff.has_value(), b.liftoff.has_value());
    if (a.liftoff) expect_equal_times(*a.liftoff, *b.liftoff, rel, "liftoff");
    EXPECT_EQ(a.times, b.times);
    ASSERT_EQ(a.brcs_year.has_value(), b.brcs_year.has_value());
    if (a.brcs_year) {
        SH_EXPECT_CLOSE(*a.brcs_year, *b.brcs_year, rel, "BRCS year");
    }
    SH_EXPECT_CLOSE(a.earth_radius_unit_km, b.earth_radius_unit_km, rel, "ERADIUS");
    SH_EXPECT_CLOSE(a.dut1_s, b.dut1_s, rel, "UT1 - UTC");
    EXPECT_EQ(a.ephemeris_path, b.ephemeris_path);
    SH_EXPECT_CLOSE(a.shaft_offset_rad, b.shaft_offset_rad, rel, "OPTICS");
    EXPECT_EQ(a.vector.body, b.vector.body);
    expect_equal_times(a.vector.epoch, b.vector.epoch, rel, "vector epoch");
    expect_equal_vectors(a.vector.r_er, b.vector.r_er, rel, "position");
    expect_equal_vectors(a.vector.v_er_per_hr, b.vector.v_er_per_hr, rel, "velocity");
    ASSERT_EQ(a.refsmmat.has_value(), b.refsmmat.has_value());
    if (a.refsmmat) {
        for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) {
                SH_EXPECT_CLOSE((*a.refsmmat)(r, c), (*b.refsmmat)(r, c), rel, "REFSMMAT");
            }
        }
    }
    ASSERT_EQ(a.stars.size(), b.stars.size());
    for (std::size_t i = 0; i < a.stars.size(); ++i) {
        expect_equal_stars(a.stars[i].star, b.stars[i].star, rel, std::fmax(rel, tol.long_card_rel));
    }
    ASSERT_EQ(a.batches.size(), b.batches.size());
    for (std::size_t i = 0; i < a.batches.size(); ++i) expect_equal_batches(a.batches[i], b.batches[i], tol);
}

}  // namespace starhorizon::test
