// The DAF/SPK reader on small files the test writes: Chebyshev series against their closed
// form, both byte orders, the summary list, segment precedence, and every kind of damage the
// reader must reject with a message that says what is wrong.
#include <cmath>
#include <fstream>
#include <iterator>

#include "astro/synthetic_spk.hpp"
#include "starhorizon/astro/data_check.hpp"
#include "starhorizon/astro/data_files.hpp"
#include "starhorizon/astro/spk.hpp"
#include "support.hpp"

namespace sh = starhorizon;
namespace astro = sh::astro;
using sh::ErrorCode;
using sh::test::DafLayout;
using sh::test::expect_error;
using sh::test::make_spk;
using sh::test::SyntheticSegment;
using sh::test::TempDir;
using sh::test::type2_words;
using sh::test::uniform_motion_segment;

namespace {

constexpr double day_s = 86400.0;
const std::vector<astro::SpkBodyPair> moon_only = {{301, 3}};

// Moon/EMB over 8 days in two 4-day records: a cubic series a record, different in each, that
// join in position and velocity at the shared boundary as a JPL ephemeris's records do:
//   x(s) = c0 + c1 s + c2 (2 s^2 - 1) + c3 (4 s^3 - 3 s),  x'(s) = c1 + 4 c2 s + c3 (12 s^2 - 3)
// (record 2's c0 and c1 solve x_2(-1) = x_1(+1), x_2'(-1) = x_1'(+1), exactly in doubles).
const std::vector<std::vector<double>> cubic_records = {
    {300000.0, 2000.0, -30.0, 4.0, -100000.0, 500.0, 7.0, -1.0, 5000.0, -50.0, 3.0, 0.5},
    {303974.0, 2023.0, 20.0, -3.0, -99009.0, 477.0, -6.0, 2.0, 4916.0, -39.25, -2.0, -0.25},
};
constexpr double cubic_init_s = 100.0 * day_s;
constexpr double cubic_intlen_s = 4.0 * day_s;
// The cubics' sizes, for relative tolerances: positions up to 3.2e5 km, velocities of order 1e-2
// km/s (c1 over half a record: 2000 km / 2 days).
constexpr double cubic_position_km = 3.2e5;
constexpr double cubic_velocity_km_s = 1e-2;
// Their records join exactly in doubles (record 2's c0 and c1 solve the join): the join is the
// rounding of the series' sums, far below 1e-9 km and 1e-15 km/s.
constexpr double exact_join_km = 1e-9;
constexpr double exact_join_km_s = 1e-15;
// DE440's records join to a millimetre at worst.
constexpr double de440_join_km = 1e-6;

SyntheticSegment cubic_moon_segment() {
    SyntheticSegment s;
    s.name = "CUBIC MOON";
    s.target_id = 301;
    s.center_id = 3;
    s.start_tdb_s = cubic_init_s;
    s.end_tdb_s = cubic_init_s + 2 * cubic_intlen_s;
    s.words = type2_words(cubic_init_s, cubic_intlen_s, cubic_records);
    return s;
}

astro::StateVector cubic_closed_form(double t_s) {
    const std::size_t i = t_s < cubic_init_s + cubic_intlen_s ? 0 : 1;
    const double radius = 0.5 * cubic_intlen_s;
    const double mid = cubic_init_s + (static_cast<double>(i) + 0.5) * cubic_intlen_s;
    const double s = (t_s - mid) / radius;
    astro::StateVector out;
    for (std::size_t axis = 0; axis < 3; ++axis) {
        const double* c = cubic_records[i].data() + 4 * axis;
        out.r_km[axis] = c[0] + c[1] * s + c[2] * (2 * s * s - 1) + c[3] * (4 * s * s * s - 3 * s);
        out.v_km_s[axis] = (c[1] + 4 * c[2] * s + c[3] * (12 * s * s - 3)) / radius;
    }
    return out;
}

std::string write_spk(const TempDir& dir, const std::vector<SyntheticSegment>& segments,
                      const DafLayout& layout = {}) {
    return dir.write("test.bsp", make_spk(segments, layout));
}

void expect_bad_file(const std::string& path, const std::string& fragment,
                     const std::vector<astro::SpkBodyPair>& needed = moon_only) {
    expect_error([&] { astro::SpkFile spk(path, needed); }, ErrorCode::bad_input, fragment);
    // Every message names the file.
    expect_error([&] { astro::SpkFile spk(path, needed); }, ErrorCode::bad_input, path);
}

// A file with a bad record in its cubic Moon segment: checked whole (SpkCheck::every_record), it
// is rejected as it opens; checked on first use, it opens, and the bad record's first use
// throws the same message (records at the segment's ends use one join, the others two).
void expect_bad_record(const std::string& path, const std::string& fragment) {
    expect_error([&] { astro::SpkFile spk(path, moon_only, astro::SpkCheck::every_record); },
                 ErrorCode::bad_input, fragment);
    expect_error([&] { astro::SpkFile spk(path, moon_only, astro::SpkCheck::every_record); },
                 ErrorCode::bad_input, path);
    const astro::SpkFile lazy(path, moon_only);
    const astro::SpkTrajectory& moon = lazy.trajectory(301, 3);
    std::string first_failure;
    for (const double t : {cubic_init_s + 0.5 * cubic_intlen_s, cubic_init_s + 1.5 * cubic_intlen_s}) {
        try {
            (void)moon.state(t);
        } catch (const sh::Error& e) {
            EXPECT_EQ(e.code(), ErrorCode::bad_input);
            if (first_failure.empty()) first_failure = e.what();
        }
    }
    EXPECT_NE(first_failure.find(fragment), std::string::npos) << first_failure;
    EXPECT_NE(first_failure.find(path), std::string::npos) << first_failure;
}

}  // namespace

TEST(SpkReader, ChebyshevSeriesMatchClosedForm) {
    const TempDir dir;
    const astro::SpkFile spk(write_spk(dir, {cubic_moon_segment()}), moon_only);
    const astro::SpkTrajectory& moon = spk.trajectory(301, 3);
    EXPECT_EQ(moon.segments().front().degree(), 3);
    EXPECT_EQ(moon.segments().front().record_count(), 2u);
    double worst_r = 0.0, worst_v = 0.0;
    for (int i = 0; i <= 64; ++i) {  // both records, their ends included
        const double t = cubic_init_s + 2 * cubic_intlen_s * i / 64.0;
        const astro::StateVector expected = cubic_closed_form(t);
        const astro::StateVector st = moon.state(t);
        const Eigen::Vector3d r = moon.position_km(t);
        worst_r = std::max({worst_r, (r - expected.r_km).norm(), (st.r_km - expected.r_km).norm()});
        worst_v = std::max(worst_v, (st.v_km_s - expected.v_km_s).norm());
    }
    EXPECT_LE(worst_r, sh::test::tol::closed_form * cubic_position_km);
    EXPECT_LE(worst_v, sh::test::tol::closed_form * cubic_velocity_km_s);
}

TEST(SpkReader, BigEndianFileReadsTheSame) {
    const TempDir dir;
    DafLayout big;
    big.big_endian = true;
    const astro::SpkFile little(dir.write("little.bsp", make_spk({cubic_moon_segment()})), moon_only);
    const astro::SpkFile bigfile(dir.write("big.bsp", make_spk({cubic_moon_segment()}, big)), moon_only);
    EXPECT_EQ(little.binary_format(), "LTL-IEEE");
    EXPECT_EQ(bigfile.binary_format(), "BIG-IEEE");
    EXPECT_NE(make_spk({cubic_moon_segment()}), make_spk({cubic_moon_segment()}, big));
    for (int i = 0; i <= 21; ++i) {
        const double t = cubic_init_s + i * 0.38 * day_s;  // to the end of the second record
        EXPECT_EQ(little.trajectory(301, 3).position_km(t), bigfile.trajectory(301, 3).position_km(t));
        EXPECT_EQ(little.trajectory(301, 3).state(t).v_km_s, bigfile.trajectory(301, 3).state(t).v_km_s);
    }
}

TEST(SpkReader, SummaryListOverSeveralRecords) {
    const TempDir dir;
    DafLayout one_per_record;
    one_per_record.summaries_per_record = 1;
    std::vector<SyntheticSegment> segments;
    const int targets[] = {10, 3, 399, 301, 499};
    for (int target : targets) {
        segments.push_back(uniform_motion_segment(target, target > 100 ? 3 : 0, {1.0 * target, 0, 0},
                                                  {0, 1, 0}, 0.0, 32 * day_s, 8 * day_s));
        segments.back().name = "BODY " + std::to_string(target);
    }
    const std::string path = write_spk(dir, segments, one_per_record);
    const astro::SpkFile spk(path, {{10, 0}, {3, 0}, {399, 3}, {301, 3}});
    ASSERT_EQ(spk.summaries().size(), 5u);
    EXPECT_EQ(spk.summaries()[4].name, "BODY 499");
    EXPECT_EQ(spk.summaries()[4].target_id, 499);
    EXPECT_EQ(spk.internal_name(), "STARHORIZON TEST");
    EXPECT_DOUBLE_EQ(spk.trajectory(399, 3).position_km(5 * day_s).x(), 399.0);
    EXPECT_DOUBLE_EQ(spk.trajectory(10, 0).state(5 * day_s).v_km_s.y(), 1.0);
    expect_error([&] { (void)spk.trajectory(499, 3); }, ErrorCode::invalid_argument, "was not loaded");
}

TEST(SpkReader, LaterSegmentWinsAndCoverageIsTheUnion) {
    const TempDir dir;
    const auto early = uniform_motion_segment(301, 3, {1, 0, 0}, {0, 0, 0}, 0.0, 40 * day_s, 4 * day_s);
    const auto late = uniform_motion_segment(301, 3, {2, 0, 0}, {0, 0, 0}, 20 * day_s, 60 * day_s, 4 * day_s);
    const astro::SpkFile spk(write_spk(dir, {early, late}), moon_only);
    const astro::SpkTrajectory& moon = spk.trajectory(301, 3);
    EXPECT_EQ(moon.start_tdb_s(), 0.0);
    EXPECT_EQ(moon.end_tdb_s(), 60 * day_s);
    EXPECT_EQ(moon.position_km(10 * day_s).x(), 1.0);
    EXPECT_EQ(moon.position_km(30 * day_s).x(), 2.0);  // both cover it: the later one in the file
    EXPECT_EQ(moon.position_km(50 * day_s).x(), 2.0);
    expect_error([&] { (void)moon.position_km(61 * day_s); }, ErrorCode::bad_input, "outside the coverage");
    expect_error([&] { (void)moon.state(-1.0); }, ErrorCode::bad_input, "outside the coverage");
    expect_error([&] { (void)moon.position_km(std::nan("")); }, ErrorCode::bad_input, "outside the coverage");
}

TEST(SpkReader, GapBetweenSegmentsIsRejected) {
    const TempDir dir;
    const auto a = uniform_motion_segment(301, 3, {1, 0, 0}, {0, 0, 0}, 0.0, 20 * day_s, 4 * day_s);
    const auto b = uniform_motion_segment(301, 3, {1, 0, 0}, {0, 0, 0}, 40 * day_s, 60 * day_s, 4 * day_s);
    expect_bad_file(write_spk(dir, {a, b}), "leave a gap");
}

TEST(SpkReader, MissingFileIsAnIoError) {
    const TempDir dir;
    expect_error([&] { astro::SpkFile spk(dir.path("absent.bsp"), moon_only); }, ErrorCode::io,
                 "no such file");
    expect_error([&] { astro::SpkFile spk(dir.path(""), moon_only); }, ErrorCode::io, "not a regular file");
}

TEST(SpkReader, DamagedFileRecordIsRejected) {
    const TempDir dir;
    const auto segment = cubic_moon_segment();
    DafLayout layout;
    layout.id_word = "NAIF/DAF";
    expect_bad_file(write_spk(dir, {segment}, layout), "id word is 'NAIF/DAF'");
    layout.id_word = "DAF/CK  ";
    expect_bad_file(write_spk(dir, {segment}, layout), "not a current SPK file");
    layout.id_word = "PK\x03\x04zip!";
    expect_bad_file(write_spk(dir, {segment}, layout), "not a DAF/SPK file");
    layout = {};
    layout.nd = 3;
    expect_bad_file(write_spk(dir, {segment}, layout), "ND = 3, NI = 6");
    layout = {};
    layout.ni = 5;
    expect_bad_file(write_spk(dir, {segment}, layout), "ND = 2, NI = 5");
    layout = {};
    layout.locfmt = "VAX-GFLT";
    expect_bad_file(write_spk(dir, {segment}, layout), "LOCFMT) is 'VAX-GFLT'");
    layout = {};
    layout.damage_ftp = true;
    expect_bad_file(write_spk(dir, {segment}, layout), "FTP validation string");
}

TEST(SpkReader, TruncatedFileIsRejected) {
    const TempDir dir;
    auto bytes = make_spk({cubic_moon_segment()});
    const auto whole = bytes.size();
    bytes.resize(whole - 8);  // the last word
    expect_bad_file(dir.write("a.bsp", bytes), "truncated");
    bytes.resize(1500);  // into the summary record
    expect_bad_file(dir.write("b.bsp", bytes), "truncated");
    bytes.resize(1000);  // not even a file record
    expect_bad_file(dir.write("c.bsp", bytes), "shorter than the 1024-byte file record");
}

TEST(SpkReader, SegmentAddressesOutsideTheFileAreRejected) {
    const TempDir dir;
    auto segment = cubic_moon_segment();
    segment.end_address_shift = 1000;
    expect_bad_file(write_spk(dir, {segment}), "outside the file");
}

TEST(SpkReader, BrokenSummaryListIsRejected) {
    const TempDir dir;
    auto bytes = make_spk({cubic_moon_segment()});
    bytes[1024 + 0] = 0;  // NEXT = 2 (itself): little-endian 2.0 is 00 .. 00 40
    bytes[1024 + 7] = 0x40;
    expect_bad_file(dir.write("loop.bsp", bytes), "summary record 2 is damaged");
}

TEST(SpkReader, SegmentThatCannotBeReadIsRejected) {
    const TempDir dir;
    auto segment = cubic_moon_segment();
    segment.data_type = 3;
    expect_bad_file(write_spk(dir, {segment}), "SPK data type 3; only type 2");
    segment = cubic_moon_segment();
    segment.frame_id = 17;
    expect_bad_file(write_spk(dir, {segment}), "frame 17");
    // A segment of another type for a body nobody asked for is fine.
    auto mars = uniform_motion_segment(499, 4, {1, 0, 0}, {0, 0, 0}, 0.0, 8 * day_s, 4 * day_s);
    mars.data_type = 13;
    EXPECT_NO_THROW(astro::SpkFile(write_spk(dir, {mars, cubic_moon_segment()}), moon_only));
    expect_bad_file(write_spk(dir, {mars}),
                    "no segment for Moon [301] relative to Earth-Moon barycentre [3]");
}

TEST(SpkReader, InconsistentSegmentDataIsRejected) {
    const TempDir dir;
    const auto good = cubic_moon_segment();
    auto damaged = [&](std::size_t word_from_end, double value) {
        auto s = good;
        s.words[s.words.size() - word_from_end] = value;
        return write_spk(dir, {s});
    };
    expect_bad_file(damaged(1, 3.0), "record count N = 3 is inconsistent with the segment length");
    expect_bad_file(damaged(1, 1.5), "record count N = 1.5");
    expect_bad_file(damaged(2, 13.0), "record size RSIZE = 13");
    expect_bad_file(damaged(3, 0.0), "INTLEN = 0");
    expect_bad_file(damaged(4, cubic_init_s + 1000.0), "is not within its records' span");

    auto s = good;
    s.words[14 + 2 + 5] = std::nan("");  // record 2, coefficient 6
    expect_bad_record(write_spk(dir, {s}), "record 2 of 2: coefficient 6 is not finite");
    s = good;
    s.words[3] = HUGE_VAL;
    expect_bad_record(write_spk(dir, {s}), "not finite (inf)");
    s = good;
    s.words[14] += 3600.0;  // MID of record 2
    expect_bad_record(write_spk(dir, {s}), "record 2 of 2 has MID");
    s = good;
    s.words.resize(2);
    expect_bad_file(write_spk(dir, {s}), "fewer than its 4-word directory");
    s = good;
    s.end_tdb_s = s.start_tdb_s - 1.0;
    expect_bad_file(write_spk(dir, {s}), "stated coverage");
}

TEST(SpkReader, RecordsThatDoNotJoinAreCorrupted) {
    // The two cubic records join to rounding; move one coefficient of record 2 by 1 m and the
    // file is rejected, naming the segment, the record and the join.
    const TempDir dir;
    const astro::SpkFile good(write_spk(dir, {cubic_moon_segment()}), moon_only);
    const astro::SpkJoins joins = good.trajectory(301, 3).segments().front().check_every_record();
    EXPECT_LE(joins.largest_km, exact_join_km);
    EXPECT_LE(joins.largest_km_s, exact_join_km_s);
    auto s = cubic_moon_segment();
    s.words[14 + 2 + 4 + 2] += 1e-3;  // record 2, y, c2: +1 m
    expect_bad_record(
        write_spk(dir, {s}),
        "segment 'CUBIC MOON' (Moon [301] relative to Earth-Moon barycentre [3]): record 1 of 2 is "
        "corrupted: records 1 and 2 do not join at");
    s = cubic_moon_segment();
    s.words[14 + 2 + 1] += 1e-8 * cubic_intlen_s;  // record 2, x, c1: the velocity alone, by 2e-8 km/s
    s.words[14 + 2 + 0] += 1e-8 * cubic_intlen_s;  // (c0 with it keeps the position at s = -1)
    expect_bad_record(write_spk(dir, {s}), "do not join");
}

TEST(SpkReader, AnyFlippedByteThatMovesTheMoonIsCaught) {
    // A copy of the bundled excerpt with one byte of one Moon coefficient flipped: either the
    // reader rejects it, naming the segment and the record, or the Moon moves by less than the
    // join tolerance anywhere in that record. Every byte of three coefficients of a record in
    // 1969 (c0, c3 and c12 of x).
    const std::string bundled = sh::astro::data_file("ephemeris/de440-1960-2040.bsp");
    std::ifstream in(bundled, std::ios::binary);
    const std::vector<unsigned char> original((std::istreambuf_iterator<char>(in)),
                                              std::istreambuf_iterator<char>());
    const astro::SpkFile file(bundled, moon_only);
    const astro::SpkType2Segment& moon = file.trajectory(301, 3).segments().front();
    const double t = -30.5 * 365.25 * day_s;  // mid-1969
    const std::size_t record =
        static_cast<std::size_t>(std::floor((t - moon.summary().start_tdb_s) / moon.record_span_s()));
    const std::size_t rsize = 2 + 3 * static_cast<std::size_t>(moon.degree() + 1);
    const TempDir dir;
    int caught = 0, harmless = 0;
    for (const int k : {0, 3, 12}) {
        for (int byte = 0; byte < 8; ++byte) {
            std::vector<unsigned char> bytes = original;
            const std::size_t word =
                static_cast<std::size_t>(moon.summary().begin_address - 1) + record * rsize + 2 + k;
            bytes[8 * word + static_cast<std::size_t>(byte)] ^= 0xFF;
            const std::string path = dir.write("flip.bsp", bytes);
            try {
                const astro::SpkFile flipped(path, moon_only);
                double moved = 0.0;
                for (int i = 0; i <= 32; ++i) {
                    const double ti = moon.summary().start_tdb_s +
                                      (static_cast<double>(record) + i / 32.0) * moon.record_span_s();
                    moved = std::max(moved, (flipped.trajectory(301, 3).position_km(ti) -
                                             file.trajectory(301, 3).position_km(ti))
                                                .norm());
                }
                EXPECT_LE(moved, astro::spk_join_tolerance_km) << "c" << k << " byte " << byte;
                ++harmless;
            } catch (const sh::Error& e) {
                EXPECT_EQ(e.code(), ErrorCode::bad_input);
                const std::string what = e.what();
                EXPECT_NE(what.find("segment '"), std::string::npos) << what;
                EXPECT_NE(what.find("record "), std::string::npos) << what;
                ++caught;
            }
        }
    }
    EXPECT_GE(caught, 10);  // the exponent and high mantissa bytes
    EXPECT_EQ(caught + harmless, 24);
}

TEST(EphemerisCheck, Sha256AndTheBundledFilesProvenance) {
    // FIPS 180-2, appendix B.1: SHA-256("abc").
    const TempDir dir;
    const std::string abc = dir.write("abc.txt", {'a', 'b', 'c'});
    EXPECT_EQ(sh::astro::sha256_of_file(abc),
              "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_FALSE(sh::astro::provenance_of(abc));
    const sh::astro::EphemerisCheck c =
        sh::astro::check_ephemeris(sh::astro::data_file("ephemeris/de440-1960-2040.bsp"));
    ASSERT_EQ(c.segments.size(), 4U);
    std::size_t records = 0;
    for (const auto& s : c.segments) {
        records += s.records;
        EXPECT_LE(s.largest_join_km, de440_join_km);
    }
    EXPECT_EQ(records, 1850U + 1850U + 7398U + 7398U);  // the provenance file's segment list
    ASSERT_TRUE(c.provenance);
    EXPECT_EQ(c.provenance->size_bytes, 6042528U);
    EXPECT_EQ(c.sha256, c.provenance->sha256);
    EXPECT_TRUE(c.provenance_matches());
}
