#include "domain/utf8.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace imucal::utf8 {
namespace {

// RFC 3629's well-formed sequences, and the ill-formed ones of its section 10 and
// of the Unicode Standard's table 3-7.
TEST(Utf8Test, FindsTheFirstByteOfNoWellFormedSequence) {
  const struct {
    std::string text;
    std::optional<std::size_t> first_invalid;
  } cases[] = {
      {"", std::nullopt},
      {"plain ASCII", std::nullopt},
      {"\xC3\xA9t\xC3\xA9", std::nullopt},            // été
      {"\xE6\xB5\x8B\xE8\xAF\x95", std::nullopt},     // 测试
      {"\xF0\x9F\x91\x8D", std::nullopt},             // U+1F44D
      {"\xF4\x8F\xBF\xBF", std::nullopt},             // U+10FFFF, the last
      {"a\x80", 1},                                   // a lone continuation byte
      {"ab\xC3", 2},                                  // cut short
      {"\xE6\xB5", 0},                                // cut short
      {"\xC0\xAF", 0},                                // overlong '/'
      {"\xE0\x80\xAF", 0},                            // overlong '/'
      {"\xED\xA0\x80", 0},                            // a surrogate, U+D800
      {"\xF4\x90\x80\x80", 0},                        // above U+10FFFF
      {"\xF5\x80\x80\x80", 0},
      {"ok \xFF", 3},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(FirstInvalid(c.text), c.first_invalid) << ::testing::PrintToString(c.text);
  }
}

TEST(Utf8Test, ReplacesEachInvalidByte) {
  EXPECT_EQ(Valid("caf\xC3\xA9"), "caf\xC3\xA9");
  EXPECT_EQ(Valid("a\xFF" "b"), "a\xEF\xBF\xBD" "b");
  EXPECT_EQ(Valid("\xE6\xB5"), "\xEF\xBF\xBD\xEF\xBF\xBD");
  EXPECT_FALSE(FirstInvalid(Valid("\xC0\xAF\xED\xA0\x80 and \x80")));
}

// Cuts that a line break may take: between characters, never inside one.
TEST(Utf8Test, CutsBetweenCharactersAsAReaderSeesThem) {
  const struct {
    std::string text;
    std::vector<std::size_t> cuts;
  } cases[] = {
      {"", {0}},
      {"ab", {0, 1, 2}},
      {"\xC3\xA9\xC3\xA9", {0, 2, 4}},                              // éé, precomposed
      {"e\xCC\x81x", {0, 3, 4}},                                    // e + U+0301, x
      {"\xE6\xB5\x8B\xE8\xAF\x95", {0, 3, 6}},                      // 测试
      {"\xF0\x9F\x91\x8D\xF0\x9F\x8F\xBDz", {0, 8, 9}},             // thumbs up, skin tone
      {"\xF0\x9F\x91\xA9\xE2\x80\x8D\xF0\x9F\x92\xBB!", {0, 11, 12}},  // woman, ZWJ, laptop
      {"\xE2\x9D\xA4\xEF\xB8\x8F.", {0, 6, 7}},                     // heart, VS16
  };
  for (const auto& c : cases) {
    EXPECT_EQ(CharacterBoundaries(c.text), c.cuts) << ::testing::PrintToString(c.text);
  }
}

}  // namespace
}  // namespace imucal::utf8
