#pragma once
#include <cstdint>
#include <random>

namespace powderdem {

// A seeded generator whose sequence is the same on every platform (std::mt19937_64 is fully
// specified; the standard distributions are not, so uniform() is written out).
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double low, double high) { return low + (high - low) * uniform(); }

 private:
  std::mt19937_64 engine_;
};

}  // namespace powderdem
