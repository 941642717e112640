// The star catalog: the bundled Hipparcos stars against the Apollo 11 onboard catalog at B1970.0,
// the strict loader, lookup by octal code and name, user stars, parallax and proper motion.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <erfa.h>
#include <erfam.h>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/error.hpp"
#include "support.hpp"

namespace sh = starhorizon;
namespace astro = sh::astro;
using sh::test::angle_between;
namespace tol = sh::test::tol;

namespace {

constexpr double arcsec_to_rad = sh::constants::arcsec_to_rad;
constexpr double au_km = ERFA_DAU / 1e3;
constexpr double seconds_per_julian_year = ERFA_DJY * astro::seconds_per_day;

const Eigen::Vector3d barycentre = Eigen::Vector3d::Zero();

// Projections of a 114 arcsec displacement on the east and north axes of its start point, against
// pmRA* t and pmDec t: the axes turn along the path (second order, ~1e-4 relative).
constexpr double on_sky_projection = 1e-3;
// Along the line of sight only the light time across 1 au is left: about 500 s of proper motion,
// 2e-5 arcsec for Sirius, against its 0.38 arcsec parallax.
constexpr double parallax_along_line_of_sight = 1e-3;

Eigen::Vector3d unit_from_ra_dec(double ra_rad, double dec_rad) {
    return {std::cos(dec_rad) * std::cos(ra_rad), std::cos(dec_rad) * std::sin(ra_rad), std::sin(dec_rad)};
}

// One row of the Apollo 11 onboard catalog (tests/data/agc_comanche055_stars_1970.tsv).
struct OnboardStar {
    int index = 0;     // decimal
    std::string code;  // octal, as keyed on the DSKY
    Eigen::Vector3d u_brcs1970;
};

std::vector<OnboardStar> load_onboard_catalog() {
    const std::string path = std::string(STARHORIZON_TEST_DATA_DIR) + "/agc_comanche055_stars_1970.tsv";
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    std::vector<OnboardStar> rows;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line.front() == '#') continue;
        std::istringstream fields(line);
        OnboardStar row;
        fields >> row.index >> row.code >> row.u_brcs1970.x() >> row.u_brcs1970.y() >> row.u_brcs1970.z();
        if (!fields) throw std::runtime_error("bad line in " + path + ": '" + line + "'");
        rows.push_back(row);
    }
    return rows;
}

// A scratch catalog file in a fresh temporary folder, removed when the test ends.
class ScratchCatalog {
public:
    ScratchCatalog() {
        const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
        std::random_device entropy;
        folder_ = std::filesystem::temp_directory_path() /
                  ("starhorizon_" + std::string(test->name()) + "_" + std::to_string(entropy()));
        std::filesystem::create_directories(folder_);
    }
    ~ScratchCatalog() {
        std::error_code ignored;
        std::filesystem::remove_all(folder_, ignored);
    }
    ScratchCatalog(const ScratchCatalog&) = delete;
    ScratchCatalog& operator=(const ScratchCatalog&) = delete;

    // Writes the header comment, the column line and `rows`; returns the file's path.
    std::string write(const std::vector<std::string>& rows, bool with_column_line = true) const {
        std::string path = (folder_ / "stars.tsv").string();
        std::ofstream out(path);
        out << "# scratch catalog for a loader test\n";
        if (with_column_line) {
            out << "code\tname\tbayer\thip\tra_deg\tdec_deg\tpmra_cosdec_mas_per_yr\tpmdec_mas_per_yr\t"
                   "parallax_mas\trv_km_s\n";
        }
        for (const auto& row : rows) out << row << "\n";
        return path;
    }
    [[nodiscard]] std::string missing_file() const { return (folder_ / "no-such-file.tsv").string(); }

private:
    std::filesystem::path folder_;
};

const std::string good_row_1 =
    "01\tAlpheratz\talpha And\t677\t2.0969161865\t29.0904311201\t137.4595\t-163.4404\t33.6200\t-";
const std::string good_row_2 =
    "15\tSirius\talpha CMa\t32349\t101.2871553885\t-16.7161157976\t-546.0185\t-1223.0662\t379.2100\t-5.5";

// The row of good_row_2 with field `index` (0-based) replaced by `value`.
std::string row_with(std::size_t index, const std::string& value) {
    std::vector<std::string> fields;
    std::istringstream in(good_row_2);
    for (std::string f; std::getline(in, f, '\t');) fields.push_back(f);
    fields.at(index) = value;
    std::string row;
    for (const auto& f : fields) row += (row.empty() ? "" : "\t") + f;
    return row;
}

// Loading `path` must fail with bad_input, and the message must contain every one of `parts`.
void expect_bad_input(const std::string& path, const std::vector<std::string>& parts) {
    try {
        (void)astro::StarCatalog::load(path);
        ADD_FAILURE() << "loading " << path << " did not throw";
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input) << e.what();
        for (const auto& part : parts)
            EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
                << "'" << part << "' not in: " << e.what();
    }
}

}  // namespace

// ---- The main reference test -------------------------------------------------------------------

TEST(StarCatalog, MatchesApollo11OnboardCatalogAtB1970) {
    // Mean places of 1970.0: space motion from J2000.0 to B1970.0, seen from the barycentre (no
    // parallax), no aberration, rotated into the mean equator and equinox of B1970.0.
    const auto catalog = astro::StarCatalog::bundled();
    const double tt_s = astro::tt_from_besselian_epoch(1970.0);
    const Eigen::Matrix3d brcs_from_gcrs = astro::brcs_from_gcrs(1970.0);
    const auto onboard = load_onboard_catalog();
    ASSERT_EQ(onboard.size(), 37u);
    ASSERT_EQ(catalog.stars().size(), onboard.size());

    double worst_rad = 0.0;
    std::string worst_star;
    std::set<std::string> matched;
    for (const auto& row : onboard) {
        // The index column counts in decimal, the code column is octal: index 8 is code 10.
        EXPECT_EQ(std::stoi(row.code, nullptr, 8), row.index) << "code " << row.code;
        const astro::Star* star = catalog.find(row.code);
        ASSERT_NE(star, nullptr) << "onboard code " << row.code << " not in the bundled catalog";
        matched.insert(star->code);
        const Eigen::Vector3d u_brcs =
            brcs_from_gcrs * astro::star_direction_gcrs(*star, tt_s, barycentre, brcs_from_gcrs);
        const double difference_rad = angle_between(u_brcs, row.u_brcs1970.normalized());
        EXPECT_LE(difference_rad, tol::onboard_star_catalog_rad)
            << star->code << " " << star->name << ": " << difference_rad / arcsec_to_rad << " arcsec";
        if (difference_rad > worst_rad) {
            worst_rad = difference_rad;
            worst_star = star->code + " " + star->name;
        }
    }
    EXPECT_EQ(matched.size(), onboard.size());
    std::cout << "worst difference from the Apollo 11 onboard catalog at B1970.0: " << std::fixed
              << std::setprecision(3) << worst_rad / arcsec_to_rad << " arcsec (" << worst_star << ")\n";
    ::testing::Test::RecordProperty("worst_onboard_difference_arcsec",
                                    std::to_string(worst_rad / arcsec_to_rad));
    ::testing::Test::RecordProperty("worst_onboard_star", worst_star);
}

// ---- The bundled file --------------------------------------------------------------------------

TEST(StarCatalog, BundledHoldsTheThirtySevenApolloStars) {
    const auto catalog = astro::StarCatalog::bundled();
    ASSERT_EQ(catalog.stars().size(), 37u);
    std::set<std::string> codes;
    for (const auto& star : catalog.stars()) {
        codes.insert(star.code);
        EXPECT_EQ(star.code.size(), 2u);
        EXPECT_GT(star.hip, 0) << star.name;
        EXPECT_FALSE(star.bayer.empty()) << star.name;
        EXPECT_EQ(star.rv_km_s, 0.0) << star.name << ": hip2 has no radial velocities";
        EXPECT_GT(star.parallax_arcsec, 0.0) << star.name;
        EXPECT_FALSE(star.u_brcs.has_value());
    }
    EXPECT_EQ(codes.size(), 37u);
    EXPECT_EQ(*codes.begin(), "01");
    EXPECT_EQ(*codes.rbegin(), "45");
}

TEST(StarCatalog, DirectionAtJ2000FromBarycentreIsTheCatalogPosition) {
    const auto catalog = astro::StarCatalog::bundled();
    for (const auto& star : catalog.stars()) {
        const Eigen::Vector3d u =
            astro::star_direction_gcrs(star, 0.0, barycentre, Eigen::Matrix3d::Identity());
        EXPECT_LE(angle_between(u, unit_from_ra_dec(star.ra_rad, star.dec_rad)), tol::round_trip)
            << star.name;
        EXPECT_NEAR(u.norm(), 1.0, tol::round_trip);
    }
}

// ---- Lookup ------------------------------------------------------------------------------------

TEST(StarCatalog, FindsByOctalCodeAndByName) {
    const auto catalog = astro::StarCatalog::bundled();
    const auto name_of = [&](const std::string& key) {
        const astro::Star* s = catalog.find(key);
        return s == nullptr ? std::string("(none)") : s->name;
    };
    EXPECT_EQ(name_of("1"), "Alpheratz");
    EXPECT_EQ(name_of("01"), "Alpheratz");
    EXPECT_EQ(name_of(" 01 "), "Alpheratz");
    EXPECT_EQ(name_of("7"), "Menkar");
    EXPECT_EQ(name_of("10"), "Mirfak");  // octal 10: the eighth star
    EXPECT_EQ(name_of("15"), "Sirius");
    EXPECT_EQ(name_of("45"), "Fomalhaut");
    EXPECT_EQ(name_of("sirius"), "Sirius");
    EXPECT_EQ(name_of("SIRIUS"), "Sirius");
    EXPECT_EQ(name_of("Alkaid"), "Alkaid");
    // Not octal, not a catalog code, or unknown.
    for (const std::string key :
         {"8", "9", "18", "29", "48", "0", "00", "46", "47", "50", "77", "001", "", "Betelgeuse", "Siri"}) {
        EXPECT_EQ(catalog.find(key), nullptr) << "'" << key << "'";
    }
    EXPECT_EQ(catalog.find("31")->hip, 69673);  // Arcturus
}

// ---- The strict loader -------------------------------------------------------------------------

TEST(StarCatalogLoader, ReadsAWellFormedFile) {
    const ScratchCatalog scratch;
    const auto catalog = astro::StarCatalog::load(
        scratch.write({good_row_1, "", "# a comment", good_row_2, "-\tUser star\t-\t-\t10\t20\t0\t0\t0\t"}));
    ASSERT_EQ(catalog.stars().size(), 3u);
    const astro::Star& sirius = *catalog.find("15");
    EXPECT_EQ(sirius.name, "Sirius");
    EXPECT_EQ(sirius.bayer, "alpha CMa");
    EXPECT_EQ(sirius.hip, 32349);
    EXPECT_DOUBLE_EQ(sirius.rv_km_s, -5.5);
    EXPECT_DOUBLE_EQ(sirius.parallax_arcsec, 0.37921);
    // Proper motion in RA is given times cos(dec) and stored as dRA/dt.
    EXPECT_REL_NEAR(sirius.pm_ra_rad_per_year * std::cos(sirius.dec_rad) / (arcsec_to_rad / 1e3), -546.0185,
                    tol::round_trip);
    EXPECT_REL_NEAR(sirius.pm_dec_rad_per_year / (arcsec_to_rad / 1e3), -1223.0662, tol::round_trip);
    EXPECT_EQ(catalog.find("01")->rv_km_s, 0.0);  // '-': unknown
    const astro::Star& user = *catalog.find("user star");
    EXPECT_TRUE(user.code.empty());
    EXPECT_EQ(user.hip, 0);
    EXPECT_TRUE(user.bayer.empty());
    EXPECT_EQ(user.rv_km_s, 0.0);  // empty: unknown
}

TEST(StarCatalogLoader, RejectsMalformedFiles) {
    const ScratchCatalog scratch;
    // Line numbers: 1 comment, 2 column header, 3 good_row_1, 4 the row under test.
    const auto with_bad_row = [&](const std::string& row) { return scratch.write({good_row_1, row}); };
    expect_bad_input(with_bad_row(row_with(5, "-16.7x")),
                     {"stars.tsv", "line 4", "field 6 (dec_deg)", "'-16.7x'", "not a number"});
    expect_bad_input(with_bad_row(row_with(4, "")), {"line 4", "ra_deg", "not a number"});
    expect_bad_input(with_bad_row(row_with(6, "nan")),
                     {"line 4", "pmra_cosdec_mas_per_yr", "'nan'", "not finite"});
    expect_bad_input(with_bad_row(row_with(8, "inf")), {"line 4", "parallax_mas", "'inf'", "not finite"});
    expect_bad_input(with_bad_row(row_with(5, "90.5")), {"line 4", "dec_deg", "'90.5'", "outside [-90, 90]"});
    expect_bad_input(with_bad_row(row_with(5, "-95")), {"line 4", "dec_deg", "'-95'"});
    expect_bad_input(with_bad_row(row_with(4, "360")), {"line 4", "ra_deg", "'360'", "outside [0, 360)"});
    expect_bad_input(with_bad_row(row_with(8, "-0.5")), {"line 4", "parallax_mas", "'-0.5'", "negative"});
    expect_bad_input(with_bad_row(row_with(9, "fast")), {"line 4", "rv_km_s", "'fast'"});
    expect_bad_input(with_bad_row(row_with(3, "12x")), {"line 4", "hip", "'12x'"});
    expect_bad_input(with_bad_row(row_with(0, "08")), {"line 4", "field 1 (code)", "'08'", "octal"});
    expect_bad_input(with_bad_row(row_with(0, "46")), {"line 4", "code", "'46'"});
    expect_bad_input(with_bad_row(row_with(1, "")), {"line 4", "name", "empty"});
    expect_bad_input(with_bad_row(row_with(1, "12")), {"line 4", "name", "'12'", "digits"});
    // Duplicates: the code (in any spelling) and the name (in any case).
    expect_bad_input(with_bad_row(row_with(0, "1")),
                     {"line 4", "code", "'1'", "duplicates the code of line 3"});
    expect_bad_input(with_bad_row(row_with(1, "ALPHERATZ")), {"line 4", "name", "'ALPHERATZ'", "line 3"});
    // Wrong column count.
    expect_bad_input(with_bad_row(good_row_2 + "\textra"),
                     {"line 4", "11 tab-separated fields, expected 10"});
    expect_bad_input(
        with_bad_row(
            "15\tSirius\talpha CMa\t32349\t101.2871553885\t-16.7161157976\t-546.0185\t-1223.0662\t379.2100"),
        {"line 4", "9 tab-separated fields, expected 10"});
    expect_bad_input(with_bad_row("15 Sirius alpha-CMa 32349 101.28 -16.71 -546.0 -1223.0 379.2 -"),
                     {"line 4", "1 tab-separated fields"});
    // No or a wrong column header.
    expect_bad_input(scratch.write({good_row_1}, /*with_column_line=*/false), {"line 2", "column header"});
    expect_bad_input(scratch.write({}, /*with_column_line=*/false), {"no column header"});
}

TEST(StarCatalogLoader, MissingFileIsAnIoError) {
    const ScratchCatalog scratch;
    const std::string path = scratch.missing_file();
    try {
        (void)astro::StarCatalog::load(path);
        ADD_FAILURE() << "no exception";
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::io);
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
}

// ---- User stars --------------------------------------------------------------------------------

TEST(StarCatalogUserStars, BrcsVectorRoundTripsThroughStarDirection) {
    auto catalog = astro::StarCatalog::bundled();
    const Eigen::Matrix3d brcs_from_gcrs = astro::brcs_from_gcrs(1969.0);
    sh::test::Random rng(1969);
    for (int i = 0; i < 50; ++i) {
        astro::Star star;
        star.name = "Target " + std::to_string(i);
        const Eigen::Vector3d u_brcs = rng.unit_vector();
        star.u_brcs = 3.0 * u_brcs;  // stored normalised
        catalog.add(star);
        const astro::Star* added = catalog.find("target " + std::to_string(i));
        ASSERT_NE(added, nullptr);
        // Time and observer do not matter for a fixed BRCS direction.
        const Eigen::Vector3d u_gcrs = astro::star_direction_gcrs(*added, rng.uniform(-1e9, 1e9),
                                                                  rng.unit_vector() * au_km, brcs_from_gcrs);
        EXPECT_NEAR(u_gcrs.norm(), 1.0, tol::round_trip);
        EXPECT_LE((brcs_from_gcrs * u_gcrs - u_brcs).norm(), tol::round_trip) << "case " << i;
    }
    EXPECT_EQ(catalog.stars().size(), 37u + 50u);
}

TEST(StarCatalogUserStars, CatalogAstrometryStarIsUsable) {
    auto catalog = astro::StarCatalog::bundled();
    astro::Star star;
    star.name = "Extra";
    star.code = "";
    star.ra_rad = -0.5;  // reduced to [0, 2 pi)
    star.dec_rad = 0.3;
    catalog.add(star);
    const astro::Star& extra = *catalog.find("EXTRA");
    EXPECT_NEAR(extra.ra_rad, 2.0 * sh::constants::pi - 0.5, tol::round_trip);
    const Eigen::Vector3d u = astro::star_direction_gcrs(extra, 0.0, barycentre, Eigen::Matrix3d::Identity());
    EXPECT_LE(angle_between(u, unit_from_ra_dec(-0.5, 0.3)), tol::round_trip);
}

TEST(StarCatalogUserStars, AddRejectsBadStars) {
    auto catalog = astro::StarCatalog::bundled();
    const auto expect_rejected = [&](const astro::Star& star, const std::string& part) {
        try {
            catalog.add(star);
            ADD_FAILURE() << "'" << star.name << "' was added";
        } catch (const sh::Error& e) {
            EXPECT_EQ(e.code(), sh::ErrorCode::bad_input) << e.what();
            EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
                << "'" << part << "' not in: " << e.what();
        }
    };
    astro::Star s;
    s.name = "sirius";
    expect_rejected(s, "already in the catalog");
    s.name = "New";
    s.code = "15";
    expect_rejected(s, "code 15");
    s.code = "8";
    expect_rejected(s, "'8' is not an Apollo star code");
    s.code = "";
    s.name = "";
    expect_rejected(s, "name");
    s.name = "17";
    expect_rejected(s, "digits");
    s.name = "New";
    s.dec_rad = 1.6;
    expect_rejected(s, "declination");
    s.dec_rad = 0.0;
    s.parallax_arcsec = -1e-3;
    expect_rejected(s, "parallax");
    s.parallax_arcsec = 0.0;
    s.pm_ra_rad_per_year = std::nan("");
    expect_rejected(s, "not finite");
    s.pm_ra_rad_per_year = 0.0;
    s.u_brcs = Eigen::Vector3d::Zero();
    expect_rejected(s, "BRCS direction");
    s.u_brcs = Eigen::Vector3d(1.0, std::numeric_limits<double>::infinity(), 0.0);
    expect_rejected(s, "BRCS direction");
    s.u_brcs.reset();
    catalog.add(s);  // now well formed
    EXPECT_EQ(catalog.stars().size(), 38u);
    s.code = "46";  // the Sun's code, not a star's
    s.name = "Other";
    expect_rejected(s, "'46'");
}

TEST(StarCatalog, NonFiniteTimeOrObserverIsRejected) {
    const auto catalog = astro::StarCatalog::bundled();
    const astro::Star& vega = *catalog.find("Vega");
    const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
    EXPECT_THROW((void)astro::star_direction_gcrs(vega, std::nan(""), barycentre, identity), sh::Error);
    EXPECT_THROW((void)astro::star_direction_gcrs(vega, 0.0, Eigen::Vector3d(std::nan(""), 0, 0), identity),
                 sh::Error);
}

// ---- Parallax and proper motion ----------------------------------------------------------------

// An observer 1 au from the barycentre at right angles to the star sees it displaced by the
// parallax, away from the observer's offset; along the line of sight it is not displaced.
void expect_annual_parallax(const astro::Star& star, double tt_s) {
    const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
    const Eigen::Vector3d u0 = astro::star_direction_gcrs(star, tt_s, barycentre, identity);
    const Eigen::Vector3d across = u0.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d u_across = astro::star_direction_gcrs(star, tt_s, across * au_km, identity);
    const double expected_rad = star.parallax_arcsec * arcsec_to_rad;
    EXPECT_REL_NEAR(angle_between(u_across, u0), expected_rad, tol::first_order) << star.name;
    EXPECT_LT((u_across - u0).dot(across), 0.0)
        << star.name << ": parallax moves the star away from the offset";
    const Eigen::Vector3d u_along = astro::star_direction_gcrs(star, tt_s, u0 * au_km, identity);
    EXPECT_LT(angle_between(u_along, u0), parallax_along_line_of_sight * expected_rad) << star.name;
}

TEST(StarCatalogSpaceMotion, ParallaxOfSiriusAtOneAu) {
    const auto catalog = astro::StarCatalog::bundled();
    const astro::Star& sirius = *catalog.find("Sirius");
    EXPECT_NEAR(sirius.parallax_arcsec, 0.379, tol::last_decimal(3));
    expect_annual_parallax(sirius, astro::tt_from_besselian_epoch(1970.0));
}

TEST(StarCatalogSpaceMotion, ParallaxOfRigilKentaurusAtOneAu) {
    // Rigil Kentaurus (alpha Cen A, HIP 71683) is not an Apollo star: a user star with its
    // Hipparcos (I/311) astrometry, parallax 754.81 mas.
    auto catalog = astro::StarCatalog::bundled();
    astro::Star star;
    star.name = "Rigil Kentaurus";
    star.hip = 71683;
    star.ra_rad = 3.8383352142;
    star.dec_rad = -1.0617735850;
    star.pm_ra_rad_per_year = -3679.25e-3 * arcsec_to_rad / std::cos(star.dec_rad);
    star.pm_dec_rad_per_year = 473.67e-3 * arcsec_to_rad;
    star.parallax_arcsec = 0.75481;
    catalog.add(star);
    expect_annual_parallax(*catalog.find("rigil kentaurus"), astro::tt_from_besselian_epoch(1969.0));
}

TEST(StarCatalogSpaceMotion, ArcturusMovesByItsProperMotionTimesTheInterval) {
    // Hand computation: with no radial velocity the star moves on a straight line at its
    // transverse angular rate mu = sqrt((dRA/dt cos dec)^2 + (dDec/dt)^2), so over t years the
    // direction turns by atan(mu t) ~ mu t (2.279 arcsec/yr: 114 arcsec in 50 years), east by
    // pmRA* t and north by pmDec t.
    const auto catalog = astro::StarCatalog::bundled();
    const astro::Star& arcturus = *catalog.find("31");
    ASSERT_EQ(arcturus.name, "Arcturus");
    const double pm_east_rad_per_year = arcturus.pm_ra_rad_per_year * std::cos(arcturus.dec_rad);
    const double pm_north_rad_per_year = arcturus.pm_dec_rad_per_year;
    const double mu_rad_per_year = std::hypot(pm_east_rad_per_year, pm_north_rad_per_year);
    EXPECT_NEAR(mu_rad_per_year / arcsec_to_rad, 2.279, tol::last_decimal(3));

    const double years = 50.0;
    const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
    const Eigen::Vector3d u0 = astro::star_direction_gcrs(arcturus, 0.0, barycentre, identity);
    const Eigen::Vector3d u50 =
        astro::star_direction_gcrs(arcturus, years * seconds_per_julian_year, barycentre, identity);
    EXPECT_REL_NEAR(angle_between(u0, u50), mu_rad_per_year * years, tol::first_order);

    const double ra = arcturus.ra_rad, dec = arcturus.dec_rad;
    const Eigen::Vector3d east(-std::sin(ra), std::cos(ra), 0.0);
    const Eigen::Vector3d north(-std::sin(dec) * std::cos(ra), -std::sin(dec) * std::sin(ra), std::cos(dec));
    const Eigen::Vector3d moved = u50 - u0;
    // Mixing up dRA/dt and dRA/dt cos(dec) would be 5 % (3 arcsec) off in the east component.
    EXPECT_REL_NEAR(moved.dot(east), pm_east_rad_per_year * years, on_sky_projection);
    EXPECT_REL_NEAR(moved.dot(north), pm_north_rad_per_year * years, on_sky_projection);
}
