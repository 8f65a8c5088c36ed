#include "engine/checkpoint.h"

#include <unistd.h>
#include <zlib.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

#include <fmt/core.h>

#include "core/error.h"
#include "core/ranks.h"
#include "core/state_io.h"

namespace forcelab {

namespace {

constexpr char kMagic[] = "forcelab checkpoint\n";
constexpr std::size_t kMagicSize = sizeof kMagic - 1;

std::uint32_t crc_of(const unsigned char* data, std::size_t size) {
  uLong crc = crc32(0L, Z_NULL, 0);
  for (std::size_t at = 0; at < size;) {  // crc32 takes at most a uInt at a time
    const std::size_t part = std::min<std::size_t>(size - at, 1u << 30);
    crc = crc32(crc, data + at, uInt(part));
    at += part;
  }
  return std::uint32_t(crc);
}

}  // namespace

std::string build_fingerprint() {
  return fmt::format("forcelab {} ({})", FORCELAB_VERSION, __VERSION__);
}

namespace {
// The checkpoint file: magic, format, size, the payload and its CRC, written to a temporary beside it and
// renamed over it.
void write_file(const std::string& path, const std::vector<unsigned char>& bytes) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw InputError(fmt::format("{}: cannot open for writing", tmp));
  const std::uint32_t format = kCheckpointFormat, crc = crc_of(bytes.data(), bytes.size());
  const std::uint64_t size = bytes.size();
  bool ok = std::fwrite(kMagic, 1, kMagicSize, f) == kMagicSize &&
            std::fwrite(&format, sizeof format, 1, f) == 1 && std::fwrite(&size, sizeof size, 1, f) == 1 &&
            std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() &&
            std::fwrite(&crc, sizeof crc, 1, f) == 1;
  ok = std::fflush(f) == 0 && ok;
  ok = fsync(fileno(f)) == 0 && ok;
  ok = std::fclose(f) == 0 && ok;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(fmt::format("{}: cannot write the checkpoint", path));
  }
}

}  // namespace

void write_checkpoint(const std::string& path, const Scene& scene, const Simulation& sim) {
  StateWriter payload;
  payload.string(build_fingerprint());
  payload.string(scene.source), payload.string(scene.text);
  payload.value(std::uint64_t(scene.overrides.size()));
  for (const auto& o : scene.overrides) payload.string(o);
  sim.save(payload);  // on every rank of a distributed run; rank 0 writes the file
  collectively([&] {
    if (rank() == 0) write_file(path, payload.buffer());
  });
}

Resumed read_checkpoint(const std::string& path, const Registry& registry, bool allow_different_build) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open the checkpoint", path));
  const std::vector<unsigned char> file((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(fmt::format("{}: cannot read the checkpoint", path));
  constexpr std::size_t head = kMagicSize + sizeof(std::uint32_t) + sizeof(std::uint64_t);
  if (file.size() < kMagicSize || std::string(file.begin(), file.begin() + kMagicSize) != kMagic)
    throw InputError(fmt::format("{}: not a forcelab checkpoint", path));
  if (file.size() < head) throw InputError(fmt::format("{}: the checkpoint is truncated", path));
  std::uint32_t format;
  std::uint64_t size;
  std::memcpy(&format, file.data() + kMagicSize, sizeof format);
  std::memcpy(&size, file.data() + kMagicSize + sizeof format, sizeof size);
  if (format != kCheckpointFormat)
    throw InputError(
        fmt::format("{}: checkpoint format {}, this build reads format {}", path, format, kCheckpointFormat));
  if (size > file.size() - head || file.size() - head - size < sizeof(std::uint32_t))
    throw InputError(fmt::format("{}: the checkpoint is truncated ({} bytes of {})", path, file.size(),
                                 head + (size < file.size() ? size : 0) + sizeof(std::uint32_t)));
  if (file.size() - head - size != sizeof(std::uint32_t))
    throw InputError(fmt::format("{}: the checkpoint has {} bytes past its end", path,
                                 file.size() - head - size - sizeof(std::uint32_t)));
  const unsigned char* data = file.data() + head;
  std::uint32_t crc;
  std::memcpy(&crc, data + size, sizeof crc);
  if (crc != crc_of(data, size))
    throw InputError(fmt::format("{}: the checkpoint is corrupted (its checksum does not match)", path));

  StateReader r(data, size, path);
  const std::string build = r.string();
  if (build != build_fingerprint() && !allow_different_build)
    throw InputError(
        fmt::format("{}: written by {}, this is {}: it would not resume to the same bits "
                    "(--allow-different-build resumes it anyway)",
                    path, build, build_fingerprint()));
  const std::string source = r.string(), text = r.string();
  std::vector<std::string> overrides;
  const std::uint64_t count = r.value<std::uint64_t>();
  for (std::uint64_t k = 0; k < count; ++k) overrides.push_back(r.string());
  Scene scene = parse_scene(text, source, overrides, registry);
  Simulation sim = make_simulation(scene, registry, ParticleSet(0));
  sim.load(r);
  if (!r.done()) r.fail();
  return {std::move(scene), std::move(sim)};
}

}  // namespace forcelab
