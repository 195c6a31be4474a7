#pragma once
// The cross product, forced inline. Eigen's `cross` is an ordinary inline function, which GCC
// stops inlining once the contact pass's body has grown large: it then made a call per contact
// (8 % of a settled step). Same formula and order of operations as Eigen's, so the bits agree.

#include "powderdem/units.hpp"

namespace powderdem {

template <class A, class B>
[[gnu::always_inline]] inline Vector3 cross(const A& a, const B& b) {
  return {a.coeff(1) * b.coeff(2) - a.coeff(2) * b.coeff(1),
          a.coeff(2) * b.coeff(0) - a.coeff(0) * b.coeff(2),
          a.coeff(0) * b.coeff(1) - a.coeff(1) * b.coeff(0)};
}

}  // namespace powderdem
