#pragma once
// NeighbourTile: the particles around one grid cell, gathered into contiguous columns (positions first, then
// whatever the model needs), so that every particle of the cell runs one long branch-free loop over them
// instead of nine short ones. The cell's particles share the neighbourhood, so the gather is paid once per
// cell (about 5 particles at cell = h in the seed water). The length is padded to a multiple of kPad with
// particles far away (every kernel is 0 there), so the vector loop has no remainder.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <vector>

#include "grid/uniform_grid.h"

namespace forcelab {

class NeighbourTile {
 public:
  static constexpr std::size_t kPad = 16;  // one AVX-512 vector of floats; a multiple of narrower ones
  static constexpr float kFar = 1e18f;     // |dx|^2 = 1e36 stays finite in float

  // Gathers the neighbourhood of cell c from the given columns (the first three are x, y, z): a short
  // memcpy per range and column. Padding holds kFar in the positions and 0 elsewhere.
  void gather(const UniformGrid& grid, std::uint32_t c, std::initializer_list<const float*> sources) {
    std::uint32_t begin[9], count[9];
    int ranges = 0;
    std::size_t total = 0;
    grid.for_each_cell_neighbour_range(c, [&](std::uint32_t b, std::uint32_t e) {
      begin[ranges] = b, count[ranges] = e - b, total += e - b;
      ++ranges;
    });
    const std::size_t padded = (total + kPad - 1) / kPad * kPad;
    if (columns_.size() < sources.size()) columns_.resize(sources.size());
    std::size_t k = 0;
    for (const float* src : sources) {
      std::vector<float>& col = columns_[k];
      if (col.size() < padded + kPad) col.resize(2 * padded + kPad);
      float* dst = col.data();
      for (int r = 0; r < ranges; ++r) {
        std::memcpy(dst, src + begin[r], count[r] * sizeof(float));
        dst += count[r];
      }
      const float pad = k < 3 ? kFar : 0.0f;
      for (std::size_t q = 0; q < kPad; ++q) dst[q] = pad;  // covers [total, padded)
      ++k;
    }
    size_ = padded;
  }

  std::size_t size() const { return size_; }  // a multiple of kPad
  const float* column(std::size_t k) const { return columns_[k].data(); }

 private:
  std::vector<std::vector<float>> columns_;
  std::size_t size_ = 0;
};

}  // namespace forcelab
