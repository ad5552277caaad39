#include "autogdm/formats/number_format.hpp"

#include <charconv>
#include <cmath>

#include "autogdm/formats/error.hpp"

namespace autogdm {

std::string format_number(double value) {
  // Shortest form that reads back as the same double.
  char buffer[64];
  char* end = std::to_chars(buffer, buffer + sizeof buffer, value).ptr;
  return std::string(buffer, end);
}

std::string format_significant(double value, int digits) {
  char buffer[64];
  char* end =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, digits).ptr;
  return std::string(buffer, end);
}

double parse_double(std::string_view text, std::string_view what) {
  std::string_view trimmed = text;
  if (!trimmed.empty() && trimmed.front() == '+') trimmed.remove_prefix(1);
  double value = 0;
  auto [end, ec] = std::from_chars(trimmed.data(), trimmed.data() + trimmed.size(), value);
  if (ec != std::errc() || end != trimmed.data() + trimmed.size() || trimmed.empty() ||
      !std::isfinite(value)) {
    throw Error(std::string(what) + ": '" + std::string(text) + "' is not a number");
  }
  return value;
}

long long parse_integer(std::string_view text, std::string_view what) {
  std::string_view trimmed = text;
  if (!trimmed.empty() && trimmed.front() == '+') trimmed.remove_prefix(1);
  long long value = 0;
  auto [end, ec] = std::from_chars(trimmed.data(), trimmed.data() + trimmed.size(), value);
  if (ec != std::errc() || end != trimmed.data() + trimmed.size() || trimmed.empty()) {
    throw Error(std::string(what) + ": '" + std::string(text) + "' is not an integer");
  }
  return value;
}

std::string format_duration(double s) {
  if (s < 90) return format_significant(s, 2) + " s";
  if (s < 5400) return format_significant(s / 60, 2) + " min";
  return format_significant(s / 3600, 2) + " h";
}

}  // namespace autogdm
