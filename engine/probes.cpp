#include "engine/probes.h"

#include <algorithm>
#include <cmath>

#include <fmt/core.h>

#include "core/error.h"

namespace forcelab {

std::vector<std::string> probe_columns(const std::vector<Probe>& probes) {
  std::vector<std::string> names;
  for (const Probe& p : probes)
    if (p.kind == Probe::Kind::kHeight)
      names.push_back(p.name + ".height");
    else
      for (const char* field : {"pressure", "density", "vx", "vy", "vz", "fraction"})
        names.push_back(p.name + "." + field);
  return names;
}

void require_probes(Simulation& sim, const std::vector<Probe>& probes) {
  if (probes.empty()) return;
  const Vec3f x{float(probes.front().at[0]), float(probes.front().at[1]), float(probes.front().at[2])};
  if (!sim.sample(x))
    throw InputError(fmt::format("[[probe]]: model {} offers no interpolation of its fields for probes",
                                 sim.model().name()));
}

namespace {

// The free surface's height above the floor on the vertical line through (x, y) (probes.h).
double surface_height(Simulation& sim, const Probe& probe) {
  const double top = sim.external().box_max[2], step = 0.25 * sim.model().interaction_radius();
  auto fraction = [&](double z) {
    return sim.sample({float(probe.at[0]), float(probe.at[1]), float(z)})->fraction;
  };
  // From a step above the floor: at the floor's face itself half the kernel lies in the wall.
  double below = std::min(probe.floor + step, top), f_below = fraction(below);
  if (f_below < 0.5) return 0.0;
  for (double z = below + step; z < top + 0.5 * step; z += step) {
    const double at = std::min(z, top), f = fraction(at);
    if (f < 0.5) return below + (at - below) * (f_below - 0.5) / (f_below - f) - probe.floor;
    below = at, f_below = f;
  }
  return top - probe.floor;
}

}  // namespace

std::vector<double> measure_probes(Simulation& sim, const std::vector<Probe>& probes) {
  std::vector<double> values;
  for (const Probe& p : probes) {
    if (p.kind == Probe::Kind::kHeight) {
      values.push_back(surface_height(sim, p));
      continue;
    }
    const auto s = sim.sample({float(p.at[0]), float(p.at[1]), float(p.at[2])});
    if (!s) throw InputError(fmt::format("[[probe]]: model {} offers no interpolation", sim.model().name()));
    values.insert(values.end(),
                  {s->pressure, s->density, s->velocity[0], s->velocity[1], s->velocity[2], s->fraction});
  }
  return values;
}

ProbeWriter::ProbeWriter(const std::string& path, const std::vector<Probe>& probes)
    : path_(path), file_(open_output(path)) {
  fmt::print(file_.get(), "step,time");
  for (const auto& name : probe_columns(probes)) fmt::print(file_.get(), ",{}", name);
  fmt::print(file_.get(), "\n");
}

void ProbeWriter::write(long step, double time, const std::vector<double>& values) {
  std::string line = fmt::format("{},{:.17g}", step, time);
  for (double v : values) {
    if (!std::isfinite(v))
      throw NumericalError(fmt::format("{}: step {} not written: a non-finite probe value", path_, step));
    line += fmt::format(",{:.9g}", v);
  }
  fmt::print(file_.get(), "{}\n", line);
  if (std::ferror(file_.get())) throw InputError(fmt::format("{}: write error", path_));
}

}  // namespace forcelab
