#pragma once
// ParticleSet: the simulation state as a structure of arrays. Core columns x y z vx vy vz ax ay az (float,
// 4 bytes each per particle), a stable id (the particle's index in the initial set), and named extra columns
// that models and integrators register (density, pressure, stage states). One permutation reorders every
// column, so data registered by anyone follows the particles when the grid sorts them; the grid's sort
// skips the derived columns (the acceleration, and extras registered as derived), which every evaluation
// recomputes after it.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/column.h"

namespace forcelab {

// A point or a vector in space [m, m/s, m/s^2].
using Vec3f = std::array<float, 3>;

// What a particle is. Fluid particles move under the model's forces; fixed boundary particles (walls and
// obstacles made of particles, [[box]] and [[block]] kind = "boundary") take part in the model's sums but
// never move: every evaluation sets their acceleration to 0 and they start at rest, so no integrator moves
// them. A particle set holds kinds only when some particle is not fluid (ParticleSet::kinds()).
enum class Kind : std::uint8_t { kFluid = 0, kBoundary = 1 };  // room for moving boundaries: 2
inline const char* kind_name(Kind k) {
  return k == Kind::kFluid ? "fluid" : "boundary";
}

class StateWriter;
class StateReader;

class ParticleSet {
 public:
  ParticleSet() = default;
  explicit ParticleSet(std::size_t n);

  std::size_t size() const { return id.size(); }

  // Every float column holds kSlack values past size(), so that a vector loop may load a whole block of
  // lanes starting at any particle (lanes past the end are masked off, never used).
  static constexpr std::size_t kSlack = 16;

  // Core columns, public for the hot loops; each holds size() values, then kSlack more.
  Column x, y, z, vx, vy, vz, ax, ay, az;
  std::vector<std::uint32_t> id;

  // The three components of a vector column, for loops over axes. Valid until the next reorder().
  std::array<float*, 3> position() { return {x.data(), y.data(), z.data()}; }
  std::array<float*, 3> velocity() { return {vx.data(), vy.data(), vz.data()}; }
  std::array<float*, 3> acceleration() { return {ax.data(), ay.data(), az.data()}; }

  // Registers a zero-filled extra column and returns its handle; registering an existing name returns the
  // existing handle, so a model and an integrator may share one. A derived column (a model's output, such
  // as density, recomputed by every evaluation) is not carried through reorder_state().
  std::size_t add_column(std::string_view name, bool derived = false);
  // Handle of a column, or npos if none has that name.
  std::size_t find_column(std::string_view name) const;
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);

  // The name a column was registered with.
  const std::string& column_name(std::size_t handle) const { return extra_[handle].name; }

  // Integrated state: a column that the integrators advance from a rate the model writes at every
  // evaluation, each in its own scheme, as they advance the velocity from the acceleration (density by the
  // continuity equation, say). The rate is a derived column, name + ".rate".
  struct Integrated {
    std::size_t value, rate;
  };
  // Registers the state column `name` and its rate as an integrated pair (again: the same pair).
  Integrated add_integrated(std::string_view name);
  // In the order registered.
  const std::vector<Integrated>& integrated() const { return integrated_; }

  // An extra column's size() values (its slack follows them in memory).
  std::span<float> column(std::size_t handle) { return {extra_[handle].data.data(), size()}; }
  std::span<const float> column(std::size_t handle) const { return {extra_[handle].data.data(), size()}; }

  // Moves particle order[k] to position k in every column: new[k] = old[order[k]].
  void reorder(std::span<const std::uint32_t> order);
  // The same for the state only: position, velocity, id and the extras not registered as derived. The
  // acceleration and derived extras keep their old order, stale until the next evaluation fills them.
  void reorder_state(std::span<const std::uint32_t> order);

  // The kind column ("kind": each particle's Kind as a float, so that pair kernels can read it as an input
  // like any column), or npos when every particle is fluid; add_column(kKindColumn) registers it.
  static constexpr std::string_view kKindColumn = "kind";
  std::size_t kinds() const { return find_column(kKindColumn); }
  Kind kind(std::size_t i) const {
    const std::size_t h = kinds();
    return h == npos ? Kind::kFluid : Kind(std::uint8_t(column(h)[i]));
  }

  // Rows between the ranks of an mpirun (engine/decomposition.h). pack_rows appends to `out` the values of
  // each listed row, a row after another: its id's bits, then its state (what reorder_state carries), then
  // with derived_too the acceleration and the derived extras, in the columns' order. replace_rows drops the
  // listed rows (in increasing order) and adds the packed ones (of a set with the same columns, packed
  // alike), in place: the packed rows take the dropped rows' places first, and the kept rows past the new
  // end move into the rest, so its order is the old one only where every row is dropped (for a grid's build,
  // which sorts them anyway); with derived_too false, the derived columns are stale, as after reorder_state.
  // Only the rows [begin, end), in their order.
  void keep_range(std::uint32_t begin, std::uint32_t end);
  void pack_rows(std::span<const std::uint32_t> rows, bool derived_too, std::vector<float>& out) const;
  void replace_rows(std::span<const std::uint32_t> drop, std::span<const float> packed, bool derived_too);
  // The float columns in pack_rows's order: the state's, then (derived_too) the derived ones.
  std::vector<Column*> packed_columns(bool derived_too);
  std::vector<const Column*> packed_columns(bool derived_too) const;

  // Index of every particle by id (inverse of the id column).
  std::vector<std::uint32_t> index_by_id() const;

  // Every column in memory order, the extras with their names (a checkpoint); load replaces the whole set,
  // and its integrated pairs are registered again by whoever registered them (ForceModel::attach).
  void save(StateWriter& w) const;
  void load(StateReader& r);

 private:
  struct Extra {
    std::string name;
    Column data;
    bool derived;
  };
  void permute(std::span<const std::uint32_t> order, bool derived_too);
  template <class Self>
  static auto columns_of(Self& self, bool derived_too);
  std::vector<Extra> extra_;
  std::vector<Integrated> integrated_;
  Column scratch_;
  std::vector<std::uint32_t> scratch_id_;
};

}  // namespace forcelab
