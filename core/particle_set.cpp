#include "core/particle_set.h"

#include <numeric>

namespace forcelab {

ParticleSet::ParticleSet(std::size_t n)
    : x(n + kSlack),
      y(n + kSlack),
      z(n + kSlack),
      vx(n + kSlack),
      vy(n + kSlack),
      vz(n + kSlack),
      ax(n + kSlack),
      ay(n + kSlack),
      az(n + kSlack),
      id(n) {
  std::iota(id.begin(), id.end(), 0u);
}

std::size_t ParticleSet::add_column(std::string_view name, bool derived) {
  if (auto h = find_column(name); h != npos) {
    extra_[h].derived = extra_[h].derived && derived;  // state if anyone needs it carried
    return h;
  }
  extra_.push_back({std::string(name), std::vector<float>(size() + kSlack, 0.0f), derived});
  return extra_.size() - 1;
}

std::size_t ParticleSet::find_column(std::string_view name) const {
  for (std::size_t h = 0; h < extra_.size(); ++h)
    if (extra_[h].name == name) return h;
  return npos;
}

void ParticleSet::reorder(std::span<const std::uint32_t> order) {
  permute(order, true);
}

void ParticleSet::reorder_state(std::span<const std::uint32_t> order) {
  permute(order, false);
}

void ParticleSet::permute(std::span<const std::uint32_t> order, bool derived_too) {
  const std::size_t n = size();
  scratch_.resize(n + kSlack);  // its slack stays zero: only [0, n) is ever written
  auto move_column = [&](std::vector<float>& col) {
    float* dst = scratch_.data();
    const float* src = col.data();
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) dst[k] = src[order[k]];
    col.swap(scratch_);
  };
  for (auto* col : {&x, &y, &z, &vx, &vy, &vz}) move_column(*col);
  if (derived_too)
    for (auto* col : {&ax, &ay, &az}) move_column(*col);
  for (auto& c : extra_)
    if (derived_too || !c.derived) move_column(c.data);

  scratch_id_.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < n; ++k) scratch_id_[k] = id[order[k]];
  id.swap(scratch_id_);
}

std::vector<std::uint32_t> ParticleSet::index_by_id() const {
  std::vector<std::uint32_t> where(size());
  for (std::size_t i = 0; i < size(); ++i) where[id[i]] = static_cast<std::uint32_t>(i);
  return where;
}

}  // namespace forcelab
