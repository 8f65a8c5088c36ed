#pragma once
// StateWriter and StateReader: the binary form of a simulation's state, for checkpoints
// (engine/checkpoint.h). Values are written as their bytes (this machine's byte order: little-endian on every
// target forcelab builds for); vectors and strings with their length first. A reader that runs out of bytes,
// or finds a length that cannot be, throws InputError naming its source.
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.h"

namespace forcelab {

class StateWriter {
 public:
  void bytes(const void* data, std::size_t size) {
    const auto* b = static_cast<const unsigned char*>(data);
    buffer_.insert(buffer_.end(), b, b + size);
  }
  template <class T>
  void value(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(&v, sizeof v);
  }
  template <class T, class A>
  void vector(const std::vector<T, A>& v, std::size_t count) {  // the first count values
    value(std::uint64_t(count));
    bytes(v.data(), count * sizeof(T));
  }
  template <class T, class A>
  void vector(const std::vector<T, A>& v) {
    vector(v, v.size());
  }
  void string(const std::string& s) {
    value(std::uint64_t(s.size()));
    bytes(s.data(), s.size());
  }
  const std::vector<unsigned char>& buffer() const { return buffer_; }

 private:
  std::vector<unsigned char> buffer_;
};

class StateReader {
 public:
  StateReader(const unsigned char* data, std::size_t size, std::string source)
      : data_(data), size_(size), source_(std::move(source)) {}

  void bytes(void* out, std::size_t size) {
    if (size > size_ - at_) fail();
    std::memcpy(out, data_ + at_, size);
    at_ += size;
  }
  template <class T>
  T value() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v;
    bytes(&v, sizeof v);
    return v;
  }
  // A vector of count values, with room for `slack` more (zero) after them.
  template <class T, class A = std::allocator<T>>
  std::vector<T, A> vector(std::size_t slack = 0) {
    const std::uint64_t count = value<std::uint64_t>();
    if (count > (size_ - at_) / sizeof(T)) fail();
    std::vector<T, A> v(count + slack);
    bytes(v.data(), count * sizeof(T));
    return v;
  }
  std::string string() {
    const std::uint64_t count = value<std::uint64_t>();
    if (count > size_ - at_) fail();
    std::string s(count, '\0');
    bytes(s.data(), count);
    return s;
  }
  bool done() const { return at_ == size_; }
  [[noreturn]] void fail() const {
    throw InputError(source_ + ": the checkpoint's state ends early or holds a length that cannot be");
  }

 private:
  const unsigned char* data_;
  std::size_t size_, at_ = 0;
  std::string source_;
};

}  // namespace forcelab
