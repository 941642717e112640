// Checks of the bundled and deck-named data files (data_check.hpp).

#include "starhorizon/astro/data_check.hpp"

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include <fmt/format.h>
#include <nettle/sha2.h>
#include <nlohmann/json.hpp>

#include "starhorizon/error.hpp"
#include "starhorizon/starhorizon.hpp"

namespace starhorizon {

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
    // The summaries first, then every pair of bodies with type-2 segments, read and checked.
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

std::string format_ephemeris_check(const EphemerisCheck& c) {
    std::ostringstream out;
    out << "STARHORIZON " << version() << "   CHECK OF THE SPK FILE " << c.path << "\n";
    out << fmt::format(
        "  {} BYTES, {} TYPE-2 SEGMENTS: EVERY RECORD READ, ITS COEFFICIENTS FINITE, AND EVERY JOIN OF "
        "CONSECUTIVE RECORDS WITHIN {:.3g} M AND {:.3g} MM/S\n",
        c.size_bytes, c.segments.size(), astro::spk_join_tolerance_km * 1e3,
        astro::spk_join_tolerance_km_s * 1e6);
    // A segment's name is its file's bytes: .c_str() prints it up to a NUL, as printf did.
    for (const SegmentCheck& s : c.segments) {
        out << fmt::format(
            "  {:3}/{:<3} {:<28} {:6} RECORDS OF {:>5.1f} DAYS, DEGREE {:2}; JOINS WITHIN {:.2g} MM AND "
            "{:.2g} MM/S  "
            "OK\n",
            s.summary.target_id, s.summary.center_id, ("'" + s.summary.name + "'").c_str(), s.records,
            s.record_span_s / 86400.0, s.degree, s.largest_join_km * 1e6, s.largest_join_km_s * 1e6);
    }
    for (const auto& s : c.unchecked) {
        out << fmt::format("  {:3}/{:<3} {:<28} SPK TYPE {}: NOT READ\n", s.target_id, s.center_id,
                           ("'" + s.name + "'").c_str(), s.data_type);
    }
    if (c.provenance) {
        const Provenance& p = *c.provenance;
        out << "  PROVENANCE " << p.path << "\n";
        out << fmt::format("    SIZE     {} BYTES, THE PROVENANCE SAYS {}  {}\n", c.size_bytes, p.size_bytes,
                           c.size_bytes == p.size_bytes ? "OK" : "DIFFERS");
        out << "    SHA-256  " << c.sha256 << "  "
            << (c.sha256 == p.sha256 ? "OK" : "DIFFERS: THE PROVENANCE SAYS " + p.sha256) << "\n";
    } else {
        out << "  NO PROVENANCE FILE BESIDE IT: THE CHECKSUM IS NOT CHECKED\n";
    }
    out << (c.provenance_matches() ? "RESULT: OK\n"
                                   : "RESULT: THE FILE IS NOT THE ONE ITS PROVENANCE DESCRIBES\n");
    return out.str();
}

std::string ephemeris_check_json(const EphemerisCheck& c) {
    using nlohmann::json;
    json segments = json::array();
    for (const SegmentCheck& s : c.segments) {
        segments.push_back({{"name", s.summary.name},
                            {"target", s.summary.target_id},
                            {"center", s.summary.center_id},
                            {"degree", s.degree},
                            {"records", s.records},
                            {"record_span_s", s.record_span_s},
                            {"largest_join_km", s.largest_join_km},
                            {"largest_join_km_s", s.largest_join_km_s}});
    }
    json unchecked = json::array();
    for (const auto& s : c.unchecked) {
        unchecked.push_back(
            {{"name", s.name}, {"target", s.target_id}, {"center", s.center_id}, {"type", s.data_type}});
    }
    json provenance = nullptr;
    if (c.provenance) {
        provenance = {{"path", c.provenance->path},
                      {"size_bytes", c.provenance->size_bytes},
                      {"sha256", c.provenance->sha256}};
    }
    return json{{"version", version()},
                {"path", c.path},
                {"size_bytes", c.size_bytes},
                {"sha256", c.provenance ? json(c.sha256) : json(nullptr)},
                {"segments", segments},
                {"unchecked_segments", unchecked},
                {"join_tolerance_km", astro::spk_join_tolerance_km},
                {"join_tolerance_km_s", astro::spk_join_tolerance_km_s},
                {"provenance", provenance},
                {"ok", c.provenance_matches()}}
               .dump(1) +
           "\n";
}

}  // namespace starhorizon
