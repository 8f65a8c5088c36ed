#include "engine/pair_list.h"

#include <algorithm>
#include <limits>

#include "core/ranks.h"

namespace forcelab {

PairList::Source PairList::source(const ParticleSet& p, const UniformGrid& grid) {
  const bool kept = grid.generation() == evaluated_generation_;
  evaluated_generation_ = grid.generation();
  if (holds(p, grid)) {
    ++list_reads_;
    return Source::kList;
  }
  if (kept || list_reads_ != 0) {
    list_reads_ = 0;
    return Source::kRangesListed;
  }
  return Source::kRanges;
}

void PairList::listed(const ParticleSet& p, const UniformGrid& grid) {
  listed_generation_ = grid.generation();
  listed_at_build_ = grid.just_built() && grid.skin() > 0.0f && grid.skin() <= margin_;
  if (listed_at_build_) {
    listed_x_.clear(), listed_y_.clear(), listed_z_.clear();
  } else {
    listed_x_.assign(p.x.begin(), p.x.begin() + std::ptrdiff_t(p.size()));
    listed_y_.assign(p.y.begin(), p.y.begin() + std::ptrdiff_t(p.size()));
    listed_z_.assign(p.z.begin(), p.z.begin() + std::ptrdiff_t(p.size()));
  }
}

namespace {
// A generation as it relates to the grid's: 0 none, 1 the grid's, 2 another (a stale one).
std::uint8_t relation(std::uint64_t generation, const UniformGrid& grid) {
  return generation == 0 ? 0 : generation == grid.generation() ? 1 : 2;
}
std::uint64_t generation_of(std::uint8_t relation, const UniformGrid& grid) {
  // No grid's generation is ever the largest value: a stale one never matches.
  return relation == 0 ? 0 : relation == 1 ? grid.generation() : std::numeric_limits<std::uint64_t>::max();
}
}  // namespace

void PairList::save(StateWriter& w, const UniformGrid& grid) const {
  if (grid.halo()) {  // a rank's list, in its own indices: saved as none (its passes meet the same pairs)
    w.value(std::uint64_t(0));
    for (int k = 0; k < 3; ++k) w.vector(std::vector<float>{});
    w.value(std::uint8_t(0)), w.value(std::uint8_t(0)), w.value(std::uint8_t(0)), w.value(std::int64_t(0));
    return;
  }
  w.value(std::uint64_t(layers.size()));
  for (const auto& l : layers) w.vector(l);
  w.vector(listed_x_), w.vector(listed_y_), w.vector(listed_z_);
  w.value(relation(listed_generation_, grid)), w.value(relation(evaluated_generation_, grid));
  w.value(std::uint8_t(listed_at_build_)), w.value(std::int64_t(list_reads_));
}

void PairList::load(StateReader& r, const UniformGrid& grid) {
  const std::uint64_t count = r.value<std::uint64_t>();
  layers.clear();
  for (std::uint64_t k = 0; k < count; ++k) layers.push_back(r.vector<std::uint32_t>());
  // Each layer: per particle a count, then that many indices of particles the grid holds.
  const std::uint32_t n = grid.cell_count() > 0 ? grid.end(std::uint32_t(grid.cell_count() - 1)) : 0;
  for (const auto& l : layers)
    for (std::size_t at = 0; at < l.size(); at += 1 + std::size_t(l[at])) {
      if (l[at] > l.size() - at - 1) r.fail();
      for (std::size_t m = 1; m <= l[at]; ++m)
        if (l[at + m] >= n) r.fail();
    }
  listed_x_ = r.vector<float>(), listed_y_ = r.vector<float>(), listed_z_ = r.vector<float>();
  const auto listed = r.value<std::uint8_t>(), evaluated = r.value<std::uint8_t>();
  if (listed > 2 || evaluated > 2) r.fail();
  listed_generation_ = generation_of(listed, grid), evaluated_generation_ = generation_of(evaluated, grid);
  listed_at_build_ = r.value<std::uint8_t>() != 0, list_reads_ = long(r.value<std::int64_t>());
}

bool PairList::holds(const ParticleSet& p, const UniformGrid& grid) const {
  if (grid.generation() != listed_generation_) return false;
  if (listed_at_build_) return true;
  if (listed_x_.size() != p.size()) return false;
  // On a rank of a distributed run, its own particles, and the list holds where it holds on every rank (a
  // ghost's owner checks it): the one process's decision.
  const Halo* halo = grid.halo();
  const float half = 0.5f * margin_, limit2 = half * half;
  const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
  const float *x0 = listed_x_.data(), *y0 = listed_y_.data(), *z0 = listed_z_.data();
  const auto begin = std::int64_t(halo ? halo->own_begin : 0),
             end = std::int64_t(halo ? halo->own_end : p.size());
  float moved2 = 0.0f;
#pragma omp parallel for simd schedule(static) reduction(max : moved2)
  for (std::int64_t i = begin; i < end; ++i) {
    const float dx = x[i] - x0[i], dy = y[i] - y0[i], dz = z[i] - z0[i];
    moved2 = std::max(moved2, dx * dx + dy * dy + dz * dz);
  }
  return halo ? !any_rank(!(moved2 < limit2)) : moved2 < limit2;
}

}  // namespace forcelab
