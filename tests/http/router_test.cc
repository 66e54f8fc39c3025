// Route matching, case by case: templates, parameters decoded per segment, 404
// and 405 with the methods a path has.
#include "http/router.h"

#include <gtest/gtest.h>

namespace imucal {
namespace {

Router Routes() {
  Router r;
  r.Add("GET", "/v1/devices", 0);
  r.Add("GET", "/v1/devices/{serial}", 1);
  r.Add("POST", "/v1/devices/{serial}/runs", 2);
  r.Add("GET", "/v1/devices/{serial}/runs", 3);
  r.Add("GET", "/v1/devices/{serial}/runs/{run_id}", 4);
  r.Add("GET", "/", 5);
  return r;
}

TEST(RouterTest, FindsTheRouteAndItsParameters) {
  const Router r = Routes();
  const struct {
    const char* method;
    const char* path;
    int id;
    const char* serial;
    const char* run_id;
  } cases[] = {
      {"GET", "/v1/devices", 0, "", ""},
      {"HEAD", "/v1/devices", 0, "", ""},
      {"GET", "/v1/devices/A1", 1, "A1", ""},
      {"POST", "/v1/devices/A1/runs", 2, "A1", ""},
      {"GET", "/v1/devices/A1/runs", 3, "A1", ""},
      {"GET", "/v1/devices/A1/runs/42", 4, "A1", "42"},
      {"GET", "/v1/devices/A%2FB/runs/4%32", 4, "A/B", "42"},  // decoded after the split
      {"GET", "/v1/devices/%2E%2E", 1, "..", ""},
      {"GET", "/", 5, "", ""},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(std::string(c.method) + " " + c.path);
    const Router::Match m = r.Find(c.method, c.path);
    EXPECT_EQ(m.id, c.id);
    EXPECT_EQ(m.params["serial"], c.serial);
    EXPECT_EQ(m.params["run_id"], c.run_id);
    EXPECT_EQ(m.allow, "");
  }
}

TEST(RouterTest, SaysWhichMethodsAKnownPathHas) {
  const Router r = Routes();
  const struct {
    const char* method;
    const char* path;
    const char* allow;  // "" for an unknown path
  } cases[] = {
      {"DELETE", "/v1/devices", "GET, HEAD, OPTIONS"},
      {"PUT", "/v1/devices/A1/runs", "GET, HEAD, OPTIONS, POST"},
      {"POST", "/v1/devices/A1/runs/7", "GET, HEAD, OPTIONS"},
      {"GET", "/v2/devices", ""},
      {"GET", "/v1/devices/", ""},        // an empty serial is no segment
      {"GET", "/v1/devices//runs", ""},
      {"GET", "/v1/devices/A1/runs/7/x", ""},
      {"GET", "", ""},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(std::string(c.method) + " " + c.path);
    const Router::Match m = r.Find(c.method, c.path);
    EXPECT_EQ(m.id, -1);
    EXPECT_EQ(m.allow, c.allow);
  }
}

}  // namespace
}  // namespace imucal
