#pragma once
// GatherPlan: the work of a one-sided pass (engine::gather_pass) over one build of the grid, made once per
// build. The grid keeps each cell's fluid first (UniformGrid::build); a cell's particles of any other kind
// are its homes, and the fluid of the cells in reach of it their candidates, in runs along the grid's rows
// (contiguous runs joined). A cell of the plan is up to split_x cells of one row (on a grid that does not
// wrap; one cell on one that does), a cell of the radius along x: the homes of its cells share one packing
// of their candidates (gather_pass), whose rows reach up to split_x - 1 cells further than one cell's. Cells
// with homes and no candidate in reach are not in the plan's cells but in its alone ranges: gather_pass
// does not visit those homes, so the pass costs nothing for the homes no fluid reaches (most of a tank's
// walls) and no search for the ones it does.
//
// The runs stay valid while the grid's cells do (the same generation: the cells hold the same particles).
#include <array>
#include <cstdint>
#include <vector>

#include "grid/uniform_grid.h"

namespace forcelab {

class GatherPlan {
 public:
  using Range = std::array<std::uint32_t, 2>;  // particles [first, second)
  struct Cell {
    std::uint32_t homes;  // the homes' ranges [homes, the next cell's homes) of homes()
    std::uint32_t runs;   // the candidates' runs [runs, the next cell's runs) of begin() and end()
  };

  // Plans the grid's cells as built, kind: each particle's Kind as a float (the kinds column). A no-op
  // while the grid is of the generation planned for.
  void plan(const UniformGrid& grid, const float* kind);

  const std::vector<Cell>& cells() const { return cells_; }
  const std::vector<Range>& homes() const { return homes_; }
  std::uint32_t homes_end(std::size_t q) const {
    return q + 1 < cells_.size() ? cells_[q + 1].homes : std::uint32_t(homes_.size());
  }
  std::uint32_t runs_end(std::size_t q) const {
    return q + 1 < cells_.size() ? cells_[q + 1].runs : std::uint32_t(begin_.size());
  }
  const std::uint32_t* begin() const { return begin_.data(); }
  const std::uint32_t* end() const { return end_.data(); }
  // The homes with no candidate in reach.
  const std::vector<Range>& alone() const { return alone_; }

 private:
  std::uint64_t generation_ = 0;
  std::vector<std::uint32_t> split_;  // per cell: where its homes begin
  std::vector<Cell> cells_;
  std::vector<Range> homes_;
  std::vector<std::uint32_t> begin_, end_;
  std::vector<Range> alone_;
};

}  // namespace forcelab
