// The CSM trajectory from an SPK file (read_spk_trajectory): files SPICE wrote, evaluated by us and
// by SPICE (tests/data/spk-trajectory-fixture.json, tools/make_spk_fixtures.py), and copies of
// them damaged byte by byte, each of which must be refused with a message naming the file, the
// segment and the record.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "astro/synthetic_spk.hpp"
#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/error.hpp"
#include "support.hpp"

namespace sh = starhorizon;
namespace astro = sh::astro;
namespace fs = std::filesystem;
using sh::ErrorCode;
using sh::test::expect_error;
using sh::test::read_bytes;
using sh::test::TempDir;

namespace {

// SPICE's states and ours differ by the rounding of two implementations of the same
// interpolation (the same states, epochs and window): measured 2e-12 km and 2e-15 km/s at worst
// (Trajectory.AgreesWithSpice prints it). The tolerance is the issue's, 1 mm and 1 mm/s.
constexpr double spice_position_km = 1e-6;
constexpr double spice_velocity_km_s = 1e-6;

fs::path data_dir() {
    return STARHORIZON_TEST_DATA_DIR;
}

const nlohmann::json& fixture() {
    static const nlohmann::json j =
        nlohmann::json::parse(sh::test::slurp(data_dir() / "spk-trajectory-fixture.json"));
    return j;
}

const nlohmann::json& fixture_file(const std::string& name) {
    for (const auto& f : fixture()["files"]) {
        if (f["file"] == "spk/" + name) return f;
    }
    throw std::runtime_error("no fixture entry for " + name);
}

std::string fixture_path(const std::string& name) {
    return (data_dir() / "spk" / name).string();
}

// The layout of a fixture's bytes (NAIF's DAF Required Reading, little-endian as SPICE wrote
// them here), read independently of the library: the summary record, segment i's summary
// fields, and its data words.
std::int32_t int32_at(const std::vector<unsigned char>& b, std::size_t at) {
    std::int32_t v = 0;
    std::memcpy(&v, b.data() + at, 4);
    return v;
}
void put_int32(std::vector<unsigned char>& b, std::size_t at, std::int32_t v) {
    std::memcpy(b.data() + at, &v, 4);
}
double double_at(const std::vector<unsigned char>& b, std::size_t at) {
    double v = 0.0;
    std::memcpy(&v, b.data() + at, 8);
    return v;
}
void put_double(std::vector<unsigned char>& b, std::size_t at, double v) {
    std::memcpy(b.data() + at, &v, 8);
}
std::size_t summary_at(const std::vector<unsigned char>& b, std::size_t segment) {
    const auto fward = static_cast<std::size_t>(int32_at(b, 76));
    return (fward - 1) * 1024 + 24 + 40 * segment;
}
enum Field { target = 0, center = 1, frame = 2, type = 3, begin_address = 4, end_address = 5 };
std::size_t field_at(const std::vector<unsigned char>& b, std::size_t segment, Field f) {
    return summary_at(b, segment) + 16 + 4 * static_cast<std::size_t>(f);
}
// The byte offset of word `k` (0-based) of segment `segment`'s data.
std::size_t word_at(const std::vector<unsigned char>& b, std::size_t segment, std::size_t k) {
    const auto begin = static_cast<std::size_t>(int32_at(b, field_at(b, segment, begin_address)));
    return (begin - 1 + k) * 8;
}
// The byte offset of the last word of segment `segment`'s data, minus `back` words.
std::size_t last_word_at(const std::vector<unsigned char>& b, std::size_t segment, std::size_t back = 0) {
    const auto end = static_cast<std::size_t>(int32_at(b, field_at(b, segment, end_address)));
    return (end - 1 - back) * 8;
}

std::string g17(double x) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return buf;
}

double norm3(const Eigen::Vector3d& a, const nlohmann::json& b) {
    return (a - Eigen::Vector3d(b[0].get<double>(), b[1].get<double>(), b[2].get<double>())).norm();
}

// A damaged copy of fixture `name` must be refused, naming the copy and `fragment`.
template <typename Damage>
void expect_refused(const std::string& name, Damage damage, const std::string& fragment) {
    const TempDir dir;
    std::vector<unsigned char> bytes = read_bytes(fixture_path(name));
    damage(bytes);
    const std::string path = dir.write("damaged-" + name, bytes);
    expect_error([&] { (void)astro::read_spk_trajectory(path); }, ErrorCode::bad_input, fragment);
    expect_error([&] { (void)astro::read_spk_trajectory(path); }, ErrorCode::bad_input, "'" + path + "'");
}

const char* const type13 = "csm-earth-type13.bsp";
const char* const type9 = "csm-earth-type9.bsp";
const char* const segments = "csm-earth-segments.bsp";
const char* const moon = "csm-moon-type13.bsp";
// csm-earth-type13.bsp: 111 states, so 666 state words, 111 epochs, 1 directory entry.
constexpr std::size_t type13_states = 111;

}  // namespace

TEST(SpkTrajectory, AgreesWithSpice) {
    double worst_km = 0.0, worst_km_s = 0.0;
    std::size_t cases = 0;
    for (const auto& f : fixture()["files"]) {
        const std::string name = f["file"].get<std::string>().substr(4);
        const auto file = astro::read_spk_trajectory(fixture_path(name));
        EXPECT_EQ(file->path(), fixture_path(name));
        EXPECT_EQ(file->center(), f["center"] == 399 ? astro::Body::earth : astro::Body::moon) << name;
        const auto spans = file->coverage();
        ASSERT_EQ(spans.size(), f["coverage"].size()) << name;
        for (std::size_t i = 0; i < spans.size(); ++i) {
            EXPECT_EQ(spans[i].start_tdb_s, f["coverage"][i][0].get<double>()) << name;
            EXPECT_EQ(spans[i].end_tdb_s, f["coverage"][i][1].get<double>()) << name;
        }
        for (const auto& c : f["states"]) {
            const double t = c["tdb_s"].get<double>();
            const astro::StateVector s = file->state_gcrs(t);
            const double dr = norm3(s.r_km, c["r_km"]), dv = norm3(s.v_km_s, c["v_km_s"]);
            EXPECT_LE(dr, spice_position_km) << name << " at " << c["note"] << " (TDB " << t << " s)";
            EXPECT_LE(dv, spice_velocity_km_s) << name << " at " << c["note"] << " (TDB " << t << " s)";
            worst_km = std::max(worst_km, dr);
            worst_km_s = std::max(worst_km_s, dv);
            ++cases;
        }
    }
    EXPECT_GE(cases, 190U);
    std::printf("SPICE against read_spk_trajectory, %zu states: worst %.3g km, %.3g km/s\n", cases, worst_km,
                worst_km_s);
}

TEST(SpkTrajectory, DescriptionNamesTargetCenterSegmentsAndInterpolation) {
    const auto describe = [](const std::string& name) {
        return astro::read_spk_trajectory(fixture_path(name))->description();
    };
    EXPECT_EQ(describe(type13),
              "SPK, target -9 relative to the Earth, 1 segment (type 13, window 8), J2000, TDB");
    EXPECT_EQ(describe(type9),
              "SPK, target -9 relative to the Earth, 1 segment (type 9, degree 8), J2000, TDB");
    EXPECT_EQ(
        describe(segments),
        "SPK, target -9 relative to the Earth, 4 segments (type 13, window 4; type 9, degree 7; type 3, "
        "degree 12; type 2, degree 12), J2000, TDB");
    EXPECT_EQ(describe(moon),
              "SPK, target -9 relative to the Moon, 1 segment (type 13, window 5), J2000, TDB");
    // The fixture's own account of the segments agrees.
    EXPECT_EQ(fixture_file(type13)["segments"][0]["states"], type13_states);
    EXPECT_EQ(fixture_file(type13)["segments"][0]["window"], 8);
}

TEST(SpkTrajectory, TheTargetIsTheOnlyOneOrTheOneNamed) {
    EXPECT_EQ(astro::read_spk_trajectory(fixture_path(type13), -9)->center(), astro::Body::earth);
    expect_error([] { (void)astro::read_spk_trajectory(fixture_path(type13), -99); }, ErrorCode::bad_input,
                 "no segment for target -99 (the file's targets: -9)");
    // Segment 1 of four given to another target: the file holds two, and -9 has the other three.
    const TempDir dir;
    std::vector<unsigned char> bytes = read_bytes(fixture_path(segments));
    put_int32(bytes, field_at(bytes, 0, target), -10);
    const std::string path = dir.write("two-targets.bsp", bytes);
    expect_error([&] { (void)astro::read_spk_trajectory(path); }, ErrorCode::bad_input,
                 "holds several targets (-10, -9)");
    const auto csm = astro::read_spk_trajectory(path, -9);
    EXPECT_NE(csm->description().find("3 segments (type 9, degree 7; type 3"), std::string::npos)
        << csm->description();
    ASSERT_EQ(csm->coverage().size(), 1U);
    EXPECT_EQ(csm->coverage()[0].start_tdb_s, fixture_file(segments)["coverage"][1][0].get<double>());
    EXPECT_EQ(astro::read_spk_trajectory(path, -10)->coverage()[0].end_tdb_s,
              fixture_file(segments)["coverage"][0][1].get<double>());
}

TEST(SpkTrajectory, ATimeInAGapOrOutsideTheCoverageNamesTheFileAndTheTime) {
    const auto file = astro::read_spk_trajectory(fixture_path(segments));
    const auto spans = file->coverage();
    ASSERT_EQ(spans.size(), 2U);  // 0-40 min and 60-150 min: the gap is not an error by itself
    const double in_gap = 0.5 * (spans[0].end_tdb_s + spans[1].start_tdb_s);
    const std::string path = fixture_path(segments);
    for (const double t : {in_gap, spans[0].start_tdb_s - 1.0, spans[1].end_tdb_s + 1e-3}) {
        expect_error([&] { (void)file->state_gcrs(t); }, ErrorCode::bad_input, "'" + path + "'");
        expect_error([&] { (void)file->state_gcrs(t); }, ErrorCode::bad_input,
                     "(TDB " + g17(t) + " s) is not covered");
    }
    expect_error([&] { (void)file->state_gcrs(in_gap); }, ErrorCode::bad_input,
                 "falls in the gap between segments from 1968-12-21");
    expect_error([&] { (void)file->state_gcrs(std::numeric_limits<double>::quiet_NaN()); },
                 ErrorCode::bad_input, "is not covered");
    // The ends of the spans themselves are covered.
    for (const auto& span : spans) {
        EXPECT_NO_THROW((void)file->state_gcrs(span.start_tdb_s));
        EXPECT_NO_THROW((void)file->state_gcrs(span.end_tdb_s));
    }
}

TEST(SpkTrajectory, BigEndianCopyReadsTheSame) {
    // Every number of the file byte-swapped and LOCFMT "BIG-IEEE": the same states to the bit.
    for (const char* name : {type13, segments}) {
        const std::vector<unsigned char> little = read_bytes(fixture_path(name));
        std::vector<unsigned char> big = little;
        const auto swap = [&](std::size_t at, std::size_t n) {
            for (std::size_t i = 0; i < n; ++i) big[at + i] = little[at + n - 1 - i];
        };
        for (const std::size_t at : {8, 12, 76, 80, 84}) swap(at, 4);
        std::memcpy(big.data() + 88, "BIG-IEEE", 8);
        for (auto record = static_cast<std::size_t>(int32_at(little, 76)); record != 0;) {
            const std::size_t at = (record - 1) * 1024;
            const auto count = static_cast<std::size_t>(double_at(little, at + 16));
            for (const std::size_t k : {0, 8, 16}) swap(at + k, 8);
            for (std::size_t i = 0; i < count; ++i) {
                const std::size_t s = at + 24 + 40 * i;
                swap(s, 8);
                swap(s + 8, 8);
                for (std::size_t k = 0; k < 6; ++k) swap(s + 16 + 4 * k, 4);
                const auto first = static_cast<std::size_t>(int32_at(little, s + 32));
                const auto last = static_cast<std::size_t>(int32_at(little, s + 36));
                for (std::size_t w = first; w <= last; ++w) swap((w - 1) * 8, 8);
            }
            record = static_cast<std::size_t>(double_at(little, at));
        }
        const TempDir dir;
        const auto a = astro::read_spk_trajectory(fixture_path(name));
        const auto b = astro::read_spk_trajectory(dir.write("big.bsp", big));
        EXPECT_EQ(a->description(), b->description());
        for (const auto& c : fixture_file(name)["states"]) {
            const double t = c["tdb_s"].get<double>();
            EXPECT_EQ(a->state_gcrs(t).r_km, b->state_gcrs(t).r_km) << name << " " << c["note"];
            EXPECT_EQ(a->state_gcrs(t).v_km_s, b->state_gcrs(t).v_km_s) << name << " " << c["note"];
        }
    }
}

TEST(SpkTrajectory, CenterFrameAndTypeMustBeTheTrajectorys) {
    expect_refused(
        type13, [](auto& b) { put_int32(b, field_at(b, 0, center), 10); },
        "segment 'CSM EARTH TYPE 13' (NAIF body -9 relative to Sun [10]): center Sun [10]; a CSM "
        "trajectory is relative to the Earth [399] or the Moon [301]");
    expect_refused(
        type13, [](auto& b) { put_int32(b, field_at(b, 0, center), 3); }, "center Earth-Moon barycentre [3]");
    expect_refused(
        segments, [](auto& b) { put_int32(b, field_at(b, 2, center), 301); },
        "segment 'CSM UPDATE' (NAIF body -9 relative to Moon [301]): center Moon [301], but an earlier "
        "segment of target -9 is relative to Earth [399]: all must be relative to one center");
    expect_refused(
        type13, [](auto& b) { put_int32(b, field_at(b, 0, frame), 17); },
        "segment 'CSM EARTH TYPE 13' (NAIF body -9 relative to Earth [399]): frame 17; only J2000 "
        "(frame 1, the ICRF) is read");
    expect_refused(
        moon, [](auto& b) { put_int32(b, field_at(b, 0, type), 5); },
        "segment 'CSM MOON TYPE 13' (NAIF body -9 relative to Moon [301]): SPK data type 5");
    // The file-level checks are the planetary reader's.
    expect_refused(
        type9, [](auto& b) { b[699 + 7] = '\n'; }, "the FTP validation string (bytes 699-726) is damaged");
    expect_refused(
        type9, [](auto& b) { b.resize(5000); }, "truncated: 5000 bytes");
    expect_refused(
        type9, [](auto& b) { std::memcpy(b.data(), "DAF/CK  ", 8); }, "id word is 'DAF/CK  '");
}

TEST(SpkTrajectory, CorruptedStatesEpochsAndDirectoryNameTheSegmentAndRecord) {
    const std::size_t n = type13_states, epochs = 6 * n;
    const std::string seg = "segment 'CSM EARTH TYPE 13' (NAIF body -9 relative to Earth [399]): ";
    expect_refused(
        type13, [&](auto& b) { put_double(b, word_at(b, 0, 6 * 4 + 1), std::nan("")); },
        seg + "state 5 of 111 (1968-12-21");
    expect_refused(
        type13, [&](auto& b) { put_double(b, word_at(b, 0, 6 * 4 + 1), std::nan("")); },
        "): component 2 is not finite (nan)");
    expect_refused(
        type13,
        [&](auto& b) { put_double(b, word_at(b, 0, 6 * 110 + 5), std::numeric_limits<double>::infinity()); },
        "state 111 of 111");
    expect_refused(
        type13,
        [&](auto& b) {
            const double e10 = double_at(b, word_at(b, 0, epochs + 9));
            put_double(b, word_at(b, 0, epochs + 9), double_at(b, word_at(b, 0, epochs + 10)));
            put_double(b, word_at(b, 0, epochs + 10), e10);
        },
        seg + "epoch 11 of 111, 1968-12-21");
    expect_refused(
        type13,
        [&](auto& b) { put_double(b, word_at(b, 0, epochs + 9), double_at(b, word_at(b, 0, epochs + 8))); },
        "is not after epoch 9");
    expect_refused(
        type13, [&](auto& b) { put_double(b, word_at(b, 0, epochs + 2), std::nan("")); },
        seg + "epoch 3 of 111 is not finite");
    // The directory: its one entry (epoch 100) changed, by a microsecond.
    expect_refused(
        type13,
        [&](auto& b) {
            const std::size_t at = word_at(b, 0, 7 * n);
            put_double(b, at, double_at(b, at) + 1e-6);
        },
        seg + "epoch directory entry 1 of 1 is ");
    // The control words: the window (size - 1) and the state count.
    expect_refused(
        type13, [&](auto& b) { put_double(b, last_word_at(b, 0, 1), 14.0); },
        seg + "window size - 1 = 14: a type-13 window holds 1 to 14 states");
    expect_refused(
        type13, [&](auto& b) { put_double(b, last_word_at(b, 0, 1), 6.5); }, "window size - 1 = 6.5");
    expect_refused(
        type9, [&](auto& b) { put_double(b, last_word_at(b, 0, 1), 28.0); },
        "polynomial degree 28: a type-9 degree is a whole number from 1 to 27");
    expect_refused(
        type9, [&](auto& b) { put_double(b, last_word_at(b, 0, 1), 0.0); }, "polynomial degree 0");
    expect_refused(
        type13, [&](auto& b) { put_double(b, last_word_at(b, 0), 110.0); },
        seg + "holds 780 words, but N = 110 states take 7 N + floor((N - 1) / 100) + 2 = 773");
    // A count far beyond the segment is refused before anything is allocated from it.
    expect_refused(
        type13, [&](auto& b) { put_double(b, last_word_at(b, 0), 1e15); },
        seg + "state count N = 1000000000000000 (the last word): must be a whole number from 1 to 111");
    expect_refused(
        type13, [&](auto& b) { put_double(b, last_word_at(b, 0), -1.0); }, "state count N = -1");
    // The summary's coverage must lie within the epochs.
    expect_refused(
        type13, [&](auto& b) { put_double(b, summary_at(b, 0), double_at(b, summary_at(b, 0)) - 1.0); },
        seg + "stated coverage 1968-12-21");
    expect_refused(
        moon, [&](auto& b) { put_double(b, summary_at(b, 0) + 8, double_at(b, summary_at(b, 0)) - 1.0); },
        "is not within its states' epochs");
    // A segment's word count must match its layout (the summary's end address one word short).
    expect_refused(
        type9,
        [&](auto& b) {
            const std::size_t at = field_at(b, 0, end_address);
            put_int32(b, at, int32_at(b, at) - 1);
        },
        "segment 'CSM EARTH TYPE 9' (NAIF body -9 relative to Earth [399]): holds 498 words, but N = 8 "
        "states take 7 N + floor((N - 1) / 100) + 2 = 58");
}

TEST(SpkTrajectory, CorruptedChebyshevRecordsNameTheSegmentAndRecord) {
    // csm-earth-segments.bsp: segment 3 is type 3 (2 records of 2 + 6 x 13 words), segment 4 type 2
    // (3 records of 2 + 3 x 13 words).
    expect_refused(
        segments,
        [&](auto& b) {
            const std::size_t at = word_at(b, 2, 80);  // record 2's MID
            put_double(b, at, double_at(b, at) + 1.0);
        },
        "segment 'CSM UPDATE' (NAIF body -9 relative to Earth [399]): record 2 of 2 has MID = ");
    expect_refused(
        segments, [&](auto& b) { put_double(b, word_at(b, 3, 41 + 2 + 4), std::nan("")); },
        "segment 'CSM ARC 4' (NAIF body -9 relative to Earth [399]): record 2 of 3: coefficient 5 is "
        "not finite");
    expect_refused(
        segments, [&](auto& b) { put_double(b, last_word_at(b, 3, 1), 42.0); },
        "segment 'CSM ARC 4' (NAIF body -9 relative to Earth [399]): record size RSIZE = 42 words: "
        "must be 2 + 3 (degree + 1)");
    expect_refused(
        segments, [&](auto& b) { put_double(b, last_word_at(b, 2, 1), 81.0); },
        "record size RSIZE = 81 words: must be 2 + 6 (degree + 1)");
    expect_refused(
        segments, [&](auto& b) { put_double(b, last_word_at(b, 3), 2.0); },
        "record count N = 2 is inconsistent with the segment length");
}

TEST(SpkTrajectory, SegmentsTooShortForTheirWindowAreRefused) {
    // Written by the tests' own writer: 3 states of a type-13 segment that declares a window of 4,
    // and a type-9 segment of one word.
    const TempDir dir;
    sh::test::SyntheticSegment s;
    s.name = "SHORT";
    s.target_id = -9;
    s.center_id = 399;
    s.data_type = 13;
    s.start_tdb_s = 0.0;
    s.end_tdb_s = 120.0;
    for (int i = 0; i < 3; ++i) s.words.insert(s.words.end(), {7000.0 + i, 0.0, 0.0, 0.0, 7.5, 0.0});
    s.words.insert(s.words.end(), {0.0, 60.0, 120.0, 3.0, 3.0});  // epochs, window - 1, N
    expect_error(
        [&] { (void)astro::read_spk_trajectory(dir.write("short.bsp", sh::test::make_spk({s}))); },
        ErrorCode::bad_input,
        "segment 'SHORT' (NAIF body -9 relative to Earth [399]): interpolation over 4 states (type 13, "
        "window 4) but the segment holds 3");
    s.words.back() = 3.0;
    s.words[s.words.size() - 2] = 2.0;  // window 3: reads, and is exact for the uniform motion at a sample
    EXPECT_NEAR(
        astro::read_spk_trajectory(dir.write("ok.bsp", sh::test::make_spk({s})))->state_gcrs(60.0).r_km.x(),
        7001.0, 1e-12);
    s.data_type = 9;
    s.words = {1.0};
    expect_error(
        [&] { (void)astro::read_spk_trajectory(dir.write("one-word.bsp", sh::test::make_spk({s}))); },
        ErrorCode::bad_input, "holds 1 word, fewer than its 2 control words (degree, N)");
    s.words.clear();
    expect_error([&] { (void)astro::read_spk_trajectory(dir.write("none.bsp", sh::test::make_spk({}))); },
                 ErrorCode::bad_input, "holds no segment");
}

TEST(SpkTrajectory, AnyFlippedByteIsReadOrRefusedAsBadInput) {
    // Every byte of a small file flipped in turn (every third byte: 2,048 copies): each copy reads,
    // or is refused with bad_input; one that reads gives finite states or bad_input at the
    // fixture's times, never another error, a crash or a hang.
    const std::vector<unsigned char> good = read_bytes(fixture_path(moon));
    const auto& states = fixture_file(moon)["states"];
    const TempDir dir;
    std::size_t refused = 0, read = 0;
    for (std::size_t at = 0; at < good.size(); at += 3) {
        std::vector<unsigned char> bytes = good;
        bytes[at] ^= 0x5A;
        // A new file each time: rewriting one (truncating it) makes ext4 flush it to the disk.
        const std::string path = dir.write("flipped-" + std::to_string(at) + ".bsp", bytes);
        std::shared_ptr<const astro::TrajectoryFile> file;
        try {
            file = astro::read_spk_trajectory(path);
            fs::remove(path);  // the file is read whole as it opens
        } catch (const sh::Error& e) {
            fs::remove(path);
            ASSERT_EQ(e.code(), ErrorCode::bad_input) << "byte " << at << ": " << e.what();
            ++refused;
            continue;
        }
        ++read;
        for (const auto& c : states) {
            try {
                const astro::StateVector s = file->state_gcrs(c["tdb_s"].get<double>());
                ASSERT_TRUE(s.r_km.allFinite() && s.v_km_s.allFinite()) << "byte " << at;
            } catch (const sh::Error& e) {
                ASSERT_EQ(e.code(), ErrorCode::bad_input) << "byte " << at << ": " << e.what();
            }
        }
    }
    EXPECT_GT(refused, 100U);
    EXPECT_GT(read, 100U);  // a flip in a state's digits, the comment area, a name, ... is not damage we see
}

TEST(SpkTrajectory, AnyWordOrHeaderIntegerSetToAnExtremeIsReadOrRefusedAsBadInput) {
    // Every word of a small file set in turn to a value that breaks a count, a time or a state
    // (0, -1, 1e300, 2^31, NaN), and every integer of its file and summary records to one that
    // breaks an address, a center, a type (0, -1, 2^31 - 1, -2^31, 129, 13): as above, each copy
    // reads or is refused with bad_input, never another error (the sanitizers' build runs this
    // for undefined conversions and reads out of bounds).
    const std::vector<unsigned char> good = read_bytes(fixture_path(moon));
    const auto& states = fixture_file(moon)["states"];
    const TempDir dir;
    std::size_t copies = 0;
    const auto check = [&](const std::vector<unsigned char>& bytes, const std::string& what) {
        const std::string path = dir.write("copy-" + std::to_string(copies++) + ".bsp", bytes);
        std::shared_ptr<const astro::TrajectoryFile> file;
        try {
            file = astro::read_spk_trajectory(path);
        } catch (const sh::Error& e) {
            fs::remove(path);
            ASSERT_EQ(e.code(), ErrorCode::bad_input) << what << ": " << e.what();
            return;
        }
        fs::remove(path);
        for (const std::size_t k : {std::size_t{0}, states.size() / 2, states.size() - 1}) {
            try {
                const astro::StateVector s = file->state_gcrs(states[k]["tdb_s"].get<double>());
                ASSERT_TRUE(s.r_km.allFinite() && s.v_km_s.allFinite()) << what;
            } catch (const sh::Error& e) {
                ASSERT_EQ(e.code(), ErrorCode::bad_input) << what << ": " << e.what();
            }
        }
    };
    for (std::size_t at = 0; at + 8 <= good.size(); at += 8) {
        for (const double v : {0.0, -1.0, 1e300, 2147483648.0, std::nan("")}) {
            std::vector<unsigned char> bytes = good;
            put_double(bytes, at, v);
            check(bytes, "word at byte " + std::to_string(at) + " = " + g17(v));
        }
    }
    for (std::size_t at = 0; at + 4 <= 2048; at += 4) {
        for (const std::int32_t v : {0, -1, std::numeric_limits<std::int32_t>::max(),
                                     std::numeric_limits<std::int32_t>::min(), 129, 13}) {
            std::vector<unsigned char> bytes = good;
            put_int32(bytes, at, v);
            check(bytes, "integer at byte " + std::to_string(at) + " = " + std::to_string(v));
        }
    }
    EXPECT_EQ(copies, good.size() / 8 * 5 + 512 * 6);
}
