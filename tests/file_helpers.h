// Reading whole files in tests, and the real recordings of ../shared/data.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace imucal::testing {

inline std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

#ifdef IMUCAL_SHARED_DATA_DIR
// The path of `name` in the real recordings (../shared/data, the folder beside this
// repository, or -DIMUCAL_SHARED_DATA_DIR); call it under ASSERT_NO_FATAL_FAILURE:
// it fails, naming the file and where it comes from, when the file is missing.
inline void SharedData(const std::string& name, std::string* path) {
  *path = std::string(IMUCAL_SHARED_DATA_DIR) + "/" + name;
  ASSERT_TRUE(std::filesystem::is_regular_file(*path))
      << "missing real recording " << *path << ": the tests read ../shared/data, the folder "
      << "beside this repository; configure -DIMUCAL_SHARED_DATA_DIR=... to point elsewhere";
}
#endif

}  // namespace imucal::testing
