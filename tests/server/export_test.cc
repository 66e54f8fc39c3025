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

// ?imu=, ?accel_id=, ?gyro_id=: the instance a file is numbered for and the ids it
// sets, each its own cached answer; bad values refused, naming the parameter.
TEST_F(ServiceTest, ParameterFilesAreForTheInstanceAndSensorsTheQueryNames) {
  StartService();
  ASSERT_EQ(Upload("SIM00001", SimulatedRunFiles(8))->status, 201);
  const std::string base = "/v1/devices/SIM00001/calibration?format=";
  httplib::Result px4 = Get(base + "px4&imu=2&accel_id=2818058&gyro_id=2818059", reader_);
  ASSERT_EQ(px4->status, 200) << px4->body;
  EXPECT_NE(px4->body.find("1\t1\tCAL_ACC2_ID\t2818058\t6\n"), std::string::npos) << px4->body;
  EXPECT_NE(px4->body.find("1\t1\tCAL_GYRO2_XOFF\t"), std::string::npos) << px4->body;
  httplib::Result plain = Get(base + "px4", reader_);
  EXPECT_NE(plain->body.find("1\t1\tCAL_ACC0_XOFF\t"), std::string::npos) << "not the cached one";
  EXPECT_NE(plain->get_header_value("ETag"), px4->get_header_value("ETag"));
  httplib::Result ardupilot = Get(base + "ardupilot&imu=1&accel_id=2818058", reader_);
  ASSERT_EQ(ardupilot->status, 200) << ardupilot->body;
  EXPECT_NE(ardupilot->body.find("\nINS_ACC2_ID,2818058\n"), std::string::npos) << ardupilot->body;
  for (const auto& [query, detail] :
       {std::pair{"px4&imu=3", "query parameter imu '3' is not a whole number from 0 to 2 (the IMU "
                               "instance, 0 the first)"},
        std::pair{"px4&accel_id=-1", "query parameter accel_id '-1' is not a whole number from 0 to "
                                     "16777215 (the accelerometer's device id, as the vehicle "
                                     "reports it)"},
        std::pair{"ardupilot&gyro_id=16777216", "query parameter gyro_id '16777216' is not a whole "
                                                "number from 0 to 16777215 (the gyroscope's device "
                                                "id, as the vehicle reports it)"},
        std::pair{"json&imu=1", "query parameter imu is for ?format=px4 and ?format=ardupilot only"}}) {
    httplib::Result r = Get(base + query, reader_);
    EXPECT_EQ(r->status, 400) << query;
    EXPECT_EQ(Json(r)["detail"], detail) << query;
  }
}

}  // namespace
}  // namespace imucal
