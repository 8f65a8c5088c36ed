#include "core/vtk_io.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <tuple>

#include <fmt/core.h>

#include "core/csv_io.h"
#include "core/error.h"

namespace forcelab {

namespace {

std::string frame_name(std::size_t n) {
  return fmt::format("frame_{:05d}.vtp", n);
}

// One array of the appended block: its XML attributes and its bytes.
struct Array {
  const char* type;
  const char* name;
  int components;
  std::vector<unsigned char> bytes;
};

template <class T>
Array make_array(const char* type, const char* name, int components, std::size_t count, auto&& value) {
  Array a{type, name, components, std::vector<unsigned char>(count * sizeof(T))};
  for (std::size_t k = 0; k < count; ++k) {
    const T v = value(k);
    std::memcpy(a.bytes.data() + k * sizeof(T), &v, sizeof(T));
  }
  return a;
}

}  // namespace

VtkWriter::VtkWriter(std::string dir) : dir_(std::move(dir)) {
  create_output_folder(dir_);
}

namespace {
// One .vtp of p's particles, in id order.
void write_vtp(const std::string& path, const ParticleSet& p) {
  const std::size_t n = p.size();
  std::vector<std::uint32_t> order(n);
  for (std::uint32_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return p.id[a] < p.id[b]; });
  const std::size_t hd = p.find_column("density"), hp = p.find_column("pressure");
  auto column = [&](std::size_t h, std::uint32_t i) {
    return h == ParticleSet::npos ? 0.0f : p.column(h)[i];
  };
  require_finite(p, path);

  auto xyz = [&](const Column& a, const Column& b, const Column& c) {
    return [&](std::size_t k) {
      const std::uint32_t i = order[k / 3];
      return (k % 3 == 0 ? a : k % 3 == 1 ? b : c)[i];
    };
  };
  std::vector<Array> point_data, points, verts;
  points.push_back(make_array<float>("Float32", "position", 3, 3 * n, xyz(p.x, p.y, p.z)));
  point_data.push_back(make_array<float>("Float32", "velocity", 3, 3 * n, xyz(p.vx, p.vy, p.vz)));
  for (const auto& named : {std::pair{"density", hd}, std::pair{"pressure", hp}}) {
    const std::size_t h = named.second;
    point_data.push_back(
        make_array<float>("Float32", named.first, 1, n, [&](std::size_t k) { return column(h, order[k]); }));
  }
  point_data.push_back(
      make_array<std::uint32_t>("UInt32", "id", 1, n, [&](std::size_t k) { return p.id[order[k]]; }));
  const std::size_t hk = p.kinds();
  point_data.push_back(make_array<std::uint8_t>(
      "UInt8", "kind", 1, n, [&](std::size_t k) { return std::uint8_t(column(hk, order[k])); }));
  verts.push_back(
      make_array<std::int64_t>("Int64", "connectivity", 1, n, [](std::size_t k) { return std::int64_t(k); }));
  verts.push_back(
      make_array<std::int64_t>("Int64", "offsets", 1, n, [](std::size_t k) { return std::int64_t(k + 1); }));
  {
    const OutputFile f = open_output(path);
    std::FILE* o = f.get();
    // Binary appended VTK XML: each array's bytes after the XML, each preceded by its length as a UInt64.
    fmt::print(
        o,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
        "header_type=\"UInt64\">\n<PolyData>\n<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\">\n",
        n, n);
    std::uint64_t offset = 0;
    auto declare = [&](const std::vector<Array>& arrays) {
      for (const Array& a : arrays) {
        fmt::print(o,
                   "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" "
                   "offset=\"{}\"/>\n",
                   a.type, a.name, a.components, offset);
        offset += sizeof(std::uint64_t) + a.bytes.size();
      }
    };
    fmt::print(o, "<Points>\n");
    declare(points);
    fmt::print(o, "</Points>\n<PointData Scalars=\"density\" Vectors=\"velocity\">\n");
    declare(point_data);
    fmt::print(o, "</PointData>\n<Verts>\n");
    declare(verts);
    fmt::print(o, "</Verts>\n</Piece>\n</PolyData>\n<AppendedData encoding=\"raw\">\n_");
    for (const auto* arrays : {&points, &point_data, &verts})
      for (const Array& a : *arrays) {
        const std::uint64_t size = a.bytes.size();
        std::fwrite(&size, sizeof size, 1, o);
        std::fwrite(a.bytes.data(), 1, a.bytes.size(), o);
      }
    fmt::print(o, "\n</AppendedData>\n</VTKFile>\n");
    if (std::ferror(o)) throw InputError(fmt::format("{}: write error", path));
  }
}
}  // namespace

void VtkWriter::write(const ParticleSet& p, double time) {
  const std::string name = frame_name(times_.size());
  write_vtp(dir_ + "/" + name, p);
  add_to_collection(time, name);
}

void VtkWriter::write_piece(const ParticleSet& own, double time, int rank, int ranks) {
  const std::string name = frame_name(times_.size()), stem = name.substr(0, name.size() - 4);
  auto piece = [&](int r) { return fmt::format("{}_p{}.vtp", stem, r); };
  write_vtp(dir_ + "/" + piece(rank), own);
  if (rank != 0) {
    times_.push_back(time);  // counts the frames
    return;
  }
  const std::string path = dir_ + "/" + stem + ".pvtp";
  {
    const OutputFile f = open_output(path);
    fmt::print(
        f.get(),
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PPolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
        "header_type=\"UInt64\">\n<PPolyData GhostLevel=\"0\">\n<PPoints>\n<PDataArray type=\"Float32\" "
        "Name=\"position\" NumberOfComponents=\"3\"/>\n</PPoints>\n<PPointData Scalars=\"density\" "
        "Vectors=\"velocity\">\n");
    for (const auto& [type, array, components] : {std::tuple{"Float32", "velocity", 3},
                                                  {"Float32", "density", 1},
                                                  {"Float32", "pressure", 1},
                                                  {"UInt32", "id", 1},
                                                  {"UInt8", "kind", 1}})
      fmt::print(f.get(), "<PDataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\"/>\n", type, array,
                 components);
    fmt::print(f.get(), "</PPointData>\n");
    for (int r = 0; r < ranks; ++r) fmt::print(f.get(), "<Piece Source=\"{}\"/>\n", piece(r));
    fmt::print(f.get(), "</PPolyData>\n</VTKFile>\n");
    if (std::ferror(f.get())) throw InputError(fmt::format("{}: write error", path));
  }
  add_to_collection(time, stem + ".pvtp");
}

void VtkWriter::add_to_collection(double time, const std::string& frame) {
  times_.push_back(time), frames_.push_back(frame);
  const OutputFile c = open_output(dir_ + "/run.pvd");
  fmt::print(c.get(),
             "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
  for (std::size_t k = 0; k < times_.size(); ++k)
    fmt::print(c.get(), "<DataSet timestep=\"{:.17g}\" part=\"0\" file=\"{}\"/>\n", times_[k], frames_[k]);
  fmt::print(c.get(), "</Collection>\n</VTKFile>\n");
  if (std::ferror(c.get())) throw InputError(fmt::format("{}: write error", dir_));
}

}  // namespace forcelab
