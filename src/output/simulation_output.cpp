// The simulator's truth file (simulation_output.hpp; docs/scenario-format.md, "Truth file").

#include "starhorizon/output/simulation_output.hpp"

#include <nlohmann/json.hpp>

#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"

namespace starhorizon::output {

using nlohmann::json;

std::string truth_json(const analysis::Simulation& simulation, std::uint64_t seed) {
    json root;
    root["seed"] = seed;
    root["deck"] = simulation.deck.source;
    json batches = json::array();
    for (const analysis::SimulatedBatch& b : simulation.truth) {
        json jb;
        jb["name"] = b.name;
        jb["h_km"] = b.true_h_km;
        jb["bias_mrad"] = b.true_bias_mrad;
        jb["noise_mrad"] = b.noise_mrad;
        json marks = json::array();
        for (const analysis::SimulatedMark& m : b.marks) {
            marks.push_back({{"card", m.card},
                             {"time_utc", astro::format_utc(m.tt_s)},
                             {"tt_s", m.tt_s},
                             {"star", m.star},
                             {"horizon", geometry::to_string(m.horizon)},
                             {"true_trunnion_deg", m.true_trunnion_rad * constants::rad_to_deg},
                             {"noise_mrad", m.noise_rad * 1e3},
                             {"recorded_trunnion_deg", m.recorded_trunnion_rad * constants::rad_to_deg},
                             {"range_km", m.range_km}});
        }
        jb["marks"] = marks;
        batches.push_back(jb);
    }
    root["batches"] = batches;
    if (simulation.true_vector) {
        const auto& v = simulation.true_vector->brcs;
        root["true_vector"] = {{"tt_s", simulation.true_vector->epoch_tt_s},
                               {"r_brcs_km", {v.r_km(0), v.r_km(1), v.r_km(2)}},
                               {"v_brcs_km_s", {v.v_km_s(0), v.v_km_s(1), v.v_km_s(2)}}};
    }
    return root.dump(1) + "\n";
}

}  // namespace starhorizon::output
