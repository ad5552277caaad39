#include "foam_fields.hpp"

#include <cctype>
#include <charconv>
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

 private:
  const std::string& t_;
  const std::filesystem::path& path_;
  size_t p_ = 0;
};

template <int N>
std::vector<std::array<double, N>> read_field(const std::filesystem::path& path, size_t cells) {
  std::string text = read_file_bytes(path);
  Cursor c(text, path);
  c.seek_internal_field();
  std::vector<std::array<double, N>> out;
  if (c.starts("uniform")) {
    std::array<double, N> v{};
    for (int k = 0; k < N; ++k) v[size_t(k)] = c.number();
    out.assign(cells, v);
    return out;
  }
  if (!c.starts("nonuniform")) c.fail("internalField is neither uniform nor nonuniform");
  c.starts(N == 3 ? "List<vector>" : "List<scalar>");
  double count = c.number();
  if (count < 0 || count > 1e9) c.fail("implausible list length");
  out.resize(size_t(count));
  for (auto& v : out) {
    for (int k = 0; k < N; ++k) v[size_t(k)] = c.number();
  }
  return out;
}

}  // namespace

std::vector<std::array<double, 3>> read_foam_vectors(const std::filesystem::path& path,
                                                     size_t cells) {
  return read_field<3>(path, cells);
}

std::vector<double> read_foam_scalars(const std::filesystem::path& path, size_t cells) {
  std::vector<double> out;
  for (const auto& v : read_field<1>(path, cells)) out.push_back(v[0]);
  return out;
}

}  // namespace autogdm
