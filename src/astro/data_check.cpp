// Checks of the bundled and deck-named data files (data_check.hpp); their report and JSON are in
// output/data_check_output.cpp.

#include "starhorizon/astro/data_check.hpp"

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include <fmt/format.h>
#include <nettle/sha2.h>

#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/error.hpp"

namespace starhorizon::astro {

std::string sha256_of_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(ErrorCode::io, "cannot read '" + path + "'");
    sha256_ctx context{};
    sha256_init(&context);
    std::vector<char> block(1 << 16);
    while (in) {
        in.read(block.data(), static_cast<std::streamsize>(block.size()));
        if (in.gcount() > 0) {
            sha256_update(&context, static_cast<std::size_t>(in.gcount()),
                          reinterpret_cast<const std::uint8_t*>(block.data()));
        }
    }
    if (in.bad()) throw Error(ErrorCode::io, "error reading '" + path + "'");
    std::uint8_t digest[SHA256_DIGEST_SIZE];
    sha256_digest(&context, SHA256_DIGEST_SIZE, digest);
    std::string hex;
    for (const std::uint8_t byte : digest) hex += fmt::format("{:02x}", byte);
    return hex;
}

std::optional<Provenance> provenance_of(const std::string& data_path) {
    std::filesystem::path p(data_path);
    p.replace_extension(".provenance");
    std::ifstream in(p, std::ios::binary);
    if (!in) return std::nullopt;
    Provenance prov;
    prov.path = p.string();
    bool size = false;
    for (std::string line; std::getline(in, line);) {
        std::istringstream words(line);
        std::string key, value;
        words >> key >> value;
        if (key == "sha256:") prov.sha256 = value;
        if (key == "Size:") size = static_cast<bool>(std::istringstream(value) >> prov.size_bytes);
    }
    if (!size || prov.sha256.size() != 64) {
        throw Error(ErrorCode::bad_input,
                    "provenance file '" + prov.path + "' lacks its 'Size:' or 'sha256:' line");
    }
    return prov;
}

EphemerisCheck check_ephemeris(const std::string& path) {
    EphemerisCheck check;
    check.path = path;
    // First what the processor requires of a file an EPHEMERIS card names, by the processor's own
    // reader: the bodies, centres, segment types and frames it reads, and their common span. A file
    // that passes here is one the processor opens, and one it refuses fails here with its message.
    (void)astro::SolarSystemEphemeris(path);
    // Then every pair of bodies with type-2 segments, read and every record checked.
    const astro::SpkFile index(path, {});
    std::vector<astro::SpkBodyPair> pairs;
    for (const auto& s : index.summaries()) {
        if (s.data_type != 2) {
            check.unchecked.push_back(s);
            continue;
        }
        bool known = false;
        for (const auto& p : pairs)
            known = known || (p.target_id == s.target_id && p.center_id == s.center_id);
        if (!known) pairs.push_back({s.target_id, s.center_id});
    }
    const astro::SpkFile file(path, pairs);
    for (const auto& p : pairs) {
        for (const astro::SpkType2Segment& s : file.trajectory(p.target_id, p.center_id).segments()) {
            const astro::SpkJoins joins = s.check_every_record();
            check.segments.push_back({s.summary(), s.degree(), s.record_count(), s.record_span_s(),
                                      joins.largest_km, joins.largest_km_s});
        }
    }
    check.size_bytes = std::filesystem::file_size(path);
    check.provenance = provenance_of(path);
    if (check.provenance) check.sha256 = sha256_of_file(path);
    return check;
}

}  // namespace starhorizon::astro
