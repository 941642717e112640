// Test tool: flips (XOR 0xFF) one byte of one Chebyshev coefficient of an SPK file, in place, to
// make the corrupted copies the CLI tests feed the processor.
//   flip_spk_byte FILE TARGET CENTER TDB_S COEFFICIENT BYTE
// The coefficient (0-based, of x) is in the record of the (TARGET, CENTER) segment that covers
// TDB_S (TDB seconds since J2000.0); BYTE 0-7 in the file's byte order.
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "starhorizon/astro/spk.hpp"

int main(int argc, char** argv) try {
    if (argc != 7) {
        std::cerr << "usage: flip_spk_byte FILE TARGET CENTER TDB_S COEFFICIENT BYTE\n";
        return 1;
    }
    const std::string path = argv[1];
    const int target = std::stoi(argv[2]), center = std::stoi(argv[3]);
    const double t = std::stod(argv[4]);
    const int k = std::stoi(argv[5]), byte = std::stoi(argv[6]);
    std::size_t offset = 0;
    {
        const starhorizon::astro::SpkFile file(path, {{target, center}});
        const auto& segment = file.trajectory(target, center).segments().front();
        const auto record =
            static_cast<std::size_t>((t - segment.summary().start_tdb_s) / segment.record_span_s());
        const std::size_t rsize = 2 + 3 * static_cast<std::size_t>(segment.degree() + 1);
        const std::size_t word = static_cast<std::size_t>(segment.summary().begin_address - 1) +
                                 record * rsize + 2 + static_cast<std::size_t>(k);
        offset = 8 * word + static_cast<std::size_t>(byte);
    }
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(offset));
    char c = 0;
    f.get(c);
    f.seekp(static_cast<std::streamoff>(offset));
    f.put(static_cast<char>(c ^ 0xFF));
    if (!f) {
        std::cerr << "flip_spk_byte: cannot rewrite byte " << offset << " of " << path << "\n";
        return 1;
    }
    std::cout << "flipped byte " << offset << " of " << path << "\n";
    return 0;
} catch (const std::exception& e) {
    std::cerr << "flip_spk_byte: " << e.what() << "\n";
    return 1;
}
