#pragma once

// The messages between autogdm bench and autogdm-plugin-host, the process a lib: plug-in runs in
// (docs/controller-protocol.md, "lib:"), on the pipes or through shared memory (host_mailbox.hpp).
// Each message: a tag byte, a little-endian u32 payload length (at most kMaxMessage), the payload.
// Host to bench: 'H' hello (abi u32, name, parameters_json, has_parameters u8), 'O' created, 'C'
// commands (the step's sequence number u32, count i32, then vx, vy f64 each), 'E' error (text).
// Bench to host: 'B' begin (the run info, params_json), 'S' step (a sequence number u32, the
// observations), 'X' end.

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>

namespace autogdm::host {

inline constexpr uint32_t kMaxMessage = 16u << 20;

class Writer {
 public:
  explicit Writer(char tag) { restart(tag); }
  // Starts a new message, keeping the buffer's memory (one allocation for a whole run's steps).
  Writer& restart(char tag) {
    buffer_.assign(5, '\0');
    buffer_[0] = tag;
    return *this;
  }
  Writer& u8(uint8_t v) { return raw(&v, 1); }
  Writer& i32(int32_t v) { return raw(&v, 4); }
  Writer& u32(uint32_t v) { return raw(&v, 4); }
  Writer& u64(uint64_t v) { return raw(&v, 8); }
  Writer& f64(double v) { return raw(&v, 8); }
  Writer& str(const std::string& s) {
    u32(uint32_t(s.size()));
    buffer_ += s;
    return *this;
  }
  // The framed message (tag, length, payload).
  const std::string& finish() {
    uint32_t n = uint32_t(buffer_.size() - 5);
    std::memcpy(buffer_.data() + 1, &n, 4);
    return buffer_;
  }

 private:
  Writer& raw(const void* p, size_t n) {
    buffer_.append(static_cast<const char*>(p), n);
    return *this;
  }
  std::string buffer_;
};

// Reads a payload; throws std::runtime_error when it is shorter than what is read from it.
class Reader {
 public:
  explicit Reader(std::string_view payload) : p_(payload.data()), end_(p_ + payload.size()) {}
  uint8_t u8() { return get<uint8_t>(); }
  int32_t i32() { return get<int32_t>(); }
  uint32_t u32() { return get<uint32_t>(); }
  uint64_t u64() { return get<uint64_t>(); }
  double f64() { return get<double>(); }
  std::string str() {
    uint32_t n = u32();
    if (size_t(end_ - p_) < n) throw std::runtime_error("a message is shorter than it says");
    std::string s(p_, n);
    p_ += n;
    return s;
  }
  bool done() const { return p_ == end_; }

 private:
  template <class T>
  T get() {
    if (size_t(end_ - p_) < sizeof(T)) throw std::runtime_error("a message is cut short");
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  const char* p_;
  const char* end_;
};

}  // namespace autogdm::host
