#include "engine/gather_plan.h"

#include "core/columns.h"
#include "core/particle_set.h"

namespace forcelab {

void GatherPlan::plan(const UniformGrid& grid, const float* kind) {
  if (generation_ == grid.generation()) return;
  generation_ = grid.generation();
  const std::size_t count = grid.cell_count();
  split_.resize(count);
  for_each_chunk(count, [&](std::size_t b, std::size_t m) {
    for (std::size_t c = b; c < b + m; ++c) {
      std::uint32_t i = grid.first(std::uint32_t(c));
      const std::uint32_t e = grid.end(std::uint32_t(c));
      while (i < e && kind[i] == float(std::uint8_t(Kind::kFluid))) ++i;
      split_[c] = i;
    }
  });
  cells_.clear(), homes_.clear(), begin_.clear(), end_.clear(), alone_.clear();
  const auto nx = std::uint32_t(grid.dims()[0]);
  const std::uint32_t most = grid.periodic().any() ? 1 : std::uint32_t(grid.split_x());
  auto has_homes = [&](std::uint32_t c) { return split_[c] != grid.end(c); };
  for (std::uint32_t c = 0; c < count;) {
    if (!has_homes(c)) {
      ++c;
      continue;
    }
    // The plan's cell: c to the last cell with homes of the next `most` of c's row. Its rows run from
    // the first cell of c's to the last of last's (the same rows, in the same order; last is c where the
    // grid wraps, whose rows may come in two ranges).
    std::uint32_t last = c;
    for (std::uint32_t k = c + 1; k < c + most && k < count && k % nx != 0; ++k)
      if (has_homes(k)) last = k;
    std::array<std::uint32_t, UniformGrid::kMaxRowRanges> firsts;
    std::size_t rows = 0;
    grid.for_each_row_of_cells(c, [&](int, int, std::uint32_t cb, std::uint32_t) { firsts[rows++] = cb; });
    const auto runs = std::uint32_t(begin_.size()), homes = std::uint32_t(homes_.size());
    rows = 0;
    grid.for_each_row_of_cells(last, [&](int, int, std::uint32_t, std::uint32_t ce) {
      for (std::uint32_t cc = firsts[rows++]; cc < ce; ++cc) {
        const std::uint32_t b = grid.first(cc), e = split_[cc];
        if (b == e) continue;
        if (end_.size() > runs && end_.back() == b)
          end_.back() = e;
        else
          begin_.push_back(b), end_.push_back(e);
      }
    });
    // Each range of homes joined to the one before where it runs on from it (within the plan's cell).
    auto join = [](std::vector<Range>& ranges, std::size_t from, std::uint32_t first, std::uint32_t stop) {
      if (ranges.size() > from && ranges.back()[1] == first)
        ranges.back()[1] = stop;
      else
        ranges.push_back({first, stop});
    };
    const bool reached = begin_.size() > runs;
    for (std::uint32_t k = c; k <= last; ++k)
      if (has_homes(k))
        reached ? join(homes_, homes, split_[k], grid.end(k)) : join(alone_, 0, split_[k], grid.end(k));
    if (reached) cells_.push_back({homes, runs});
    c = last + 1;
  }
}

}  // namespace forcelab
