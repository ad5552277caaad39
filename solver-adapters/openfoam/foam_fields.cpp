#include "foam_fields.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"

namespace autogdm {
namespace {

class Cursor {
 public:
  Cursor(const std::string& text, const std::filesystem::path& path) : t_(text), path_(path) {}
  void skip() {
    while (p_ < t_.size() &&
           (std::isspace(static_cast<unsigned char>(t_[p_])) || t_[p_] == '(' || t_[p_] == ')'))
      ++p_;
  }
  double number() {
    skip();
    double v = 0;
    auto [end, ec] = std::from_chars(t_.data() + p_, t_.data() + t_.size(), v);
    if (ec != std::errc()) fail("expected a number");
    p_ = size_t(end - t_.data());
    return v;
  }
  void expect(char c) {
    while (p_ < t_.size() && std::isspace(static_cast<unsigned char>(t_[p_]))) ++p_;
    if (p_ >= t_.size() || t_[p_] != c) fail(std::string("expected '") + c + "'");
    ++p_;
  }
  bool starts(const std::string& word) {
    while (p_ < t_.size() && std::isspace(static_cast<unsigned char>(t_[p_]))) ++p_;
    if (t_.compare(p_, word.size(), word) != 0) return false;
    p_ += word.size();
    return true;
  }
  void seek_internal_field() {
    size_t at = t_.find("internalField");
    if (at == std::string::npos) fail("no internalField");
    p_ = at + 13;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(path_.string() + ": " + what + " at byte " + std::to_string(p_));
  }
  size_t position() const { return p_; }
  size_t remaining() const { return t_.size() - p_; }
  // A list of `count` items of at least `bytes_each` bytes must fit in the rest of the file:
  // checked before anything is allocated for it.
  void check_length(double count, size_t bytes_each) const {
    if (count < 0 || count != std::floor(count)) fail("implausible list length");
    if (count * double(bytes_each) > double(remaining()))
      fail("list length " + std::to_string((long long)count) + " exceeds the file");
  }
  // `bytes` raw bytes from after the next '(' (a binary list's data), then its ')'.
  const char* binary_block(size_t bytes) {
    expect('(');
    if (t_.size() - p_ < bytes + 1) fail("binary list truncated");
    const char* data = t_.data() + p_;
    p_ += bytes;
    if (t_[p_] != ')') fail("binary list longer than its length");
    ++p_;
    return data;
  }
  void seek(size_t at) { p_ = at; }
  void skip_comments() {
    for (;;) {
      while (p_ < t_.size() && std::isspace(static_cast<unsigned char>(t_[p_]))) ++p_;
      if (t_.compare(p_, 2, "//") != 0) return;
      size_t eol = t_.find('\n', p_);
      p_ = eol == std::string::npos ? t_.size() : eol + 1;
    }
  }

 private:
  const std::string& t_;
  const std::filesystem::path& path_;
  size_t p_ = 0;
};

// What the FoamFile header says of the data's encoding: ASCII, or binary with labels of 4 or 8
// bytes and scalars of 8 (OpenFOAM's `arch "LSB;label=32;scalar=64"`).
struct Encoding {
  bool binary = false;
  size_t label_bytes = 4;
  size_t header_end = 0;  // just past the header's closing brace; 0 without a header
};

Encoding encoding(const std::string& text, const Cursor& c) {
  Encoding e;
  size_t header = text.find("FoamFile");
  if (header == std::string::npos) return e;
  size_t end = text.find('}', header);
  if (end == std::string::npos) c.fail("unterminated FoamFile header");
  e.header_end = end + 1;
  std::string h = text.substr(header, end - header);
  auto value = [&](const std::string& key) {  // a word, or a quoted string such as arch's
    size_t at = h.find(key);
    if (at == std::string::npos) return std::string();
    at = h.find_first_not_of(" \t\n", at + key.size());
    if (at == std::string::npos) return std::string();
    size_t stop = h[at] == '"' ? h.find('"', ++at) : h.find_first_of("; \t\n", at);
    return h.substr(at, stop == std::string::npos ? std::string::npos : stop - at);
  };
  std::string format = value("format");
  if (format.empty() || format == "ascii") return e;
  if (format != "binary") c.fail("unknown format '" + format + "'");
  e.binary = true;
  std::string arch = value("arch");
  if (arch.find("MSB") != std::string::npos) c.fail("big-endian binary data is not supported");
  if (arch.find("label=64") != std::string::npos) e.label_bytes = 8;
  if (!arch.empty() && arch.find("scalar=64") == std::string::npos)
    c.fail("binary scalars other than 64-bit are not supported (arch " + arch + ")");
  return e;
}

// A list of N-component values from the cursor on: its length, then the values.
template <int N>
std::vector<std::array<double, N>> read_list(Cursor& c, const Encoding& e) {
  double count = c.number();
  // ASCII: a number and a separator at the least per value.
  c.check_length(count, e.binary ? N * sizeof(double) : 2 * N);
  std::vector<std::array<double, N>> out(static_cast<size_t>(count));
  if (e.binary) {
    size_t bytes = out.size() * N * sizeof(double);
    if (bytes) std::memcpy(out.data(), c.binary_block(bytes), bytes);  // array<double, N>: packed
    return out;
  }
  for (auto& v : out) {
    for (int k = 0; k < N; ++k) v[size_t(k)] = c.number();
  }
  return out;
}

template <int N>
std::vector<std::array<double, N>> read_field(const std::filesystem::path& path, size_t cells) {
  std::string text = read_file_bytes(path);
  Cursor c(text, path);
  Encoding e = encoding(text, c);
  c.seek_internal_field();
  if (c.starts("uniform")) {
    std::array<double, N> v{};
    for (int k = 0; k < N; ++k) v[size_t(k)] = c.number();
    return std::vector<std::array<double, N>>(cells, v);
  }
  if (!c.starts("nonuniform")) c.fail("internalField is neither uniform nor nonuniform");
  c.starts(N == 3 ? "List<vector>" : "List<scalar>");
  return read_list<N>(c, e);
}

}  // namespace

std::vector<std::array<double, 3>> read_foam_vectors(const std::filesystem::path& path,
                                                     size_t cells) {
  return read_field<3>(path, cells);
}

std::vector<long long> read_foam_labels(const std::filesystem::path& path) {
  std::string text = read_file_bytes(path);
  Cursor c(text, path);
  Encoding e = encoding(text, c);
  c.seek(e.header_end);  // a plain list file: its length after the header and banner comments
  c.skip_comments();
  double count = c.number();
  c.check_length(count, e.binary ? e.label_bytes : 2);
  std::vector<long long> out(static_cast<size_t>(count));
  if (e.binary) {
    const char* data = c.binary_block(out.size() * e.label_bytes);
    for (size_t i = 0; i < out.size(); ++i) {
      if (e.label_bytes == 8) {
        int64_t v;
        std::memcpy(&v, data + 8 * i, 8);
        out[i] = v;
      } else {
        int32_t v;
        std::memcpy(&v, data + 4 * i, 4);
        out[i] = v;
      }
      if (out[i] < 0) c.fail("expected a cell label");
    }
    return out;
  }
  for (auto& v : out) {
    double x = c.number();
    if (x < 0 || x != std::floor(x)) c.fail("expected a cell label");
    v = static_cast<long long>(x);
  }
  return out;
}

std::vector<std::array<double, 3>> read_foam_points(const std::filesystem::path& path) {
  std::string text = read_file_bytes(path);
  Cursor c(text, path);
  Encoding e = encoding(text, c);
  c.seek(e.header_end);  // a plain list file: its length after the header and banner comments
  c.skip_comments();
  return read_list<3>(c, e);
}

std::vector<double> read_foam_scalars(const std::filesystem::path& path, size_t cells) {
  std::vector<double> out;
  for (const auto& v : read_field<1>(path, cells)) out.push_back(v[0]);
  return out;
}

}  // namespace autogdm
