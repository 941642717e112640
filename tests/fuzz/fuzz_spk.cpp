// libFuzzer target for the SPK trajectory reader (make fuzz; include/starhorizon/astro/spk.hpp,
// "CSM trajectories"; seeded with the SPICE-written files of tests/data/spk/).
//
// read_spk_trajectory gets arbitrary bytes as a file (written to a scratch file of the process:
// the reader maps a path). A starhorizon::Error of code bad_input is the expected answer to bad
// input; another code, any other exception escaping, a crash, a hang or an
// AddressSanitizer/UndefinedBehaviorSanitizer report is a finding. A file that reads must say
// what it is (a description, a center) and give spans in time order, disjoint; at each span's
// ends and middle its state must be finite or a bad_input error, and just outside them a
// bad_input error (nothing is extrapolated).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>

#include <unistd.h>

#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/error.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
    std::fprintf(stderr, "fuzz_spk: %s\n%s\n", what, detail.c_str());
    std::abort();
}

// The process's scratch file (one a process: libFuzzer's -jobs run several).
const std::string& scratch_path() {
    static const std::string path =
        (std::filesystem::temp_directory_path() / ("fuzz_spk-" + std::to_string(::getpid()) + ".bsp"))
            .string();
    return path;
}

// The state at t: finite, or a bad_input error (covered = false: it must be the error).
void check_state(const starhorizon::astro::TrajectoryFile& file, double t, bool covered) {
    try {
        const starhorizon::astro::StateVector s = file.state_gcrs(t);
        if (!covered) finding("a state outside the coverage (extrapolated)", file.description());
        if (!(s.r_km.allFinite() && s.v_km_s.allFinite()))
            finding("a state that is not finite", file.description());
    } catch (const starhorizon::Error& e) {
        if (e.code() != starhorizon::ErrorCode::bad_input)
            finding("a state's error that is not bad_input", e.what());
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    namespace astro = starhorizon::astro;
    {
        // A new file each time: ext4 flushes a file truncated and written again to the disk.
        std::error_code ec;
        std::filesystem::remove(scratch_path(), ec);
        std::ofstream out(scratch_path(), std::ios::binary);
        out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
        if (!out) finding("cannot write the scratch file", scratch_path());
    }
    std::shared_ptr<const astro::TrajectoryFile> file;
    try {
        file = astro::read_spk_trajectory(scratch_path());
    } catch (const starhorizon::Error& e) {
        if (e.code() != starhorizon::ErrorCode::bad_input)
            finding("an error that is not bad_input", e.what());
        return 0;  // bad input, rejected with a message: as it should be
    }

    if (file->description().empty()) finding("an empty description", scratch_path());
    if (file->center() != astro::Body::earth && file->center() != astro::Body::moon) {
        finding("a center that is neither the Earth nor the Moon", file->description());
    }
    const auto spans = file->coverage();
    if (spans.empty()) finding("a file that reads but covers nothing", file->description());
    for (std::size_t i = 0; i < spans.size(); ++i) {
        const astro::TrajectorySpan& s = spans[i];
        if (!(s.start_tdb_s <= s.end_tdb_s) || (i > 0 && !(spans[i - 1].end_tdb_s < s.start_tdb_s))) {
            finding("spans out of order or overlapping", file->description());
        }
        check_state(*file, s.start_tdb_s, true);
        check_state(*file, 0.5 * s.start_tdb_s + 0.5 * s.end_tdb_s, true);
        check_state(*file, s.end_tdb_s, true);
    }
    check_state(*file, std::nextafter(spans.front().start_tdb_s, -std::numeric_limits<double>::infinity()),
                false);
    check_state(*file, std::nextafter(spans.back().end_tdb_s, std::numeric_limits<double>::infinity()),
                false);
    check_state(*file, std::numeric_limits<double>::quiet_NaN(), false);
    return 0;
}
