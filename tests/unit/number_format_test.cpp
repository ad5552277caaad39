#include "autogdm/formats/number_format.hpp"

#include <gtest/gtest.h>

#include <clocale>
#include <locale>

#include "autogdm/formats/error.hpp"

namespace autogdm {

TEST(NumberFormat, ShortAndExact) {
  EXPECT_EQ(format_number(3 / 10.0), "0.3");
  EXPECT_EQ(format_number(10.0), "10");
  EXPECT_EQ(format_number(-2.5), "-2.5");
  EXPECT_EQ(format_number(1e-7), "1e-07");
  double precise = 0.123456789012345;
  EXPECT_EQ(parse_double(format_number(precise), "x"), precise);
}

TEST(NumberFormat, RejectsGarbage) {
  EXPECT_THROW(parse_double("1,5", "--cell"), Error);
  EXPECT_THROW(parse_double("", "--cell"), Error);
  EXPECT_THROW(parse_double("nan", "--cell"), Error);
  EXPECT_THROW(parse_integer("3.5", "--rooms"), Error);
  try {
    parse_double("0,1", "--cell");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--cell: '0,1' is not a number"), std::string::npos);
  }
}

// A user with a decimal-comma locale must get the same numbers.
TEST(NumberFormat, IgnoresDecimalCommaLocale) {
  const char* name = "de_DE.UTF-8";
  ASSERT_NE(std::setlocale(LC_ALL, name), nullptr)
      << "locale " << name << " is missing; scripts/setup.sh generates it";
  std::locale::global(std::locale(name));
  EXPECT_EQ(format_number(0.25), "0.25");
  EXPECT_EQ(parse_double("0.25", "x"), 0.25);
  std::setlocale(LC_ALL, "C");
  std::locale::global(std::locale::classic());
}

}  // namespace autogdm
