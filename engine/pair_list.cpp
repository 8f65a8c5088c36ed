#include "engine/pair_list.h"

#include <algorithm>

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

bool PairList::holds(const ParticleSet& p, const UniformGrid& grid) const {
  if (grid.generation() != listed_generation_) return false;
  if (listed_at_build_) return true;
  if (listed_x_.size() != p.size()) return false;
  const float half = 0.5f * margin_, limit2 = half * half;
  const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
  const float *x0 = listed_x_.data(), *y0 = listed_y_.data(), *z0 = listed_z_.data();
  const auto n = std::int64_t(p.size());
  float moved2 = 0.0f;
#pragma omp parallel for simd schedule(static) reduction(max : moved2)
  for (std::int64_t i = 0; i < n; ++i) {
    const float dx = x[i] - x0[i], dy = y[i] - y0[i], dz = z[i] - z0[i];
    moved2 = std::max(moved2, dx * dx + dy * dy + dz * dz);
  }
  return moved2 < limit2;
}

}  // namespace forcelab
