// starhorizon._core: the Python package's bindings over the C++ library (nanobind).
//
// Thin on purpose: every result crosses as the JSON text the CLI writes (docs/json-schema.md),
// which the package's Python side turns into attribute objects and NumPy arrays, so that
// `result.to_dict()` is the CLI's JSON by construction. What does not fit JSON crosses as NumPy
// arrays: the vectorised geometry core and the Monte Carlo's per-run outcomes (whose doubles must
// travel exactly, so that runs made on a cluster fold to the CLI's statistics bit for bit).
//
// The rules the package shares with the CLI are the library's (starhorizon/frontend/): every C++
// exception becomes a starhorizon.StarhorizonError (python/starhorizon/_errors.py) with the line
// the CLI prints, its code ("bad_input", "io", ..., "usage", "internal") and so its exit status
// (frontend::failure_of), of the subclass that is also the built-in it is (_errors.library_error:
// bad input a ValueError, a file not read an OSError, std::bad_alloc a MemoryError, an output
// the command refuses an OutputIsInputError). The HTML page is written by frontend::Outputs, and
// a Monte Carlo honours Ctrl-C between runs (MonteCarloSettings::cancelled).

#include <sys/stat.h>

#include <chrono>
#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>
#include <Eigen/Core>

#include "starhorizon/analysis/monte_carlo.hpp"
#include "starhorizon/analysis/plan.hpp"
#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/astro/data_files.hpp"
#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/deck/values.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/frontend/exit_status.hpp"
#include "starhorizon/frontend/inputs.hpp"
#include "starhorizon/frontend/numbers.hpp"
#include "starhorizon/frontend/outputs.hpp"
#include "starhorizon/geometry/observation.hpp"
#include "starhorizon/output/analysis_output.hpp"
#include "starhorizon/output/report.hpp"
#include "starhorizon/output/simulation_output.hpp"
#include "starhorizon/processing/process.hpp"
#include "starhorizon/starhorizon.hpp"

namespace nb = nanobind;
namespace sh = starhorizon;
namespace fe = starhorizon::frontend;

namespace {

// The bundled star catalog, read once.
const sh::astro::StarCatalog& bundled_catalog() {
    static const sh::astro::StarCatalog catalog = sh::astro::StarCatalog::bundled();
    return catalog;
}

// A deck as read (its marks' stars looked up in the bundled catalog and the deck's own STAR and
// STARVEC cards); processed with the same catalog.
struct PyDeck {
    sh::deck::Deck deck;
};

// A scenario as read (python/starhorizon/__init__.py keeps its JSON text, for Dask's workers).
struct PyScenario {
    sh::deck::Scenario scenario;
};

// A scenario file read by the library's reader (its size limit, its messages), and its JSON text,
// which travels to a Dask cluster's workers: the file read again, no more than its size, and the
// scenario made from that text, so that here and there it is the same scenario.
std::pair<PyScenario, std::string> read_scenario_file(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
        throw sh::Error(sh::ErrorCode::io,
                        "cannot read scenario file '" + path +
                            "': not a regular file (a Scenario keeps its text, read twice)");
    }
    (void)sh::deck::read_scenario_file(path, bundled_catalog());
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    const std::streamoff size = in ? static_cast<std::streamoff>(in.tellg()) : -1;
    if (size < 0) throw sh::Error(sh::ErrorCode::io, "cannot read scenario file '" + path + "' again");
    std::string text(static_cast<std::size_t>(size), '\0');
    in.seekg(0);
    in.read(text.data(), size);
    text.resize(static_cast<std::size_t>(in.gcount()));
    const std::size_t slash = path.find_last_of('/');
    const std::string source = slash == std::string::npos ? path : path.substr(slash + 1);
    return {PyScenario{sh::deck::read_scenario(text, source, bundled_catalog())}, text};
}

// frontend::Outputs, its writers Python callables that return the output's text (str, UTF-8) or
// bytes; write_all runs them with the GIL held.
class PyOutputs {
public:
    void input(const std::string& what, const std::string& path) { outputs_.input(what, path); }
    void deck(const std::string& path, const PyDeck& d) { fe::add_deck_inputs(outputs_, path, d.deck); }
    void bundled() { fe::add_bundled_inputs(outputs_); }
    void output(const std::string& option, const std::string& path, const nb::callable& writer) {
        outputs_.output(option, path, make_writer(writer));
    }
    void primary(const std::string& option, const std::string& path, const nb::callable& writer) {
        outputs_.primary(option, path, make_writer(writer));
    }
    void check() const { outputs_.check(); }
    void write_all() { outputs_.write_all(); }

private:
    static fe::Outputs::Writer make_writer(const nb::callable& writer) {
        return [writer](std::ostream& os) {
            const nb::object text = writer();
            if (nb::isinstance<nb::bytes>(text)) {
                const auto b = nb::cast<nb::bytes>(text);
                os.write(b.c_str(), static_cast<std::streamsize>(b.size()));
            } else if (nb::isinstance<nb::str>(text)) {
                Py_ssize_t size = 0;
                const char* utf8 = PyUnicode_AsUTF8AndSize(text.ptr(), &size);
                if (utf8 == nullptr) throw nb::python_error();
                os.write(utf8, static_cast<std::streamsize>(size));
            } else {
                throw nb::type_error("an output's writer must return str or bytes");
            }
        };
    }
    fe::Outputs outputs_;
};

// An (n, k) C-contiguous float64 array owned by Python.
using Matrix = nb::ndarray<nb::numpy, double, nb::ndim<2>>;
using Vector = nb::ndarray<nb::numpy, double, nb::ndim<1>>;
using Cube = nb::ndarray<nb::numpy, double, nb::ndim<3>>;
using Mask = nb::ndarray<nb::numpy, bool, nb::ndim<1>>;
using InMatrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using InMask = nb::ndarray<const bool, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

template <typename T>
nb::capsule owner(T* data) {
    return nb::capsule(data, [](void* p) noexcept { delete[] static_cast<T*>(p); });
}

Matrix new_matrix(std::size_t n, std::size_t k, double*& data) {
    data = new double[n * k]();
    return Matrix(data, {n, k}, owner(data));
}

Vector new_vector(std::size_t n, double*& data) {
    data = new double[n]();
    return Vector(data, {n}, owner(data));
}

Eigen::Vector3d row3(const InMatrix& a, std::size_t i) {
    return {a(i, 0), a(i, 1), a(i, 2)};
}

void require_rows(const InMatrix& a, std::size_t n, const char* name) {
    if (a.shape(0) != n || a.shape(1) != 3) {
        throw sh::Error(sh::ErrorCode::invalid_argument,
                        std::string(name) + " must be an (N, 3) array with N = " + std::to_string(n) +
                            ", got (" + std::to_string(a.shape(0)) + ", " + std::to_string(a.shape(1)) + ")");
    }
}

// The geometry core over N sightings (starhorizon.geometry.observations).
nb::dict observations(const InMatrix& r_vehicle_km, const InMatrix& v_vehicle_km_s, const InMatrix& u_star,
                      const InMask& near, double h_km, double bias_mrad, double a_km, double b_km,
                      double c_km, int method, const std::optional<InMatrix>& u_landmark, bool raise_errors) {
    const std::size_t n = r_vehicle_km.shape(0);
    require_rows(r_vehicle_km, n, "r_vehicle_km");
    require_rows(v_vehicle_km_s, n, "v_vehicle_km_s");
    require_rows(u_star, n, "u_star");
    if (near.shape(0) != n) {
        throw sh::Error(
            sh::ErrorCode::invalid_argument,
            "near must have N = " + std::to_string(n) + " entries, got " + std::to_string(near.shape(0)));
    }
    if (method != 1 && method != 2) {
        throw sh::Error(sh::ErrorCode::invalid_argument,
                        "method must be 1 or 2, got " + std::to_string(method));
    }
    if (method == 2) {
        if (!u_landmark) throw sh::Error(sh::ErrorCode::invalid_argument, "method 2 needs u_landmark");
        require_rows(*u_landmark, n, "u_landmark");
    }
    // The star and landmark lines are unit vectors, as a STARVEC card's (deck/values.hpp).
    const auto require_units = [n](const InMatrix& a, const char* name) {
        for (std::size_t i = 0; i < n; ++i) {
            const Eigen::Vector3d u = row3(a, i);
            if (!u.allFinite()) continue;  // the sighting's own error (non_finite_input), below
            if (const std::string why = sh::deck::values::star_unit_vector(u); !why.empty()) {
                throw sh::Error(sh::ErrorCode::bad_input,
                                "sighting " + std::to_string(i) + ": " + name + " " + why);
            }
        }
    };
    require_units(u_star, "u_star");
    if (method == 2) require_units(*u_landmark, "u_landmark");
    const sh::geometry::Ellipsoid reference(a_km, b_km, c_km);
    double *m = nullptr, *dm_dh = nullptr, *rs = nullptr, *dr = nullptr, *dv = nullptr, *du = nullptr,
           *dul = nullptr;
    Vector m_rad = new_vector(n, m), dm_dh_rad_per_km = new_vector(n, dm_dh);
    Matrix r_horizon_km = new_matrix(n, 3, rs), dm_dr = new_matrix(n, 3, dr), dm_dv = new_matrix(n, 3, dv),
           dm_du = new_matrix(n, 3, du), dm_dul = new_matrix(n, 3, dul);
    bool* ok_data = new bool[n]();
    Mask ok(ok_data, {n}, owner(ok_data));
    std::vector<std::string> errors(n);
    {
        const nb::gil_scoped_release release;
        for (std::size_t i = 0; i < n; ++i) {
            const sh::geometry::Sighting s{
                row3(r_vehicle_km, i), row3(v_vehicle_km_s, i), row3(u_star, i),
                near(i) ? sh::geometry::Horizon::near : sh::geometry::Horizon::far};
            try {
                sh::geometry::ComputedObservation obs;
                sh::geometry::GeometryPartials p;
                if (method == 1) {
                    obs = sh::geometry::computed_observation_method1(reference, h_km, bias_mrad * 1e-3, s);
                    p = sh::geometry::geometry_partials_method1(reference, h_km, s, obs);
                } else {
                    const Eigen::Vector3d ul = row3(*u_landmark, i);
                    obs =
                        sh::geometry::computed_observation_method2(reference, h_km, bias_mrad * 1e-3, s, ul);
                    p = sh::geometry::geometry_partials_method2(reference, h_km, s, ul, obs);
                }
                m[i] = obs.m_rad;
                dm_dh[i] = obs.dm_dh_rad_per_km;
                for (int k = 0; k < 3; ++k) {
                    rs[3 * i + k] = obs.r_horizon_km(k);
                    dr[3 * i + k] = p.dm_dr_vehicle_rad_per_km(k);
                    dv[3 * i + k] = p.dm_dv_vehicle_rad_per_km_s(k);
                    du[3 * i + k] = p.dm_du_star(k);
                    dul[3 * i + k] = p.dm_du_landmark(k);
                }
                ok_data[i] = true;
            } catch (const sh::Error& e) {
                if (raise_errors) {
                    throw sh::Error(e.code(), "sighting " + std::to_string(i) + ": " + e.what());
                }
                errors[i] = std::string(sh::to_string(e.code())) + ": " + e.what();
                const double nan = std::numeric_limits<double>::quiet_NaN();
                m[i] = dm_dh[i] = nan;
                for (int k = 0; k < 3; ++k)
                    rs[3 * i + k] = dr[3 * i + k] = dv[3 * i + k] = du[3 * i + k] = dul[3 * i + k] = nan;
            }
        }
    }
    nb::dict out;
    out["m_rad"] = m_rad;
    out["dm_dh_rad_per_km"] = dm_dh_rad_per_km;
    out["r_horizon_km"] = r_horizon_km;
    out["dm_dr_vehicle_rad_per_km"] = dm_dr;
    out["dm_dv_vehicle_rad_per_km_s"] = dm_dv;
    out["dm_du_star"] = dm_du;
    out["dm_du_landmark"] = dm_dul;
    out["ok"] = ok;
    out["errors"] = errors;
    return out;
}

// A Monte Carlo in parts (sh::analysis::MonteCarlo), its chunks as NumPy arrays: a slot's outcomes as
// (ok (n,), error (n, d), covariance (n, d, d), marks edited (n,)), the doubles exactly as computed.
class PyMonteCarlo {
public:
    PyMonteCarlo(const PyScenario& scenario, int runs, std::uint64_t seed, int threads)
        : mc_(scenario.scenario, make_settings(runs, seed, threads), bundled_catalog()) {
        for (std::size_t slot = 0; slot < mc_.slots(); ++slot) parameters_.push_back(mc_.parameters(slot));
    }

    [[nodiscard]] int runs() const { return mc_.runs(); }
    [[nodiscard]] const std::vector<std::vector<std::string>>& parameters() const { return parameters_; }

    nb::tuple run(int begin, int end) const {
        sh::analysis::MonteCarloChunk chunk;
        try {
            const nb::gil_scoped_release release;
            chunk = mc_.run(begin, end);
        } catch (const sh::analysis::MonteCarloCancelled&) {
            throw nb::python_error();  // the KeyboardInterrupt (or other exception) of a signal handler
        }
        nb::list slots;
        const std::size_t n = chunk.outcomes.size();
        for (std::size_t slot = 0; slot < mc_.slots(); ++slot) {
            const std::size_t d = parameters_[slot].size();
            bool* ok = new bool[n]();
            double* e = new double[n * d]();
            double* c = new double[n * d * d]();
            double* edited = new double[n]();
            for (std::size_t r = 0; r < n; ++r) {
                const sh::analysis::MonteCarloOutcome& o = chunk.outcomes[r][slot];
                ok[r] = o.ok;
                if (!o.ok) continue;
                edited[r] = o.edited;
                for (std::size_t i = 0; i < d; ++i) {
                    e[r * d + i] = o.error(static_cast<Eigen::Index>(i));
                    for (std::size_t j = 0; j < d; ++j)
                        c[(r * d + i) * d + j] =
                            o.covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
                }
            }
            slots.append(nb::make_tuple(Mask(ok, {n}, owner(ok)), Matrix(e, {n, d}, owner(e)),
                                        Cube(c, {n, d, d}, owner(c)), Vector(edited, {n}, owner(edited))));
        }
        return nb::make_tuple(chunk.begin, chunk.threads, slots);
    }

    void add(int begin, int threads, const nb::list& slots) {
        if (nb::len(slots) != mc_.slots()) {
            throw sh::Error(sh::ErrorCode::invalid_argument, "a Monte Carlo chunk needs one entry a slot");
        }
        sh::analysis::MonteCarloChunk chunk;
        chunk.begin = begin;
        chunk.threads = threads;
        for (std::size_t slot = 0; slot < mc_.slots(); ++slot) {
            const auto entry = nb::cast<nb::tuple>(slots[slot]);
            const auto ok = nb::cast<InMask>(entry[0]);
            const auto e = nb::cast<InMatrix>(entry[1]);
            const auto c =
                nb::cast<nb::ndarray<const double, nb::ndim<3>, nb::c_contig, nb::device::cpu>>(entry[2]);
            const auto edited =
                nb::cast<nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>>(entry[3]);
            const std::size_t n = ok.shape(0), d = parameters_[slot].size();
            if (slot == 0)
                chunk.outcomes.assign(n, std::vector<sh::analysis::MonteCarloOutcome>(mc_.slots()));
            if (n != chunk.outcomes.size() || e.shape(0) != n || e.shape(1) != d || c.shape(0) != n ||
                c.shape(1) != d || c.shape(2) != d || edited.shape(0) != n) {
                throw sh::Error(sh::ErrorCode::invalid_argument,
                                "a Monte Carlo chunk's arrays do not agree in shape");
            }
            for (std::size_t r = 0; r < n; ++r) {
                sh::analysis::MonteCarloOutcome& o = chunk.outcomes[r][slot];
                o.ok = ok(r);
                if (!o.ok) continue;
                o.edited = static_cast<int>(edited(r));
                o.error.resize(static_cast<Eigen::Index>(d));
                o.covariance.resize(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(d));
                for (std::size_t i = 0; i < d; ++i) {
                    o.error(static_cast<Eigen::Index>(i)) = e(r, i);
                    for (std::size_t j = 0; j < d; ++j)
                        o.covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = c(r, i, j);
                }
            }
        }
        mc_.add(chunk);
    }

    [[nodiscard]] nb::tuple result() const {
        const sh::analysis::MonteCarloResult r = mc_.result();
        return nb::make_tuple(sh::output::monte_carlo_json(r), sh::output::format_monte_carlo(r));
    }

private:
    static sh::analysis::MonteCarloSettings make_settings(int runs, std::uint64_t seed, int threads) {
        sh::analysis::MonteCarloSettings s;
        s.runs = runs;
        s.seed = seed;
        s.threads = threads;
        // Python's signal handlers (Ctrl-C: KeyboardInterrupt) run between runs, ten times a
        // second at most (each check takes the GIL); an exception they raise stops the runs.
        auto last = std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::now());
        s.cancelled = [last] {
            const auto now = std::chrono::steady_clock::now();
            if (now - *last < std::chrono::milliseconds(100)) return false;
            *last = now;
            const nb::gil_scoped_acquire acquire;
            return PyErr_CheckSignals() != 0;
        };
        return s;
    }
    sh::analysis::MonteCarlo mc_;
    std::vector<std::vector<std::string>> parameters_;
};

}  // namespace

NB_MODULE(_core, m) {
    m.doc() = "starhorizon's C++ library (the package's private layer: use the starhorizon module)";

    // Every C++ exception -> starhorizon.StarhorizonError(message, code) or its subclasses, as
    // frontend::failure_of words it; nanobind's own exceptions (a Python error passing through,
    // a TypeError of an argument) go on as they are.
    // (handles kept for the interpreter's life: no reference is dropped after it has ended)
    // The class is _errors.py's choice (library_error): the code's, also the built-in it is
    // (FileNotFoundError, ValueError, MemoryError, ...).
    const nb::object errors = nb::module_::import_("starhorizon._errors");
    static const nb::handle library_error = nb::object(errors.attr("library_error")).release();
    nb::register_exception_translator([](const std::exception_ptr& p, void*) {
        try {
            std::rethrow_exception(p);
        } catch (const nb::python_error&) {
            throw;
        } catch (const nb::builtin_exception&) {
            throw;
        } catch (const std::exception&) {
            const fe::Failure f = fe::failure_of(p);
            // (a message may quote the input's bytes, which need not be UTF-8)
            const nb::object message = nb::steal(PyUnicode_DecodeUTF8(
                f.message.data(), static_cast<Py_ssize_t>(f.message.size()), "backslashreplace"));
            if (!message) throw nb::python_error();
            const nb::object err = library_error(message, f.code, f.out_of_memory);
            PyErr_SetObject(reinterpret_cast<PyObject*>(Py_TYPE(err.ptr())), err.ptr());
        }
    });

    nb::enum_<fe::ExitStatus>(m, "ExitStatus", nb::is_arithmetic())
        .value("done", fe::ExitStatus::done)
        .value("usage", fe::ExitStatus::usage)
        .value("bad_input", fe::ExitStatus::bad_input)
        .value("not_solved", fe::ExitStatus::not_solved)
        .value("internal", fe::ExitStatus::internal)
        .value("suspect", fe::ExitStatus::suspect);
    m.def(
        "exit_status_for_code",
        [](const std::string& code) { return static_cast<int>(fe::exit_status_for_code(code)); },
        nb::arg("code"));
    m.def(
        "verdict_line", [](fe::ExitStatus status) { return std::string(fe::verdict_line(status)); },
        nb::arg("status"));
    m.attr("MIN_RUNS") = fe::min_runs;
    m.attr("MAX_RUNS") = fe::max_runs;
    m.attr("MAX_THREADS") = fe::max_threads;
    m.attr("MAX_CHUNK_RUNS") = fe::max_chunk_runs;
    m.def(
        "input_kind",
        [](const std::string& path) {
            return std::string(fe::input_kind(path) == fe::InputKind::scenario ? "scenario" : "deck");
        },
        nb::arg("path"), nb::call_guard<nb::gil_scoped_release>());

    nb::class_<PyOutputs>(m, "Outputs")
        .def(nb::init<>())
        .def("input", &PyOutputs::input, nb::arg("what"), nb::arg("path"))
        .def("deck", &PyOutputs::deck, nb::arg("path"), nb::arg("deck"))
        .def("bundled", &PyOutputs::bundled)
        .def("output", &PyOutputs::output, nb::arg("option"), nb::arg("path"), nb::arg("writer"))
        .def("primary", &PyOutputs::primary, nb::arg("option"), nb::arg("path"), nb::arg("writer"))
        .def("check", &PyOutputs::check)
        .def("write_all", &PyOutputs::write_all);

    // Time scales (astro/time.hpp), for the package's datetimes: a UTC instant as (year, month,
    // day, seconds of the day; 86400 <= s < 86401 in a leap second), TT as s since J2000.0.
    m.def(
        "tt_from_utc",
        [](int year, int month, int day, double seconds_of_day) {
            return sh::astro::tt_from_utc(sh::astro::UtcTime{{year, month, day}, seconds_of_day});
        },
        nb::arg("year"), nb::arg("month"), nb::arg("day"), nb::arg("seconds_of_day"));
    m.def(
        "utc_from_tt",
        [](double tt_s) {
            const sh::astro::UtcTime u = sh::astro::utc_from_tt(tt_s);
            return std::make_tuple(u.date.year, u.date.month, u.date.day, u.seconds_of_day);
        },
        nb::arg("tt_s"));
    m.def(
        "tt_from_gmt_clock",
        [](int year, int month, int day, double clock_s) {
            return sh::astro::tt_from_gmt_clock(sh::astro::CalendarDate{year, month, day}, clock_s);
        },
        nb::arg("year"), nb::arg("month"), nb::arg("day"), nb::arg("clock_s"));

    m.def("version", &sh::version);
    m.def("data_folders", &sh::astro::data_folders);
    m.def("data_file", &sh::astro::data_file, nb::arg("name"));

    nb::class_<PyDeck>(m, "Deck")
        .def_prop_ro("source", [](const PyDeck& d) { return d.deck.source; })
        .def_prop_ro("title", [](const PyDeck& d) { return d.deck.title; })
        .def_prop_ro("batch_names",
                     [](const PyDeck& d) {
                         std::vector<std::string> names;
                         for (const auto& b : d.deck.batches) names.push_back(b.name);
                         return names;
                     })
        .def_prop_ro("ephemeris_path", [](const PyDeck& d) { return d.deck.ephemeris_path; })
        .def("text", [](const PyDeck& d) { return sh::deck::write_deck(d.deck); });

    m.def(
        "read_deck_file",
        [](const std::string& path) { return PyDeck{sh::deck::read_deck_file(path, bundled_catalog())}; },
        nb::arg("path"), nb::call_guard<nb::gil_scoped_release>());
    m.def(
        "read_deck_text",
        [](const std::string& text, const std::string& source, const std::string& folder) {
            return PyDeck{sh::deck::read_deck(text, source, bundled_catalog(), folder)};
        },
        nb::arg("text"), nb::arg("source"), nb::arg("folder") = "");

    // The processed deck: (JSON, report, exit status) as `starhorizon process` writes them.
    m.def(
        "process",
        [](const PyDeck& d) {
            sh::processing::ProcessResult result;
            {
                const nb::gil_scoped_release release;
                result = sh::processing::process_deck(
                    d.deck, sh::deck::catalog_with_user_stars(bundled_catalog(), d.deck));
            }
            return nb::make_tuple(sh::output::format_json(d.deck, result),
                                  sh::output::format_report(d.deck, result),
                                  static_cast<int>(fe::exit_status_for(result)));
        },
        nb::arg("deck"));

    nb::class_<PyScenario>(m, "Scenario").def_prop_ro("source", [](const PyScenario& s) {
        return s.scenario.source;
    });
    // (the files are read without the GIL: a FIFO's writer may be a Python thread)
    m.def("read_scenario_file", &read_scenario_file, nb::arg("path"),
          nb::call_guard<nb::gil_scoped_release>());
    m.def(
        "read_scenario_text",
        [](const std::string& text, const std::string& source) {
            return PyScenario{sh::deck::read_scenario(text, source, bundled_catalog())};
        },
        nb::arg("text"), nb::arg("source"));

    // A simulated deck: (deck card text, truth JSON) as `starhorizon simulate` writes them.
    m.def(
        "simulate",
        [](const PyScenario& s, std::uint64_t seed, const std::string& deck_name) {
            sh::deck::Scenario scenario = s.scenario;
            if (!deck_name.empty()) scenario.deck.source = deck_name;
            sh::analysis::Simulation sim = sh::analysis::simulate(scenario, seed, bundled_catalog());
            const std::string text = sh::analysis::write_simulated_deck(sim);
            return nb::make_tuple(text, sh::output::truth_json(sim, seed), sim.deck.source);
        },
        nb::arg("scenario"), nb::arg("seed"), nb::arg("deck_name") = "");

    // A plan: (JSON, text) as `starhorizon plan` writes them.
    m.def(
        "plan_deck",
        [](const PyDeck& d) {
            const sh::analysis::PlanResult p = sh::analysis::plan_deck(d.deck, bundled_catalog());
            return nb::make_tuple(sh::output::plan_json(p), sh::output::format_plan(p));
        },
        nb::arg("deck"));
    m.def(
        "plan_scenario",
        [](const PyScenario& s) {
            const sh::analysis::PlanResult p = sh::analysis::plan_scenario(s.scenario, bundled_catalog());
            return nb::make_tuple(sh::output::plan_json(p), sh::output::format_plan(p));
        },
        nb::arg("scenario"));

    nb::class_<PyMonteCarlo>(m, "MonteCarlo")
        .def(nb::init<const PyScenario&, int, std::uint64_t, int>(), nb::arg("scenario"), nb::arg("runs"),
             nb::arg("seed"), nb::arg("threads"))
        .def_prop_ro("runs", &PyMonteCarlo::runs)
        .def_prop_ro("parameters", &PyMonteCarlo::parameters)
        .def("run", &PyMonteCarlo::run, nb::arg("begin"), nb::arg("end"))
        .def("add", &PyMonteCarlo::add, nb::arg("begin"), nb::arg("threads"), nb::arg("slots"))
        .def("result", &PyMonteCarlo::result);

    m.def("observations", &observations, nb::arg("r_vehicle_km"), nb::arg("v_vehicle_km_s"),
          nb::arg("u_star"), nb::arg("near"), nb::arg("h_km"), nb::arg("bias_mrad"), nb::arg("a_km"),
          nb::arg("b_km"), nb::arg("c_km"), nb::arg("method"), nb::arg("u_landmark").none(),
          nb::arg("raise_errors"));
}
