#include "core/chunk_balance.hpp"

#include <algorithm>
#include <cmath>

namespace powderdem {
namespace {

// No chunk's share falls below this fraction of an equal one: a thread stalled for a window
// (preempted, its vCPU taken by the host) keeps enough work to be measured when it is back.
constexpr double kSmallestShareOfEqual = 0.25;

std::vector<double>& forced_shares() {
  static std::vector<double> shares;
  return shares;
}

double median(std::vector<double> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// Rates into shares summing to 1, none below `smallest`: those that would be get it, and the
// others share the rest in proportion to their rates.
void floor_shares(std::vector<double>& rates, double smallest) {
  std::vector<char> floored(rates.size(), 0);
  for (bool changed = true; changed;) {
    changed = false;
    double free_rate = 0.0;
    double free_share = 1.0;
    for (std::size_t c = 0; c < rates.size(); ++c) {
      if (floored[c]) {
        free_share -= smallest;
      } else {
        free_rate += rates[c];
      }
    }
    for (std::size_t c = 0; c < rates.size(); ++c) {
      if (floored[c] || rates[c] / free_rate * free_share >= smallest) continue;
      floored[c] = 1;
      changed = true;
    }
    if (changed) continue;
    for (std::size_t c = 0; c < rates.size(); ++c) {
      rates[c] = floored[c] ? smallest : rates[c] / free_rate * free_share;
    }
  }
}

}  // namespace

void ChunkBalance::force_shares(std::vector<double> shares) { forced_shares() = std::move(shares); }

void ChunkBalance::reset(int chunks) {
  const auto count = static_cast<std::size_t>(chunks);
  shares_.assign(count, 1.0 / chunks);
  timings_.assign(count, Timing{});
  rates_.assign(count, {});
  calls_ = 0;
}

const std::vector<double>& ChunkBalance::shares_in_use() const {
  const std::vector<double>& forced = forced_shares();
  return forced.size() == shares_.size() ? forced : shares_;
}

std::vector<std::int64_t> ChunkBalance::split(std::int64_t n, int chunks) {
  prepare(chunks);
  std::vector<std::int64_t> first(static_cast<std::size_t>(chunks) + 1);
  split_alike(n, first);
  return first;
}

void ChunkBalance::split_alike(std::int64_t n, std::vector<std::int64_t>& first) const {
  const std::vector<double>& shares = shares_in_use();
  const std::size_t chunks = first.size() - 1;
  first[0] = 0;
  double before = 0.0;
  for (std::size_t c = 1; c < chunks; ++c) {
    before += shares[c - 1];
    first[c] =
        std::clamp<std::int64_t>(std::llround(before * static_cast<double>(n)), first[c - 1], n);
  }
  first[chunks] = n;
}

bool ChunkBalance::update(std::span<const std::int64_t> first) {
  const std::size_t chunks = shares_.size();
  if (first.size() != chunks + 1) return false;
  for (std::size_t c = 0; c < chunks; ++c) {
    // A chunk without elements or a time has no rate: the call tells nothing.
    if (first[c + 1] <= first[c] || !(timings_[c].seconds > 0.0)) return false;
  }
  for (std::size_t c = 0; c < chunks; ++c) {
    rates_[c].push_back(static_cast<double>(first[c + 1] - first[c]) / timings_[c].seconds);
  }
  if (++calls_ < window_) return false;
  std::vector<double> target(chunks);
  for (std::size_t c = 0; c < chunks; ++c) {
    target[c] = median(rates_[c]);
    rates_[c].clear();
  }
  calls_ = 0;
  floor_shares(target, kSmallestShareOfEqual / static_cast<double>(chunks));
  double largest_move = 0.0;
  for (std::size_t c = 0; c < chunks; ++c) {
    largest_move = std::max(largest_move, std::abs(target[c] - shares_[c]));
  }
  if (largest_move < deadband_) return false;
  shares_ = target;
  ++moves_;
  return true;
}

}  // namespace powderdem
