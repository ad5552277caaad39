#include "autogdm/formats/number_format.hpp"

#include <charconv>
#include <cmath>

#include "autogdm/formats/error.hpp"

namespace autogdm {

std::string format_number(double value) {
  // Shortest round-trip form, but snap values within 1e-9 of a 9-significant-digit decimal to it,
  // so 3 * 0.1 prints as 0.3, not 0.30000000000000004.
  char buffer[64];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 9);
  double rounded = 0;
  std::from_chars(buffer, end, rounded);
  if (std::abs(rounded - value) > 1e-9 * std::max(1.0, std::abs(value))) {
    end = std::to_chars(buffer, buffer + sizeof buffer, value).ptr;
  }
  (void)ec;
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

}  // namespace autogdm
