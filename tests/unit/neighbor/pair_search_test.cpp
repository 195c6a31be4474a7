#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "neighbor/brute_force.hpp"
#include "neighbor/cell_list.hpp"

namespace powderdem::neighbor {
namespace {

// A pair as (lower sphere index, higher index, image of the higher one in box lengths along x, y).
using PairTuple = std::tuple<int, int, int, int>;

struct Spheres {
  std::string name;
  Domain domain;
  Eigen::Matrix3Xd position;
  Eigen::VectorXd radius;
  std::vector<std::int32_t> owner;
  double margin = 0.0;
};

Domain box_domain(const Vector3& upper, bool periodic_x, bool periodic_y) {
  Domain d;
  d.lower_m = Vector3(-20e-6, 10e-6, 0.0);
  d.upper_m = d.lower_m + upper;
  d.periodic_x = periodic_x;
  d.periodic_y = periodic_y;
  return d;
}

// Random polydisperse spheres (r in [5, 20] um) anywhere in the box, every fifth with an
// overlapping partner of the same owner (as the spheres of a clump are), plus spheres on, just
// inside and just across every periodic face and on the corners, all wrapped back into the box as
// the engine does before a search.
Spheres random_spheres(std::string name, const Domain& domain, int count, unsigned seed,
                       double margin) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Vector3 lower = domain.lower_m;
  const Vector3 length = domain.upper_m - domain.lower_m;
  std::vector<Vector3> points;
  for (int i = 0; i < count; ++i)
    points.push_back(lower +
                     length.cwiseProduct(Vector3(unit(random), unit(random), unit(random))));
  // 8 um apart: closer than any two radii (>= 10 um), so only the owner rule keeps them apart.
  for (std::size_t i = 0; i + 1 < points.size(); i += 5)
    points[i + 1] = points[i] + Vector3(8e-6, 0.0, 0.0);
  const double eps = 1e-12;
  for (int axis = 0; axis < 2; ++axis) {
    if (axis == 0 ? !domain.periodic_x : !domain.periodic_y) continue;
    for (double offset :
         {0.0, eps, -eps, length[axis], length[axis] - eps, length[axis] + eps, 3e-6, -3e-6}) {
      Vector3 p = lower + length.cwiseProduct(Vector3(unit(random), unit(random), unit(random)));
      p[axis] = lower[axis] + offset;
      points.push_back(p);
    }
  }
  if (domain.periodic_x && domain.periodic_y) {
    for (double dx : {0.0, -eps, 2e-6}) {
      for (double dy : {0.0, eps, -2e-6})
        points.push_back(lower + Vector3(dx, dy, 0.5 * length.z()));
    }
  }
  const PeriodicBox box(domain);
  Spheres s{std::move(name),
            domain,
            Eigen::Matrix3Xd(3, points.size()),
            Eigen::VectorXd(points.size()),
            {},
            margin};
  for (std::size_t i = 0; i < points.size(); ++i) {
    Vector3 p = points[i];
    box.wrap(p);
    s.position.col(static_cast<Eigen::Index>(i)) = p;
    s.radius[static_cast<Eigen::Index>(i)] = 5e-6 + 15e-6 * unit(random);
    const bool partner = static_cast<int>(i) < count && i % 5 == 1;
    s.owner.push_back(static_cast<std::int32_t>(partner ? i - 1 : i));
  }
  return s;
}

std::vector<Spheres> scenarios() {
  std::vector<Spheres> all;
  // 40 um is the largest reach (2 x 20 um) without margin: cells are at least that wide.
  all.push_back(random_spheres(
      "closed box", box_domain(Vector3(300e-6, 250e-6, 200e-6), false, false), 500, 1, 0.0));
  all.push_back(random_spheres(
      "periodic y", box_domain(Vector3(300e-6, 250e-6, 200e-6), false, true), 500, 2, 3e-6));
  all.push_back(random_spheres(
      "periodic x and y", box_domain(Vector3(300e-6, 250e-6, 200e-6), true, true), 500, 3, 3e-6));
  // Fewer than three cells along a periodic axis: two along x, one along y. The 70 um y period is
  // shorter than twice the reach, which scenes reject (resolve.cpp); here it checks only that both
  // searches agree on the nearest image.
  all.push_back(random_spheres("two cells in x, one in y",
                               box_domain(Vector3(100e-6, 70e-6, 200e-6), true, true), 120, 4,
                               2e-6));
  all.push_back(random_spheres("two cells along periodic y",
                               box_domain(Vector3(300e-6, 95e-6, 150e-6), false, true), 200, 5,
                               0.0));
  return all;
}

// The oracle: the nearest image of b, found by trying every shift by one box length along each
// periodic axis rather than by the box's own image arithmetic.
std::vector<PairTuple> expected_pairs(const Spheres& s) {
  const Vector3 length = s.domain.upper_m - s.domain.lower_m;
  const int nx = s.domain.periodic_x ? 1 : 0;
  const int ny = s.domain.periodic_y ? 1 : 0;
  std::vector<PairTuple> pairs;
  for (int i = 0; i < s.radius.size(); ++i) {
    for (int j = i + 1; j < s.radius.size(); ++j) {
      if (s.owner[static_cast<std::size_t>(i)] == s.owner[static_cast<std::size_t>(j)]) continue;
      double nearest = std::numeric_limits<double>::infinity();
      std::array<int, 2> image{};
      for (int ix = -nx; ix <= nx; ++ix) {
        for (int iy = -ny; iy <= ny; ++iy) {
          const Vector3 d = s.position.col(j) + Vector3(ix * length.x(), iy * length.y(), 0.0) -
                            s.position.col(i);
          if (d.norm() < nearest) {
            nearest = d.norm();
            image = {ix, iy};
          }
        }
      }
      if (nearest < s.radius[i] + s.radius[j] + s.margin)
        pairs.emplace_back(i, j, image[0], image[1]);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

std::vector<PairTuple> as_tuples(const SpherePairs& found, const Vector3& length) {
  std::vector<PairTuple> pairs;
  for (std::size_t k = 0; k < found.size(); ++k) {
    int a = found.a[k], b = found.b[k];
    Vector3 shift = found.shift_m[k];
    if (a > b) {
      std::swap(a, b);
      shift = -shift;
    }
    EXPECT_EQ(shift.z(), 0.0);
    pairs.emplace_back(a, b, static_cast<int>(std::lround(shift.x() / length.x())),
                       static_cast<int>(std::lround(shift.y() / length.y())));
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

struct CellListSearch {
  static void find(const PairQuery& query, SpherePairs& out) {
    CellList cells;
    cells.find_pairs(query, out);
  }
};
struct BruteForceSearch {
  static void find(const PairQuery& query, SpherePairs& out) { find_pairs_brute_force(query, out); }
};

template <class Search>
class PairSearch : public ::testing::Test {};
using Searches = ::testing::Types<CellListSearch, BruteForceSearch>;
TYPED_TEST_SUITE(PairSearch, Searches);

TYPED_TEST(PairSearch, FindsExactlyThePairsWithinReachThroughEveryPeriodicImage) {
  for (const Spheres& s : scenarios()) {
    SCOPED_TRACE(s.name);
    const PeriodicBox box(s.domain);
    SpherePairs found;
    TypeParam::find({s.position, s.radius, s.owner, box, s.margin}, found);
    const std::vector<PairTuple> expected = expected_pairs(s);
    EXPECT_EQ(as_tuples(found, box.length()), expected);

    // The scenario exercises what it claims: crossing pairs exist where the box is periodic.
    const auto crossing = std::count_if(expected.begin(), expected.end(), [](const PairTuple& p) {
      return std::get<2>(p) != 0 || std::get<3>(p) != 0;
    });
    EXPECT_GT(expected.size(), 20u);
    if (s.domain.periodic_x || s.domain.periodic_y) {
      EXPECT_GT(crossing, 3);
    }
  }
}

// The order of the cell list's pairs, which the contact pass sums loads in and the regression
// records were taken with: a < b, sorted by the traversal rank of a, then of b. That is the order
// of a full-shell search that keeps j > i; the search visits only half the shell, so where a
// sphere's index order and its rank order disagree (a body not re-sorted since it moved, a
// clump's spheres in different cells) it must put the pair back in its place. Random spheres are
// in no spatial order: most pairs are such. Checked on one thread and on two; the 3,000-sphere
// bed is large enough to be split (the pairs of the two halves of the run of cells are merged).
TEST(CellList, ListsPairsByTheTraversalRankOfAThenOfB) {
  std::vector<Spheres> all = scenarios();
  all.push_back(random_spheres("periodic x and y, 3,000 spheres",
                               box_domain(Vector3(600e-6, 500e-6, 300e-6), true, true), 3000, 9,
                               3e-6));
  for (const Spheres& s : all) {
    SCOPED_TRACE(s.name);
    const PeriodicBox box(s.domain);
    for (const int threads : {1, 2}) {
      SCOPED_TRACE(::testing::Message() << threads << " threads");
      CellList cells;
      SpherePairs found;
      cells.find_pairs({s.position, s.radius, s.owner, box, s.margin, threads}, found);
      std::vector<std::int32_t> rank(s.owner.size());
      for (std::size_t r = 0; r < cells.traversal_order().size(); ++r)
        rank[static_cast<std::size_t>(cells.traversal_order()[r])] = static_cast<std::int32_t>(r);
      std::vector<PairTuple> expected = expected_pairs(s);
      std::sort(expected.begin(), expected.end(), [&](const PairTuple& p, const PairTuple& q) {
        return std::pair(rank[std::get<0>(p)], rank[std::get<1>(p)]) <
               std::pair(rank[std::get<0>(q)], rank[std::get<1>(q)]);
      });
      ASSERT_EQ(found.size(), expected.size());
      std::size_t out_of_index_order = 0;
      for (std::size_t k = 0; k < found.size(); ++k) {
        ASSERT_EQ(found.a[k], std::get<0>(expected[k])) << "pair " << k;
        ASSERT_EQ(found.b[k], std::get<1>(expected[k])) << "pair " << k;
        const Vector3 length = box.length();
        EXPECT_EQ(found.shift_m[k].x(), std::get<2>(expected[k]) * length.x());
        EXPECT_EQ(found.shift_m[k].y(), std::get<3>(expected[k]) * length.y());
        if (rank[found.a[k]] > rank[found.b[k]]) ++out_of_index_order;
      }
      EXPECT_GT(out_of_index_order, found.size() / 5) << "the scenario has few such pairs";
    }
  }
}

// The cell list visits its cells along the axis with the fewest cells fastest and the one with
// the most slowest, so that a split of its run between threads cuts the box across its smallest
// section. One sphere at the centre of each cell of a 6 x 3 x 2 grid (x, y, z) of 50 um cells:
// z must run fastest, then y, then x; and of a 2 x 3 x 6 grid, x fastest, then y, then z.
TEST(CellList, TraversesTheAxisWithTheFewestCellsFastest) {
  const double cell = 50e-6;
  for (const std::array<int, 3>& counts :
       {std::array<int, 3>{6, 3, 2}, std::array<int, 3>{2, 3, 6}, std::array<int, 3>{4, 4, 4}}) {
    SCOPED_TRACE(::testing::Message() << counts[0] << " x " << counts[1] << " x " << counts[2]);
    Domain domain;
    domain.lower_m = Vector3::Zero();
    domain.upper_m = cell * Vector3(counts[0], counts[1], counts[2]);
    const PeriodicBox box(domain);
    std::vector<std::array<int, 3>> site;
    for (int x = 0; x < counts[0]; ++x)
      for (int y = 0; y < counts[1]; ++y)
        for (int z = 0; z < counts[2]; ++z) site.push_back({x, y, z});
    const auto n = static_cast<Eigen::Index>(site.size());
    Eigen::Matrix3Xd position(3, n);
    for (Eigen::Index i = 0; i < n; ++i)
      for (int axis = 0; axis < 3; ++axis)
        position(axis, i) = cell * (site[static_cast<std::size_t>(i)][axis] + 0.5);
    // Radius 12 um with no margin: the reach (24 um) fits the 50 um cells, which the grid keeps.
    const Eigen::VectorXd radius = Eigen::VectorXd::Constant(n, 12e-6);
    std::vector<std::int32_t> owner(static_cast<std::size_t>(n));
    std::iota(owner.begin(), owner.end(), 0);
    CellList cells;
    SpherePairs found;
    cells.find_pairs({position, radius, owner, box, 0.0}, found);
    // Ties keep z fastest, then y, then x.
    std::array<int, 3> fastest_first{2, 1, 0};
    std::stable_sort(fastest_first.begin(), fastest_first.end(),
                     [&](int a, int b) { return counts[a] < counts[b]; });
    std::vector<std::int32_t> expected(static_cast<std::size_t>(n));
    std::iota(expected.begin(), expected.end(), 0);
    std::stable_sort(expected.begin(), expected.end(), [&](std::int32_t i, std::int32_t j) {
      const auto& a = site[static_cast<std::size_t>(i)];
      const auto& b = site[static_cast<std::size_t>(j)];
      return std::tie(a[fastest_first[2]], a[fastest_first[1]], a[fastest_first[0]]) <
             std::tie(b[fastest_first[2]], b[fastest_first[1]], b[fastest_first[0]]);
    });
    EXPECT_EQ(cells.traversal_order(), expected);
    EXPECT_EQ(found.size(), 0u) << "the spheres are 50 um apart, beyond their reach";
  }
}

}  // namespace
}  // namespace powderdem::neighbor
