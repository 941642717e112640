// CCSDS Orbit Data Messages in KVN: the OPM of a solved vector, the OEM of trajectories
// (ndm_output.hpp; CCSDS 502.0-B-3, Orbit Data Messages, sections 3 and 5, and docs/ndm.md).

#include "starhorizon/output/ndm_output.hpp"

#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>
#include <utility>

#include <fmt/format.h>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/processing/navigation.hpp"
#include "starhorizon/processing/quality.hpp"
#include "starhorizon/version.hpp"

namespace starhorizon::output {

namespace {

// The lower triangle's keywords, row by row (CCSDS 502.0-B-3 Table 3-3), with their units.
constexpr const char* axes[6] = {"X", "Y", "Z", "X_DOT", "Y_DOT", "Z_DOT"};

const char* covariance_unit(int row, int column) {
    const int velocities = (row >= 3 ? 1 : 0) + (column >= 3 ? 1 : 0);
    return velocities == 0 ? "km**2" : velocities == 1 ? "km**2/s" : "km**2/s**2";
}

void require_finite(double value, const char* what) {
    if (!std::isfinite(value)) {
        throw Error(ErrorCode::invalid_argument, std::string("NDM: ") + what + " is not finite");
    }
}

void require_finite(const Eigen::Vector3d& v, const char* what) {
    for (int i = 0; i < 3; ++i) require_finite(v(i), what);
}

// A KVN value: printable ASCII on one line, not empty (a keyword's value).
std::string kvn_value(const std::string& value, const char* keyword) {
    bool printable = !value.empty();
    for (const char c : value) printable = printable && c >= ' ' && c <= '~';
    if (!printable) {
        throw Error(ErrorCode::invalid_argument,
                    std::string("NDM: ") + keyword + " '" + value + "' must be printable ASCII on one line");
    }
    return value;
}

void write_comments(std::ostream& out, const std::vector<std::string>& comments) {
    for (const std::string& c : comments) {
        for (const char ch : c) {
            if (ch < ' ' || ch > '~') {
                throw Error(ErrorCode::invalid_argument,
                            "NDM: a COMMENT must be printable ASCII on one line: '" + c + "'");
            }
        }
        out << "COMMENT " << c << "\n";
    }
}

void write_header(std::ostream& out, const char* version_keyword, const std::vector<std::string>& comments,
                  const std::string& creation_date, const std::string& originator) {
    out << version_keyword << " = 3.0\n";
    write_comments(out, comments);
    out << "CREATION_DATE = " << kvn_value(creation_date, "CREATION_DATE") << "\n"
        << "ORIGINATOR = " << kvn_value(originator, "ORIGINATOR") << "\n";
}

void write_object(std::ostream& out, const NdmObject& o) {
    out << "OBJECT_NAME = " << kvn_value(o.object_name, "OBJECT_NAME") << "\n"
        << "OBJECT_ID = " << kvn_value(o.object_id, "OBJECT_ID") << "\n"
        << "CENTER_NAME = " << kvn_value(o.center_name, "CENTER_NAME") << "\n"
        << "REF_FRAME = " << kvn_value(o.ref_frame, "REF_FRAME") << "\n"
        << "TIME_SYSTEM = UTC\n";
}

// Positions to the micrometre, velocities to the nanometre a second; covariances to 16
// significant digits: a reader gets the library's numbers back to far below their meaning.
// (+ 0.0: a negative zero is written 0.)
std::string position(double km) {
    return fmt::format("{:.9f}", km + 0.0);
}
std::string velocity(double km_s) {
    return fmt::format("{:.12f}", km_s + 0.0);
}
std::string covariance_value(double c) {
    return fmt::format("{:.15e}", c + 0.0);
}

std::string method_name(processing::Method m) {
    return m == processing::Method::trunnion ? "method 1 (trunnion only)"
                                             : "method 2 (sextant line of sight)";
}

std::string deck_comment(const deck::Deck& deck) {
    return "deck " + deck.source + (deck.title.empty() ? "" : ": " + deck.title);
}

NdmObject object_of(astro::Body central_body, NdmFrame frame) {
    NdmObject o;
    o.center_name = astro::to_string(central_body);
    o.ref_frame = to_string(frame);
    return o;
}

// The name of a batch in a file name: letters, digits, '-', '_' and '+' kept, the rest '_'.
std::string file_safe(const std::string& name) {
    std::string out = name;
    for (char& c : out) {
        const bool keep = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                          c == '-' || c == '_' || c == '+';
        if (!keep) c = '_';
    }
    return out;
}

}  // namespace

const char* to_string(NdmFrame frame) {
    return frame == NdmFrame::eme2000 ? "EME2000" : "ICRF";
}

Eigen::Matrix3d ndm_frame_from_brcs(NdmFrame frame, double brcs_year) {
    const Eigen::Matrix3d gcrs_from_brcs = astro::brcs_from_gcrs(brcs_year).transpose();
    return frame == NdmFrame::eme2000 ? Eigen::Matrix3d(astro::eme2000_from_gcrs() * gcrs_from_brcs)
                                      : gcrs_from_brcs;
}

astro::Matrix6 rotated_covariance(const Eigen::Matrix3d& to_from_from, const astro::Matrix6& covariance) {
    astro::Matrix6 r6 = astro::Matrix6::Zero();
    r6.topLeftCorner<3, 3>() = to_from_from;
    r6.bottomRightCorner<3, 3>() = to_from_from;
    const astro::Matrix6 rotated = r6 * covariance * r6.transpose();
    return 0.5 * (rotated + rotated.transpose());  // symmetric to the bit, as the message's triangle
}

astro::Matrix6 rtn_covariance(const astro::StateVector& state, const astro::Matrix6& covariance) {
    const double r = state.r_km.norm(), h = state.r_km.cross(state.v_km_s).norm();
    if (!(std::isfinite(r) && std::isfinite(h) && r > 0.0 && h > 0.0)) {
        throw Error(ErrorCode::degenerate_geometry,
                    "RTN axes need a finite state with r and r x v not zero (a radial or zero velocity)");
    }
    return rotated_covariance(processing::rsw_from_brcs(state), covariance);
}

std::string ndm_epoch(double tt_s, EpochRounding rounding) {
    require_finite(tt_s, "an epoch");
    const astro::UtcTime utc = astro::utc_from_tt(tt_s);  // to the microsecond (ERFA eraD2dtf)
    const double in_us = utc.seconds_of_day * 1e6;
    // Down (up): to a whole microsecond at least half a microsecond before (after) the instant, a
    // margin far above the rounding of the time scales' conversions (a TT double near 1e9 s
    // steps by 1.2e-7 s), so that a reader's conversion back does not cross the instant.
    const auto us = static_cast<long long>(rounding == EpochRounding::down ? std::floor(in_us - 0.5)
                                           : rounding == EpochRounding::up ? std::ceil(in_us + 0.5)
                                                                           : std::round(in_us));
    const long long day_us = 86400LL * 1000000LL;
    // A leap second (seconds of day 86400 to 86401) is 23:59:60.
    const long long in_day = us < day_us ? us : day_us - 1000000LL + (us - day_us);
    const long long second_of_day = in_day / 1000000LL;
    const int hour = static_cast<int>(second_of_day / 3600),
              minute = static_cast<int>(second_of_day / 60 % 60);
    const int second = static_cast<int>(second_of_day % 60) + (us < day_us ? 0 : 1);
    return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}.{:06d}", utc.date.year, utc.date.month,
                       utc.date.day, hour, minute, second, static_cast<int>(in_day % 1000000LL));
}

std::string ndm_creation_date(std::time_t when) {
    std::tm utc{};
    if (gmtime_r(&when, &utc) == nullptr)
        throw Error(ErrorCode::invalid_argument, "NDM: no UTC for the clock");
    return fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}", utc.tm_year + 1900, utc.tm_mon + 1,
                       utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec);
}

void write_opm(std::ostream& out, const OpmMessage& m) {
    require_finite(m.epoch_tt_s, "the OPM's epoch");
    require_finite(m.r_km, "the OPM's position");
    require_finite(m.v_km_s, "the OPM's velocity");
    std::ostringstream text;  // written whole once every value has been checked
    write_header(text, "CCSDS_OPM_VERS", m.comments, m.creation_date, m.originator);
    text << "\n";
    write_object(text, m.object);
    text << "\nEPOCH = " << ndm_epoch(m.epoch_tt_s) << "\n";
    for (int i = 0; i < 3; ++i) text << axes[i] << " = " << position(m.r_km(i)) << " [km]\n";
    for (int i = 0; i < 3; ++i) text << axes[i + 3] << " = " << velocity(m.v_km_s(i)) << " [km/s]\n";
    if (m.covariance) {
        text << "\nCOV_REF_FRAME = " << kvn_value(m.covariance_frame, "COV_REF_FRAME") << "\n";
        for (int i = 0; i < 6; ++i) {
            for (int j = 0; j <= i; ++j) {
                require_finite((*m.covariance)(i, j), "an OPM covariance element");
                text << "C" << axes[i] << "_" << axes[j] << " = " << covariance_value((*m.covariance)(i, j))
                     << " [" << covariance_unit(i, j) << "]\n";
            }
        }
    }
    out << text.str();
}

std::string format_opm(const OpmMessage& message) {
    std::ostringstream out;
    write_opm(out, message);
    return out.str();
}

void write_oem(std::ostream& out, const OemMessage& m) {
    if (m.segments.empty())
        throw Error(ErrorCode::invalid_argument, "NDM: an OEM needs at least one segment");
    write_header(out, "CCSDS_OEM_VERS", m.comments, m.creation_date, m.originator);
    for (std::size_t k = 0; k < m.segments.size(); ++k) {
        const OemSegment& s = m.segments[k];
        const std::string which = "OEM segment " + std::to_string(k + 1);
        if (s.samples.empty()) throw Error(ErrorCode::invalid_argument, "NDM: " + which + " has no samples");
        for (std::size_t j = 0; j < s.samples.size(); ++j) {
            require_finite(s.samples[j].tt_s, "a sample's time");
            if (j > 0 && !(s.samples[j].tt_s > s.samples[j - 1].tt_s)) {
                throw Error(ErrorCode::invalid_argument, "NDM: " + which + ": sample times must increase");
            }
        }
        const std::string start = ndm_epoch(s.samples.front().tt_s, EpochRounding::down),
                          stop = ndm_epoch(s.samples.back().tt_s, EpochRounding::up);
        out << "\nMETA_START\n";
        write_object(out, s.object);
        out << "START_TIME = " << start << "\nUSEABLE_START_TIME = " << start
            << "\nUSEABLE_STOP_TIME = " << stop << "\nSTOP_TIME = " << stop << "\n";
        // Hermite interpolation of degree d = 2n - 1 takes n samples, each with its position and
        // velocity (docs/trajectory-files.md): at most the segment's, and odd.
        const int degree =
            std::min<long long>(s.interpolation_degree, 2 * static_cast<long long>(s.samples.size()) - 1);
        if (s.samples.size() > 1) out << "INTERPOLATION = HERMITE\nINTERPOLATION_DEGREE = " << degree << "\n";
        out << "META_STOP\n\n";
        write_comments(out, s.comments);
        for (std::size_t j = 0; j < s.samples.size(); ++j) {
            const OemSample& p = s.samples[j];
            require_finite(p.r_km, "a sample's position");
            require_finite(p.v_km_s, "a sample's velocity");
            out << (j == 0                      ? start
                    : j + 1 == s.samples.size() ? stop
                                                : ndm_epoch(p.tt_s))
                << " " << position(p.r_km.x()) << " " << position(p.r_km.y()) << " " << position(p.r_km.z())
                << " " << velocity(p.v_km_s.x()) << " " << velocity(p.v_km_s.y()) << " "
                << velocity(p.v_km_s.z()) << "\n";
        }
    }
}

std::string format_oem(const OemMessage& message) {
    std::ostringstream out;
    write_oem(out, message);
    return out.str();
}

std::vector<OpmFile> opm_files(const deck::Deck& deck, const std::string& path) {
    std::vector<OpmFile> files;
    for (std::size_t b = 0; b < deck.batches.size(); ++b) {
        if (!deck.batches[b].solve.vector) continue;
        for (const processing::Method method : processing::batch_methods(deck.batches[b]))
            files.push_back({b, method, path});
    }
    if (files.size() < 2) return files;
    // nav.opm -> nav.BATCH.mN.opm: the extension is what follows the file name's last '.'.
    const std::size_t slash = path.find_last_of('/');
    const std::size_t dot = path.find_last_of('.');
    const bool has_extension = dot != std::string::npos && (slash == std::string::npos || dot > slash + 1);
    const std::string stem = has_extension ? path.substr(0, dot) : path;
    const std::string extension = has_extension ? path.substr(dot) : "";
    for (OpmFile& f : files) {
        f.path = stem;
        f.path += "." + file_safe(deck.batches[f.batch_index].name);
        f.path += ".m" + std::to_string(static_cast<int>(f.method));
        f.path += extension;
    }
    return files;
}

namespace {

// The run and solution of a file's (batch, method), when its estimate solved.
std::pair<const processing::BatchRun*, const processing::Solution*> solved(
    const processing::ProcessResult& result, const OpmFile& file) {
    for (const processing::BatchRun& run : result.batches) {
        if (run.batch_index != file.batch_index || run.error) continue;
        for (const processing::Solution& s : run.solutions)
            if (s.method == file.method && s.ok() && s.solves_vector()) return {&run, &s};
    }
    return {nullptr, nullptr};
}

}  // namespace

std::string unsolved_vector(const deck::Deck& deck, const processing::ProcessResult& result,
                            const std::vector<OpmFile>& files) {
    for (const OpmFile& f : files) {
        if (solved(result, f).second == nullptr) {
            return "batch " + deck.batches.at(f.batch_index).name + ", method " +
                   std::to_string(static_cast<int>(f.method)) + " did not solve for the vector";
        }
    }
    return "";
}

std::vector<OpmMessage> solution_opms(const deck::Deck& deck, const processing::ProcessResult& result,
                                      const std::vector<OpmFile>& files, const NdmSettings& settings) {
    std::vector<OpmMessage> messages;
    for (const OpmFile& f : files) {
        const auto [run, solution] = solved(result, f);
        if (solution == nullptr) throw Error(ErrorCode::invalid_argument, unsolved_vector(deck, result, {f}));
        messages.push_back(opm_of_solution(deck, *run, *solution, settings));
    }
    return messages;
}

OpmMessage opm_of_solution(const deck::Deck& deck, const processing::BatchRun& run,
                           const processing::Solution& solution, const NdmSettings& settings) {
    if (!solution.ok() || !solution.solves_vector()) {
        throw Error(ErrorCode::invalid_argument, "an OPM needs a solution that solved for the CSM vector");
    }
    const deck::Batch& batch = deck.batches.at(run.batch_index);
    const processing::State& state = solution.state();
    const astro::CsmVector vector = state.vector();
    // r_frame = frame_from_brcs * r_brcs, v likewise; C_frame = R6 C_brcs R6'.
    const Eigen::Matrix3d frame_from_brcs = ndm_frame_from_brcs(settings.frame, run.brcs_year);
    OpmMessage m;
    m.creation_date = settings.creation_date;
    m.object = object_of(vector.central_body, settings.frame);
    m.epoch_tt_s = vector.epoch_tt_s;
    m.r_km = frame_from_brcs * vector.brcs.r_km;
    m.v_km_s = frame_from_brcs * vector.brcs.v_km_s;
    const astro::Matrix6 covariance = rotated_covariance(frame_from_brcs, state.vector_covariance());
    m.covariance = settings.covariance == CovarianceAxes::rtn
                       ? rtn_covariance(astro::StateVector{m.r_km, m.v_km_s}, covariance)
                       : covariance;
    m.covariance_frame = settings.covariance == CovarianceAxes::rtn ? "RTN" : m.object.ref_frame;
    std::string status = "(no verdict)";
    for (std::size_t k = 0; k < run.solutions.size() && k < run.verdicts.size(); ++k) {
        if (&run.solutions[k] == &solution)
            status = processing::to_string(processing::solution_status(solution, run.verdicts[k]));
    }
    std::string solved;
    for (const estimation::Parameter& p : solution.parameters)
        solved += (solved.empty() ? "" : ", ") + p.name;
    m.comments = {"starhorizon " + version() + ", " + deck_comment(deck),
                  "batch " + batch.name + ", " + method_name(solution.method) + ", solved for " + solved +
                      ": " + status,
                  fmt::format("h {:.4f} km (sigma {:.4f}), bT {:.6f} mrad (sigma {:.6f})", state.h_km(),
                              state.sigma_h_km(), state.bias_mrad(), state.sigma_bias_mrad()),
                  std::string("the solved CSM vector at the VECTOR epoch, relative to ") +
                      m.object.center_name + ", BRCS B" + fmt::format("{:g}", run.brcs_year) +
                      " rotated to " + m.object.ref_frame,
                  "covariance: the vector's 6 x 6 block of the solution's (h and bT marginalised)" +
                      std::string(settings.covariance == CovarianceAxes::rtn ? ", in RTN at the epoch" : "")};
    return m;
}

OemMessage trajectory_oem(const deck::Deck& deck, const processing::ProcessResult& result,
                          const std::vector<processing::SampledTrajectory>& trajectories,
                          const NdmSettings& settings, const std::string& what) {
    if (trajectories.empty())
        throw Error(ErrorCode::invalid_argument, "an OEM needs at least one trajectory");
    OemMessage m;
    m.creation_date = settings.creation_date;
    m.comments = {"starhorizon " + version() + ", " + deck_comment(deck), what};
    for (const processing::SampledTrajectory& t : trajectories) {
        const processing::BatchRun* run = nullptr;
        for (const processing::BatchRun& r : result.batches) {
            if (r.batch_index == t.batch_index) run = &r;
        }
        if (run == nullptr)
            throw Error(ErrorCode::invalid_argument, "an OEM trajectory of a batch not processed");
        const deck::Batch& batch = deck.batches.at(t.batch_index);
        const Eigen::Matrix3d frame_from_brcs = ndm_frame_from_brcs(settings.frame, run->brcs_year);
        OemSegment s;
        s.object = object_of(t.vector.central_body, settings.frame);
        s.interpolation_degree = settings.interpolation_degree;
        s.comments.push_back("batch " + batch.name +
                             (t.method
                                  ? ", the trajectory of the vector " + method_name(*t.method) + " solved for"
                                  : ", the trajectory of the vector its marks were sighted along"));
        s.comments.push_back("predicted from the vector at " + ndm_epoch(t.vector.epoch_tt_s) +
                             " UTC, relative to " + s.object.center_name + ", BRCS B" +
                             fmt::format("{:g}", run->brcs_year) + " rotated to " + s.object.ref_frame);
        s.samples.reserve(t.tt_s.size());
        for (std::size_t j = 0; j < t.tt_s.size(); ++j) {
            s.samples.push_back(
                {t.tt_s[j], frame_from_brcs * t.states[j].r_km, frame_from_brcs * t.states[j].v_km_s});
        }
        m.segments.push_back(std::move(s));
    }
    return m;
}

}  // namespace starhorizon::output
