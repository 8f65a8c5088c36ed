#include "grid/halo.h"

#include <chrono>
#include <cstddef>
#include <cstring>
#include <utility>
#include <vector>

#include "core/ranks.h"

namespace forcelab {

namespace {
// The columns' values of [begin, end), one column after another.
std::vector<float> pack(std::span<float* const> columns, std::uint32_t begin, std::uint32_t end) {
  std::vector<float> out;
  out.reserve(columns.size() * (end - begin));
  for (float* c : columns) out.insert(out.end(), c + begin, c + end);
  return out;
}
void unpack(std::span<float* const> columns, std::uint32_t begin, std::uint32_t end,
            const std::vector<float>& in) {
  const std::size_t n = end - begin;
  for (std::size_t k = 0; k < columns.size(); ++k)
    std::memcpy(columns[k] + begin, in.data() + k * n, n * sizeof(float));
}
}  // namespace

void Halo::refresh(std::span<float* const> columns) const {
  const auto start = std::chrono::steady_clock::now();
  // Up (to the rank above, from the one below), then down: each a matched exchange, so none waits forever.
  for (const auto& [to, from] : {std::pair{&above, &below}, std::pair{&below, &above}}) {
    const std::vector<float> send = pack(columns, to->send_begin, to->send_end);
    std::vector<float> receive(columns.size() * (from->receive_end - from->receive_begin));
    shift_bytes(to->rank, std::as_bytes(std::span(send)), from->rank,
                std::as_writable_bytes(std::span(receive)));
    if (from->rank >= 0) unpack(columns, from->receive_begin, from->receive_end, receive);
    if (to->rank >= 0) bytes_sent += send.size() * sizeof(float), ++messages_sent;
  }
  seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace forcelab
