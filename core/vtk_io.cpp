#include "core/vtk_io.h"

#include <cstdio>

#include <fmt/core.h>

#include "core/csv_io.h"
#include "core/error.h"

namespace forcelab {

namespace {

std::string frame_name(std::size_t n) {
  return fmt::format("frame_{:05d}.vtp", n);
}

}  // namespace

VtkWriter::VtkWriter(std::string dir) : dir_(std::move(dir)) {
  create_output_folder(dir_);
}

void VtkWriter::write(const ParticleSet& p, double time) {
  const std::size_t n = p.size();
  const std::vector<std::uint32_t> order = p.index_by_id();
  const std::size_t hd = p.find_column("density"), hp = p.find_column("pressure");
  {
    const OutputFile f = open_output(dir_ + "/" + frame_name(times_.size()));
    std::FILE* o = f.get();
    fmt::print(
        o,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    fmt::print(o, "<PolyData>\n<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\">\n", n, n);
    // 9 significant digits round-trip a float exactly.
    auto array = [&](const char* type, const char* name, int components, auto&& value) {
      fmt::print(o, "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">\n", type,
                 name, components);
      for (std::uint32_t i : order) value(i);
      fmt::print(o, "</DataArray>\n");
    };
    fmt::print(o, "<Points>\n");
    array("Float32", "position", 3,
          [&](std::uint32_t i) { fmt::print(o, "{:.9g} {:.9g} {:.9g}\n", p.x[i], p.y[i], p.z[i]); });
    fmt::print(o, "</Points>\n<PointData Scalars=\"density\" Vectors=\"velocity\">\n");
    array("Float32", "velocity", 3,
          [&](std::uint32_t i) { fmt::print(o, "{:.9g} {:.9g} {:.9g}\n", p.vx[i], p.vy[i], p.vz[i]); });
    for (auto [name, h] : {std::pair{"density", hd}, std::pair{"pressure", hp}})
      array("Float32", name, 1, [&](std::uint32_t i) {
        fmt::print(o, "{:.9g}\n", h == ParticleSet::npos ? 0.0f : p.column(h)[i]);
      });
    array("UInt32", "id", 1, [&](std::uint32_t i) { fmt::print(o, "{}\n", p.id[i]); });
    fmt::print(o, "</PointData>\n<Verts>\n");
    fmt::print(o, "<DataArray type=\"UInt32\" Name=\"connectivity\" format=\"ascii\">\n");
    for (std::size_t k = 0; k < n; ++k) fmt::print(o, "{}\n", k);
    fmt::print(o, "</DataArray>\n<DataArray type=\"UInt32\" Name=\"offsets\" format=\"ascii\">\n");
    for (std::size_t k = 1; k <= n; ++k) fmt::print(o, "{}\n", k);
    fmt::print(o, "</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    if (std::ferror(o)) throw InputError(fmt::format("{}: write error", dir_));
  }
  times_.push_back(time);
  const OutputFile c = open_output(dir_ + "/run.pvd");
  fmt::print(c.get(),
             "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
  for (std::size_t k = 0; k < times_.size(); ++k)
    fmt::print(c.get(), "<DataSet timestep=\"{:.17g}\" part=\"0\" file=\"{}\"/>\n", times_[k], frame_name(k));
  fmt::print(c.get(), "</Collection>\n</VTKFile>\n");
  if (std::ferror(c.get())) throw InputError(fmt::format("{}: write error", dir_));
}

}  // namespace forcelab
