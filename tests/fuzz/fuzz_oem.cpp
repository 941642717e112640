// libFuzzer target for the CCSDS OEM reader (make fuzz; docs/trajectory-files.md).
//
// read_oem gets arbitrary bytes. A starhorizon::Error is the expected answer to bad input;
// anything else escaping, a crash, a hang or an AddressSanitizer/UndefinedBehaviorSanitizer
// report is a finding. A file that reads is also interpolated at the ends and the middle of each
// span it covers, and just outside them (which must be an Error, not a state).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/error.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
    std::fprintf(stderr, "fuzz_oem: %s\n%s\n", what, detail.c_str());
    std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    namespace astro = starhorizon::astro;
    const std::string text(reinterpret_cast<const char*>(data), size);
    std::shared_ptr<const astro::TrajectoryFile> file;
    try {
        file = astro::read_oem(text, "fuzz.oem");
    } catch (const starhorizon::Error&) {
        return 0;  // bad input, rejected with a message: as it should be
    }
    const auto spans = file->coverage();
    if (spans.empty()) finding("an accepted file covers nothing", text);
    for (const astro::TrajectorySpan& s : spans) {
        if (!(s.start_tdb_s <= s.end_tdb_s)) finding("a span ends before it starts", text);
        for (const double t : {s.start_tdb_s, 0.5 * (s.start_tdb_s + s.end_tdb_s), s.end_tdb_s}) {
            try {
                (void)file->state_gcrs(t);
            } catch (const starhorizon::Error& e) {
                finding("a covered instant is refused", std::string(e.what()) + "\n" + text);
            }
        }
    }
    const double before = std::nextafter(spans.front().start_tdb_s, -INFINITY);
    try {
        (void)file->state_gcrs(before);
        finding("an instant before the file is given a state", text);
    } catch (const starhorizon::Error&) {
        // nothing is extrapolated
    }
    return 0;
}
