// The 132-column line-printer report (docs/model.md §8).

#include "starhorizon/output/report.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/geometry/cdu.hpp"
#include "starhorizon/processing/navigation.hpp"
#include "starhorizon/processing/quality.hpp"
#include "starhorizon/version.hpp"
#include "util/text.hpp"

namespace starhorizon::output {

namespace {

using processing::BatchRun;
using processing::index_bias;
using processing::index_h;
using processing::index_vector;
using processing::Iteration;
using processing::MarkGeometry;
using processing::MarkResidual;
using processing::Method;
using processing::OnboardComparison;
using processing::OnboardReplay;
using processing::OnboardUpdate;
using processing::Solution;
using processing::State;
using processing::Verdict;

constexpr int width = 132;

// Collects lines and cuts them into pages, each headed by the page line.
class Printer {
public:
    Printer(std::ostream& out, std::string heading, int page_lines)
        : heading_(std::move(heading)), page_lines_(page_lines), out_(out) {}

    void line(const std::string& text = "") {
        if (used_ == 0 || used_ >= page_lines_) start_page();
        out_ << text << '\n';  // lines are laid out to fit; the tests check the 132 columns
        ++used_;
    }
    /// Starts a new page unless fewer than `lines` lines are left blank on this one... i.e. keeps
    /// a block of `lines` lines together.
    void keep(int lines) {
        if (used_ > 0 && used_ + lines > page_lines_) used_ = page_lines_;
    }
    void rule(char c = '-') { line(std::string(width, c)); }

private:
    void start_page() {
        ++page_;
        if (page_ > 1) out_ << '\n';
        const std::string page = fmt::format("PAGE {:4}", page_);
        std::string head = heading_.substr(0, width - page.size() - 2);
        head.append(width - head.size() - page.size(), ' ');
        out_ << head << page << '\n';
        used_ = 1;
    }
    std::string heading_;
    int page_lines_;
    int page_ = 0;
    int used_ = 0;
    std::ostream& out_;
};

const char* method_title(Method m) {
    return m == Method::trunnion
               ? "METHOD 1  TRUNNION ONLY (HORIZON POINT FROM THE LIMB CONDITIONS)"
               : "METHOD 2  SEXTANT LINE OF SIGHT (HORIZON POINT IN THE PLANE OF RV AND THE LANDMARK LINE)";
}
// A signed quantity as printed with `decimals` places: one that rounds to zero is +0, so that a
// report never prints "-0.000000" for a correction or residual that is zero to its last digit.
double unsigned_zero(double v, int decimals) {
    return std::fabs(v) < 0.5 * std::pow(10.0, -decimals) ? 0.0 : v;
}

std::string optional_number(const std::optional<double>& v, fmt::format_string<double> format, int field,
                            int decimals) {
    return v ? fmt::format(format, unsigned_zero(*v, decimals)) : fmt::format("{:>{}}", "N/A", field);
}

std::string star_label(const MarkGeometry& m) {
    return m.star_code.empty() ? m.star_name : m.star_code + " " + m.star_name;
}

// The SPK description with its file's folder left out (the report should not depend on where the
// program is installed).
std::string ephemeris_without_folder(const std::string& description) {
    const std::size_t space = description.find(' ');
    const std::size_t slash = description.rfind('/', space);
    return slash == std::string::npos ? description : description.substr(slash + 1);
}

// Words of `text` after `lead`, wrapped to the page width with the lead's indentation.
void print_wrapped(Printer& p, const std::string& lead, const std::string& text) {
    std::istringstream words(text);
    std::string word, line = lead;
    bool first_word = true;
    while (words >> word) {
        if (!first_word && line.size() + 1 + word.size() > static_cast<std::size_t>(width)) {
            p.line(line);
            line = std::string(lead.size(), ' ');
            first_word = true;
        }
        line += (first_word ? "" : " ") + word;
        first_word = false;
    }
    p.line(line);
}

void print_cards(Printer& p, const deck::Deck& deck) {
    p.line(fmt::format("INPUT CARDS   ({}, {} cards)", deck.source, deck.cards.size()));
    p.line("  CARD  ....+....1....+....2....+....3....+....4....+....5....+....6....+....7....+....8");
    for (const deck::Card& c : deck.cards) p.line(fmt::format("  {:4}  {}", c.number, c.text));
    p.line();
    if (!deck.notes.empty()) {
        p.line("NOTES FROM THE DECK READER");
        for (const deck::Note& n : deck.notes) {
            p.line(n.card > 0 ? fmt::format("  CARD {:4}  {}", n.card, n.text)
                              : fmt::format("  DECK       {}", n.text));
        }
        p.line();
    }
}

void print_deck_summary(Printer& p, const deck::Deck& deck, const processing::ProcessResult& result) {
    p.keep(12);
    p.rule('=');
    p.line("DECK SUMMARY");
    p.line(fmt::format("  TITLE      {}", deck.title));
    std::string zero = fmt::format("  TIME ZERO  {:04}-{:02}-{:02} 0H GMT", deck.date_zero.year,
                                   deck.date_zero.month, deck.date_zero.day);
    if (deck.liftoff) {
        zero += fmt::format("    LIFTOFF GMT {} = {}", format_clock(deck.liftoff->clock_s),
                            astro::format_utc(deck.liftoff->tt_s));
    }
    zero += deck.times == deck::TimeBase::get ? "    CARD TIMES ARE GET" : "    CARD TIMES ARE GMT";
    p.line(zero);
    const double year =
        result.batches.empty() ? processing::deck_brcs_year(deck) : result.batches.front().brcs_year;
    p.line(fmt::format(
        "  BRCS       MEAN EQUATOR AND EQUINOX OF B{:.1f}{}    1 E.R. = {:.3f} KM    UT1-UTC {:.3f} S", year,
        deck.brcs_year ? "" : " (NEAREST THE DATA)", deck.earth_radius_unit_km, deck.dut1_s));
    p.line(fmt::format("  OPTICS     SHAFT-AXIS OFFSET EPS {:.6f} DEG",
                       deck.shaft_offset_rad * constants::rad_to_deg));
    print_wrapped(p, "  EPHEMERIS  ", ephemeris_without_folder(result.ephemeris_description));
    const deck::VectorCards& v = deck.vector;
    if (result.trajectory_description) {
        // The CSM's states from a file: its name (not its folder) and what it is.
        print_wrapped(p, "  TRAJECTORY ",
                      std::filesystem::path(result.trajectory_path.value_or("")).filename().string() + ": " +
                          *result.trajectory_description);
        p.line(
            v.given
                ? fmt::format("  CSM STATES FROM THE TRAJECTORY FILE; A SOLVED VECTOR IS AT EPOCH {} = {}",
                              format_card_time(v.epoch), astro::format_utc(v.epoch.tt_s))
                : std::string(
                      "  CSM STATES FROM THE TRAJECTORY FILE; A SOLVED VECTOR IS AT ITS BATCH'S FIRST MARK"));
    }
    if (v.state_given) {
        p.line(fmt::format("  CSM VECTOR EPOCH {} = {}, RELATIVE TO THE {}, BRCS", format_card_time(v.epoch),
                           astro::format_utc(v.epoch.tt_s), astro::to_string(v.body)));
        p.line(fmt::format("             R (E.R.)    {:>16.10f} {:>16.10f} {:>16.10f}    |R| {:>12.3f} KM",
                           v.r_er.x(), v.r_er.y(), v.r_er.z(), v.r_er.norm() * deck.earth_radius_unit_km));
        p.line(fmt::format("             V (E.R./HR) {:>16.10f} {:>16.10f} {:>16.10f}    |V| {:>12.6f} KM/S",
                           v.v_er_per_hr.x(), v.v_er_per_hr.y(), v.v_er_per_hr.z(),
                           v.v_er_per_hr.norm() * deck.earth_radius_unit_km / 3600.0));
    }
    if (deck.vector_covariance) {
        // As read, with its units: VECSIGMA's velocity is km/s, which a sigma in m/s would mistake.
        const Eigen::Matrix<double, 6, 1> sigma =
            deck.vector_covariance->diagonal().cwiseMax(0.0).cwiseSqrt();
        p.line("  VECTOR SIGMAS AS READ (" + text::upper(deck.vector_covariance_source) + "), BRCS:");
        p.line(fmt::format(
            "             X Y Z  {:g} {:g} {:g} KM   VX VY VZ  {:g} {:g} {:g} KM/S = {:g} {:g} {:g} M/S",
            sigma(0), sigma(1), sigma(2), sigma(3), sigma(4), sigma(5), 1000.0 * sigma(3), 1000.0 * sigma(4),
            1000.0 * sigma(5)));
    }
    if (deck.refsmmat) {
        for (int i = 0; i < 3; ++i) {
            p.line(fmt::format("  {:<10} ROW {} {:>16.12f} {:>16.12f} {:>16.12f}", i == 0 ? "REFSMMAT" : "",
                               i + 1, (*deck.refsmmat)(i, 0), (*deck.refsmmat)(i, 1),
                               (*deck.refsmmat)(i, 2)));
        }
    }
    p.line();
}

void print_marks(Printer& p, const deck::Batch& batch, const BatchRun& run) {
    p.keep(6);
    p.line("  MARKS (AS MEASURED; RANGE FROM THE PREDICTED CSM EPHEMERIS)");
    p.line(
        "    CARD  TIME                 UTC                          STAR               N/F   TR (DEG)     K "
        "   RANGE (KM)"
        "   SA (DEG)");
    for (std::size_t k = 0; k < batch.marks.size(); ++k) {
        const deck::Mark& m = batch.marks[k];
        // The geometry (catalog name, range) exists unless the batch failed before it was made.
        const bool has_geometry = k < run.marks().size();
        std::string line = fmt::format(
            "    {:4}  {:<19}  {:<27}  {:<18}  {}  {:>11.6f} {:>5.2f} {:>13}", m.card,
            format_card_time(m.time), astro::format_utc(m.time.tt_s),
            has_geometry ? star_label(run.marks()[k]) : m.star, geometry::to_string(m.horizon),
            m.trunnion_rad * constants::rad_to_deg, m.weight,
            has_geometry ? fmt::format("{:.1f}", run.marks()[k].csm_brcs.r_km.norm()) : std::string());
        if (m.optics) line += fmt::format("  {:>9.4f}", m.optics->shaft_rad * constants::rad_to_deg);
        p.line(line);
    }
    p.line();
}

void print_solution_block(Printer& p, const char* label, const State& s) {
    p.line(fmt::format("  {:<13} {:>12.6f} {:>11.3f} {:>11.4f} {:>13.6f} {:>13.3f} {:>11.4f} {:>9.5f}", label,
                       s.bias_mrad(), geometry::cdu::trunnion_counts_from_mrad(s.bias_mrad()), s.h_km(),
                       s.sigma_bias_mrad(), geometry::cdu::trunnion_counts_from_mrad(s.sigma_bias_mrad()),
                       s.sigma_h_km(), s.rho()));
}

// The 6x6 rotation BRCS -> radial / along-track / cross-track at a state: x_rsw = T x_brcs.
Eigen::Matrix<double, 6, 6> rsw6_from_brcs(const astro::StateVector& at) {
    Eigen::Matrix<double, 6, 6> t = Eigen::Matrix<double, 6, 6>::Zero();
    t.topLeftCorner<3, 3>() = t.bottomRightCorner<3, 3>() = processing::rsw_from_brcs(at);
    return t;
}

// One line of a vector's six components (km, and km/s printed as m/s).
void print_vector_line(Printer& p, const char* label, const char* axes,
                       const Eigen::Matrix<double, 6, 1>& x) {
    p.line(fmt::format(
        "    {:<18} {:<3} {:>11.4f} {:>11.4f} {:>11.4f} KM   {:>10.4f} {:>10.4f} {:>10.4f} M/S", label, axes,
        unsigned_zero(x(0), 4), unsigned_zero(x(1), 4), unsigned_zero(x(2), 4),
        unsigned_zero(1000.0 * x(3), 4), unsigned_zero(1000.0 * x(4), 4), unsigned_zero(1000.0 * x(5), 4)));
}

// A vector's sigmas, BRCS and radial / along-track / cross-track at `at` (processing::rsw_covariance).
void print_vector_sigmas(Printer& p, const char* label, const astro::StateVector& at,
                         const Eigen::Matrix<double, 6, 6>& cov) {
    const processing::RswCovariance rsw = processing::rsw_covariance(at, cov);
    Eigen::Matrix<double, 6, 1> sigma_rsw;
    sigma_rsw << rsw.sigma_position_km, rsw.sigma_velocity_km_s;
    print_vector_line(p, label, "XYZ", cov.diagonal().cwiseMax(0.0).cwiseSqrt());
    print_vector_line(p, "", "RSW", sigma_rsw);
}

// The vector's correction and sigmas at an iterate (the a priori's sigmas for iteration 0), BRCS
// and radial / along-track / cross-track at the epoch (axes of the iterate's vector).
void print_vector_block(Printer& p, const Iteration& it) {
    const astro::StateVector at = it.state.vector().brcs;
    if (it.iteration > 0) {
        const Eigen::Matrix<double, 6, 1> dx = it.correction.segment<6>(index_vector);
        print_vector_line(p, "VECTOR CORRECTION", "XYZ", dx);
        print_vector_line(p, "", "RSW", rsw6_from_brcs(at) * dx);
    }
    print_vector_sigmas(p, it.iteration > 0 ? "VECTOR SIGMA" : "A PRIORI SIGMA", at,
                        it.state.vector_covariance());
}

// A vector as VECTOR, POSITION and VELOCITY cards (e.r. and e.r./hr, BRCS).
void print_vector_cards(Printer& p, const deck::Deck& deck, double clock_s, astro::Body body,
                        const astro::StateVector& x) {
    const double er = deck.earth_radius_unit_km;
    p.line(fmt::format("    VECTOR {} {}", deck::format_clock(clock_s), astro::to_string(body)));
    const Eigen::Vector3d r_er = x.r_km / er;
    const Eigen::Vector3d v_er = x.v_km_s * 3600.0 / er;
    p.line(fmt::format("    POSITION {:.12f} {:.12f} {:.12f}", r_er(0), r_er(1), r_er(2)));
    p.line(fmt::format("    VELOCITY {:.12f} {:.12f} {:.12f}", v_er(0), v_er(1), v_er(2)));
}

// The solved vector at its report epoch (SOLVE ... VECTOR AT, or the batch's last mark), as cards,
// with its sigmas.
void print_vector_at(Printer& p, const deck::Deck& deck, const deck::Batch& batch, const Solution& est) {
    const processing::VectorAtEpoch& at = *est.vector_at;
    const bool card = at.source == processing::VectorEpochSource::solve_card;
    const deck::CardTime& time = card ? *batch.vector_at : batch.marks.back().time;
    p.keep(7);
    p.line(fmt::format("  THE SOLVED VECTOR PREDICTED TO {} ({}), WITH ITS COVARIANCE PHI P PHI':",
                       deck::format_clock(time.clock_s),
                       card ? fmt::format("SOLVE CARD {}: VECTOR AT", batch.solve_card)
                            : fmt::format("THE LAST MARK, CARD {}: THE BATCH CARRIES A SOLVED VECTOR",
                                          batch.marks.back().card)));
    print_vector_cards(p, deck, time.clock_s, est.state().central_body, at.brcs);
    print_vector_sigmas(p, "SIGMA THERE", at.brcs, at.covariance);
}

// The final vector as cards for a new deck, and the correlation matrix of the solved parameters.
void print_vector_result(Printer& p, const deck::Deck& deck, const Solution& est) {
    const astro::CsmVector solved = est.state().vector(), apriori = est.apriori().vector();
    p.keep(6);
    p.line(
        "  THE UPDATED CSM VECTOR, AS CARDS FOR A NEW DECK (E.R. AND E.R./HR, BRCS, AT THE VECTOR EPOCH):");
    print_vector_cards(p, deck, deck.vector.epoch.clock_s, solved.central_body, solved.brcs);
    const Eigen::Vector3d dr = solved.brcs.r_km - apriori.brcs.r_km,
                          dv = solved.brcs.v_km_s - apriori.brcs.v_km_s;
    p.line(fmt::format("    (MOVED {:.4f} KM AND {:.4f} M/S FROM THE A PRIORI VECTOR)", dr.norm(),
                       1000.0 * dv.norm()));
    const Eigen::MatrixXd covariance = est.state().solved_covariance();
    const auto n = static_cast<Eigen::Index>(est.parameters.size());
    p.keep(static_cast<int>(n) + 2);
    p.line("  CORRELATIONS OF THE SOLVED PARAMETERS");
    std::string head = "         ";
    for (Eigen::Index b = 0; b < n; ++b)
        head += fmt::format(" {:>7}", est.parameters[static_cast<std::size_t>(b)].symbol);
    p.line(head);
    for (Eigen::Index a = 0; a < n; ++a) {
        std::string row = fmt::format("    {:<5}", est.parameters[static_cast<std::size_t>(a)].symbol);
        for (Eigen::Index b = 0; b <= a; ++b) {
            const double d = std::sqrt(covariance(a, a) * covariance(b, b));
            row += fmt::format(" {:>7.4f}", unsigned_zero(d > 0.0 ? covariance(a, b) / d : 0.0, 4));
        }
        p.line(row);
    }
}

void print_statistics(Printer& p, const Iteration& it) {
    const estimation::ResidualStatistics& st = it.statistics;
    std::string line = fmt::format("  ITERATION {:3}  MU {}  SIGMA {} MRAD  S {:>12.4f}  N {:3}",
                                   it.iteration, optional_number(st.mu, "{:>10.6f}", 10, 6),
                                   optional_number(st.sigma, "{:>10.6f}", 10, 6), st.cost, st.used);
    if (it.iteration > 0) {
        line += fmt::format("  CORRECTION DH {:>10.6f} KM  DBT {:>10.7f} MRAD",
                            unsigned_zero(it.correction(index_h), 6),
                            unsigned_zero(it.correction(index_bias), 7));
    }
    p.line(line);
}

void print_final_table(Printer& p, const deck::Batch& batch, const BatchRun& run, const Solution& est,
                       const ReportOptions& options) {
    const Iteration& last = est.final_iteration();
    const bool method2 = est.method == Method::line_of_sight;
    p.keep(8);
    if (est.failure) {
        p.line(fmt::format(
            "  RESIDUALS, METHOD {}, AT ITERATION {}, THE LAST BEFORE THE ESTIMATE STOPPED (H {:.4f} KM, BT "
            "{:.6f} MRAD: "
            "NOT A SOLUTION)",
            static_cast<int>(est.method), last.iteration, last.state.h_km(), last.state.bias_mrad()));
    } else {
        p.line(fmt::format("  FINAL RESIDUALS, METHOD {}, AT ITERATION {} (H {:.4f} KM, BT {:.6f} MRAD)",
                           static_cast<int>(est.method), last.iteration, last.state.h_km(),
                           last.state.bias_mrad()));
    }
    p.line(fmt::format("  {:>4}  {:<19}  {:<14}  {:<3}  {:<2} {:>11} {:>15} {:>10} {:>11} {:>11} {:>11}",
                       "CARD", "TIME", "STAR", "N/F", "FL", "DM (MRAD)", "DM/DH (MR/KM)", "H (KM)",
                       "W (1/MR2)", method2 ? "SFOV (DEG)" : "", "NROT (DEG)"));
    std::vector<std::pair<std::string, std::string>> rejections;  // lead, text
    for (std::size_t k = 0; k < last.residuals.size(); ++k) {
        const MarkResidual& o = last.residuals[k];
        const MarkGeometry& m = run.marks()[k];
        std::string flag;
        if (!o.evaluated()) {
            flag = "R";
            rejections.emplace_back(fmt::format("  CARD {:4} REJECTED: ", m.card), o.rejection);
        } else if (o.edited()) {
            flag = "E";
            rejections.emplace_back(fmt::format("  CARD {:4} ", m.card), o.edit);
        } else if (!o.used) {
            flag = "0";
        }
        if (m.nrot_deg && std::fabs(*m.nrot_deg) > options.nrot_flag_deg) flag += "*";
        std::string line =
            fmt::format("  {:4}  {:<19}  {:<14}  {:<3}  {:<2}", m.card, format_card_time(batch.marks[k].time),
                        star_label(m).substr(0, 14), geometry::to_string(m.horizon), flag);
        if (o.evaluated()) {
            line += fmt::format(" {:>11.6f} {:>15.8f} {:>10.4f}", unsigned_zero(o.residual, 6),
                                o.dm_dh_mrad_per_km, processing::effective_height_km(last, o));
        } else {
            line += fmt::format(" {:>11} {:>15} {:>10}", "-", "-", "-");
        }
        line += fmt::format(" {:>11.2f}", o.weight);
        line += method2 ? " " + optional_number(m.sfov_deg, "{:>11.4f}", 11, 4) : std::string(12, ' ');
        line += " " + optional_number(m.nrot_deg, "{:>11.4f}", 11, 4);
        p.line(line);
    }
    for (const auto& [lead, why] : rejections) print_wrapped(p, lead, why);
    p.line();
}

// The checks of quality.hpp, one line each, then the reasons of a suspect solution.
void print_verdict(Printer& p, const deck::Batch& batch, const BatchRun& run, const Solution& est,
                   const Verdict& v) {
    const auto card = [&](int mark) {
        return mark >= 0 ? fmt::format("CARD {}", run.marks().at(static_cast<std::size_t>(mark)).card)
                         : std::string("-");
    };
    const auto check = [&p](const char* label, const std::string& what, std::optional<bool> passed) {
        std::string line = fmt::format("    {:<17} {}", label, what);
        if (line.size() < 124) line.append(124 - line.size(), ' ');
        p.line(line + "  " + (!passed ? "-" : *passed ? "PASS" : "FAIL"));
    };
    p.keep(7 + static_cast<int>(v.reasons.size()));
    p.line("  QUALITY CHECKS (A SOLUTION THAT FAILS ONE IS SUSPECT)");
    const processing::ResidualScaleCheck& rs = v.residual_scale;
    check("RESIDUAL SCALE",
          rs.tested
              ? fmt::format("S {:.4f} FOR {} DEGREES OF FREEDOM: CHI-SQUARE P {:.3g} ABOVE, {:.3g} BELOW, "
                            "FAILS UNDER 0.001",
                            rs.cost, rs.dof, rs.p, rs.p_lower)
              : std::string("NOT TESTED: NO DEGREES OF FREEDOM"),
          rs.tested ? std::optional<bool>(rs.passed) : std::nullopt);
    const processing::LeaveOneOutCheck& lo = v.leave_one_out;
    check("LEAVE-ONE-OUT",
          lo.tested
              ? fmt::format("LARGEST |T| {:.2f} SIGMA ({}), LIMIT {:.2f} SIGMA FOR {} MARKS", lo.largest_t,
                            card(lo.mark), lo.limit, est.final_iteration().statistics.used)
              : std::string("NOT TESTED: TOO FEW MARKS TO CHECK EACH OTHER"),
          lo.tested ? std::optional<bool>(lo.passed) : std::nullopt);
    const processing::BoundsCheck& b = v.bounds;
    const State& s = est.state();
    check("HORIZON ALTITUDE",
          fmt::format("H {:.4f} KM, WITHIN {:g} TO {:g} KM FOR THE {}", s.h_km(), b.h_min_km, b.h_max_km,
                      astro::to_string(batch.body)),
          b.h_passed);
    check("TRUNNION BIAS",
          fmt::format("|BT| {:.6f} MRAD, AT MOST {:g} MRAD", std::fabs(s.bias_mrad()), b.max_abs_bias_mrad),
          b.bias_passed);
    check("CSM RANGE",
          fmt::format("FARTHEST {:.0f} KM FROM THE BODY ({}), AT MOST {:.0f} KM", b.farthest_km,
                      card(b.farthest_mark), b.max_range_km),
          b.range_passed);
    const processing::ObservabilityCheck& ob = v.observability;
    if (ob.tested) {
        // "H 99.8%, BT 97.1%, R 12.0%, V 40.2%": the vector's least component's share.
        std::string shares;
        for (const processing::ObservabilityCheck::Share& share : ob.shares) {
            if (share.index > index_vector && share.index != index_vector + 3) continue;
            const bool vector = share.index >= index_vector;
            double least = share.share;
            for (const processing::ObservabilityCheck::Share& other : ob.shares) {
                if (vector && other.index >= share.index && other.index < share.index + 3)
                    least = std::min(least, other.share);
            }
            const std::string name =
                vector ? (share.index == index_vector ? "R" : "V")
                       : text::upper(
                             processing::state_parameters()[static_cast<std::size_t>(share.index)].symbol);
            shares +=
                fmt::format("{}{} {:.1f}%", shares.empty() ? "" : " ", name, 100.0 * std::fmax(least, 0.0));
        }
        check("OBSERVABILITY",
              fmt::format("FROM MARKS {} (MIN {:g}%); |RHO| {:.4f} (MAX {:g}); {}/{} MARKS WEIGH", shares,
                          100.0 * ob.min_share, std::fabs(ob.correlation), ob.max_correlation,
                          ob.marks_with_weight, ob.marks_used),
              ob.passed());
    }
    const processing::FieldOfViewCheck& fv = v.field_of_view;
    if (fv.tested) {
        check("FIELD OF VIEW",
              fmt::format("LARGEST |SFOV| {:.4f} DEG ({}), AT MOST {:g} DEG", fv.worst_deg,
                          card(fv.worst_mark), fv.max_abs_sfov_deg),
              fv.passed);
    }
    for (const std::string& reason : v.reasons) print_wrapped(p, "  SUSPECT: ", reason);
}

// The convergence tolerances of the solved parameters, as the CONVERGED line says them: "1E-6 KM
// AND 1E-6 MRAD, AND 1 MM AND 1 UM/S IN THE VECTOR" (`join` " AND " or " OR ").
std::string tolerances(const Solution& est, const char* join) {
    std::string horizon, vector;
    for (std::size_t a = 0; a < est.parameters.size(); ++a) {
        const int i = processing::state_index(est.parameters[a].name);
        const double tol =
            a < est.tolerances.size() ? est.tolerances[a] : processing::convergence_tolerance(i);
        const auto upper = [](std::string t) {
            for (char& c : t) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
            return t;
        };
        if (i == index_h || i == index_bias) {
            horizon += (horizon.empty() ? "" : join) + upper(processing::short_number(tol)) +
                       (i == index_h ? " KM" : " MRAD");
        } else if (i == index_vector) {
            vector += upper(processing::short_number(1e6 * tol)) + " MM";
        } else if (i == index_vector + 3) {
            vector += join + upper(processing::short_number(1e9 * tol)) + " UM/S IN THE VECTOR";
        }
    }
    if (horizon.empty()) return vector;
    return vector.empty() ? horizon : horizon + "," + join + vector;
}

void print_estimate(Printer& p, const deck::Deck& deck, const deck::Batch& batch, const BatchRun& run,
                    const Solution& est, const Verdict& verdict, const ReportOptions& options) {
    p.keep(10);
    p.line(method_title(est.method));
    p.line(
        "                   BT (MRAD)  BT (COUNTS)      H (KM)  SIG BT (MRAD) SIG BT (COUNTS)  SIG H (KM)    "
        "   RHO");
    print_solution_block(p, "A PRIORI", est.iterations.front().state);
    print_statistics(p, est.iterations.front());
    if (est.solves_vector()) print_vector_block(p, est.iterations.front());
    for (std::size_t i = 1; i < est.iterations.size(); ++i) {
        print_solution_block(p, fmt::format("SOLUTION {}", est.iterations[i].iteration).c_str(),
                             est.iterations[i].state);
        print_statistics(p, est.iterations[i]);
        if (est.solves_vector()) print_vector_block(p, est.iterations[i]);
    }
    if (!est.editing.empty()) {
        p.line(fmt::format(
            "  RESIDUAL EDITING: {} PASS{} (EACH A FULL ESTIMATE; THE ITERATIONS ABOVE ARE THE LAST PASS'S)",
            est.editing.size(), est.editing.size() == 1 ? "" : "ES"));
        for (const estimation::EditPass& pass : est.editing) {
            std::string cards;
            for (int j : pass.edited)
                cards += fmt::format(" {}", run.marks().at(static_cast<std::size_t>(j)).card);
            if (pass.test == estimation::EditTest::leave_one_out) {
                print_wrapped(
                    p,
                    fmt::format("    PASS {}  LEAVE-ONE-OUT  LARGEST |T| {:.2f} SIGMA > K  EDITED CARD: ",
                                pass.pass, pass.largest_t),
                    cards);
                continue;
            }
            print_wrapped(
                p,
                fmt::format("    PASS {}  {:<6} {:>10.6f} MRAD  SCALE {:>10.6f} MRAD  EDITED CARDS: ",
                            pass.pass, pass.robust ? "MEDIAN" : "MU", pass.centre, pass.scale),
                cards.empty() ? " NONE" : cards);
        }
    }
    if (est.failure) {
        print_wrapped(p, "  ESTIMATE STOPPED, NO SOLUTION: ", *est.failure);
    } else {
        p.line(est.converged ? "  CONVERGED: THE LAST CORRECTION IS BELOW " + tolerances(est, " AND ")
                             : "  NOT CONVERGED: THE LAST CORRECTION EXCEEDS " + tolerances(est, " OR ") +
                                   " (ASK FOR MORE ITERATIONS)");
    }
    if (!est.solves("h") || !est.solves("bias")) {
        p.line(fmt::format("  HELD AT THE A PRIORI (SOLVE CARD {}): {}", batch.solve_card,
                           !est.solves("h") && !est.solves("bias") ? "H AND BT"
                           : !est.solves("h")                      ? "H (ITS SIGMA IS THE A PRIORI'S)"
                                                                   : "BT (ITS SIGMA IS THE A PRIORI'S)"));
    }
    if (est.solves_vector() && !est.failure) print_vector_result(p, deck, est);
    if (est.vector_at) print_vector_at(p, deck, batch, est);
    if (est.consider) {
        const processing::Consider& c = *est.consider;
        p.keep(7);
        p.line(
            "  CONSIDER COVARIANCE: THE CSM VECTOR'S UNCERTAINTY (VECSIGMA/VECCOV) MAPPED THROUGH THE "
            "PREDICTOR");
        p.line("                              SIG BT (MRAD) SIG BT (COUNTS)  SIG H (KM)       RHO");
        for (const auto& [label, s] :
             {std::pair<const char*, const State*>{"SIGHTING NOISE ONLY", &c.noise_only},
              {"NOISE AND CSM VECTOR", &c.with_vector}}) {
            p.line(fmt::format(
                "    {:<24} {:>13.6f} {:>15.3f} {:>11.4f} {:>9.5f}", label, s->sigma_bias_mrad(),
                geometry::cdu::trunnion_counts_from_mrad(s->sigma_bias_mrad()), s->sigma_h_km(), s->rho()));
        }
        const auto& k = c.sensitivity;
        p.line(
            fmt::format("    SENSITIVITY  DH/DR  {:>11.4e} {:>11.4e} {:>11.4e} KM/KM     DH/DV  {:>11.4e} "
                        "{:>11.4e} {:>11.4e} KM/(KM/S)",
                        k(0, 0), k(0, 1), k(0, 2), k(0, 3), k(0, 4), k(0, 5)));
        p.line(
            fmt::format("                 DBT/DR {:>11.4e} {:>11.4e} {:>11.4e} MRAD/KM   DBT/DV {:>11.4e} "
                        "{:>11.4e} {:>11.4e} MRAD/(KM/S)",
                        k(1, 0), k(1, 1), k(1, 2), k(1, 3), k(1, 4), k(1, 5)));
    }
    if (!est.failure) print_verdict(p, batch, run, est, verdict);
    p.line();
    print_final_table(p, batch, run, est, options);
}

// The ONBOARD card's replays of the CMC's P23 (docs/model.md §10): each mark's update, then the
// onboard vectors next to the ground solution.
void print_onboard_run(Printer& p, const char* title, const OnboardReplay& replay, astro::Body body) {
    p.keep(6);
    const std::string horizon =
        body == astro::Body::moon
            ? fmt::format("THE MOON A SPHERE OF {:.3f} KM, NO ALTITUDE", replay.settings.moon_radius_km)
            : fmt::format("HORIZON ALTITUDE {:.4f} KM", replay.settings.horizon_altitude_km);
    p.line(fmt::format("  {} ({}; W {:.1f} M, {:.3f} M/S)", title, horizon,
                       1000.0 * replay.settings.w_position_km, 1000.0 * replay.settings.w_velocity_km_s));
    p.line(
        "    CARD      Q (DEG)  THETA (DEG)  RANGE (KM)  DELTAQ (KM)  SQRT VAR (KM)  DQ/SIG   |DR| (KM)  "
        "|DV| (M/S)  "
        "SIG R (KM)  SIG V (M/S)");
    for (const OnboardUpdate& u : replay.updates) {
        std::string line =
            fmt::format("    {:4}  {:>11.6f}  {:>11.6f}  {:>10.1f}  {:>11.4f}  {:>13.4f}", u.card,
                        u.computed_rad * constants::rad_to_deg, u.measured_rad * constants::rad_to_deg,
                        u.range_m / 1000.0, u.delta_q_m / 1000.0, std::sqrt(u.variance_m2) / 1000.0);
        if (u.incorporated) {
            line += fmt::format("  {:>6.1f}", unsigned_zero(u.delta_q_m / u.predicted_sigma_m, 1));
            line += fmt::format("  {:>10.4f}  {:>10.4f}  {:>10.4f}  {:>11.4f}", u.correction.head<3>().norm(),
                                1000.0 * u.correction.tail<3>().norm(), u.sigmas_after.head<3>().norm(),
                                1000.0 * u.sigmas_after.tail<3>().norm());
        } else {
            line += "  NOT INCORPORATED: " + u.skipped;
        }
        p.line(line);
    }
    // DQ/SIG: DELTAQ against the scatter the update expected of it, sqrt(|W' b|^2 + VARIANCE).
    if (const auto why = replay.suspect()) {
        print_wrapped(p, "    SUSPECT: ", *why);
    } else {
        p.line(fmt::format(
            "    CHECK: EVERY INCORPORATED MARK'S |DELTAQ| WITHIN {:g} SIGMA OF ITS PREDICTED SCATTER "
            "(LARGEST {:.1f})",
            processing::onboard_suspect_sigmas, replay.largest_normalized_residual()));
    }
}

void print_onboard(Printer& p, const deck::Deck& deck, const deck::Batch& batch, const BatchRun& run) {
    const OnboardComparison& c = *run.onboard;
    p.keep(8);
    p.line(fmt::format(
        "ONBOARD REPLAY (ONBOARD CARD {}): THE CMC'S P23 INCORPORATION (COMANCHE055), MARK BY MARK, "
        "FROM THE BATCH'S A PRIORI VECTOR",
        c.card));
    if (c.error) {
        print_wrapped(p, "  NO REPLAY: ", *c.error);
        p.line();
        return;
    }
    p.line(
        c.ground_method != 0
            ? fmt::format(
                  "  THETA = TR - BT, BT {:.6f} MRAD FROM THE METHOD-{} SOLUTION (AS THE CMC'S R57 TRUNBIAS)",
                  c.ground_bias_mrad, c.ground_method)
            : std::string("  THETA = TR (NO GROUND SOLUTION FOR BT)"));
    print_onboard_run(p, "WITH THE LOADED ALTITUDE", *c.loaded, batch.body);
    // The CMC adds no altitude to the Moon: the ground's h replays the same.
    const bool ground = c.ground && batch.body == astro::Body::earth;
    if (ground) {
        print_onboard_run(p, fmt::format("WITH THE GROUND H (METHOD {})", c.ground_method).c_str(), *c.ground,
                          batch.body);
    }
    p.keep(8);
    p.line(fmt::format("  THE VECTORS AT THE VECTOR EPOCH {} (BRCS, KM AND M/S)",
                       deck::format_clock(deck.vector.epoch.clock_s)));
    const auto vector_line = [&](const std::string& label, const astro::StateVector& v) {
        const Eigen::Vector3d dr = v.r_km - c.start.brcs.r_km, dv = 1000.0 * (v.v_km_s - c.start.brcs.v_km_s);
        p.line(fmt::format(
            "    {:<34} DR {:>10.4f} {:>10.4f} {:>10.4f}   DV {:>9.4f} {:>9.4f} {:>9.4f}   |DR| {:>9.4f}",
            label, unsigned_zero(dr(0), 4), unsigned_zero(dr(1), 4), unsigned_zero(dr(2), 4),
            unsigned_zero(dv(0), 4), unsigned_zero(dv(1), 4), unsigned_zero(dv(2), 4), dr.norm()));
    };
    p.line("    (EACH AS ITS DIFFERENCE FROM THE A PRIORI VECTOR)");
    vector_line("ONBOARD, LOADED ALTITUDE", c.loaded->final_at_epoch);
    if (ground) vector_line("ONBOARD, GROUND H", c.ground->final_at_epoch);
    if (c.ground_vector) vector_line("GROUND SOLUTION (SOLVE ... VECTOR)", *c.ground_vector);
    if (c.ground_vector) {
        const Eigen::Vector3d loaded_off = c.loaded->final_at_epoch.r_km - c.ground_vector->r_km;
        p.line(fmt::format("    ONBOARD - GROUND: {:.4f} KM WITH THE LOADED ALTITUDE{}", loaded_off.norm(),
                           ground
                               ? fmt::format(", {:.4f} KM WITH THE GROUND H",
                                             (c.ground->final_at_epoch.r_km - c.ground_vector->r_km).norm())
                               : std::string()));
    }
    p.line();
}

// The final solutions, one line each; a solution that failed prints no numbers, and a deck with a
// vector covariance shows the consider sigmas next to the noise-only ones.
void print_summary(Printer& p, const deck::Deck& deck, const processing::ProcessResult& result) {
    const bool consider = deck.vector_covariance.has_value();
    const auto suspect_onboard =
        std::count_if(result.batches.begin(), result.batches.end(),
                      [](const BatchRun& r) { return r.onboard && r.onboard->suspect(); });
    p.keep(5 + static_cast<int>(result.batches.size()) * 4 + 3 * static_cast<int>(suspect_onboard));
    p.rule('=');
    p.line("SUMMARY OF SOLUTIONS");
    p.line(std::string("  BATCH        METHOD     H (KM)  SIG H (KM)") + (consider ? "  CONSIDER" : "") +
           "    BT (MRAD)  SIG BT (MRAD)" + (consider ? "  CONSIDER" : "") + "      RHO   ITER  STATUS");
    for (const BatchRun& run : result.batches) {
        const std::string& name = deck.batches.at(run.batch_index).name;
        if (run.error) {
            p.line(fmt::format("  {:<12}  NOT PROCESSED", name));
            continue;
        }
        for (std::size_t k = 0; k < run.solutions.size(); ++k) {
            const Solution& est = run.solutions[k];
            const char* status = to_string(processing::solution_status(est, run.verdicts.at(k)));
            const int iterations = est.final_iteration().iteration;
            if (est.failure) {
                p.line(fmt::format("  {:<12}  {:6} {:>10} {:>11}{} {:>12} {:>14}{} {:>8} {:6}  {}", name,
                                   static_cast<int>(est.method), "-", "-",
                                   consider ? fmt::format(" {:>9}", "-") : std::string(), "-", "-",
                                   consider ? fmt::format(" {:>9}", "-") : std::string(), "-", iterations,
                                   status));
                continue;
            }
            const State& s = est.state();
            // A solution that solves for the vector has no consider column: its sigmas include it.
            const auto consider_sigma = [&](double sigma) {
                if (!consider) return std::string();
                return est.solves_vector() ? fmt::format(" {:>9}", "SOLVED")
                                           : fmt::format(" {:>9.4f}", sigma);
            };
            const State* c = est.consider ? &est.consider->with_vector : nullptr;
            p.line(fmt::format("  {:<12}  {:6} {:>10.4f} {:>11.4f}{} {:>12.6f} {:>14.6f}{} {:>8.4f} {:6}  {}",
                               name, static_cast<int>(est.method), s.h_km(), s.sigma_h_km(),
                               consider_sigma(c ? c->sigma_h_km() : 0.0), s.bias_mrad(), s.sigma_bias_mrad(),
                               consider_sigma(c ? c->sigma_bias_mrad() : 0.0), s.rho(), iterations, status));
        }
    }
    if (consider)
        p.line(
            "  CONSIDER: THE SIGMAS WITH THE CSM VECTOR'S UNCERTAINTY (VECSIGMA/VECCOV), NEXT TO THE "
            "SIGHTING NOISE ONLY");
    bool solves_vector = false;
    for (const BatchRun& run : result.batches) {
        for (const Solution& est : run.solutions) solves_vector = solves_vector || est.solves_vector();
    }
    if (solves_vector) {
        p.line(
            "  SOLVED: THE SOLUTION SOLVES FOR THE CSM VECTOR, AND ITS SIGMAS INCLUDE THE VECTOR'S "
            "UNCERTAINTY");
        // Each solved vector: how far it moved, and its sigmas in the navigation frame.
        p.line(
            "  SOLVED VECTORS AT THEIR EPOCH: THE MOVE FROM THE A PRIORI, AND THE SIGMAS RADIAL, "
            "ALONG-TRACK, "
            "CROSS-TRACK");
        for (const BatchRun& run : result.batches) {
            for (const Solution& est : run.solutions) {
                if (!est.solves_vector() || est.failure) continue;
                const astro::CsmVector v = est.state().vector(), v0 = est.apriori().vector();
                const processing::RswCovariance c =
                    processing::rsw_covariance(v.brcs, est.state().vector_covariance());
                p.line(fmt::format(
                    "  {:<12}  {:6}  |DR| {:9.4f} KM  |DV| {:8.4f} M/S   SIG R {:8.4f} {:8.4f} {:8.4f} KM   "
                    "SIG V {:7.4f} {:7.4f} {:7.4f} M/S",
                    deck.batches.at(run.batch_index).name, static_cast<int>(est.method),
                    (v.brcs.r_km - v0.brcs.r_km).norm(), 1000.0 * (v.brcs.v_km_s - v0.brcs.v_km_s).norm(),
                    c.sigma_position_km(0), c.sigma_position_km(1), c.sigma_position_km(2),
                    1000.0 * c.sigma_velocity_km_s(0), 1000.0 * c.sigma_velocity_km_s(1),
                    1000.0 * c.sigma_velocity_km_s(2)));
                if (!est.vector_at) continue;
                // ... and at its report epoch (SOLVE ... VECTOR AT, or the batch's last mark).
                const deck::Batch& batch = deck.batches.at(run.batch_index);
                const processing::VectorAtEpoch& at = *est.vector_at;
                const processing::RswCovariance ca = processing::rsw_covariance(at.brcs, at.covariance);
                p.line(fmt::format(
                    "  {:<12}  {:6}  AT {:<15}                     SIG R {:8.4f} {:8.4f} {:8.4f} KM   "
                    "SIG V {:7.4f} {:7.4f} {:7.4f} M/S",
                    "", "",
                    deck::format_clock(at.source == processing::VectorEpochSource::solve_card
                                           ? batch.vector_at->clock_s
                                           : batch.marks.back().time.clock_s),
                    ca.sigma_position_km(0), ca.sigma_position_km(1), ca.sigma_position_km(2),
                    1000.0 * ca.sigma_velocity_km_s(0), 1000.0 * ca.sigma_velocity_km_s(1),
                    1000.0 * ca.sigma_velocity_km_s(2)));
            }
        }
    }
    // An ONBOARD replay the batch's verdict takes in (exit status 5), said where the verdicts are.
    for (const BatchRun& run : result.batches) {
        if (!run.onboard) continue;
        if (const auto why = run.onboard->suspect()) {
            print_wrapped(
                p, fmt::format("  {:<12}  ONBOARD REPLAY SUSPECT: ", deck.batches.at(run.batch_index).name),
                *why);
        }
    }
}

void print_legend(Printer& p, const ReportOptions& options) {
    p.keep(32);
    p.rule('=');
    p.line("LEGEND");
    const char* lines[] = {
        "  BT        TRUNNION BIAS (MRAD; COUNTS = MRAD x 20.861, THE TRUNNION CDU'S 2 PI / 2^17 RAD A "
        "COUNT)",
        "  H         HORIZON ALTITUDE ABOVE THE REFERENCE ELLIPSOID (KM); THE SIGHTED HORIZON IS (A0+H, "
        "B0+H, C0+H)",
        "  SIG, RHO  STANDARD DEVIATIONS AND CORRELATION FROM THE COVARIANCE (A PRIORI: B0; SOLUTION I: P_I)",
        "  MU        (1/N) SUM K_J DM_J, N = MARKS USED (K_J > 0, MODEL EVALUATED)",
        "  SIGMA     SQRT((SUM (K_J DM_J)^2 - N MU^2) / (N - 1))",
        "  S         SUM W_J DM_J^2 + (X - X0)' B0^-1 (X - X0), THE COST MINIMISED (DIMENSIONLESS)",
        "  ITERATION 0 GIVES THE PREFIT STATISTICS AT THE A PRIORI X0; ITERATION I THOSE AT THE SOLUTION X_I",
        "  DM        RESIDUAL TR - M (MRAD): MEASURED TRUNNION MINUS COMPUTED M = BT + ANGLE(APPARENT "
        "HORIZON, APPARENT STAR)",
        "  DM/DH     PARTIAL OF M WITH RESPECT TO H (MRAD/KM): NEGATIVE FOR NEAR (N), POSITIVE FOR FAR (F) "
        "HORIZONS",
        "  H (TABLE) EFFECTIVE HEIGHT H + DM / (DM/DH): THE ALTITUDE THAT ZEROES THE MARK'S RESIDUAL",
        "  W         WEIGHT K / SC^2 (1/MRAD^2), K THE WEIGHT SCALE FACTOR, SC THE TRUNNION SIGMA",
        "  SFOV      STAR FIELD-OF-VIEW ERROR ASIN(U . UN) (DEG): THE STAR'S DISTANCE FROM THE MEASUREMENT "
        "PLANE",
        "  NROT      NORMAL ROTATION ERROR (DEG): ROTATION OF THE MEASUREMENT PLANE ABOUT THE STAR FROM THE "
        "VERTICAL",
        "  N/F       NEAR OR FAR HORIZON        TR  MEASURED TRUNNION ANGLE        SA  SHAFT ANGLE",
        "  FL        R: THE MODEL COULD NOT BE EVALUATED (THE REASON FOLLOWS THE TABLE); 0: K = 0, CARRIED "
        "BUT NOT USED;",
        "            E: EDITED OUT BY THE BATCH'S EDIT RULE (WEIGHT 0, NOT IN N; THE REASON FOLLOWS THE "
        "TABLE);",
    };
    for (const char* l : lines) p.line(l);
    p.line(
        fmt::format("            *: |NROT| > {:.2f} DEG, THE MEASUREMENT PLANE IS TILTED FROM THE VERTICAL: "
                    "METHOD 2 IS THE BETTER MODEL",
                    options.nrot_flag_deg));
    p.line("  TIMES     UTC FROM THE CARDS' GMT OR GET (GET COUNTS SI SECONDS FROM LIFTOFF)");
    const char* checks[] = {
        "  CHECKS    RESIDUAL SCALE: S AGAINST CHI-SQUARE, N + N0 - D DOF (N0 A PRIORI SIGMAS, D PARAMETERS "
        "SOLVED), EITHER TAIL",
        "            FAILS AT P < 0.001;",
        "            LEAVE-ONE-OUT: EACH MARK AGAINST THE FIT OF THE OTHERS, |T| = |DM| SQRT(W) / SQRT(1 - "
        "LEVERAGE), FAILS ABOVE",
        "            Z(1 - 0.001 / 2N) SIGMA; BOUNDS OF H (EARTH 0-100 KM, MOON -20-20 KM), |BT| (1 MRAD) "
        "AND THE CSM RANGE (1.5E6 KM);",
        "            OBSERVABILITY: EACH SOLVED PARAMETER'S SHARE OF ITS INFORMATION FROM THE MARKS (THESE "
        "AND "
        "EARLIER BATCHES'),",
        "            1 - P/P0, AT LEAST 10% (R, V: THE LEAST COMPONENT'S), NO |RHO| ABOVE 0.99 BETWEEN "
        "SOLVED "
        "PARAMETERS, AS MANY",
        "            MARKS WITH A LEVERAGE OF 1E-9 OR MORE AS PARAMETERS; FIELD OF VIEW (METHOD 2): |SFOV| "
        "AT "
        "MOST 0.9 DEG,",
        "            HALF THE SEXTANT'S 1.8 DEG FIELD",
        "  STATUS    CONVERGED: SOLVED, EVERY CHECK PASSED.  SUSPECT: SOLVED, A CHECK FAILED (EXIT STATUS "
        "5).  NOT CONVERGED: THE LAST",
        "            CORRECTION EXCEEDS THE TOLERANCE (SUSPECT).  UNDETERMINED: ONLY THE OBSERVABILITY CHECK "
        "FAILED, THE ANSWER IS",
        "            THE A PRIORI'S (SUSPECT).  NO MARKS USED, TOO FEW MARKS (FEWER THAN THE PARAMETERS "
        "SOLVED), STOPPED",
        "            (SINGULAR NORMAL MATRIX, A NON-FINITE VALUE): NO SOLUTION (EXIT STATUS 3)",
    };
    for (const char* l : checks) p.line(l);
}

}  // namespace

std::string format_report(const deck::Deck& deck, const processing::ProcessResult& result,
                          const ReportOptions& options) {
    std::ostringstream out;
    write_report(out, deck, result, options);
    return out.str();
}

void write_report(std::ostream& out, const deck::Deck& deck, const processing::ProcessResult& result,
                  const ReportOptions& options) {
    Printer p(out, "STARHORIZON " + version() + "   STAR-HORIZON OBSERVATION PROCESSOR   " + deck.title,
              options.page_lines);
    print_cards(p, deck);
    print_deck_summary(p, deck, result);
    for (const BatchRun& run : result.batches) {
        const deck::Batch& batch = deck.batches.at(run.batch_index);
        p.keep(12);
        p.rule('=');
        p.line(fmt::format(
            "BATCH {}   (CARD {})   HORIZON BODY {}   ELLIPSOID {} A0 {:.3f} B0 {:.3f} C0 {:.3f} KM",
            batch.name, batch.card, astro::to_string(batch.body), batch.ellipsoid.name, batch.ellipsoid.a_km,
            batch.ellipsoid.b_km, batch.ellipsoid.c_km));
        std::string span;
        if (!batch.marks.empty()) {
            span = fmt::format("   SPAN {:.3f} HR",
                               (batch.marks.back().time.tt_s - batch.marks.front().time.tt_s) / 3600.0);
        }
        p.line(fmt::format("  {} MARKS{}   SC {:.4f} MRAD   {} ITERATIONS   BRCS B{:.1f}", batch.marks.size(),
                           span, batch.trunnion_sigma_mrad, batch.iterations, run.brcs_year));
        if (!batch.solve.is_default()) {
            p.line(fmt::format("  SOLVES FOR{}{}{} (SOLVE CARD {}){}", batch.solve.h ? " H" : "",
                               batch.solve.bias ? " BT" : "",
                               batch.solve.vector ? " AND THE CSM VECTOR AT ITS EPOCH" : "", batch.solve_card,
                               batch.apriori.from_previous && batch.solve.vector
                                   ? "; THE A PRIORI VECTOR: THE PREVIOUS BATCH'S, IF IT SOLVED FOR ONE"
                                   : ""));
        }
        if (run.trajectory_drift) {
            const auto& d = *run.trajectory_drift;
            print_wrapped(
                p, "  TRAJECTORY ",
                fmt::format(
                    "THE FORCE MODEL PREDICTED FROM THE FILE'S STATE AT THE START VECTOR'S EPOCH DRIFTS "
                    "FROM THE FILE BY UP TO {:.6f} KM ({}) AND {:.6f} M/S OVER THE MARKS",
                    d.position_km, astro::format_utc(d.position_at_tt_s), d.velocity_km_s * 1e3));
        }
        for (const std::string& hint : run.input_hints) print_wrapped(p, "  INPUT HINT: ", hint);
        p.line();
        print_marks(p, batch, run);
        if (run.error) {
            p.line("  BATCH NOT PROCESSED: " + *run.error);
            p.line();
            continue;
        }
        for (std::size_t k = 0; k < run.solutions.size(); ++k) {
            print_estimate(p, deck, batch, run, run.solutions[k], run.verdicts.at(k), options);
        }
        if (run.onboard) print_onboard(p, deck, batch, run);
    }
    print_summary(p, deck, result);
    p.line();
    print_legend(p, options);
}

}  // namespace starhorizon::output
