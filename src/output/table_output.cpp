// The `ephem` and `stars` tables (table_output.hpp).

#include "starhorizon/output/table_output.hpp"

#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/version.hpp"
#include "util/json_stream.hpp"

namespace starhorizon::output {

void write_mark_states(std::ostream& out, const deck::Deck& deck, const processing::ProcessResult& result) {
    out << "CSM EPHEMERIS AT THE MARKS (RELATIVE TO THE HORIZON BODY, BRCS), " << deck.source << "\n";
    for (const processing::BatchRun& run : result.batches) {
        const deck::Batch& batch = deck.batches.at(run.batch_index);
        out << "\nBATCH " << batch.name << "   BODY " << astro::to_string(batch.body) << "   BRCS B"
            << run.brcs_year << "\n";
        if (run.error) {
            out << "  NOT PROCESSED: " << *run.error << "\n";
            continue;
        }
        out << "  CARD  TIME                 UTC                               X (KM)           Y (KM)      "
               "     Z (KM)"
               "       VX (KM/S)      VY (KM/S)      VZ (KM/S)\n";
        for (std::size_t k = 0; k < run.marks().size(); ++k) {
            const processing::MarkGeometry& m = run.marks()[k];
            const Eigen::Vector3d& r = m.csm_brcs.r_km;
            const Eigen::Vector3d& v = m.csm_brcs.v_km_s;
            out << fmt::format(
                "  {:4}  {:<19}  {:<27} {:>16.6f} {:>16.6f} {:>16.6f} {:>14.9f} {:>14.9f} {:>14.9f}\n",
                m.card, deck::format_card_time(batch.marks[k].time), astro::format_utc(m.tt_s), r.x(), r.y(),
                r.z(), v.x(), v.y(), v.z());
        }
    }
}

std::string format_mark_states(const deck::Deck& deck, const processing::ProcessResult& result) {
    std::ostringstream text;
    write_mark_states(text, deck, result);
    return text.str();
}

void write_mark_states_json(std::ostream& out, const deck::Deck& deck,
                            const processing::ProcessResult& result) {
    using Stream = detail::JsonStream;
    Stream stream(out);
    const auto write_batch = [&](Stream& s, const processing::BatchRun& run) {
        const deck::Batch& batch = deck.batches.at(run.batch_index);
        nlohmann::json small{
            {"name", batch.name}, {"body", astro::to_string(batch.body)}, {"brcs_year", run.brcs_year}};
        if (run.error) {
            small["error"] = *run.error;
            s.value(small);
            return;
        }
        s.write_object(small, {{"states", [&](Stream& states) {
                                    states.begin_array();
                                    for (std::size_t k = 0; k < run.marks().size(); ++k) {
                                        const processing::MarkGeometry& m = run.marks()[k];
                                        const Eigen::Vector3d& r = m.csm_brcs.r_km;
                                        const Eigen::Vector3d& v = m.csm_brcs.v_km_s;
                                        states.value({{"card", m.card},
                                                      {"time", deck::format_card_time(batch.marks[k].time)},
                                                      {"time_utc", astro::format_utc(m.tt_s)},
                                                      {"tt_s", m.tt_s},
                                                      {"r_km", {r.x(), r.y(), r.z()}},
                                                      {"v_km_s", {v.x(), v.y(), v.z()}}});
                                    }
                                    states.end_array();
                                }}});
    };
    stream.write_object({{"version", version()}, {"deck", deck.source}},
                        {{"batches", Stream::array_of(result.batches, write_batch)}});
    out << "\n";
}

std::string mark_states_json(const deck::Deck& deck, const processing::ProcessResult& result) {
    std::ostringstream out;
    write_mark_states_json(out, deck, result);
    return out.str();
}

MeanPlaces mean_places(const astro::StarCatalog& catalog, double brcs_year, double tt_s) {
    MeanPlaces places;
    places.brcs_year = brcs_year;
    places.tt_s = tt_s;
    const Eigen::Matrix3d brcs_from_gcrs = astro::brcs_from_gcrs(brcs_year);
    for (const astro::Star& s : catalog.stars()) {
        places.stars.push_back(s);
        places.u_brcs.push_back(brcs_from_gcrs *
                                astro::star_direction_gcrs(s, tt_s, Eigen::Vector3d::Zero(), brcs_from_gcrs));
    }
    return places;
}

std::string format_mean_places(const MeanPlaces& places) {
    std::ostringstream text;
    text << "APOLLO NAVIGATION STARS: MEAN PLACES AT " << astro::format_utc(places.tt_s) << " IN BRCS B"
         << places.brcs_year << "\n"
         << "CODE  NAME          HIP         X               Y               Z\n";
    for (std::size_t i = 0; i < places.stars.size(); ++i) {
        const astro::Star& s = places.stars[i];
        const Eigen::Vector3d& u = places.u_brcs[i];
        text << fmt::format("{:<4}  {:<12} {:6}  {:>14.10f}  {:>14.10f}  {:>14.10f}\n", s.code, s.name, s.hip,
                            u.x(), u.y(), u.z());
    }
    return text.str();
}

std::string mean_places_json(const MeanPlaces& places) {
    nlohmann::json stars = nlohmann::json::array();
    for (std::size_t i = 0; i < places.stars.size(); ++i) {
        const astro::Star& s = places.stars[i];
        const Eigen::Vector3d& u = places.u_brcs[i];
        stars.push_back(
            {{"code", s.code}, {"name", s.name}, {"hip", s.hip}, {"u_brcs", {u.x(), u.y(), u.z()}}});
    }
    return nlohmann::json{{"version", version()},
                          {"brcs_year", places.brcs_year},
                          {"date_utc", astro::format_utc(places.tt_s)},
                          {"stars", stars}}
               .dump(1) +
           "\n";
}

}  // namespace starhorizon::output
