#include "core/csv_io.h"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <utility>
#include <vector>

#include <fmt/core.h>

#include "core/error.h"

namespace forcelab {

namespace {

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t b = 0;
  while (true) {
    const std::size_t e = line.find(',', b);
    std::string f = line.substr(b, e == std::string::npos ? std::string::npos : e - b);
    const auto first = f.find_first_not_of(" \t\r"), last = f.find_last_not_of(" \t\r");
    out.push_back(first == std::string::npos ? "" : f.substr(first, last - first + 1));
    if (e == std::string::npos) return out;
    b = e + 1;
  }
}

}  // namespace

OutputFile open_output(const std::string& path) {
  OutputFile f(std::fopen(path.c_str(), "w"), std::fclose);
  if (!f) throw InputError(fmt::format("{}: cannot open for writing", path));
  return f;
}

void create_output_folder(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(fmt::format("{}: cannot create the folder ({})", dir, ec.message()));
}

ParticleSet read_particles_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the particle file", path));
  std::string line;
  if (!std::getline(in, line)) throw InputError(fmt::format("{}: empty file, expected a header x,y,z", path));
  const auto header = split_fields(line);
  const std::vector<std::string> pos = {"x", "y", "z"}, posvel = {"x", "y", "z", "vx", "vy", "vz"};
  if (header != pos && header != posvel)
    throw InputError(fmt::format("{}:1: header '{}': expected 'x,y,z' or 'x,y,z,vx,vy,vz'", path, line));
  const std::size_t columns = header.size();

  std::vector<std::array<double, 6>> rows;
  for (long number = 2; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto fields = split_fields(line);
    if (fields.size() != columns)
      throw InputError(fmt::format("{}:{}: {} values, expected {}", path, number, fields.size(), columns));
    std::array<double, 6> row{};
    for (std::size_t k = 0; k < columns; ++k) {
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(fields[k].c_str(), &end);
      if (fields[k].empty() || *end || errno == ERANGE || !std::isfinite(v))
        throw InputError(
            fmt::format("{}:{}: {} = '{}': expected a finite number", path, number, header[k], fields[k]));
      row[k] = v;
    }
    rows.push_back(row);
  }
  if (in.bad()) throw InputError(fmt::format("{}: read error", path));
  return particles_from_rows(rows, path);
}

ParticleSet particles_from_rows(const std::vector<std::array<double, 6>>& rows, const std::string& source) {
  if (rows.empty()) throw InputError(fmt::format("{}: no particles", source));
  constexpr const char* names[6] = {"x", "y", "z", "vx", "vy", "vz"};
  ParticleSet p(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (int k = 0; k < 6; ++k) {
      const double v = rows[i][std::size_t(k)];
      if (!std::isfinite(v) || !std::isfinite(float(v)))
        throw InputError(
            fmt::format("{}: particle {}: {} = {:g}: expected a finite number within float's range", source,
                        i, names[k], v));
    }
    p.x[i] = float(rows[i][0]), p.y[i] = float(rows[i][1]), p.z[i] = float(rows[i][2]);
    p.vx[i] = float(rows[i][3]), p.vy[i] = float(rows[i][4]), p.vz[i] = float(rows[i][5]);
  }
  return p;
}

void require_finite(const ParticleSet& p, const std::string& path) {
  const std::size_t hd = p.find_column("density"), hp = p.find_column("pressure");
  const std::pair<const char*, const Column*> columns[] = {{"x", &p.x},   {"y", &p.y},   {"z", &p.z},
                                                           {"vx", &p.vx}, {"vy", &p.vy}, {"vz", &p.vz},
                                                           {"ax", &p.ax}, {"ay", &p.ay}, {"az", &p.az}};
  auto refuse = [&](std::size_t i, const char* what) {
    throw NumericalError(fmt::format(
        "{}: not written: particle {} has a non-finite {} (the state is not valid)", path, p.id[i], what));
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (const auto& [name, c] : columns)
      if (!std::isfinite((*c)[i])) refuse(i, name);
    if (hd != ParticleSet::npos && !std::isfinite(p.column(hd)[i])) refuse(i, "density");
    if (hp != ParticleSet::npos && !std::isfinite(p.column(hp)[i])) refuse(i, "pressure");
  }
}

void write_state_csv(const std::string& path, const ParticleSet& p) {
  require_finite(p, path);  // before the file is opened
  const std::size_t hd = p.find_column("density"), hp = p.find_column("pressure"), hk = p.kinds();
  const OutputFile f = open_output(path);
  fmt::print(f.get(), "id,x,y,z,vx,vy,vz,ax,ay,az,density,pressure,kind\n");
  for (std::uint32_t i : p.index_by_id()) {
    const float rho = hd == ParticleSet::npos ? 0.0f : p.column(hd)[i];
    const float pr = hp == ParticleSet::npos ? 0.0f : p.column(hp)[i];
    const int kind = hk == ParticleSet::npos ? 0 : int(p.column(hk)[i]);
    // 9 significant digits round-trip a float exactly.
    fmt::print(
        f.get(), "{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{}\n",
        p.id[i], p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.ax[i], p.ay[i], p.az[i], rho, pr, kind);
  }
  if (std::ferror(f.get())) throw InputError(fmt::format("{}: write error", path));
}

DiagnosticsWriter::DiagnosticsWriter(const std::string& path) : path_(path), file_(open_output(path)) {
  for (std::size_t c = 0; c < kDiagnosticsColumns.size(); ++c)
    fmt::print(file_.get(), "{}{}", c ? "," : "", kDiagnosticsColumns[c].name);
  fmt::print(file_.get(), "\n");
}

void DiagnosticsWriter::write(long step, double time, double dt, const Diagnostics& d) {
  const DiagnosticsRow row = diagnostics_row(step, time, dt, d);
  for (double v : row)
    if (!std::isfinite(v))
      throw NumericalError(fmt::format("{}: step {} not written: a non-finite diagnostic", path_, step));
  std::string line = fmt::format("{}", step);
  for (std::size_t c = 1; c < row.size(); ++c)
    line += fmt::format(",{:.{}g}", row[c], kDiagnosticsColumns[c].digits);
  fmt::print(file_.get(), "{}\n", line);
  if (std::ferror(file_.get())) throw InputError(fmt::format("{}: write error", path_));
}

}  // namespace forcelab
