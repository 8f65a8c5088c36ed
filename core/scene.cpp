#include "core/scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include <unistd.h>

#include <fmt/core.h>
#include <toml++/toml.h>

#include "core/error.h"

namespace forcelab {

namespace {

constexpr long kMaxParticles = 1L << 31;  // ids are 32-bit

// A value as TOML writes it, on one line (toml++ spreads an array over several).
std::string text_of(const toml::node& node) {
  std::ostringstream os;
  node.visit([&](const auto& v) { os << v; });
  return one_line(os.str());
}

// Whether a finite number keeps its magnitude as a float (single precision, which the particle columns and
// the models' constants are): 0, or a magnitude in [FLT_MIN, FLT_MAX].
bool float_representable(double v) {
  const double m = std::abs(v);
  return !std::isfinite(v) || m == 0.0 ||
         (m >= double(std::numeric_limits<float>::min()) && m <= double(std::numeric_limits<float>::max()));
}
constexpr const char* kFloatRange =
    "out of single precision's range (a magnitude from 1.2e-38 to 3.4e+38, or 0)";

// Reads one scene table by table, so every error can name its file, dotted key and value.
class Reader {
 public:
  Reader(std::string source, std::set<std::string> overridden, const Registry& registry)
      : source_(std::move(source)), overridden_(std::move(overridden)), registry_(registry) {}

  [[noreturn]] void fail(const std::string& key, const toml::node* value, const std::string& what) const {
    std::string where = overridden_.count(key) ? " (from the command line)" : "";
    if (value) throw InputError(fmt::format("{}: {} = {}{}: {}", source_, key, text_of(*value), where, what));
    throw InputError(fmt::format("{}: {}{}: {}", source_, key, where, what));
  }

  // Rejects keys of `table` that are not in `allowed`, suggesting the nearest.
  void check_keys(const toml::table& table, const std::string& prefix,
                  const std::vector<std::string>& allowed) const {
    for (const auto& [k, v] : table) {
      const std::string key(k.str());
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      const std::string near = nearest_name(key, allowed);
      fail(prefix + key, nullptr,
           near.empty() ? "unknown key" : fmt::format("unknown key (did you mean '{}{}'?)", prefix, near));
    }
  }

  const toml::table* table(const toml::table& root, const std::string& name, bool required) const {
    const toml::node* n = root.get(name);
    if (!n) {
      if (required) fail("[" + name + "]", nullptr, "missing table");
      return nullptr;
    }
    if (!n->is_table()) fail(name, n, "expected a table");
    return n->as_table();
  }

  double number(const toml::table* t, const std::string& prefix, const ParamSpec& spec, bool required) const {
    const std::string key = prefix + spec.name;
    const toml::node* n = t ? t->get(spec.name) : nullptr;
    if (!n) {
      if (required) fail(key, nullptr, fmt::format("missing ({}, {})", spec.unit, spec.description));
      return spec.default_value;
    }
    std::optional<double> v = n->is_number() ? n->value<double>() : std::nullopt;
    if (!v) fail(key, n, fmt::format("expected a number in {}", spec.unit));
    if (!spec.allows(*v)) fail(key, n, fmt::format("out of range {} {}", spec.range_text(), spec.unit));
    if (!float_representable(*v)) fail(key, n, kFloatRange);
    return *v;
  }

  long integer(const toml::table* t, const std::string& prefix, const std::string& name, long fallback,
               long min, long max = std::numeric_limits<long>::max()) const {
    const toml::node* n = t ? t->get(name) : nullptr;
    if (!n) return fallback;
    if (!n->is_integer()) fail(prefix + name, n, "expected an integer");
    const long v = n->value<long>().value();
    if (v < min || v > max) fail(prefix + name, n, fmt::format("out of range [{}, {}]", min, max));
    return v;
  }

  bool boolean(const toml::table* t, const std::string& prefix, const std::string& name,
               bool fallback) const {
    const toml::node* n = t ? t->get(name) : nullptr;
    if (!n) return fallback;
    if (!n->is_boolean()) fail(prefix + name, n, "expected true or false");
    return n->value<bool>().value();
  }

  // A flag per axis: true or false for all three, or an array of 3 of them.
  std::array<bool, 3> axes(const toml::table* t, const std::string& prefix, const std::string& name,
                           const std::array<bool, 3>& fallback) const {
    const toml::node* n = t ? t->get(name) : nullptr;
    if (!n) return fallback;
    if (n->is_boolean()) {
      const bool b = n->value<bool>().value();
      return {b, b, b};
    }
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3)
      fail(prefix + name, n, "expected true, false or an array of 3 of them (x, y, z)");
    std::array<bool, 3> v{};
    for (std::size_t k = 0; k < 3; ++k) {
      if (!a->get(k)->is_boolean())
        fail(prefix + name, n, "expected true, false or an array of 3 of them (x, y, z)");
      v[k] = a->get(k)->value<bool>().value();
    }
    return v;
  }

  std::string string(const toml::table* t, const std::string& prefix, const std::string& name,
                     const std::string* fallback) const {
    const toml::node* n = t ? t->get(name) : nullptr;
    if (!n) {
      if (!fallback) fail(prefix + name, nullptr, "missing");
      return *fallback;
    }
    if (!n->is_string()) fail(prefix + name, n, "expected a string");
    return n->value<std::string>().value();
  }

  // A 3-vector of finite numbers; `fallback` null means required.
  Vec3d vec3(const toml::table* t, const std::string& prefix, const std::string& name,
             const Vec3d* fallback) const {
    const toml::node* n = t ? t->get(name) : nullptr;
    if (!n) {
      if (!fallback) fail(prefix + name, nullptr, "missing (an array of 3 numbers)");
      return *fallback;
    }
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) fail(prefix + name, n, "expected an array of 3 numbers");
    Vec3d v{};
    for (std::size_t k = 0; k < 3; ++k) {
      const toml::node& e = *a->get(k);
      std::optional<double> x = e.is_number() ? e.value<double>() : std::nullopt;
      if (!x || !std::isfinite(*x)) fail(prefix + name, n, "expected an array of 3 finite numbers");
      if (!float_representable(*x)) fail(prefix + name, n, kFloatRange);
      v[k] = *x;
    }
    return v;
  }

  // A model's or integrator's parameter table: defaults, overridden by its scene table if present.
  template <class Entry>
  ParamValues parameters(const toml::table& root, const Entry& entry) const {
    const toml::table* t = table(root, entry.name, false);
    ParamValues values = defaults_of(entry.parameters);
    if (!t) return values;
    std::vector<std::string> names;
    for (const auto& spec : entry.parameters) names.push_back(spec.name);
    check_keys(*t, entry.name + ".", names);
    for (const auto& spec : entry.parameters) values[spec.name] = number(t, entry.name + ".", spec, false);
    return values;
  }

  Scene read(const toml::table& root) const;

 private:
  Block block(const toml::table& t, const std::string& prefix) const;
  void box(const toml::table& t, const std::string& prefix, double radius, Scene& s) const;
  void check_overlaps(const Scene& s) const;
  Probe probe(const toml::table& t, const std::string& prefix, std::size_t index, const Scene& s) const;

  std::string source_;
  std::set<std::string> overridden_;
  const Registry& registry_;
};

Block Reader::block(const toml::table& t, const std::string& prefix) const {
  check_keys(t, prefix, {"min", "max", "count", "spacing", "velocity", "jitter", "lattice", "kind"});
  Block b;
  const Vec3d zero{0.0, 0.0, 0.0};
  b.min = vec3(&t, prefix, "min", nullptr);
  b.spacing = number(&t, prefix, {"spacing", 0.0, "m", 0.0, kInf, true, "lattice spacing"}, true);
  b.velocity = vec3(&t, prefix, "velocity", &zero);
  b.jitter =
      number(&t, prefix, {"jitter", 0.0, "spacings", 0.0, 0.5, false, "random offset per axis"}, false);
  const std::string cubic = "cubic", lattice = string(&t, prefix, "lattice", &cubic);
  if (lattice != "cubic" && lattice != "fcc")
    fail(prefix + "lattice", t.get("lattice"), "expected \"cubic\" or \"fcc\" (face-centred cubic)");
  b.lattice = lattice == "fcc" ? Lattice::kFcc : Lattice::kCubic;
  const std::string fluid = "fluid", kind = string(&t, prefix, "kind", &fluid);
  if (kind != "fluid" && kind != "boundary")
    fail(prefix + "kind", t.get("kind"), "expected \"fluid\" or \"boundary\"");
  b.kind = kind == "boundary" ? Kind::kBoundary : Kind::kFluid;
  if (b.kind == Kind::kBoundary && b.velocity != zero)
    fail(prefix + "velocity", t.get("velocity"), "a boundary block stays at rest: expected [0, 0, 0]");
  const bool has_max = t.contains("max"), has_count = t.contains("count");
  if (has_max == has_count) fail(prefix + "max", nullptr, "give exactly one of 'max' and 'count'");
  if (has_max) {
    const Vec3d max = vec3(&t, prefix, "max", nullptr);
    for (int k = 0; k < 3; ++k) {
      // Particles sit at min + (i + 1/2) spacing, all inside [min, max]; the tolerance keeps an exact
      // multiple of the spacing from losing its last layer to rounding.
      const double n = std::floor((max[k] - b.min[k]) / b.spacing * (1.0 + 1e-9));
      b.count[k] = n > 0.0 ? static_cast<long>(std::min(n, double(kMaxParticles))) : 0;
    }
  } else {
    const toml::node* n = t.get("count");
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3 || !a->is_homogeneous(toml::node_type::integer))
      fail(prefix + "count", n, "expected an array of 3 integers");
    for (std::size_t k = 0; k < 3; ++k) b.count[k] = a->get(k)->value<long>().value();
    if (*std::min_element(b.count.begin(), b.count.end()) < 0)
      fail(prefix + "count", n, "counts must be >= 0");
  }
  if (b.count[0] == 0 || b.count[1] == 0 || b.count[2] == 0)
    fail(prefix.substr(0, prefix.size() - 1), nullptr,
         fmt::format("the block holds no particles ({} x {} x {} at spacing {:g} m)", b.count[0], b.count[1],
                     b.count[2], b.spacing));
  if (double(b.count[0]) * double(b.count[1]) * double(b.count[2]) * double(b.per_cell()) >
      double(kMaxParticles))
    fail(prefix.substr(0, prefix.size() - 1), nullptr, "the block holds more than 2^31 particles");
  return b;
}

// [[box]]: boundary particles on a simple cubic lattice of `spacing`, at min + (i + 1/2) spacing. Solid:
// filling [min, max]. Hollow: `layers` layers just outside [min, max] (a tank whose inside is [min, max]),
// without the faces that `open` names ("x-", "x+", "y-", "y+", "z-", "z+"); by default as many layers as
// the model's interaction radius takes, so that a particle at the wall sees a full kernel of them. Each
// side must be a whole number of spacings, so that the lattice meets [min, max] exactly.
void Reader::box(const toml::table& t, const std::string& prefix, double radius, Scene& s) const {
  check_keys(t, prefix, {"min", "max", "spacing", "hollow", "open", "layers"});
  const Vec3d min = vec3(&t, prefix, "min", nullptr), max = vec3(&t, prefix, "max", nullptr);
  const double spacing = number(&t, prefix, {"spacing", 0.0, "m", 0.0, kInf, true, "lattice spacing"}, true);
  std::array<long, 3> n{};
  for (int k = 0; k < 3; ++k) {
    const double cells = (max[k] - min[k]) / spacing;
    n[k] = std::lround(std::min(cells, double(kMaxParticles)));
    if (!(cells >= 0.5) || std::abs(cells - double(n[k])) > 1e-6 * std::max(1.0, cells))
      fail(prefix + "max", t.get("max"),
           fmt::format("along {}, max - min must be a positive whole number of spacings ({:g} of {:g} m)",
                       "xyz"[k], cells, spacing));
  }
  const bool hollow = boolean(&t, prefix, "hollow", false);
  std::array<bool, 6> open{};  // x-, x+, y-, y+, z-, z+
  if (const toml::node* o = t.get("open")) {
    static constexpr const char* kFaces[6] = {"x-", "x+", "y-", "y+", "z-", "z+"};
    const toml::array* a = o->as_array();
    if (!a || (!a->empty() && !a->is_homogeneous(toml::node_type::string)))
      fail(prefix + "open", o, "expected an array of faces such as [\"z+\"]");
    for (const auto& face : *a) {
      const auto it = std::find(std::begin(kFaces), std::end(kFaces), face.value<std::string>().value());
      if (it == std::end(kFaces))
        fail(prefix + "open", o, "expected faces among \"x-\", \"x+\", \"y-\", \"y+\", \"z-\", \"z+\"");
      open[std::size_t(it - std::begin(kFaces))] = true;
    }
    if (!hollow && !a->empty()) fail(prefix + "open", o, "only a hollow box (hollow = true) has open faces");
  }
  if (t.contains("layers") && !hollow)
    fail(prefix + "layers", t.get("layers"), "only a hollow box has layers");
  const long layers =
      integer(&t, prefix, "layers", std::max(1L, long(std::ceil(radius / spacing * (1.0 - 1e-9)))), 1, 1000);
  auto add = [&](std::array<long, 3> lo, std::array<long, 3> hi) {  // the cells [lo, hi) of the lattice
    Block b;
    for (int k = 0; k < 3; ++k) {
      b.min[k] = min[k] + double(lo[k]) * spacing;
      b.count[k] = hi[k] - lo[k];
    }
    if (b.count[0] <= 0 || b.count[1] <= 0 || b.count[2] <= 0) return;
    if (double(b.count[0]) * double(b.count[1]) * double(b.count[2]) > double(kMaxParticles))
      fail(prefix.substr(0, prefix.size() - 1), nullptr, "the box holds more than 2^31 particles");
    b.spacing = spacing;
    b.kind = Kind::kBoundary;
    s.blocks.push_back(b);
    s.block_origin.push_back(prefix.substr(0, prefix.size() - 1));
  };
  if (!hollow) return add({0, 0, 0}, n);
  // A slab per closed face: those across x first, then y over the x walls' extent, then z over both.
  std::array<long, 3> lo{}, hi{};
  for (int k = 0; k < 3; ++k) {
    lo[k] = open[2 * k] ? 0 : -layers;
    hi[k] = n[k] + (open[2 * k + 1] ? 0 : layers);
  }
  for (int k = 0; k < 3; ++k) {
    std::array<long, 3> a{}, b{};
    for (int m = 0; m < 3; ++m) a[m] = m < k ? lo[m] : 0, b[m] = m < k ? hi[m] : n[m];
    if (!open[2 * k]) {
      auto a0 = a, b0 = b;
      a0[k] = -layers, b0[k] = 0;
      add(a0, b0);
    }
    if (!open[2 * k + 1]) {
      auto a1 = a, b1 = b;
      a1[k] = n[k], b1[k] = n[k] + layers;
      add(a1, b1);
    }
  }
}

// No boundary block may overlap another block: a box's particles would sit on the fluid's, or on another
// box's. (Fluid blocks may overlap each other, as they always could.)
void Reader::check_overlaps(const Scene& s) const {
  auto extent = [](const Block& b, int k) { return double(b.count[std::size_t(k)]) * b.spacing; };
  for (std::size_t a = 0; a < s.blocks.size(); ++a)
    for (std::size_t b = 0; b < a; ++b) {
      const Block &A = s.blocks[a], &B = s.blocks[b];
      if (A.kind == Kind::kFluid && B.kind == Kind::kFluid) continue;
      if (s.block_origin[a] == s.block_origin[b]) continue;  // one box's own slabs
      bool apart = false;
      for (int k = 0; k < 3; ++k) {
        const double tol = 1e-6 * std::min(A.spacing, B.spacing);
        apart =
            apart || A.min[k] + extent(A, k) <= B.min[k] + tol || B.min[k] + extent(B, k) <= A.min[k] + tol;
      }
      if (!apart) {
        const std::string& key = s.block_origin[a];
        fail(key, nullptr,
             fmt::format("overlaps {}: boundary particles must not overlap other particles",
                         s.block_origin[b]));
      }
    }
}

// [[probe]]: kind "point" (default) at [x, y, z], or "height" on the vertical line through [x, y] (and
// floor, default the domain's bottom); named by `name` (default probe<index>), inside the domain.
Probe Reader::probe(const toml::table& t, const std::string& prefix, std::size_t index,
                    const Scene& s) const {
  check_keys(t, prefix, {"name", "kind", "at", "floor"});
  Probe p;
  const std::string fallback = fmt::format("probe{}", index), point = "point";
  p.name = string(&t, prefix, "name", &fallback);
  if (p.name.empty() || p.name.find_first_of(",\"\n\r") != std::string::npos)
    fail(prefix + "name", t.get("name"), "expected a name without commas, quotes or line breaks");
  const std::string kind = string(&t, prefix, "kind", &point);
  if (kind != "point" && kind != "height")
    fail(prefix + "kind", t.get("kind"), "expected \"point\" or \"height\"");
  p.kind = kind == "height" ? Probe::Kind::kHeight : Probe::Kind::kPoint;
  const toml::node* at = t.get("at");
  const std::size_t axes = p.kind == Probe::Kind::kHeight ? 2 : 3;
  const toml::array* a = at ? at->as_array() : nullptr;
  if (!a || a->size() != axes ||
      !std::all_of(a->begin(), a->end(), [](const toml::node& n) { return n.is_number(); }))
    fail(prefix + "at", at,
         axes == 2 ? "expected [x, y] in m (a height probe's vertical line)" : "expected [x, y, z] in m");
  for (std::size_t k = 0; k < axes; ++k) {
    p.at[k] = a->get(k)->value<double>().value();
    if (!(p.at[k] >= s.domain_min[k] && p.at[k] <= s.domain_max[k]))
      fail(prefix + "at", at, fmt::format("outside the domain along {}", "xyz"[k]));
  }
  if (t.contains("floor") && p.kind != Probe::Kind::kHeight)
    fail(prefix + "floor", t.get("floor"), "only a height probe has a floor");
  p.floor =
      number(&t, prefix, {"floor", s.domain_min[2], "m", -kInf, kInf, false, "height measured from"}, false);
  if (p.kind == Probe::Kind::kHeight && !(p.floor >= s.domain_min[2] && p.floor < s.domain_max[2]))
    fail(prefix + "floor", t.get("floor"), "outside the domain along z");
  for (const Probe& other : s.probes)
    if (other.name == p.name) fail(prefix + "name", t.get("name"), "another probe has this name");
  return p;
}

Scene Reader::read(const toml::table& root) const {
  std::vector<std::string> tables = {"simulation", "domain", "walls", "grid",
                                     "kinds",      "block",  "box",   "probe"};
  for (const auto& m : registry_.models()) tables.push_back(m.name);
  for (const auto& i : registry_.integrators()) tables.push_back(i.name);
  check_keys(root, "", tables);

  Scene s;
  s.source = source_;
  const toml::table* sim = table(root, "simulation", true);
  check_keys(*sim, "simulation.", {"model", "integrator", "dt", "dt_safety", "steps", "time"});
  s.model = string(sim, "simulation.", "model", nullptr);
  const std::string leapfrog = "leapfrog";
  s.integrator = string(sim, "simulation.", "integrator", &leapfrog);
  // dt is a number of seconds, or "auto": each step dt_safety times the model's stable step.
  const toml::node* dt = sim->get("dt");
  if (dt && dt->is_string()) {
    if (dt->value<std::string>() != "auto") fail("simulation.dt", dt, "expected a number in s or \"auto\"");
    s.auto_dt = true;
  } else {
    s.dt = number(sim, "simulation.", {"dt", 0.0, "s", 0.0, kInf, true, "time step"}, true);
  }
  s.dt_safety = number(
      sim, "simulation.",
      {"dt_safety", 0.5, "(a fraction)", 0.0, 1.0, true, "of the stable step, with dt = \"auto\""}, false);
  s.steps = integer(sim, "simulation.", "steps", 100, 0);
  if (sim->contains("time")) {
    s.end_time =
        number(sim, "simulation.", {"time", 0.0, "s", 0.0, kInf, true, "simulated time to run"}, true);
    if (!sim->contains("steps")) s.steps = std::numeric_limits<long>::max();  // the time alone ends it
  }

  std::vector<std::string> names;
  for (const auto& m : registry_.models()) names.push_back(m.name);
  const ModelEntry* model = registry_.find_model(s.model);
  if (!model)
    fail("simulation.model", sim->get("model"),
         fmt::format("unknown model (did you mean '{}'?)", nearest_name(s.model, names)));
  names.clear();
  for (const auto& i : registry_.integrators()) names.push_back(i.name);
  const IntegratorEntry* integrator = registry_.find_integrator(s.integrator);
  if (!integrator)
    fail("simulation.integrator", sim->get("integrator"),
         fmt::format("unknown integrator (did you mean '{}'?)", nearest_name(s.integrator, names)));
  // Every model's table is validated, so a scene may carry parameters for several models.
  for (const auto& m : registry_.models()) {
    ParamValues v = parameters(root, m);
    if (&m == model) s.model_parameters = std::move(v);
  }
  for (const auto& i : registry_.integrators()) {
    ParamValues v = parameters(root, i);
    if (&i == integrator) s.integrator_parameters = std::move(v);
  }

  const toml::table* domain = table(root, "domain", true);
  check_keys(*domain, "domain.", {"min", "max", "gravity", "periodic"});
  s.domain_min = vec3(domain, "domain.", "min", nullptr);
  s.domain_max = vec3(domain, "domain.", "max", nullptr);
  for (int k = 0; k < 3; ++k)
    if (!(s.domain_max[k] > s.domain_min[k]))
      fail("domain.max", domain->get("max"), fmt::format("must exceed domain.min on axis {}", "xyz"[k]));
  const Vec3d down{0.0, 0.0, -9.81};
  s.gravity = vec3(domain, "domain.", "gravity", &down);
  s.periodic = axes(domain, "domain.", "periodic", {false, false, false});

  const toml::table* walls = table(root, "walls", false);
  if (walls) check_keys(*walls, "walls.", {"enabled", "stiffness", "damping", "particles"});
  // By default the walls stand on every axis that does not wrap.
  s.walls = axes(walls, "walls.", "enabled", {!s.periodic[0], !s.periodic[1], !s.periodic[2]});
  for (int k = 0; k < 3; ++k)
    if (s.walls[k] && s.periodic[k])
      fail("walls.enabled", walls->get("enabled"),
           fmt::format("axis {} is periodic (domain.periodic) and can have no walls; give the walled axes, "
                       "e.g. [{}, {}, {}]",
                       "xyz"[k], !s.periodic[0], !s.periodic[1], !s.periodic[2]));
  s.wall_particles = boolean(walls, "walls.", "particles", false);
  s.wall_stiffness =
      number(walls, "walls.",
             {"stiffness", 1.0e6, "1/s^2", 0.0, kInf, false, "penalty acceleration per metre"}, false);
  s.wall_damping =
      number(walls, "walls.", {"damping", 100.0, "1/s", 0.0, kInf, false, "normal damping"}, false);

  const toml::table* kinds = table(root, "kinds", false);
  if (kinds) check_keys(*kinds, "kinds.", {"boundary_mass"});
  if (kinds && kinds->get("boundary_mass"))
    s.boundary_mass = number(
        kinds, "kinds.",
        {"boundary_mass", 0.0, "kg", 0.0, kInf, true, "mass of a boundary particle (default the model's)"},
        false);

  const toml::table* grid = table(root, "grid", false);
  if (grid) check_keys(*grid, "grid.", {"skin"});
  if (grid && grid->get("skin"))
    s.skin = number(
        grid, "grid.",
        {"skin", 0.0, "1", 0.0, 1.0, false, "Verlet skin as a fraction of the interaction radius"}, false);

  if (const toml::node* blocks = root.get("block")) {
    const toml::array* a = blocks->as_array();
    if (!a || !a->is_array_of_tables()) fail("block", blocks, "expected [[block]] tables");
    long total = 0;
    for (std::size_t b = 0; b < a->size(); ++b) {
      s.blocks.push_back(block(*a->get(b)->as_table(), fmt::format("block.{}.", b)));
      s.block_origin.push_back(fmt::format("block.{}", b));
      total += s.blocks.back().particles();
      if (total > kMaxParticles) fail("block", nullptr, "the blocks hold more than 2^31 particles");
    }
  }
  if (const toml::node* boxes = root.get("box")) {
    const toml::array* a = boxes->as_array();
    if (!a || !a->is_array_of_tables()) fail("box", boxes, "expected [[box]] tables");
    const double radius = model->make(s.model_parameters)->interaction_radius();
    for (std::size_t b = 0; b < a->size(); ++b)
      box(*a->get(b)->as_table(), fmt::format("box.{}.", b), radius, s);
    double total = 0.0;  // each block's count is below 2^31 now, so their products fit a long
    for (const Block& b : s.blocks) total += double(b.particles());
    if (total > double(kMaxParticles))
      fail("box", nullptr, "the blocks and boxes hold more than 2^31 particles");
  }
  check_overlaps(s);
  if (const toml::node* probes = root.get("probe")) {
    const toml::array* a = probes->as_array();
    if (!a || !a->is_array_of_tables()) fail("probe", probes, "expected [[probe]] tables");
    for (std::size_t k = 0; k < a->size(); ++k)
      s.probes.push_back(probe(*a->get(k)->as_table(), fmt::format("probe.{}.", k), k, s));
  }
  return s;
}

// Splits "a.b.c=value" and writes the value into the table, creating tables on the way; a numeric segment
// indexes an array of tables ("block.0.spacing").
std::string apply_override(toml::table& root, const std::string& source, const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(fmt::format("{}: --set {}: expected KEY=VALUE", source, text));
  const std::string key = text.substr(0, eq), value_text = text.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value_text);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", value_text}};  // not TOML: a bare string such as a model name
  }
  std::vector<std::string> parts;
  for (std::size_t b = 0, e; b <= key.size(); b = e + 1) {
    e = std::min(key.find('.', b), key.size());
    parts.push_back(key.substr(b, e - b));
    if (parts.back().empty()) throw InputError(fmt::format("{}: --set {}: empty key segment", source, text));
  }
  toml::table* t = &root;
  for (std::size_t k = 0; k + 1 < parts.size(); ++k) {
    toml::node* next = t->get(parts[k]);
    if (!next) next = t->insert(parts[k], toml::table{}).first->second.as_table();
    if (toml::array* arr = next->as_array()) {
      const std::string& idx = parts[++k];
      char* end = nullptr;
      const unsigned long i = std::strtoul(idx.c_str(), &end, 10);
      if (idx.empty() || *end || i >= arr->size() || !arr->get(i)->is_table() || k + 1 >= parts.size())
        throw InputError(fmt::format("{}: --set {}: '{}' is not an index into {} ({} entries)", source, text,
                                     idx, parts[k - 1], arr->size()));
      next = arr->get(i);
    }
    if (!next->is_table())
      throw InputError(fmt::format("{}: --set {}: '{}' is not a table", source, text, parts[k]));
    t = next->as_table();
  }
  parsed.get("v")->visit([&](const auto& v) { t->insert_or_assign(parts.back(), v); });
  return key;
}

Scene read_table(toml::table root, const std::string& source, const std::vector<std::string>& overrides,
                 const Registry& registry) {
  std::set<std::string> overridden;
  for (const auto& o : overrides) overridden.insert(apply_override(root, source, o));
  return Reader(source, std::move(overridden), registry).read(root);
}

}  // namespace

std::string nearest_name(const std::string& name, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const auto& c : candidates) {
    // Levenshtein distance, one row at a time.
    std::vector<std::size_t> row(c.size() + 1);
    for (std::size_t j = 0; j <= c.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= name.size(); ++i) {
      std::size_t diag = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= c.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (name[i - 1] == c[j - 1] ? 0 : 1)});
        diag = up;
      }
    }
    if (row[c.size()] < best_d) best_d = row[c.size()], best = c;
  }
  return best;
}

Scene parse_scene(const std::string& text, const std::string& source,
                  const std::vector<std::string>& overrides, const Registry& registry) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
  Scene s = read_table(std::move(root), source, overrides, registry);
  s.text = text, s.overrides = overrides;
  return s;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides,
                 const Registry& registry) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(fmt::format("{}: cannot read the scene file: it is a directory", path));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open the scene file", path));
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(fmt::format("{}: cannot read the scene file", path));
  return parse_scene(buffer.str(), path, overrides, registry);
}

long scene_particles(const Scene& scene) {
  long total = 0;
  for (const auto& b : scene.blocks) total += b.particles();
  return total;
}

double run_memory_estimate(long particles) {
  return double(particles) * kRunBytesPerParticle;
}

double machine_memory() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? double(pages) * double(page) : kInf;
}

ParticleSet make_particles(const Scene& scene) {
  const long total = scene_particles(scene);
  if (total == 0)
    throw InputError(fmt::format("{}: the scene has no [[block]] (and no --init file)", scene.source));
  if (const double need = run_memory_estimate(total), have = machine_memory(); need > have)
    throw InputError(
        fmt::format("{}: {} particles need about {:.1f} GiB to run, more than this machine's "
                    "{:.1f} GiB of memory",
                    scene.source, total, need / double(1L << 30), have / double(1L << 30)));
  ParticleSet p(static_cast<std::size_t>(total));
  // The kind column only where some particle is not fluid (ParticleSet::kinds()).
  float* kind = std::any_of(scene.blocks.begin(), scene.blocks.end(),
                            [](const Block& b) { return b.kind != Kind::kFluid; })
                    ? p.column(p.add_column(ParticleSet::kKindColumn)).data()
                    : nullptr;
  std::size_t i = 0;
  for (std::size_t n = 0; n < scene.blocks.size(); ++n) {
    const Block& b = scene.blocks[n];
    // The jitter's generator is seeded by the block's index, and its doubles are built from the raw
    // 32-bit draws (the standard distributions differ between library implementations), so a scene's
    // particles are the same everywhere.
    std::mt19937 rng(std::uint32_t(n + 1));
    auto offset = [&] {
      return b.jitter > 0.0 ? b.jitter * (2.0 * double(rng()) / 4294967296.0 - 1.0) : 0.0;
    };
    // The offsets of a cell's particles, in spacings (Block).
    static constexpr double kCubic[1][3] = {{0.5, 0.5, 0.5}};
    static constexpr double kFcc[4][3] = {
        {0.25, 0.25, 0.25}, {0.75, 0.75, 0.25}, {0.75, 0.25, 0.75}, {0.25, 0.75, 0.75}};
    const auto* in_cell = b.lattice == Lattice::kFcc ? kFcc : kCubic;
    for (long kz = 0; kz < b.count[2]; ++kz)
      for (long ky = 0; ky < b.count[1]; ++ky)
        for (long kx = 0; kx < b.count[0]; ++kx)
          for (long c = 0; c < b.per_cell(); ++c, ++i) {
            p.x[i] = float(b.min[0] + (double(kx) + in_cell[c][0] + offset()) * b.spacing);
            p.y[i] = float(b.min[1] + (double(ky) + in_cell[c][1] + offset()) * b.spacing);
            p.z[i] = float(b.min[2] + (double(kz) + in_cell[c][2] + offset()) * b.spacing);
            p.vx[i] = float(b.velocity[0]);
            p.vy[i] = float(b.velocity[1]);
            p.vz[i] = float(b.velocity[2]);
            if (kind) kind[i] = float(std::uint8_t(b.kind));
          }
  }
  return p;
}

External external_of(const Scene& s) {
  External e;
  for (int k = 0; k < 3; ++k) {
    e.gravity[k] = float(s.gravity[k]);
    e.box_min[k] = float(s.domain_min[k]);
    e.box_max[k] = float(s.domain_max[k]);
  }
  e.walls = s.walls;
  e.periodic = s.periodic;
  e.wall_stiffness = float(s.wall_stiffness);
  e.wall_damping = float(s.wall_damping);
  e.wall_particles = e.any_walls() && s.wall_particles;
  e.boundary_mass = s.boundary_mass.value_or(0.0);
  return e;
}

}  // namespace forcelab
