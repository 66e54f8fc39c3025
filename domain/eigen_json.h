// JSON of the core's vectors, matrices, optional values and corrections: arrays of
// numbers, rows of arrays, null for a missing value.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "core/correction.h"

namespace imucal::json_of {

inline nlohmann::json Vec(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

template <typename T>
nlohmann::json Vec(const std::optional<T>& v) {
  return v ? Vec(*v) : nlohmann::json(nullptr);
}

inline nlohmann::json Mat(const Eigen::Matrix3d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) rows.push_back(Vec(Eigen::Vector3d(m.row(i))));
  return rows;
}

inline nlohmann::json Mat(const std::optional<Eigen::Matrix3d>& m) {
  return m ? Mat(*m) : nlohmann::json(nullptr);
}

template <typename T>
nlohmann::json Opt(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

// `input_unit`: of the raw readings and the offset; `unit`: of the corrected x.
inline nlohmann::json CorrectionJson(const Correction& c, const std::string& input_unit,
                                     const char* unit) {
  return {{"matrix", Mat(c.matrix)},
          {"offset", Vec(c.offset)},
          {"input_unit", input_unit},
          {"unit", unit},
          {"formula", "x = matrix * (raw - offset)"}};
}

}  // namespace imucal::json_of
