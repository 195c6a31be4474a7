#pragma once
// What the insertions of a scene placed, and why each stopped.

#include <cstdint>
#include <string>
#include <vector>

namespace powderdem {

struct InsertionReport {
  struct Entry {
    std::string kind;  // "random_box", "lattice", "explicit"
    std::int64_t placed = 0;
    double volume_m3 = 0.0;
    std::string outcome;  // why it stopped
    // The volume each population received, by population index (zeros for those not inserted):
    // volume_by_population_m3[p] / volume_m3 is the realised volume fraction, e.g. alpha.
    std::vector<double> volume_by_population_m3;
  };
  std::vector<Entry> entries;
};

}  // namespace powderdem
