// The World Magnetic Model 2025 through GeographicLib against NOAA's 100 published
// test values (tests/reference/WMM2025_TestValues.txt, byte for byte NOAA's: its
// SHA-256 is in domain/data/README.md): declination and inclination within 0.01°
// (they are published to two decimals), X, Y, Z and F within 1 nT.
#include "domain/field_model.h"

#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace imucal {
namespace {

TEST(FieldModelTest, ReproducesNoaasOneHundredTestValues) {
  std::ifstream in(std::string(IMUCAL_SOURCE_DIR) + "/tests/reference/WMM2025_TestValues.txt");
  ASSERT_TRUE(in.good());
  int points = 0;
  double worst_angle = 0, worst_nt = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream row(line);
    double year, km, lat, lon, d, i, h, x, y, z, f;
    ASSERT_TRUE(row >> year >> km >> lat >> lon >> d >> i >> h >> x >> y >> z >> f) << line;
    Result<LocalField> field = Wmm2025Field(lat, lon, km * 1000, year);
    ASSERT_TRUE(field.ok()) << line << ": " << field.status().message();
    EXPECT_NEAR(field->declination_deg, d, 0.01) << line;
    EXPECT_NEAR(field->inclination_deg, i, 0.01) << line;
    for (const auto& [got, want] : {std::pair{field->north_nt, x}, std::pair{field->east_nt, y},
                                    std::pair{field->down_nt, z}, std::pair{field->total_intensity_nt, f},
                                    std::pair{field->horizontal_intensity_nt, h}}) {
      EXPECT_NEAR(got, want, 1) << line;
      worst_nt = std::max(worst_nt, std::abs(got - want));
    }
    worst_angle = std::max({worst_angle, std::abs(field->declination_deg - d),
                            std::abs(field->inclination_deg - i)});
    ++points;
  }
  EXPECT_EQ(points, 100);
  std::printf("worst of 100: %.4f deg, %.2e nT\n", worst_angle, worst_nt);
}

TEST(FieldModelTest, RefusesWhatTheModelDoesNotCover) {
  Result<LocalField> f = Wmm2025Field(91, 0, 0, 2026);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().message(),
            "field latitude_deg: 91 is outside -90 to 90 deg (the World Magnetic Model 2025)");
  f = Wmm2025Field(50, 8, 0, 2031.5);
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.status().message().find("field recorded_at: 2031.5 is outside 2025 to 2030"),
            std::string::npos)
      << f.status().message();
}

}  // namespace
}  // namespace imucal
