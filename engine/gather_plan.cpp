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
  cells_.clear(), begin_.clear(), end_.clear(), alone_.clear();
  for (std::uint32_t c = 0; c < count; ++c) {
    const std::uint32_t homes = split_[c], stop = grid.end(c);
    if (homes == stop) continue;
    const auto runs = std::uint32_t(begin_.size());
    grid.for_each_row_of_cells(c, [&](int, int, std::uint32_t cb, std::uint32_t ce) {
      for (std::uint32_t cc = cb; cc < ce; ++cc) {
        const std::uint32_t b = grid.first(cc), e = split_[cc];
        if (b == e) continue;
        if (end_.size() > runs && end_.back() == b)
          end_.back() = e;
        else
          begin_.push_back(b), end_.push_back(e);
      }
    });
    if (begin_.size() > runs)
      cells_.push_back({homes, stop, runs});
    else if (!alone_.empty() && alone_.back()[1] == homes)
      alone_.back()[1] = stop;
    else
      alone_.push_back({homes, stop});
  }
}

}  // namespace forcelab
