// Where the library finds its bundled data (data_files.hpp): no absolute path is compiled in,
// so that an installed copy can be moved (README, "Installing").

#include "starhorizon/astro/data_files.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "starhorizon/error.hpp"

namespace starhorizon::astro {

namespace fs = std::filesystem;

namespace {

// The file the library's code was loaded from: the shared library, or (for a static library)
// the executable it is linked into.
fs::path library_file() {
    Dl_info info{};
    if (dladdr(reinterpret_cast<void*>(&data_file), &info) != 0 && info.dli_fname != nullptr &&
        *info.dli_fname) {
        std::error_code ec;
        fs::path p = fs::canonical(info.dli_fname, ec);
        if (!ec) return p;
    }
    return {};
}

fs::path executable_file() {
    std::error_code ec;
    const fs::path p = fs::canonical("/proc/self/exe", ec);
    return ec ? fs::path() : p;
}

// The folders searched, in order (data_folders()).
std::vector<std::string> search_path() {
    std::vector<std::string> folders;
    if (const char* env = std::getenv("STARHORIZON_DATA_DIR"); env != nullptr && *env != '\0') {
        folders.emplace_back(env);
    }
    // STARHORIZON_DATA_FROM_LIB_DIR and _FROM_BIN_DIR: the install layout's relative paths from
    // the library's folder and the executables' folder to share/starhorizon (CMake computes them
    // from GNUInstallDirs; the build tree mirrors that layout).
    if (const fs::path lib = library_file(); !lib.empty()) {
        folders.push_back((lib.parent_path() / STARHORIZON_DATA_FROM_LIB_DIR).lexically_normal().string());
    }
    if (const fs::path exe = executable_file(); !exe.empty()) {
        folders.push_back((exe.parent_path() / STARHORIZON_DATA_FROM_BIN_DIR).lexically_normal().string());
    }
    return folders;
}

}  // namespace

std::vector<std::string> data_folders() {
    return search_path();
}

std::string data_file(const std::string& name) {
    std::string searched;
    for (const std::string& folder : search_path()) {
        const fs::path path = fs::path(folder) / name;
        std::error_code ec;
        if (fs::is_regular_file(path, ec)) return path.string();
        searched.append(searched.empty() ? "" : ", ").append(folder);
    }
    throw Error(ErrorCode::io, "bundled data file '" + name + "' not found in " +
                                   (searched.empty() ? std::string("no folder") : searched) +
                                   " (set STARHORIZON_DATA_DIR to the folder that holds it)");
}

}  // namespace starhorizon::astro
