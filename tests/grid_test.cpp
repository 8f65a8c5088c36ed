// The grid's neighbour search against a brute-force oracle.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <numeric>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include <omp.h>

#include <catch2/catch.hpp>

#include "core/columns.h"
#include "core/thread_count.h"
#include "engine/gather_plan.h"
#include "engine/layer_schedule.h"
#include "grid/uniform_grid.h"
#include "helpers.h"

using namespace forcelab;

namespace {

using Pairs = std::set<std::pair<std::uint32_t, std::uint32_t>>;  // (id_i, id_j), i itself included

// Every pair closer than the radius, by the same float expression the grid uses.
Pairs brute_force(const ParticleSet& p, float radius) {
  Pairs out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < p.size(); ++j) {
      const float dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], dz = p.z[j] - p.z[i];
      if (dx * dx + dy * dy + dz * dz < radius * radius) out.insert({p.id[i], p.id[j]});
    }
  return out;
}

Pairs from_grid(const UniformGrid& g, const ParticleSet& p, float radius) {
  Pairs out;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    g.for_each_neighbour(p, i, radius * radius, [&](std::uint32_t j, float, float, float, float) {
      REQUIRE(j < p.size());
      out.insert({p.id[i], p.id[j]});
    });
  return out;
}

void check_against_oracle(ParticleSet p, const Vec3f& lo, const Vec3f& hi, float radius) {
  // A column that must follow the particles through the reorder: its value is the particle's id.
  const std::size_t tag = p.add_column("tag");
  for (std::size_t i = 0; i < p.size(); ++i) p.column(tag)[i] = float(p.id[i]);
  const float x0 = p.x[0];
  UniformGrid g(lo, hi, radius);
  g.build(p);
  for (std::size_t i = 0; i < p.size(); ++i) REQUIRE(p.column(tag)[i] == float(p.id[i]));
  REQUIRE(p.x[p.index_by_id()[0]] == x0);
  // Memory order is (cell, id).
  for (std::size_t i = 1; i < p.size(); ++i) {
    const auto ca = g.cell_of(p.x[i - 1], p.y[i - 1], p.z[i - 1]), cb = g.cell_of(p.x[i], p.y[i], p.z[i]);
    REQUIRE((ca < cb || (ca == cb && p.id[i - 1] < p.id[i])));
  }
  const Pairs expected = brute_force(p, radius);
  const Pairs found = from_grid(g, p, radius);
  CHECK(found.size() == expected.size());
  CHECK(found == expected);
  CHECK(expected.size() > p.size());  // the set is dense enough that real pairs were checked
}

// The tests of the pair loops' layers: a grid of about 12 layers over a cloud of 3000 particles, and a visit
// that takes ms milliseconds.
UniformGrid layered_grid(ParticleSet& p) {
  UniformGrid g({0, 0, 0}, {1, 1, 1}, 0.08f);
  g.build(p);
  REQUIRE(g.dims()[2] >= 8);
  return g;
}

void busy_for(int ms) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (std::chrono::steady_clock::now() < until) {
  }
}

}  // namespace

TEST_CASE("grid neighbours equal brute force on a random set", "[grid]") {
  check_against_oracle(test::random_cloud(2000, 0.0f, 1.0f, 0.0f, 1), {0, 0, 0}, {1, 1, 1}, 0.07f);
}

TEST_CASE("grid neighbours equal brute force on a clustered set", "[grid]") {
  // Three tight clusters, one of them inside a single cell, in a sparse background.
  ParticleSet p = test::random_cloud(1500, 0.0f, 1.0f, 0.0f, 2);
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.0f, 1.0f);
  const float centres[3][3] = {{0.2f, 0.2f, 0.2f}, {0.5f, 0.55f, 0.5f}, {0.81f, 0.81f, 0.81f}};
  const float widths[3] = {0.01f, 0.05f, 0.002f};
  for (std::size_t i = 0; i < 1200; ++i) {
    const auto c = i % 3;
    p.x[i] = centres[c][0] + widths[c] * n(rng);
    p.y[i] = centres[c][1] + widths[c] * n(rng);
    p.z[i] = centres[c][2] + widths[c] * n(rng);
  }
  check_against_oracle(std::move(p), {0, 0, 0}, {1, 1, 1}, 0.05f);
}

TEST_CASE("grid neighbours are exact for particles on cell borders and outside the domain", "[grid]") {
  const float cell = 0.1f;
  ParticleSet p = test::random_cloud(1000, -0.3f, 1.3f, 0.0f, 4);  // a third of them outside [0, 1]^3
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> k(-2, 12);
  for (std::size_t i = 0; i < 400; ++i) {  // exactly on cell faces, edges and corners (and beyond the box)
    p.x[i] = float(k(rng)) * cell;
    if (i % 2) p.y[i] = float(k(rng)) * cell;
    if (i % 3) p.z[i] = float(k(rng)) * cell;
  }
  p.x[400] = 1e6f, p.y[401] = -1e6f, p.z[402] = 1e30f;  // far away: clamped into a border cell
  check_against_oracle(std::move(p), {0, 0, 0}, {1, 1, 1}, cell);
}

TEST_CASE("grid cells are never smaller than the search needs", "[grid]") {
  // Along y and z a cell is at least the radius; along x at least radius / split, searched split cells
  // either side. A single cell on an axis narrower than that holds everything.
  for (int split : {1, 2, 3}) {
    UniformGrid g({0, 0, 0}, {1.0f, 0.35f, 0.05f}, 0.1f, 0.0f, split);
    CHECK(g.dims() == std::array<int, 3>{10 * split - 1, 3, 1});  // 10 cells of exactly 0.1 leave no margin
    CHECK(g.cell_size()[0] * float(split) >= 0.1f);
    CHECK(g.cell_size()[1] >= 0.1f);
  }
}

TEST_CASE("grid neighbours equal brute force with split cells along x", "[grid]") {
  for (int split : {2, 3}) {
    ParticleSet p = test::random_cloud(1500, -0.1f, 1.1f, 0.0f, 31);
    const Pairs expected = brute_force(p, 0.07f);
    UniformGrid g({0, 0, 0}, {1, 1, 1}, 0.07f, 0.0f, split);
    g.build(p);
    CHECK(from_grid(g, p, 0.07f) == expected);
  }
}

// Kicks the 1500 particles of a random cloud in the unit box by a normal step of sigma per axis, 40 times,
// checking the grid's neighbours (update() first) against brute force before each kick, and that the grid
// says whether it was just built (what spring_mass's contact list trusts); returns the number of builds.
// The check run over ranges of 97 particles (moved_too_far, as an integrator's drift runs it) decides as
// update()'s own does; every other step the grid takes that decision instead of checking again.
long kicked_builds(float radius, float skin, float sigma, unsigned seed) {
  ParticleSet p = test::random_cloud(1500, 0.0f, 1.0f, 0.0f, seed);
  UniformGrid g({0, 0, 0}, {1, 1, 1}, radius, skin);
  std::mt19937 rng(seed + 1);
  std::normal_distribution<float> kick(0.0f, sigma);
  for (int s = 0; s < 40; ++s) {
    const long before = g.builds();
    bool moved = false;
    for (std::size_t b = 0; b < p.size(); b += 97) moved |= g.moved_too_far(p, b, std::min(p.size(), b + 97));
    const bool built = s % 2 == 0 ? g.update(p) : g.update(p, moved);
    REQUIRE(built == moved);
    REQUIRE(built == g.just_built());
    REQUIRE(g.builds() == before + (built ? 1 : 0));
    REQUIRE(from_grid(g, p, radius) == brute_force(p, radius));
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] += kick(rng), p.y[i] += kick(rng), p.z[i] += kick(rng);
  }
  return g.builds();
}

TEST_CASE("with a Verlet skin the reused grid still finds exactly the brute-force neighbours", "[grid]") {
  // The largest of 1500 3-D kicks of 1 mm per axis is ~4 mm: the skin/2 = 10.5 mm lasts ~6 steps. Reuse
  // happened, and so did rebuilds: both branches of update() were checked against the oracle.
  const long builds = kicked_builds(0.07f, 0.3f * 0.07f, 0.001f, 8);
  CHECK(builds > 1);
  CHECK(builds < 20);
}

TEST_CASE("without a skin the grid is kept while no particle leaves its cell, and stays exact", "[grid]") {
  // Kicks of 10 um per axis: each step some 1500 x 3 x 0.8 x 10 um / 70 mm ~ 0.5 particles cross a cell
  // face, so some steps keep the cells and others rebuild them.
  const long builds = kicked_builds(0.07f, 0.0f, 1e-5f, 10);
  CHECK(builds > 1);
  CHECK(builds < 40);
}

// Memory order (cell, id), each cell's range holding exactly the particles binned into it.
void check_cell_order(const UniformGrid& g, const ParticleSet& p) {
  REQUIRE(g.first(0) == 0);
  REQUIRE(g.end(std::uint32_t(g.cell_count() - 1)) == p.size());
  const auto key = [&](std::uint32_t k) { return std::pair(p.kind(k), p.id[k]); };
  for (std::uint32_t c = 0; c < g.cell_count(); ++c)
    for (std::uint32_t k = g.first(c); k < g.end(c); ++k) {
      REQUIRE(g.cell_of(p.x[k], p.y[k], p.z[k]) == c);
      if (k > g.first(c)) REQUIRE(key(k - 1) < key(k));
    }
}

TEST_CASE("a build orders the particles by (cell, kind, id) for any thread count and any order they came in",
          "[grid]") {
  // From a random memory order (every cell out of order), then after kicks that move a few particles to
  // another cell (nearly in order, the common case), then all in one cell (every thread's share of the
  // cells but one empty), then fewer particles than threads.
  const ThreadCount restore;  // the count of before, back when this returns
  for (int threads : {1, 2, 3, 5}) {
    INFO(threads << " threads");
    omp_set_num_threads(threads);
    REQUIRE(team_size() == threads);  // not capped (OMP_THREAD_LIMIT): else nothing is compared
    ParticleSet p = test::random_cloud(4000, 0.0f, 1.0f, 0.0f, 21);
    // A third of them boundary particles, at random ids.
    float* kind = p.column(p.add_column(ParticleSet::kKindColumn)).data();
    for (std::size_t i = 0; i < p.size(); ++i)
      kind[i] = float(std::uint8_t(i % 3 == 1 ? Kind::kBoundary : Kind::kFluid));
    std::vector<std::uint32_t> order(p.size());
    std::iota(order.begin(), order.end(), 0u);
    std::shuffle(order.begin(), order.end(), std::mt19937(22));
    p.reorder(order);
    UniformGrid g({0, 0, 0}, {1, 1, 1}, 0.05f);
    g.build(p);
    check_cell_order(g, p);
    std::mt19937 rng(23);
    std::normal_distribution<float> kick(0.0f, 0.01f);
    for (int s = 0; s < 3; ++s) {
      for (std::size_t i = 0; i < p.size(); ++i)
        p.x[i] += kick(rng), p.y[i] += kick(rng), p.z[i] += kick(rng);
      g.build(p);
      check_cell_order(g, p);
    }
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] = p.y[i] = p.z[i] = 0.5f + 1e-3f * float(i % 7);
    g.build(p);
    REQUIRE(g.end(g.cell_of(0.5f, 0.5f, 0.5f)) - g.first(g.cell_of(0.5f, 0.5f, 0.5f)) == p.size());
    check_cell_order(g, p);
    ParticleSet few = test::random_cloud(2, 0.0f, 1.0f, 0.0f, 24);
    g.build(few);
    check_cell_order(g, few);
  }
}

TEST_CASE("a gather plan gives each boundary particle its fluid in reach, or none where it has none",
          "[grid]") {
  // Boundary in a slab 0.3 < x < 0.7, whose middle meets no fluid, and every tenth particle elsewhere, so
  // that cells mix the kinds and fluid lies on every side: each boundary particle is a home of one planned
  // cell, whose runs hold every fluid particle within the radius of it (the oracle), or alone with none
  // there; no fluid particle is a home.
  const float radius = 0.1f;
  ParticleSet p = test::random_cloud(3000, 0.0f, 1.0f, 0.0f, 31);
  float* kind = p.column(p.add_column(ParticleSet::kKindColumn)).data();
  for (std::size_t i = 0; i < p.size(); ++i)
    kind[i] =
        float(std::uint8_t((p.x[i] > 0.3f && p.x[i] < 0.7f) || i % 10 == 0 ? Kind::kBoundary : Kind::kFluid));
  // With cells a third of the radius along x, a planned cell joins up to 3 of a row.
  const int split = GENERATE(1, 3);
  UniformGrid g({0, 0, 0}, {1, 1, 1}, radius, 0.0f, split);
  g.build(p);
  kind = p.column(p.kinds()).data();
  GatherPlan plan;
  plan.plan(g, kind);
  auto fluid = [&](std::uint32_t i) { return kind[i] == float(std::uint8_t(Kind::kFluid)); };
  auto in_reach = [&](std::uint32_t i, std::uint32_t j) {
    const float dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], dz = p.z[j] - p.z[i];
    return dx * dx + dy * dy + dz * dz < radius * radius;
  };
  std::vector<int> seen(p.size(), 0);
  std::size_t reached = 0, alone = 0;
  for (std::size_t q = 0; q < plan.cells().size(); ++q) {
    const GatherPlan::Cell& cell = plan.cells()[q];
    std::vector<char> candidate(p.size(), 0);
    for (std::uint32_t r = cell.runs; r < plan.runs_end(q); ++r)
      for (std::uint32_t j = plan.begin()[r]; j < plan.end()[r]; ++j) {
        REQUIRE(fluid(j));
        candidate[j] = 1;
      }
    for (std::uint32_t h = cell.homes; h < plan.homes_end(q); ++h)
      for (std::uint32_t i = plan.homes()[h][0]; i < plan.homes()[h][1]; ++i) {
        REQUIRE_FALSE(fluid(i));
        ++seen[i], ++reached;
        for (std::uint32_t j = 0; j < p.size(); ++j)
          if (fluid(j) && in_reach(i, j)) REQUIRE(candidate[j]);
      }
  }
  for (const auto& [first, stop] : plan.alone())
    for (std::uint32_t i = first; i < stop; ++i) {
      REQUIRE_FALSE(fluid(i));
      ++seen[i], ++alone;
      for (std::uint32_t j = 0; j < p.size(); ++j) REQUIRE_FALSE((fluid(j) && in_reach(i, j)));
    }
  for (std::uint32_t i = 0; i < p.size(); ++i) REQUIRE(seen[i] == (fluid(i) ? 0 : 1));
  CHECK(reached > 0);
  CHECK(alone > 0);
  std::set<std::uint32_t> cells;  // the grid's cells of the planned homes
  for (const auto& [first, stop] : plan.homes())
    for (std::uint32_t i = first; i < stop; ++i) cells.insert(g.cell_of(p.x[i], p.y[i], p.z[i]));
  if (split == 1)
    CHECK(cells.size() == plan.cells().size());
  else
    CHECK(cells.size() > plan.cells().size());
  // A plan is made once per build: the next build's plan follows the particles to their new order.
  for (std::size_t i = 0; i < p.size(); ++i) p.x[i] = 1.0f - p.x[i], p.y[i] = 1.0f - p.y[i];
  g.build(p);
  kind = p.column(p.kinds()).data();
  plan.plan(g, kind);
  for (const auto& [first, stop] : plan.homes())
    for (std::uint32_t i = first; i < stop; ++i) REQUIRE_FALSE(fluid(i));
}

TEST_CASE("a reorder moves every column it carries, within runs of successive indices and outside them",
          "[grid]") {
  // Successive indices for the most part (copied 16 at a time), a particle moved far back as a build
  // moves one to another cell (every index between shifts by one), a few swapped, and a tail shorter than
  // a run of 16; then a random order.
  const std::size_t n = 1003;
  std::vector<std::uint32_t> near(n);
  std::iota(near.begin(), near.end(), 0u);
  std::rotate(near.begin() + 100, near.begin() + 700, near.begin() + 701);
  std::swap(near[5], near[6]);
  std::swap(near[998], near[1001]);
  std::vector<std::uint32_t> random = near;
  std::shuffle(random.begin(), random.end(), std::mt19937(31));
  const ThreadCount restore;  // the count of before, back when this returns
  for (int threads : {1, 2, 3})
    for (const auto* order : {&near, &random})
      for (bool state_only : {false, true}) {
        INFO(threads << " threads, " << (order == &near ? "near" : "random") << " order, state only "
                     << state_only);
        omp_set_num_threads(threads);
        REQUIRE(team_size() == threads);
        ParticleSet p(n);
        const std::size_t kept = p.add_column("kept"), derived = p.add_column("derived", true);
        for (std::size_t i = 0; i < n; ++i) {
          const float f = float(i);
          p.x[i] = f, p.y[i] = f + 0.1f, p.z[i] = f + 0.2f, p.vx[i] = f + 0.3f, p.vy[i] = f + 0.4f;
          p.vz[i] = f + 0.5f, p.ax[i] = f + 0.6f, p.column(kept)[i] = f + 0.7f,
          p.column(derived)[i] = f + 0.8f;
        }
        state_only ? p.reorder_state(*order) : p.reorder(*order);
        for (std::size_t k = 0; k < n; ++k) {
          const std::uint32_t from = (*order)[k];
          const float f = float(from);
          REQUIRE(p.id[k] == from);
          REQUIRE((p.x[k] == f && p.y[k] == f + 0.1f && p.z[k] == f + 0.2f));
          REQUIRE((p.vx[k] == f + 0.3f && p.vy[k] == f + 0.4f && p.vz[k] == f + 0.5f));
          REQUIRE(p.column(kept)[k] == f + 0.7f);
          const float g = state_only ? float(k) : f;  // the derived columns stay where they were
          REQUIRE((p.ax[k] == g + 0.6f && p.column(derived)[k] == g + 0.8f));
        }
        for (std::size_t k = n; k < n + ParticleSet::kSlack; ++k)
          REQUIRE((p.x[k] == 0.0f && p.vz[k] == 0.0f));
      }
}

TEST_CASE("a pass over the layers apart visits each once and finishes each after its visit and the one below",
          "[grid]") {
  // Some visits take far longer than others, in a pattern that changes from pass to pass; in the last
  // pass the visit of layer 0 waits until every other layer has been visited, which it can only see if
  // the threads done with their own runs take the rest of the held-up thread's. Checked after each pass,
  // from what the visits noted (the assertions are not for use on several threads).
  const ParticleSet p0 = test::random_cloud(3000, 0.0f, 1.0f, 0.0f, 4);
  const ThreadCount restore;  // the count of before, back when this returns
  for (int threads : {1, 2, 3, 5}) {
    ParticleSet p = p0;
    const UniformGrid g = layered_grid(p);
    const int layers = g.dims()[2];
    const std::size_t count = static_cast<std::size_t>(layers);
    omp_set_num_threads(threads);
    REQUIRE(team_size() == threads);  // not capped (OMP_THREAD_LIMIT): else nothing is compared
    for (int pass = 0; pass < 4; ++pass) {
      const bool held = pass == 3 && threads > 1;
      std::vector<std::atomic<int>> visits(count), lasts(count);
      std::vector<int> ranges_ok(count, 0), early(count, 0);
      std::vector<std::uint32_t> begins(count, 0), ends(count, 0);
      for (int z = 0; z < layers; ++z) {
        begins[std::size_t(z)] = g.first(g.cell_index(0, 0, z));
        ends[std::size_t(z)] = z + 1 < layers ? g.first(g.cell_index(0, 0, z + 1)) : std::uint32_t(p.size());
      }
      std::atomic<int> visited{0};
      bool waited_out = false;
      LayerSchedule().for_each_layer_apart(
          g,
          [&](int z, std::uint32_t begin, std::uint32_t end, std::uint32_t next_begin,
              std::uint32_t next_end) {
            const std::size_t k = std::size_t(z);
            ranges_ok[k] = begin == begins[k] && end == ends[k] && next_begin == end &&
                           next_end == (z + 1 < layers ? ends[k + 1] : end);
            if (held && z == 0) {
              const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
              while (visited.load() < layers - 1 && std::chrono::steady_clock::now() < give_up) {
              }
              waited_out = visited.load() < layers - 1;
            }
            busy_for(!held && (z + pass) % 4 == 0 ? 4 : 0);
            ++visits[k];
            if (z > 0) ++visited;
          },
          [&](std::uint32_t begin, std::uint32_t end) {
            // the layer finished: the one that begins here (an empty layer shares its begin with the next)
            for (int z = 0; z < layers; ++z) {
              const std::size_t k = std::size_t(z);
              if (begins[k] != begin || ends[k] != end || lasts[k].load() != 0) continue;
              ++lasts[k];
              if (visits[k].load() != 1 || (z > 0 && visits[k - 1].load() != 1)) early[k] = 1;
              break;
            }
          });
      INFO("threads " << threads << ", pass " << pass);
      CHECK_FALSE(waited_out);
      for (int z = 0; z < layers; ++z) {
        INFO("layer " << z);
        const std::size_t k = std::size_t(z);
        CHECK(ranges_ok[k] == 1);
        CHECK(visits[k].load() == 1);
        CHECK(lasts[k].load() == 1);
        CHECK(early[k] == 0);
      }
    }
  }
}

TEST_CASE("the pair loops visit every layer once per pass, even layers before odd, whatever the visits took",
          "[grid]") {
  // The passes after the first split the layers by how long their visits took; here some take far
  // longer than others, in a pattern that changes from pass to pass, and one thread may get no layer.
  const ParticleSet p0 = test::random_cloud(3000, 0.0f, 1.0f, 0.0f, 4);
  const ThreadCount restore;  // the count of before, back when this returns
  for (int threads : {1, 2, 3, 5}) {
    ParticleSet p = p0;
    const UniformGrid g = layered_grid(p);
    const int layers = g.dims()[2];
    omp_set_num_threads(threads);
    REQUIRE(team_size() == threads);  // not capped (OMP_THREAD_LIMIT): else nothing is compared
    for (int pass = 0; pass < 6; ++pass) {
      std::vector<int> visits(std::size_t(layers), 0), order(std::size_t(layers), -1);
      std::atomic<int> next{0};
      LayerSchedule().for_each_layer(g, [&](int z, std::uint32_t begin, std::uint32_t end) {
        REQUIRE(begin <= end);
        ++visits[std::size_t(z)];  // a layer to one thread only, so no two writes meet here
        order[std::size_t(z)] = next++;
        busy_for((z + pass) % 4 == 0 ? 4 : 0);  // a few slow layers, moving each pass
      });
      for (int z = 0; z < layers; ++z) {
        INFO("threads " << threads << ", pass " << pass << ", layer " << z);
        CHECK(visits[std::size_t(z)] == 1);
        // the barrier between the parities: every even layer before every odd one
        if (z % 2 == 1)
          for (int e = 0; e < layers; e += 2) CHECK(order[std::size_t(e)] < order[std::size_t(z)]);
      }
    }
  }
}

TEST_CASE("a thread held up in a pair loop has the rest of its layers taken by the others", "[grid]") {
  // The visit of layer 0 waits until every other even layer has been visited: it can only end that way
  // if the threads done with their own runs take the held-up thread's remaining layers.
  const ParticleSet p0 = test::random_cloud(3000, 0.0f, 1.0f, 0.0f, 4);
  const ThreadCount restore;  // the count of before, back when this returns
  for (int threads : {2, 3}) {
    ParticleSet p = p0;
    const UniformGrid g = layered_grid(p);
    const int even_layers = (g.dims()[2] + 1) / 2;
    omp_set_num_threads(threads);
    REQUIRE(team_size() == threads);  // not capped (OMP_THREAD_LIMIT): else nothing is compared
    std::atomic<int> visited{0};
    bool waited_out = false;
    LayerSchedule().for_each_layer(g, [&](int z, std::uint32_t, std::uint32_t) {
      if (z == 0) {
        const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
        while (visited.load() < even_layers - 1 && std::chrono::steady_clock::now() < give_up) {
        }
        waited_out = visited.load() < even_layers - 1;
      }
      if (z % 2 == 0 && z > 0) ++visited;
    });
    INFO("threads " << threads);
    CHECK_FALSE(waited_out);
    CHECK(visited.load() == even_layers - 1);
  }
}
