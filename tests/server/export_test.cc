// The calibration lookup's exports (?format=) through the real service.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/server/service_fixture.h"

namespace imucal {
namespace {

using imucal::testing::ServiceTest;
using imucal::testing::SimulatedRunFiles;
using nlohmann::json;

TEST_F(ServiceTest, TheLookupExportsParameterFilesAndTheHistory) {
  StartService();
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(8), {{"notes", "bench 2, \"north\""}})->status,
            201);
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(9))->status, 201);
  const json lookup = Json(Get("/v1/devices/SIM00001/calibration", reader_));
  const std::string base = "/v1/devices/SIM00001/calibration?format=";

  httplib::Result px4 = Get(base + "px4", reader_);
  ASSERT_EQ(px4->status, 200) << px4->body;
  EXPECT_EQ(px4->get_header_value("Content-Type"), "text/plain; charset=utf-8");
  char expected[64];
  std::snprintf(expected, sizeof expected, "1\t1\tCAL_ACC0_XOFF\t%.9g\t9\n",
                lookup["accelerometer"]["correction"]["offset"][0].get<double>());
  EXPECT_NE(px4->body.find(expected), std::string::npos) << px4->body;
  EXPECT_NE(px4->body.find("from run " + lookup["run_id"].get<std::string>()), std::string::npos);
  // Saved under the name each ground station loads.
  EXPECT_EQ(px4->get_header_value("Content-Disposition"), "attachment; filename=\"SIM00001.params\"");

  httplib::Result ardupilot = Get(base + "ardupilot", reader_);
  ASSERT_EQ(ardupilot->status, 200);
  EXPECT_NE(ardupilot->body.find("INS_ACCSCAL_Z,"), std::string::npos);
  EXPECT_NE(ardupilot->get_header_value("ETag"), px4->get_header_value("ETag"));
  httplib::Headers again = Auth(reader_);
  again.emplace("If-None-Match", ardupilot->get_header_value("ETag"));
  EXPECT_EQ(Client().Get((base + "ardupilot").c_str(), again)->status, 304);
  EXPECT_TRUE(ardupilot->get_header_value("ETag").starts_with("W/\"")) << "weak: of what it sets";
  EXPECT_EQ(ardupilot->get_header_value("Content-Disposition"), "attachment; filename=\"SIM00001.parm\"");
  EXPECT_FALSE(Get(base + "json", reader_)->has_header("Content-Disposition"));

  httplib::Result csv = Get(base + "csv", reader_);
  ASSERT_EQ(csv->status, 200);
  EXPECT_EQ(csv->get_header_value("Content-Type"), "text/csv; charset=utf-8");
  EXPECT_EQ(csv->get_header_value("Content-Disposition"), "attachment; filename=\"SIM00001-history.csv\"");
  std::size_t records = 0;
  for (std::size_t at = 0; (at = csv->body.find("\r\n", at)) != std::string::npos; at += 2) {
    ++records;
  }
  EXPECT_EQ(records, 3u) << "a header and two runs";
  EXPECT_NE(csv->body.find(",\"bench 2, \"\"north\"\"\"\r\n"), std::string::npos) << csv->body;

  httplib::Result kalibr = Get(base + "kalibr", reader_);
  EXPECT_EQ(kalibr->status, 422);
  EXPECT_NE(Json(kalibr)["detail"].get<std::string>().find("no accepted Allan run"),
            std::string::npos);
  httplib::Result bogus = Get(base + "mavlink", reader_);
  EXPECT_EQ(bogus->status, 400);
  EXPECT_EQ(Json(bogus)["detail"],
            "query parameter format 'mavlink' is not one of json, px4, ardupilot, kalibr, csv");
}

}  // namespace
}  // namespace imucal
