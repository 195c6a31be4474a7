#pragma once
// Byte-for-byte comparison of particle state, for restart, re-ordering and thread-count tests.
// It walks the arrays' field registry, so a new field is compared without editing this file.

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "powderdem/state.hpp"

namespace powderdem::test {

template <class Dense>
bool bitwise_equal(const Dense& x, const Dense& y) {
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), sizeof(*x.data()) * x.size()) == 0;
}

// Every field of two BodyArrays or SphereArrays (work arrays too, unless `state_only`), byte for
// byte; a failure names the fields that differ.
template <class Arrays>
::testing::AssertionResult identical_fields(const Arrays& x, const Arrays& y,
                                            bool state_only = false) {
  struct Bytes {
    std::string name;
    std::pair<const void*, std::size_t> bytes;
  };
  auto collect = [state_only](const Arrays& arrays) {
    std::vector<Bytes> out;
    arrays.for_each_field([&](std::string_view name, FieldRole role, const auto& field) {
      if (!state_only || role == FieldRole::kState)
        out.push_back({std::string(name), fields::bytes(field)});
    });
    return out;
  };
  const std::vector<Bytes> a = collect(x);
  const std::vector<Bytes> b = collect(y);
  std::string differing;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const bool same = a[k].bytes.second == b[k].bytes.second &&
                      std::memcmp(a[k].bytes.first, b[k].bytes.first, a[k].bytes.second) == 0;
    if (!same) differing += (differing.empty() ? "" : ", ") + a[k].name;
  }
  if (differing.empty()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "fields differ: " << differing;
}

// Every array of the bodies, byte for byte.
inline ::testing::AssertionResult identical_bodies(const BodyArrays& x, const BodyArrays& y) {
  return identical_fields(x, y);
}

}  // namespace powderdem::test
