// The reorder's gathers, compiled once per SIMD target (Highway), as the pair loops are: the grid reorders
// every column at each build. Copies only, so the same bits on every target.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "core/particle_set.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "core/particle_set.h"

#include <algorithm>
#include <bit>
#include <numeric>
#include <stdexcept>

#include <omp.h>

#include "core/columns.h"
#include "core/state_io.h"

HWY_BEFORE_NAMESPACE();
namespace forcelab::HWY_NAMESPACE {
namespace {

// dst[k] = src[order[k]] for k in [begin, end). Where 16 successive entries of order are successive
// indices, as nearly all are after a grid build that moved few particles to another cell, one vector
// copy does the 16 loads.
template <class T>
void gather(T* dst, const T* src, const std::uint32_t* order, std::size_t begin, std::size_t end) {
  constexpr std::size_t kRun = 16;
  std::size_t k = begin;
  for (; k + kRun <= end; k += kRun) {
    const std::uint32_t base = order[k];
    int run = 1;
#pragma omp simd reduction(& : run)
    for (std::size_t l = 0; l < kRun; ++l) run &= order[k + l] == base + l;
    if (run) {
#pragma omp simd
      for (std::size_t l = 0; l < kRun; ++l) dst[k + l] = src[base + l];
    } else {
      for (std::size_t l = 0; l < kRun; ++l) dst[k + l] = src[order[k + l]];
    }
  }
  for (; k < end; ++k) dst[k] = src[order[k]];
}

}  // namespace

void GatherFloats(float* dst, const float* src, const std::uint32_t* order, std::size_t begin,
                  std::size_t end) {
  gather(dst, src, order, begin, end);
}
void GatherIds(std::uint32_t* dst, const std::uint32_t* src, const std::uint32_t* order, std::size_t begin,
               std::size_t end) {
  gather(dst, src, order, begin, end);
}

}  // namespace forcelab::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace forcelab {

HWY_EXPORT(GatherFloats);
HWY_EXPORT(GatherIds);

void ParticleSet::save(StateWriter& w) const {
  const std::size_t n = size();
  w.vector(id);
  for (const auto* c : {&x, &y, &z, &vx, &vy, &vz, &ax, &ay, &az}) w.vector(*c, n);
  w.value(std::uint64_t(extra_.size()));
  for (const auto& c : extra_) {
    w.string(c.name);
    w.value(std::uint8_t(c.derived));
    w.vector(c.data, n);
  }
}

void ParticleSet::load(StateReader& r) {
  id = r.vector<std::uint32_t>();
  const std::size_t n = id.size();
  for (auto* c : {&x, &y, &z, &vx, &vy, &vz, &ax, &ay, &az}) {
    *c = r.vector<float, Column::allocator_type>(kSlack);
    if (c->size() != n + kSlack) r.fail();
  }
  extra_.clear();
  integrated_.clear();
  const std::uint64_t extras = r.value<std::uint64_t>();
  for (std::uint64_t k = 0; k < extras; ++k) {
    Extra c;
    c.name = r.string();
    c.derived = r.value<std::uint8_t>() != 0;
    c.data = r.vector<float, Column::allocator_type>(kSlack);
    if (c.data.size() != n + kSlack) r.fail();
    extra_.push_back(std::move(c));
  }
}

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
  extra_.push_back({std::string(name), Column(size() + kSlack, 0.0f), derived});
  return extra_.size() - 1;
}

ParticleSet::Integrated ParticleSet::add_integrated(std::string_view name) {
  const Integrated pair{add_column(name), add_column(std::string(name) + ".rate", true)};
  for (const Integrated& known : integrated_)
    if (known.value == pair.value) return known;
  integrated_.push_back(pair);
  return pair;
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

// One parallel region: column j is gathered into the buffer that column j - 1 had (the scratch for the
// first), which is free once every thread is done with column j - 1, so the columns cost a barrier each
// and one spare column of memory. The swaps after it hand each column its new buffer.
void ParticleSet::permute(std::span<const std::uint32_t> order, bool derived_too) {
  const std::size_t n = size();
  std::vector<Column*> columns = {&x, &y, &z, &vx, &vy, &vz};
  if (derived_too) columns.insert(columns.end(), {&ax, &ay, &az});
  for (auto& c : extra_)
    if (derived_too || !c.derived) columns.push_back(&c.data);
  scratch_.resize(n + kSlack);  // its slack stays zero: only [0, n) is ever written
  scratch_id_.resize(n);
  std::vector<float*> into(columns.size());
  for (std::size_t j = 0; j < columns.size(); ++j)
    into[j] = j == 0 ? scratch_.data() : columns[j - 1]->data();
#pragma omp parallel
  {
    const auto [begin, end] = chunk(n, omp_get_thread_num(), omp_get_num_threads());
    HWY_DYNAMIC_DISPATCH(GatherIds)(scratch_id_.data(), id.data(), order.data(), begin, end);
    for (std::size_t j = 0; j < columns.size(); ++j) {
      if (j > 0) {
#pragma omp barrier
      }
      HWY_DYNAMIC_DISPATCH(GatherFloats)(into[j], columns[j]->data(), order.data(), begin, end);
    }
  }
  for (auto* c : columns) c->swap(scratch_);
  id.swap(scratch_id_);
}

template <class Self>
auto ParticleSet::columns_of(Self& self, bool derived_too) {
  std::vector<decltype(&self.x)> columns = {&self.x, &self.y, &self.z, &self.vx, &self.vy, &self.vz};
  for (auto& c : self.extra_)
    if (!c.derived) columns.push_back(&c.data);
  if (derived_too) {
    columns.insert(columns.end(), {&self.ax, &self.ay, &self.az});
    for (auto& c : self.extra_)
      if (c.derived) columns.push_back(&c.data);
  }
  return columns;
}

std::vector<Column*> ParticleSet::packed_columns(bool derived_too) {
  return columns_of(*this, derived_too);
}
std::vector<const Column*> ParticleSet::packed_columns(bool derived_too) const {
  return columns_of(*this, derived_too);
}

void ParticleSet::keep_range(std::uint32_t begin, std::uint32_t end) {
  const std::size_t m = end - begin;
  for (auto* c : packed_columns(true)) {
    std::copy(c->begin() + begin, c->begin() + end, c->begin());
    c->resize(m + kSlack);
    std::fill(c->begin() + std::ptrdiff_t(m), c->end(), 0.0f);
  }
  std::copy(id.begin() + begin, id.begin() + end, id.begin());
  id.resize(m);
}

void ParticleSet::pack_rows(std::span<const std::uint32_t> rows, bool derived_too,
                            std::vector<float>& out) const {
  const auto columns = packed_columns(derived_too);
  const std::size_t at = out.size(), width = 1 + columns.size();
  out.resize(at + rows.size() * width);
  float* o = out.data() + at;
  for (const std::uint32_t r : rows) {
    *o++ = std::bit_cast<float>(id[r]);
    for (const auto* c : columns) *o++ = (*c)[r];
  }
}

void ParticleSet::replace_rows(std::span<const std::uint32_t> drop, std::span<const float> packed,
                               bool derived_too) {
  const auto columns = packed_columns(derived_too);
  const std::size_t width = 1 + columns.size(), n = size(), holes = drop.size(),
                    added = packed.size() / width;
  for (std::size_t k = 1; k < holes; ++k)
    if (drop[k] <= drop[k - 1]) throw std::invalid_argument("replace_rows: rows not in increasing order");
  const std::size_t kept = n - holes, m = kept + added;
  std::vector<Column*> all = {&x, &y, &z, &vx, &vy, &vz, &ax, &ay, &az};
  for (auto& c : extra_) all.push_back(&c.data);
  // The rows at or past m that are kept go to the holes below m, so that [0, m) holds every kept row.
  std::size_t filled = std::min(holes, added);  // the holes the packed rows take
  for (std::size_t from = n, h = holes; filled < holes && drop[filled] < m;) {
    --from;
    if (h > filled && drop[h - 1] == from) {  // a dropped row: nothing to keep
      --h;
      continue;
    }
    const std::uint32_t to = drop[filled++];
    for (auto* c : all) (*c)[to] = (*c)[from];
    id[to] = id[from];
  }
  for (auto* c : all) {
    c->resize(m + kSlack);
    std::fill(c->begin() + std::ptrdiff_t(m), c->end(), 0.0f);  // the slack stays zero
  }
  id.resize(m);
  // The packed rows: into the first holes, then after the kept rows.
  const float* in = packed.data();
  for (std::size_t k = 0; k < added; ++k) {
    const std::size_t to = k < holes ? drop[k] : kept + k;
    id[to] = std::bit_cast<std::uint32_t>(*in++);
    for (auto* c : columns) (*c)[to] = *in++;
  }
}

std::vector<std::uint32_t> ParticleSet::index_by_id() const {
  std::vector<std::uint32_t> where(size());
  for (std::size_t i = 0; i < size(); ++i) where[id[i]] = static_cast<std::uint32_t>(i);
  return where;
}

}  // namespace forcelab
#endif  // HWY_ONCE
