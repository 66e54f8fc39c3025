// Number parsing of the readers: the fast path must give exactly what from_chars gives.
#include "core/number_parse.h"

#include <charconv>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

namespace imucal {
namespace {

double FromChars(const std::string& s) {
  double v = 0;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

TEST(NumberParseTest, FastPathIsBitIdenticalToFromChars) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> value(-2e3, 2e3);
  std::uniform_int_distribution<int> decimals(0, 12);
  char buf[64];
  for (int i = 0; i < 200000; ++i) {
    std::snprintf(buf, sizeof buf, "%.*f", decimals(rng), value(rng));
    double parsed = 0;
    ASSERT_TRUE(text::ParseDouble(buf, &parsed)) << buf;
    ASSERT_EQ(parsed, FromChars(buf)) << buf;
  }
}

TEST(NumberParseTest, AcceptsAndRefusesLikeADecimalField) {
  const struct {
    const char* text;
    bool ok;
    double value;
  } cases[] = {
      {"9.812345", true, 9.812345}, {"-0.000001", true, -0.000001}, {"+3", true, 3},
      {"1.", true, 1},              {".5", true, 0.5},              {"1e-3", true, 1e-3},
      {"12345678901234567890", true, 12345678901234567890.0},
      {"", false, 0},               {"-", false, 0},                {".", false, 0},
      {"+-1", false, 0},            {"1.2.3", false, 0},            {"0x10", false, 0},
      {"nan", false, 0},            {"inf", false, 0},              {"1e999", false, 0},
      {"1,5", false, 0},            {" 1", false, 0},
  };
  for (const auto& c : cases) {
    double v = 0;
    EXPECT_EQ(text::ParseDouble(c.text, &v), c.ok) << c.text;
    if (c.ok) {
      EXPECT_EQ(v, c.value) << c.text;
    }
  }
}

}  // namespace
}  // namespace imucal
