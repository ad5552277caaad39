#pragma once

#include <string>
#include <string_view>

namespace autogdm {

// Numbers written and read with std::to_chars / std::from_chars, which ignore the process locale:
// a user with a decimal-comma locale gets the same files as everyone else.
std::string format_number(double value);
// For messages: `digits` significant digits.
std::string format_significant(double value, int digits);
// "42 s", "3.5 min", "2.1 h": a duration for progress lines (ETAs).
std::string format_duration(double seconds);
double parse_double(std::string_view text, std::string_view what);
long long parse_integer(std::string_view text, std::string_view what);

}  // namespace autogdm
