# imucal: IMU calibration core library, offline CLI, and (later) the service.
cmake_minimum_required(VERSION 3.22)
project(imucal VERSION 0.1.0 LANGUAGES CXX)

option(IMUCAL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(IMUCAL_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(IMUCAL_FUZZ "Build the libFuzzer targets (clang only)" OFF)
option(IMUCAL_E2E "Run the dashboard's browser tests with the suite (node, chromium)" ON)
option(IMUCAL_SERVICE "Build the service (imucald, the HTTP API, imucal upload); OFF: the core and the offline CLI only, as the arm64 cross build" ON)
option(IMUCAL_CONTAINER_TESTS "Run the container image's tests with the suite (root, docker)" ON)
set(IMUCAL_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Unity builds: each target's files compiled in batches of eight, so that the
# templates of nlohmann/json and Eigen are instantiated and optimised once per
# batch rather than once per file (make run's build on 2 cores: 232 s one file at
# a time, 132 s in batches). -DCMAKE_UNITY_BUILD=OFF for one file at a time.
if(NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
add_compile_options(-Wall -Wextra -Wpedantic)
if(IMUCAL_SANITIZE)
  add_compile_options(-fsanitize=${IMUCAL_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${IMUCAL_SANITIZE})
endif()

if(IMUCAL_FUZZ)
  # Coverage for libFuzzer in every library the targets call, not only in them.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)

add_subdirectory(core)
add_subdirectory(domain)
if(IMUCAL_SERVICE)
  add_subdirectory(http)
  add_subdirectory(server)
endif()
add_subdirectory(cli)

if(IMUCAL_BUILD_TESTS)
  enable_testing()
  if(CMAKE_CROSSCOMPILING)
    # Debian's libgtest-dev is built for this machine; the target's is built here
    # from the sources it ships.
    set(IMUCAL_GTEST_SOURCE_DIR "/usr/src/googletest" CACHE PATH "GoogleTest's sources")
    set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
    add_subdirectory(${IMUCAL_GTEST_SOURCE_DIR} googletest EXCLUDE_FROM_ALL)
    # GCC 12's false -Wrestrict in libstdc++'s string code inlined into gtest.cc
    # (GCC bug 105329): GoogleTest's own source, not ours.
    target_compile_options(gtest PRIVATE -Wno-restrict)
  else()
    find_package(GTest REQUIRED)
  endif()
  add_subdirectory(tests)
endif()

if(IMUCAL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(IMUCAL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
