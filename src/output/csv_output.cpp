// The final residual table as CSV.

#include <cstdio>
#include <sstream>

#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/output/report.hpp"

namespace starhorizon::output {

namespace {
using processing::BatchRun;
using processing::Iteration;
using processing::MarkGeometry;
using processing::MarkResidual;
using processing::Solution;
std::string number(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}
std::string optional_number(const std::optional<double>& v) {
    return v ? number(*v) : "";
}
// RFC 4180: quote a field holding a comma, a quote or a line break.
std::string field(const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}
}  // namespace

std::string format_csv(const deck::Deck& deck, const processing::ProcessResult& result) {
    std::ostringstream out;
    out << "batch,method,card,time,time_utc,star,horizon,trunnion_deg,weight_k,residual_mrad,dm_dh_mrad_per_"
           "km,"
           "effective_height_km,weight,used,sfov_deg,nrot_deg,rejection,edit\n";
    for (const BatchRun& run : result.batches) {
        const deck::Batch& batch = deck.batches.at(run.batch_index);
        for (const Solution& est : run.solutions) {
            const Iteration& last = est.final_iteration();
            for (std::size_t k = 0; k < last.residuals.size(); ++k) {
                const deck::Mark& mark = batch.marks[k];
                const MarkResidual& o = last.residuals[k];
                const MarkGeometry& m = run.marks()[k];
                out << field(batch.name) << ',' << static_cast<int>(est.method) << ',' << mark.card << ','
                    << format_card_time(mark.time) << ',' << astro::format_utc(mark.time.tt_s) << ','
                    << field(m.star_code.empty() ? m.star_name : m.star_code) << ','
                    << geometry::to_string(mark.horizon) << ','
                    << number(mark.trunnion_rad * constants::rad_to_deg) << ',' << number(mark.weight) << ','
                    << (o.evaluated() ? number(o.residual) : "") << ','
                    << (o.evaluated() ? number(o.dm_dh_mrad_per_km) : "") << ','
                    << (o.evaluated() ? number(processing::effective_height_km(last, o)) : "") << ','
                    << number(o.weight) << ',' << (o.used ? "true" : "false") << ','
                    << optional_number(m.sfov_deg) << ',' << optional_number(m.nrot_deg) << ','
                    << field(o.rejection) << ',' << field(o.edit) << '\n';
            }
        }
    }
    return out.str();
}

}  // namespace starhorizon::output
