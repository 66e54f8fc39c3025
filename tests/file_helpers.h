// Reading whole files in tests.
#pragma once

#include <fstream>
#include <sstream>
#include <string>

namespace imucal::testing {

inline std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace imucal::testing
