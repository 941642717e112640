// The check of an SPK file as a report and as JSON (data_check_output.hpp).

#include "starhorizon/output/data_check_output.hpp"

#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "starhorizon/version.hpp"

namespace starhorizon::output {

std::string format_ephemeris_check(const astro::EphemerisCheck& c) {
    std::ostringstream out;
    out << "STARHORIZON " << version() << "   CHECK OF THE SPK FILE " << c.path << "\n";
    out << fmt::format(
        "  {} BYTES, {} TYPE-2 SEGMENTS: EVERY RECORD READ, ITS COEFFICIENTS FINITE, AND EVERY JOIN OF "
        "CONSECUTIVE RECORDS WITHIN {:.3g} M AND {:.3g} MM/S\n",
        c.size_bytes, c.segments.size(), astro::spk_join_tolerance_km * 1e3,
        astro::spk_join_tolerance_km_s * 1e6);
    // (A segment's name is printable ASCII: the SPK reader writes other bytes as \xNN.)
    for (const astro::SegmentCheck& s : c.segments) {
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
        const astro::Provenance& p = *c.provenance;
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

std::string ephemeris_check_json(const astro::EphemerisCheck& c) {
    using nlohmann::json;
    json segments = json::array();
    for (const astro::SegmentCheck& s : c.segments) {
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

}  // namespace starhorizon::output
