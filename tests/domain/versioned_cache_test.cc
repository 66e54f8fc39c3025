#include "domain/versioned_cache.h"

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

TEST(VersionedCacheTest, StaysWithinItsBoundByEvictingTheKeyPutLongestAgo) {
  VersionedCache<int> cache(2);
  cache.Put(1, "a", 1);
  cache.Put(1, "b", 2);
  cache.Put(1, "a", 10);  // a is now the one put last
  cache.Put(1, "c", 3);   // full: b goes, a stays
  EXPECT_EQ(cache.Get(1, "a"), 10);
  EXPECT_EQ(cache.Get(1, "b"), std::nullopt);
  EXPECT_EQ(cache.Get(1, "c"), 3);
  EXPECT_EQ(cache.LastKnown("a"), 10);
  EXPECT_EQ(cache.LastKnown("b"), std::nullopt);
  EXPECT_EQ(cache.Evictions(), 2u) << "b, from the current map and from the last-known one";
}

// Stale-if-error through an outage: more keys polled than the bound keeps the
// bound's worth of them, not none (every key beyond it used to empty the map).
TEST(VersionedCacheTest, KeepsItsBoundOfLastKnownValuesUnderManyMoreKeys) {
  constexpr int kBound = 4096, kKeys = 4200;
  VersionedCache<int> cache(kBound);
  for (int version = 1; version <= 3; ++version) {
    for (int k = 0; k < kKeys; ++k) cache.Put(version, "SIM" + std::to_string(k), version * k);
  }
  int known = 0;
  for (int k = 0; k < kKeys; ++k) known += cache.LastKnown("SIM" + std::to_string(k)).has_value();
  EXPECT_EQ(known, kBound);
  EXPECT_EQ(cache.LastKnown("SIM" + std::to_string(kKeys - 1)), 3 * (kKeys - 1));
}

}  // namespace
}  // namespace imucal
