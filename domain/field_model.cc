#include "domain/field_model.h"

#include <stdlib.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <GeographicLib/MagneticModel.hpp>

#include "core/messages.h"

namespace imucal {

extern const char kWmm2025Cof[];  // domain/data/WMM2025.COF, compiled in

namespace {

constexpr int kDegree = 12;
constexpr const char* kId = "WMM2025A";  // GeographicLib's 8-character model id

// The coefficients as GeographicLib's SphericalEngine reads them: N and M as int32,
// then C (g) and S (h) in column-major order (m outer, n from m), little-endian
// doubles; one set for the field at the epoch and one for its rate per year.
struct Sets {
  std::vector<double> c[2], s[2];  // [0] at the epoch, [1] per year
};
Result<Sets> ReadCof(const std::string& text) {
  double g[2][kDegree + 1][kDegree + 1] = {}, h[2][kDegree + 1][kDegree + 1] = {};
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // "    2025.0            WMM-2025     11/13/2024"
  int rows = 0;
  while (std::getline(in, line) && line.rfind("9999", 0) != 0) {
    std::istringstream row(line);
    int n = -1, m = -1;
    double v[4];
    if (!(row >> n >> m >> v[0] >> v[1] >> v[2] >> v[3]) || n < 1 || n > kDegree || m < 0 || m > n) {
      return Status::Internal("WMM2025.COF: line " + std::to_string(rows + 2) + " is not n m g h dg dh");
    }
    g[0][n][m] = v[0], h[0][n][m] = v[1], g[1][n][m] = v[2], h[1][n][m] = v[3];
    ++rows;
  }
  if (rows != kDegree * (kDegree + 3) / 2) {
    return Status::Internal("WMM2025.COF holds " + std::to_string(rows) + " coefficient rows, not 90");
  }
  Sets sets;
  for (int k = 0; k < 2; ++k) {
    for (int m = 0; m <= kDegree; ++m) {
      for (int n = m; n <= kDegree; ++n) {
        sets.c[k].push_back(g[k][n][m]);
        if (m > 0) sets.s[k].push_back(h[k][n][m]);
      }
    }
  }
  return sets;
}

// GeographicLib reads a model from files only: they are written once, to a
// directory of the process's own, read, and removed.
Result<std::unique_ptr<const GeographicLib::MagneticModel>> Load() {
  Result<Sets> sets = ReadCof(kWmm2025Cof);
  if (!sets.ok()) return sets.status();
  std::error_code error;
  const std::filesystem::path tmp = std::filesystem::temp_directory_path(error);
  std::string dir = ((error ? std::filesystem::path("/tmp") : tmp) / "imucal-wmm-XXXXXX").string();
  if (mkdtemp(dir.data()) == nullptr) {
    return Status::Internal("cannot make a directory for the field model in " + dir);
  }
  const auto remove = [&] {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  };
  {
    std::ofstream meta(dir + "/wmm2025.wmm");
    meta << "WMMF-2\nName wmm2025\nDescription World Magnetic Model 2025\nReleaseDate 2024-11-13\n"
            "Radius 6371200\nNumModels 1\nNumConstants 0\nEpoch 2025\nDeltaEpoch 5\nMinTime 2025\n"
            "MaxTime 2030\nMinHeight -1000\nMaxHeight 850000\nNormalization Schmidt\n"
            "ByteOrder Little\nID " << kId << "\n";
    std::ofstream cof(dir + "/wmm2025.wmm.cof", std::ios::binary);
    cof.write(kId, 8);
    for (int k = 0; k < 2; ++k) {
      const std::int32_t nm[2] = {kDegree, kDegree};
      cof.write(reinterpret_cast<const char*>(nm), sizeof nm);
      cof.write(reinterpret_cast<const char*>(sets->c[k].data()),
                static_cast<std::streamsize>(sets->c[k].size() * sizeof(double)));
      cof.write(reinterpret_cast<const char*>(sets->s[k].data()),
                static_cast<std::streamsize>(sets->s[k].size() * sizeof(double)));
    }
    if (!meta || !cof) {
      remove();
      return Status::Internal("cannot write the field model to " + dir);
    }
  }
  try {
    auto model = std::make_unique<const GeographicLib::MagneticModel>("wmm2025", dir);
    remove();
    return std::unique_ptr<const GeographicLib::MagneticModel>(std::move(model));
  } catch (const std::exception& e) {  // GeographicErr, or an allocation's
    remove();
    return Status::Internal(std::string("GeographicLib cannot read the field model: ") + e.what());
  }
}

Status Within(const char* field, double v, double lo, double hi, const char* unit) {
  if (std::isfinite(v) && v >= lo && v <= hi) return Status::Ok();
  return Status::InvalidInput(text::Format("field %s: %g is outside %g to %g %s (the World Magnetic "
                                           "Model 2025)", field, v, lo, hi, unit));
}

}  // namespace

Result<LocalField> Wmm2025Field(double latitude_deg, double longitude_deg, double height_m,
                                double decimal_year) {
  for (const Status& s : {Within("latitude_deg", latitude_deg, -90, 90, "deg"),
                          Within("longitude_deg", longitude_deg, -180, 180, "deg"),
                          Within("height_m", height_m, -1000, 850000, "m"),
                          Within("recorded_at", decimal_year, 2025, 2030, "(decimal year)")}) {
    if (!s.ok()) return s;
  }
  static const Result<std::unique_ptr<const GeographicLib::MagneticModel>> model = Load();
  if (!model.ok()) return model.status();
  double east = 0, north = 0, up = 0;
  (**model)(decimal_year, latitude_deg, longitude_deg, height_m, east, north, up);
  LocalField f;
  f.north_nt = north, f.east_nt = east, f.down_nt = -up;
  GeographicLib::MagneticModel::FieldComponents(east, north, up, f.horizontal_intensity_nt,
                                                f.total_intensity_nt, f.declination_deg,
                                                f.inclination_deg);
  return f;
}

}  // namespace imucal
