#include "engine/decomposition.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <limits>
#include <string>

#include <fmt/core.h>

#include "core/error.h"
#include "core/ranks.h"

namespace forcelab {

namespace {
// The slabs: K runs of whole layers, each holding about 1/K of the particles (rank r's first layer the
// boundary nearest to r/K of them below it), each at least one layer where there are K layers (else the
// ranks past the layers own none).
std::vector<int> cut(const std::vector<std::int64_t>& per_layer, int ranks) {
  const int nz = int(per_layer.size());
  std::int64_t total = 0;
  for (auto c : per_layer) total += c;
  std::vector<int> bounds(std::size_t(ranks) + 1, nz);
  bounds[0] = 0;
  std::int64_t below = 0;
  int z = 0;
  for (int r = 1; r < ranks; ++r) {
    const std::int64_t target = total * r / ranks;
    // the layer boundary nearest the target
    while (z < nz && below + per_layer[std::size_t(z)] / 2 < target) below += per_layer[std::size_t(z++)];
    // at least one layer each, and one left for every rank above
    const int lowest = std::min(bounds[std::size_t(r) - 1] + 1, nz),
              highest = std::max(nz - (ranks - r), lowest);
    bounds[std::size_t(r)] = std::clamp(z, lowest, highest);
  }
  return bounds;
}
}  // namespace

void Decomposition::redistribute(ParticleSet& p, UniformGrid& grid) {
  const int ranks = rank_count(), me = rank();
  if (whole_) own_begin_ = 0, own_end_ = std::uint32_t(p.size());
  // The cover: every rank's own particles' bounding box (min and max are exact in any order), written as
  // the grid's own so that NaN changes nothing.
  std::array<double, 3> lo, hi;
  {
    const float big = std::numeric_limits<float>::max();
    float l[3] = {big, big, big}, h[3] = {-big, -big, -big};
    const float* x[3] = {p.x.data(), p.y.data(), p.z.data()};
    for (std::uint32_t i = own_begin_; i < own_end_; ++i)
      for (int a = 0; a < 3; ++a)
        l[a] = x[a][i] < l[a] ? x[a][i] : l[a], h[a] = x[a][i] > h[a] ? x[a][i] : h[a];
    for (int a = 0; a < 3; ++a) lo[std::size_t(a)] = l[a], hi[std::size_t(a)] = h[a];
  }
  auto exchange = [&](auto&& f) {  // timed as communication
    const auto start = std::chrono::steady_clock::now();
    f();
    exchange_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  exchange([&] { min_over_ranks(lo), max_over_ranks(hi); });
  // As the grid folds its own box: from the domain's far faces (an axis where every particle lies past
  // one face then covers that face alone, as on one process).
  for (int a = 0; a < 3; ++a)
    lo[std::size_t(a)] = std::min(lo[std::size_t(a)], double(grid.periodic().max[a])),
    hi[std::size_t(a)] = std::max(hi[std::size_t(a)], double(grid.periodic().min[a]));
  grid.set_cover(std::pair{Vec3f{float(lo[0]), float(lo[1]), float(lo[2])},
                           Vec3f{float(hi[0]), float(hi[1]), float(hi[2])}});
  grid.fit_cover();
  const int nz = grid.dims()[2];
  const bool wraps = grid.periodic().axes[2];
  std::vector<int> layer(own_end_ - own_begin_);
  std::vector<std::int64_t> per_layer(std::size_t(nz), 0);
  for (std::uint32_t i = own_begin_; i < own_end_; ++i) {
    const int z = grid.coord(p.z[i], 2);
    layer[i - own_begin_] = z;
    ++per_layer[std::size_t(z)];
  }
  if (!whole_) exchange([&] { sum_over_ranks(per_layer); });
  bounds_ = cut(per_layer, ranks);
  // Each particle to its owner, and to the neighbour whose ghost layer holds it; what this rank keeps stays
  // where it is (the build sorts it), the rest, with the old ghosts, is dropped.
  owner_of_.assign(static_cast<std::size_t>(nz), 0);
  for (int r = 0; r < ranks; ++r)
    for (int z = bounds_[std::size_t(r)]; z < bounds_[std::size_t(r) + 1]; ++z) owner_of_[std::size_t(z)] = r;
  std::vector<std::uint32_t> drop;
  for (std::uint32_t i = 0; i < own_begin_; ++i) drop.push_back(i);
  std::vector<std::vector<std::uint32_t>> rows(static_cast<std::size_t>(ranks));
  for (std::uint32_t i = own_begin_; i < own_end_; ++i) {
    // its owner, and the owners of the layers below and above where those are another's
    const int z = layer[i - own_begin_], r = owner_of_[std::size_t(z)];
    // (round the wrap of a periodic z; once where both are one rank's)
    const int below = z > 0 || wraps ? owner_of_[std::size_t((z - 1 + nz) % nz)] : r,
              above = z + 1 < nz || wraps ? owner_of_[std::size_t((z + 1) % nz)] : r;
    bool kept = false;
    for (const int to : {r, below != r ? below : -1, above != r && above != below ? above : -1}) {
      if (to == me)
        kept = true;
      else if (to >= 0 && !whole_)
        rows[std::size_t(to)].push_back(i), ++(to == r ? migrated_ : ghosts_sent_);
    }
    if (!kept) drop.push_back(i);
  }
  for (std::uint32_t i = own_end_; i < p.size(); ++i) drop.push_back(i);
  std::vector<float> received;
  if (!whole_) {
    std::vector<std::string> to(static_cast<std::size_t>(ranks));
    std::vector<float> packed;
    for (int r = 0; r < ranks; ++r) {
      packed.clear();
      p.pack_rows(rows[std::size_t(r)], false, packed);
      to[std::size_t(r)] = bytes_of(packed);
      exchange_bytes_ += to[std::size_t(r)].size();
    }
    exchange([&] { received = concatenated_floats(all_to_all(to)); });
  }
  p.replace_rows(drop, received, false);
  whole_ = false;
}

void Decomposition::adopt(ParticleSet& p, UniformGrid& grid) {
  const int nz = grid.dims()[2], me = rank();
  if (grid.periodic().axes[2])  // a window round the wrap is two runs of the memory
    throw InputError(fmt::format(
        "resume on {} ranks: a domain periodic along z resumes as one process for now", rank_count()));
  std::vector<std::int64_t> per_layer(static_cast<std::size_t>(nz));
  for (int z = 0; z < nz; ++z) per_layer[std::size_t(z)] = grid.layer_begin(z + 1) - grid.layer_begin(z);
  bounds_ = cut(per_layer, rank_count());
  owner_of_.assign(static_cast<std::size_t>(nz), 0);
  for (int r = 0; r < rank_count(); ++r)
    for (int z = bounds_[std::size_t(r)]; z < bounds_[std::size_t(r) + 1]; ++z) owner_of_[std::size_t(z)] = r;
  const int first = bounds_[std::size_t(me)], end = bounds_[std::size_t(me) + 1];
  const std::uint32_t begin = first < end ? grid.layer_begin(std::max(first - 1, 0)) : 0,
                      stop = first < end ? grid.layer_begin(std::min(end + 1, nz)) : 0;
  p.keep_range(begin, stop);
  grid.keep_window(begin, stop);
  whole_ = false;
  index(grid);
}

void Decomposition::index(UniformGrid& grid) {
  const int me = rank(), nz = grid.dims()[2];
  const int first = bounds_[std::size_t(me)], end = bounds_[std::size_t(me) + 1];
  own_begin_ = grid.layer_begin(first), own_end_ = grid.layer_begin(end);
  // The neighbours: the owners of the layers just below and above the slab, round the wrap of a periodic z
  // (none for a rank past the layers).
  const bool some = first < end, wraps = grid.periodic().axes[2];
  const int below = some && (first > 0 || wraps) ? (first - 1 + nz) % nz : -1,
            above = some && (end < nz || wraps) ? end % nz : -1;
  halo_.below = below >= 0 ? Halo::Side{owner_of_[std::size_t(below)], grid.layer_begin(first),
                                        grid.layer_begin(first + 1), grid.layer_begin(below),
                                        grid.layer_begin(below + 1)}
                           : Halo::Side{};
  halo_.above = above >= 0
                    ? Halo::Side{owner_of_[std::size_t(above)], grid.layer_begin(end - 1),
                                 grid.layer_begin(end), grid.layer_begin(above), grid.layer_begin(above + 1)}
                    : Halo::Side{};
  halo_.first_layer = first, halo_.end_layer = end, halo_.ghost_below = below;
  halo_.own_begin = own_begin_, halo_.own_end = own_end_;
  grid.set_halo(&halo_);
}

std::optional<ParticleSet> Decomposition::gather(const ParticleSet& p, std::uint32_t begin,
                                                 std::uint32_t end) {
  std::vector<std::uint32_t> own(end - begin);
  for (std::uint32_t i = begin; i < end; ++i) own[i - begin] = i;
  std::vector<float> packed;
  p.pack_rows(own, true, packed);
  const std::vector<float> all = concatenated_floats(gather_to_root(bytes_of(packed)));
  if (rank() != 0) return std::nullopt;
  ParticleSet whole = p;
  std::vector<std::uint32_t> every(p.size());
  for (std::uint32_t i = 0; i < p.size(); ++i) every[i] = i;
  whole.replace_rows(every, all, true);
  return whole;
}

}  // namespace forcelab
