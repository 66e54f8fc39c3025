// The dashboard's files and the samples endpoint its run page draws.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/outliers.h"
#include "core/xsens_reader.h"
#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;
using nlohmann::json;

TEST_F(ServiceTest, EveryPageAddressServesTheDashboardAndItsFiles) {
  StartService();
  for (const char* page : {"/", "/devices/SIM00001", "/devices/SIM00001/runs/3", "/upload"}) {
    httplib::Result r = Client().Get(page);  // no key: the page asks for one
    ASSERT_EQ(r->status, 200) << page;
    EXPECT_EQ(r->get_header_value("Content-Type"), "text/html; charset=utf-8");
    EXPECT_NE(r->body.find("<title>imucal</title>"), std::string::npos);
    EXPECT_EQ(r->get_header_value("Content-Security-Policy").rfind("default-src 'self'", 0), 0u);
  }
  httplib::Result js = Client().Get("/web/app.js");
  ASSERT_EQ(js->status, 200);
  EXPECT_EQ(js->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
  EXPECT_EQ(Client().Get("/web/style.css")->get_header_value("Content-Type"),
            "text/css; charset=utf-8");
  httplib::Result missing = Client().Get("/web/missing.js");
  EXPECT_EQ(missing->status, 404);
  EXPECT_EQ(Json(missing)["detail"], "no dashboard file 'missing.js'");
}

TEST_F(ServiceTest, SamplesShowEachChannelBeforeAndAfterTheOutlierFilter) {
  StartService();
  const json run = Json(Upload("SIM00001", SimulatedRunFiles(12)));
  const std::string base = "/v1/devices/SIM00001/runs/" + run["run_id"].get<std::string>() +
                           "/samples";
  const json& pose = run["positions"][0];
  httplib::Result r = Get(base + "?file=" + pose["file"].get<std::string>(), reader_);
  ASSERT_EQ(r->status, 200) << r->body;
  const json s = Json(r);
  EXPECT_EQ(s["stride"], 1);
  ASSERT_EQ(s["channels"].size(), 6u);
  for (const auto& [name, c] : s["channels"].items()) {
    ASSERT_EQ(c["values"].size(), s["samples"].get<std::size_t>()) << name;
    ASSERT_EQ(c["kept"].size(), c["values"].size()) << name;
    std::size_t removed = 0;
    for (const json& k : c["kept"]) removed += !k.get<bool>();
    // The filter the calibration ran: the same samples removed.
    EXPECT_EQ(removed, c["outliers"].get<std::size_t>()) << name;
    EXPECT_EQ(c["outliers"], pose["outliers_removed"][name]) << name;
  }
  EXPECT_EQ(Get(base, reader_)->status, 400);
  httplib::Result unknown = Get(base + "?file=nope.txt", reader_);
  EXPECT_EQ(unknown->status, 404);
  EXPECT_NE(Json(unknown)["detail"].get<std::string>().find("has no recording 'nope.txt'"),
            std::string::npos);
  EXPECT_EQ(Client().Get((base + "?file=x").c_str())->status, 401) << "samples need a key";
}

// A recording longer than the points a view holds (25,000 rows, several MB, read
// from the store in many pieces): every stride-th row, and the filter's verdicts
// over all rows as the core filter gives them for the recording read whole.
TEST_F(ServiceTest, SamplesOfALongRecordingAreEveryStrideThRowWithTheWholeFiltersVerdicts) {
  config_.max_upload_mb = 32;
  StartService();
  const RunFiles files = SimulatedRunFiles(13, "SIM00001", 250);
  httplib::Result upload = Upload("SIM00001", files);
  ASSERT_EQ(upload->status, 201) << upload->body;
  const auto& [name, content] = files.files[2];
  Result<Recording> whole = ReadXsensText(content, name, {}, {.time = ReadColumns::Time::kSkip});
  ASSERT_TRUE(whole.ok()) << whole.status().message();
  const std::size_t n = whole->size();
  ASSERT_GT(n, 20000u);
  const std::size_t stride = (n + 19999) / 20000;
  httplib::Result r = Get("/v1/devices/SIM00001/runs/" + Json(upload)["run_id"].get<std::string>() +
                              "/samples?file=" + name,
                          reader_);
  ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
  const json s = Json(r);
  EXPECT_EQ(s["samples"], n);
  EXPECT_EQ(s["stride"], stride);
  for (int ch = 0; ch < kChannelCount; ++ch) {
    SCOPED_TRACE(kChannelNames[ch]);
    const json& c = s["channels"][kChannelNames[ch]];
    std::vector<std::uint8_t> kept;
    double mean = 0;
    const std::size_t dropped = ZScoreFilter(whole->channels[ch], 2.5, &kept, &mean);
    EXPECT_EQ(c["outliers"], dropped);
    EXPECT_EQ(c["mean"].get<double>(), mean);
    ASSERT_EQ(c["values"].size(), (n + stride - 1) / stride);
    for (std::size_t k = 0; k < c["values"].size(); ++k) {
      ASSERT_EQ(c["values"][k].get<double>(), whole->channels[ch][k * stride]) << "point " << k;
      ASSERT_EQ(c["kept"][k].get<bool>(), kept[k * stride] != 0) << "point " << k;
    }
  }
  EXPECT_TRUE(whole->temperature_c.empty());
  EXPECT_TRUE(s["temperature_c"].is_null());  // the simulated exports have no Temperature
}

}  // namespace
}  // namespace imucal
