#include "api/versioned_cache.h"

#include <string>

#include <gtest/gtest.h>

namespace imucal {
namespace {

TEST(VersionedCacheTest, ServesAValueUntilTheVersionChanges) {
  VersionedCache<std::string> cache(8);
  cache.Put(1, "SIM1", "body at 1");
  EXPECT_EQ(cache.Get(1, "SIM1"), "body at 1");
  EXPECT_EQ(cache.Get(1, "SIM2"), std::nullopt);
  EXPECT_EQ(cache.Get(2, "SIM1"), std::nullopt) << "a newer version must empty the cache";
  EXPECT_EQ(cache.Get(1, "SIM1"), std::nullopt) << "an older version must not bring it back";
}

TEST(VersionedCacheTest, KeepsNothingComputedAtAnOlderVersion) {
  VersionedCache<std::string> cache(8);
  // A request read version 1, another then saw version 2 before the first stored.
  EXPECT_EQ(cache.Get(2, "SIM1"), std::nullopt);
  cache.Put(1, "SIM1", "stale");
  EXPECT_EQ(cache.Get(2, "SIM1"), std::nullopt);
  cache.Put(3, "SIM1", "fresh");
  EXPECT_EQ(cache.Get(3, "SIM1"), "fresh");
}

TEST(VersionedCacheTest, RemembersTheLastValueOfAKeyAcrossVersions) {
  VersionedCache<std::string> cache(8);
  EXPECT_EQ(cache.LastKnown("SIM1"), std::nullopt);
  cache.Put(1, "SIM1", "at 1");
  cache.Put(2, "SIM1", "at 2");
  EXPECT_EQ(cache.Get(3, "SIM1"), std::nullopt);
  EXPECT_EQ(cache.LastKnown("SIM1"), "at 2") << "a new version must not forget it";
  cache.Put(2, "SIM1", "late");  // computed before version 3 was seen
  EXPECT_EQ(cache.LastKnown("SIM1"), "at 2");
  EXPECT_EQ(cache.LastKnown("SIM2"), std::nullopt);
}

TEST(VersionedCacheTest, StaysWithinItsBound) {
  VersionedCache<int> cache(2);
  cache.Put(1, "a", 1);
  cache.Put(1, "b", 2);
  EXPECT_EQ(cache.Get(1, "b"), 2);
  cache.Put(1, "c", 3);  // full: emptied, then c
  EXPECT_EQ(cache.Get(1, "a"), std::nullopt);
  EXPECT_EQ(cache.Get(1, "b"), std::nullopt);
  EXPECT_EQ(cache.Get(1, "c"), 3);
  cache.Put(1, "c", 4);  // a key already there replaces its value without emptying
  cache.Put(1, "d", 5);
  EXPECT_EQ(cache.Get(1, "c"), 4);
  EXPECT_EQ(cache.Get(1, "d"), 5);
}

}  // namespace
}  // namespace imucal
