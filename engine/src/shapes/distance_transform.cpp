#include "shapes/distance_transform.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace powderdem {
namespace {

// One line: d(q) = min over p of (q - p)^2 + f(p). Infinite f(p) never reach the lower envelope
// and are left out, which also keeps inf - inf out of the intersections.
class LowerEnvelope {
 public:
  explicit LowerEnvelope(int length) : input_(length), vertex_(length), boundary_(length + 1) {}

  // `line` is read and overwritten: n values, `stride` apart.
  void transform(float* line, int n, std::int64_t stride) {
    for (int q = 0; q < n; ++q) input_[q] = line[q * stride];
    int k = -1;  // the last parabola of the envelope
    for (int q = 0; q < n; ++q) {
      if (std::isinf(input_[q])) continue;
      double s = -std::numeric_limits<double>::infinity();
      while (k >= 0) {
        const int p = vertex_[k];
        // Where the parabolas from p and q cross.
        s = ((input_[q] + static_cast<double>(q) * q) - (input_[p] + static_cast<double>(p) * p)) /
            (2.0 * (q - p));
        if (s > boundary_[k]) break;
        --k;
      }
      ++k;
      vertex_[k] = q;
      boundary_[k] = k == 0 ? -std::numeric_limits<double>::infinity() : s;
      boundary_[k + 1] = std::numeric_limits<double>::infinity();
    }
    if (k < 0) return;  // all infinite: stays so
    k = 0;
    for (int q = 0; q < n; ++q) {
      while (boundary_[k + 1] < q) ++k;
      const double offset = q - vertex_[k];
      line[q * stride] = static_cast<float>(offset * offset + input_[vertex_[k]]);
    }
  }

 private:
  std::vector<double> input_;
  std::vector<int> vertex_;
  std::vector<double> boundary_;
};

}  // namespace

std::vector<float> squared_distance_to_outside(const std::vector<std::uint8_t>& inside,
                                               const std::array<int, 3>& count) {
  for (const int n : count) {
    if (n < 1) throw std::invalid_argument("a distance transform needs at least one voxel a side");
  }
  const std::int64_t size = std::int64_t{count[0]} * count[1] * count[2];
  if (static_cast<std::int64_t>(inside.size()) != size)
    throw std::invalid_argument("the voxel flags do not match the grid's size");
  std::vector<float> distance(size);
  for (std::int64_t v = 0; v < size; ++v)
    distance[v] = inside[v] ? std::numeric_limits<float>::infinity() : 0.0f;
  const std::int64_t stride[3] = {1, count[0], std::int64_t{count[0]} * count[1]};
  for (int axis = 0; axis < 3; ++axis) {
    LowerEnvelope envelope(count[axis]);
    const int a = (axis + 1) % 3;  // the two axes across the lines
    const int b = (axis + 2) % 3;
    for (int u = 0; u < count[a]; ++u) {
      for (int w = 0; w < count[b]; ++w) {
        envelope.transform(distance.data() + u * stride[a] + w * stride[b], count[axis],
                           stride[axis]);
      }
    }
  }
  return distance;
}

}  // namespace powderdem
