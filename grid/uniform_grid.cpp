// The grid's hot loops (the build's counting sort and the check of how far the particles moved) compiled
// once per SIMD target (Highway), as the pair loops are; integer work and comparisons, so the same cells on
// every target.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "grid/uniform_grid.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "grid/uniform_grid.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>

#include <fmt/core.h>
#include <omp.h>

#include "core/columns.h"
#include "core/error.h"

HWY_BEFORE_NAMESPACE();
namespace forcelab {

// In blocks, stopping at the first block that finds a particle moved too far: a scene in motion pays for a
// few blocks, not a pass.
template <>
bool UniformGrid::moved_too_far_for<HWY_TARGET>(const ParticleSet& p, std::size_t begin,
                                                std::size_t end) const {
  constexpr std::size_t kBlock = 4096;
  const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
  const std::uint32_t* binned = particle_cell_.data();
  const float *bx = built_x_.data(), *by = built_y_.data(), *bz = built_z_.data();
  const float limit2 = 0.25f * skin_ * skin_;  // (skin/2)^2
  for (std::size_t b = begin; b < end; b += kBlock) {
    const std::size_t e = std::min(end, b + kBlock);
    int moved = 0;
    if (skin_ == 0.0f) {
#pragma omp simd reduction(| : moved)
      for (std::size_t i = b; i < e; ++i) moved |= cell_of(x[i], y[i], z[i]) != binned[i];
      // Past a periodic face a particle belongs in the cells at the other, where build() wraps it to.
      const float* column[3] = {x, y, z};
      for (int a = 0; a < 3; ++a)
        if (periodic_.axes[a]) {
          const float *c = column[a], lo = periodic_.min[a], hi = periodic_.max[a];
#pragma omp simd reduction(| : moved)
          for (std::size_t i = b; i < e; ++i) moved |= !(c[i] >= lo && c[i] < hi);
        }
    } else {
#pragma omp simd reduction(| : moved)
      for (std::size_t i = b; i < e; ++i) {
        const float dx = x[i] - bx[i], dy = y[i] - by[i], dz = z[i] - bz[i];
        // !(d2 <= limit2) also catches NaN, which must not keep stale cells
        moved |= !(dx * dx + dy * dy + dz * dz <= limit2);
      }
    }
    if (moved) return true;
  }
  return false;
}

// A parallel counting sort that is stable in memory order, so its result does not depend on the thread
// count: thread t histograms its chunk of particles, the offsets of (cell c, thread t) are the prefix sum
// over c-major, t-minor order, and each thread scatters its chunk from its own offsets.
//
// The passes over the cells split them where the particle chunks start: the particles are still nearly
// in the previous build's cell order, so a thread's cells hold mostly its own particles, and each thread
// clears, sums and sorts the entries that its own histogram and scatter wrote, in its own cache. The split
// changes which thread does what, never the result.
template <>
void UniformGrid::build_for<HWY_TARGET>(ParticleSet& p) {
  if (periodic_.any()) {
    const auto x = p.position();
    for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
      for (int a = 0; a < 3; ++a)
        if (periodic_.axes[a])
          for (std::size_t i = b; i < b + m; ++i) x[a][i] = periodic_.wrap(x[a][i], a);
    });
  }
  // Cover only the particles' bounding box (within the domain): cells where no particle is cost memory and
  // time in every pass over the cells. Min and max are exact, so the fit is the same for any thread count.
  if (cover_) {
    fit_cover();
  } else {
    Vec3f lo = box_max_, hi = box_min_;
    const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();
    const auto n = static_cast<std::int64_t>(p.size());
    float lx = lo[0], ly = lo[1], lz = lo[2], hx = hi[0], hy = hi[1], hz = hi[2];
#pragma omp parallel for simd schedule(static) reduction(min : lx, ly, lz) reduction(max : hx, hy, hz)
    for (std::int64_t i = 0; i < n; ++i) {
      // written so that NaN changes nothing (coord() bins it into cell 0)
      lx = x[i] < lx ? x[i] : lx, ly = y[i] < ly ? y[i] : ly, lz = z[i] < lz ? z[i] : lz;
      hx = x[i] > hx ? x[i] : hx, hy = y[i] > hy ? y[i] : hy, hz = z[i] > hz ? z[i] : hz;
    }
    fit_box({lx, ly, lz}, {hx, hy, hz});
  }

  const std::size_t n = p.size(), ncell = cell_count();
  const int threads = omp_get_max_threads();
  cell_.resize(n);
  order_.resize(n);
  particle_cell_.resize(n);
  counts_.resize(std::size_t(threads) * ncell);
  chunk_total_.resize(std::size_t(threads));
  const std::uint32_t* ids = p.id.data();
  const float* kinds = p.kinds() == ParticleSet::npos ? nullptr : p.column(p.kinds()).data();
  // The order within a cell: by kind (fluid first), then by id.
  const auto key = [&](std::uint32_t i) {
    return (kinds ? std::uint64_t(kinds[i]) << 32 : std::uint64_t(0)) | std::uint64_t(ids[i]);
  };
  const float *x = p.x.data(), *y = p.y.data(), *z = p.z.data();

#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const auto range = chunk(n, t, nt);
    const std::size_t pb = range.first, pe = range.second;
    // Thread t's cells: from the cell of its first particle to that of the next thread's first, each
    // bound raised to the one before it, so that the cells are cut into nt contiguous runs whatever the
    // particles' order.
    auto cells_from = [&](int u) {
      std::uint32_t bound = 0;
      for (int v = 1; v <= u; ++v) {
        const std::size_t i = chunk(n, v, nt).first;
        bound = std::max(bound, i < n ? cell_of(x[i], y[i], z[i]) : std::uint32_t(ncell));
      }
      return std::size_t(bound);
    };
    const std::size_t cb = cells_from(t), ce = cells_from(t + 1);
    for (int u = 0; u < nt; ++u) std::fill_n(counts_.data() + std::size_t(u) * ncell + cb, ce - cb, 0u);
    std::uint32_t* cells = cell_.data();
#pragma omp simd
    for (std::size_t i = pb; i < pe; ++i) cells[i] = cell_of(x[i], y[i], z[i]);
#pragma omp barrier
    std::uint32_t* mine = counts_.data() + std::size_t(t) * ncell;
    for (std::size_t i = pb; i < pe; ++i) ++mine[cells[i]];
#pragma omp barrier
    std::uint32_t total = 0;
    for (int u = 0; u < nt; ++u) {
      const std::uint32_t* theirs = counts_.data() + std::size_t(u) * ncell;
#pragma omp simd reduction(+ : total)
      for (std::size_t c = cb; c < ce; ++c) total += theirs[c];
    }
    chunk_total_[std::size_t(t)] = total;
#pragma omp barrier
    std::uint32_t offset = 0;
    for (int u = 0; u < t; ++u) offset += chunk_total_[std::size_t(u)];
    for (std::size_t c = cb; c < ce; ++c) {
      cell_start_[c] = offset;
      for (int u = 0; u < nt; ++u) {
        std::uint32_t& k = counts_[std::size_t(u) * ncell + c];
        const std::uint32_t count = k;
        k = offset;  // from here on: thread u's scatter cursor in cell c
        offset += count;
      }
    }
    if (t == nt - 1) cell_start_[ncell] = static_cast<std::uint32_t>(n);
#pragma omp barrier
    for (std::size_t i = pb; i < pe; ++i) order_[mine[cells[i]]++] = static_cast<std::uint32_t>(i);
#pragma omp barrier
    // Ties by kind and id: the cells hold a handful of particles each, nearly always in that order already,
    // since the previous build left memory in (cell, kind, id) order. So one pass notes each particle's
    // cell and meets the first particle out of order in a cell, whose cell it then insertion-sorts whole.
    // This makes the order, and so every floating-point sum, independent of the order the particles came
    // in.
    const std::uint32_t kb = cell_start_[cb], ke = cell_start_[ce];
#pragma omp simd
    for (std::uint32_t k = kb; k < ke; ++k) particle_cell_[k] = cells[order_[k]];
    for (std::uint32_t k = kb + 1; k < ke; ++k) {
      const std::uint32_t c = particle_cell_[k];
      if (c != particle_cell_[k - 1] || key(order_[k]) > key(order_[k - 1])) continue;
      const std::uint32_t first = cell_start_[c], last = cell_start_[c + 1];
      for (std::uint32_t j = first + 1; j < last; ++j) {
        const std::uint32_t moving = order_[j];
        std::uint32_t m = j;
        while (m > first && key(order_[m - 1]) > key(moving)) {
          order_[m] = order_[m - 1];
          --m;
        }
        order_[m] = moving;
      }
      k = last - 1;
    }
  }
  p.reorder_state(order_);  // evaluations recompute the rest after the sort
  if (skin_ > 0.0f) {       // in parallel: three columns, at a build that moved every column already
    built_x_.resize(n), built_y_.resize(n), built_z_.resize(n);
    for_each_chunk(n, [&](std::size_t b, std::size_t m) {
      std::copy_n(p.x.data() + b, m, built_x_.data() + b);
      std::copy_n(p.y.data() + b, m, built_y_.data() + b);
      std::copy_n(p.z.data() + b, m, built_z_.data() + b);
    });
  }
}

namespace HWY_NAMESPACE {
bool GridMovedTooFar(const UniformGrid& g, const ParticleSet& p, std::size_t begin, std::size_t end) {
  return g.moved_too_far_for<HWY_TARGET>(p, begin, end);
}
void GridBuild(UniformGrid& g, ParticleSet& p) {
  g.build_for<HWY_TARGET>(p);
}
}  // namespace HWY_NAMESPACE

}  // namespace forcelab
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace forcelab {

HWY_EXPORT(GridMovedTooFar);
HWY_EXPORT(GridBuild);

namespace {
// 2^28 cells is 1 GiB of offsets: far beyond any sensible domain-to-radius ratio.
constexpr double kMaxCells = 268435456.0;

}  // namespace

Periodic::Periodic(const Vec3f& box_min, const Vec3f& box_max, const std::array<bool, 3>& periodic)
    : axes(periodic), min(box_min), max(box_max) {
  for (int a = 0; a < 3; ++a) {
    length[a] = box_max[a] - box_min[a];
    if (axes[a]) half[a] = 0.5f * length[a], inverse[a] = 1.0f / length[a];
  }
}

float Periodic::wrap(float x, int a) const {
  const float lo = min[a], hi = max[a], l = length[a];
  if ((x >= lo && x < hi) || std::isnan(x)) return x;
  float w = x < lo ? x + l : x - l;  // a particle that crossed a face since the last build
  if (!(w >= lo && w < hi)) {        // farther: by whole lengths (fmod is exact)
    w = lo + std::fmod(x - lo, l);
    if (w < lo) w += l;
  }
  return w < lo ? lo : w >= hi ? lo : w;  // a value rounded onto a face goes in at the lower one
}

void UniformGrid::fit_box(Vec3f lo, Vec3f hi) {
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(lo[a], box_min_[a]);
    hi[a] = std::min(hi[a], box_max_[a]);
    if (!(hi[a] >= lo[a])) lo[a] = box_min_[a], hi[a] = box_max_[a];  // no particle inside on this axis
    if (periodic_.axes[a]) lo[a] = box_min_[a], hi[a] = box_max_[a];  // the cells wrap round the domain
  }
  fit(lo, hi);
}

void UniformGrid::fit_cover() {
  if (cover_) fit_box(cover_->first, cover_->second);
}

UniformGrid::UniformGrid(const Vec3f& box_min, const Vec3f& box_max, float radius, float skin, int split_x,
                         const std::array<bool, 3>& periodic)
    : box_min_(box_min),
      box_max_(box_max),
      periodic_(box_min, box_max, periodic),
      cell_size_(radius + skin),
      reach_(cell_size_ * (1.0f + 1e-4f)),
      skin_(skin),
      split_x_(split_x) {
  if (!(radius > 0.0f) || !std::isfinite(cell_size_) || !(skin >= 0.0f) || split_x < 1)
    throw InputError(fmt::format(
        "grid: radius must be positive, the skin non-negative and split_x at least 1, got {}, {} and {}",
        radius, skin, split_x));
  for (int a = 0; a < 3; ++a)
    if (!(double(box_max[a]) - double(box_min[a]) > 0.0) || !std::isfinite(box_max[a] - box_min[a]))
      throw InputError(fmt::format("domain: max must exceed min on every axis (axis {}: {} .. {})", "xyz"[a],
                                   box_min[a], box_max[a]));
  // The grid never covers more than the domain, so this bounds every later fit.
  double cells = 1.0;
  for (int a = 0; a < 3; ++a) {
    cells *= std::max(
        1.0, std::floor((double(box_max[a]) - double(box_min[a])) / cell_size_ * (a == 0 ? split_x : 1)));
    if (cells > kMaxCells)
      throw InputError(fmt::format("domain: {:g} m wide on axis {} needs too many grid cells of {:g} m",
                                   double(box_max[a]) - double(box_min[a]), "xyz"[a], cell_size_));
  }
  fit(box_min, box_max);
  for (int a = 0; a < 3; ++a) {
    const int least = a == 0 ? 2 * split_x + 1 : a == 1 ? 3 : 4;
    if (periodic_.axes[a] && n_[a] < least)
      throw InputError(fmt::format(
          "domain.periodic: the domain is {:g} m along {}, too short to be periodic "
          "for an interaction radius plus skin of {:g} m (it needs at least {:g} m)",
          double(box_max[a]) - double(box_min[a]), "xyz"[a], cell_size_,
          std::ceil(least * double(cell_size_) / (a == 0 ? split_x : 1) * (1.0 + 2e-4) * 1e6) / 1e6));
  }
}

void UniformGrid::fit(const Vec3f& lo, const Vec3f& hi) {
  std::size_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    const double extent = std::max(double(hi[a]) - double(lo[a]), double(cell_size_));
    // floor: the cell edge extent/n is never below the requested size (except on an axis narrower than one
    // cell, where the single cell holds everything). The 1e-4 margin covers coord()'s float rounding, whose
    // absolute error in cells grows with the coordinate: ~6e-8 n, below the margin for n < 1600 cells.
    const double edge = a == 0 ? double(cell_size_) / split_x_ : double(cell_size_);
    double n = std::max(1.0, std::floor(extent / (edge * (1.0 + 1e-4))));
    // Along a periodic z, an even number of layers (LayerSchedule's parities alternate round the wrap).
    if (a == 2 && periodic_.axes[2] && n > 1.0) n -= std::fmod(n, 2.0);
    min_[a] = lo[a];
    n_[a] = static_cast<int>(n);
    inv_[a] = static_cast<float>(n / extent);
    cells *= std::size_t(n);
  }
  cell_start_.resize(cells + 1);
}

bool UniformGrid::moved_too_far(const ParticleSet& p, std::size_t begin, std::size_t end) const {
  if (builds_ == 0 || particle_cell_.size() != p.size()) return true;
  return HWY_DYNAMIC_DISPATCH(GridMovedTooFar)(*this, p, begin, end);
}

bool UniformGrid::update(ParticleSet& p) {
  std::atomic<bool> moved{false};
  for_each_chunk(p.size(), [&](std::size_t b, std::size_t m) {
    if (moved_too_far(p, b, b + m)) moved.store(true, std::memory_order_relaxed);
  });
  return update(p, moved.load());
}

bool UniformGrid::update(ParticleSet& p, bool moved) {
  const bool stale = moved || builds_ == 0 || particle_cell_.size() != p.size();
  if (stale)
    build(p);
  else
    just_built_ = false;
  return stale;
}

void UniformGrid::build(ParticleSet& p) {
  HWY_DYNAMIC_DISPATCH(GridBuild)(*this, p);
  ++builds_;
  just_built_ = true;
  next_generation();
}

void UniformGrid::next_generation() {
  static std::atomic<std::uint64_t> generations{0};
  generation_ = ++generations;
}

void UniformGrid::save(StateWriter& w) const {
  w.value(min_), w.value(inv_), w.value(n_);
  w.value(std::int64_t(builds_)), w.value(std::uint8_t(just_built_));
  w.vector(cell_start_), w.vector(particle_cell_);
  w.vector(built_x_), w.vector(built_y_), w.vector(built_z_);
}

std::vector<float> UniformGrid::build_rows(std::uint32_t begin, std::uint32_t end) const {
  const bool positions = !built_x_.empty();
  std::vector<float> rows;
  rows.reserve(std::size_t(end - begin) * (positions ? 4 : 1));
  for (std::uint32_t i = begin; i < end; ++i) {
    rows.push_back(std::bit_cast<float>(particle_cell_[i]));
    if (positions) rows.insert(rows.end(), {built_x_[i], built_y_[i], built_z_[i]});
  }
  return rows;
}

void UniformGrid::set_build_rows(const std::vector<float>& rows) {
  const bool positions = !built_x_.empty();
  const std::size_t width = positions ? 4 : 1, n = rows.size() / width;
  particle_cell_.resize(n);
  if (positions) built_x_.resize(n), built_y_.resize(n), built_z_.resize(n);
  std::fill(cell_start_.begin(), cell_start_.end(), 0u);
  for (std::size_t i = 0; i < n; ++i) {
    particle_cell_[i] = std::bit_cast<std::uint32_t>(rows[i * width]);
    ++cell_start_[particle_cell_[i] + 1];
    if (positions)
      built_x_[i] = rows[i * width + 1], built_y_[i] = rows[i * width + 2], built_z_[i] = rows[i * width + 3];
  }
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
}

void UniformGrid::keep_window(std::uint32_t begin, std::uint32_t end) {
  for (auto& c : cell_start_) c = std::clamp(c, begin, end) - begin;
  auto window = [&](auto& v) {
    if (v.size() < end) return;
    v.erase(v.begin() + end, v.end());
    v.erase(v.begin(), v.begin() + begin);
  };
  window(particle_cell_), window(built_x_), window(built_y_), window(built_z_);
  next_generation();
}

void UniformGrid::load(StateReader& r) {
  min_ = r.value<Vec3f>(), inv_ = r.value<Vec3f>(), n_ = r.value<std::array<int, 3>>();
  builds_ = long(r.value<std::int64_t>()), just_built_ = r.value<std::uint8_t>() != 0;
  cell_start_ = r.vector<std::uint32_t>(), particle_cell_ = r.vector<std::uint32_t>();
  built_x_ = r.vector<float>(), built_y_ = r.vector<float>(), built_z_ = r.vector<float>();
  std::size_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    if (n_[a] < 1 || !std::isfinite(min_[a]) || !(inv_[a] > 0.0f)) r.fail();
    cells *= std::size_t(n_[a]);
  }
  if (double(cells) > kMaxCells || cell_start_.size() != cells + 1) r.fail();
  for (std::uint32_t c : particle_cell_)
    if (c >= cells) r.fail();
  for (std::size_t c = 0; c + 1 < cell_start_.size(); ++c)
    if (cell_start_[c] > cell_start_[c + 1]) r.fail();
  if (cell_start_.back() != particle_cell_.size()) r.fail();
  for (const auto* b : {&built_x_, &built_y_, &built_z_})
    if (skin_ > 0.0f && builds_ > 0 && b->size() != particle_cell_.size()) r.fail();
  next_generation();
}

}  // namespace forcelab
#endif  // HWY_ONCE
