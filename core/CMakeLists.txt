# libimucal_core: parsing, filtering, calibration and statistics. Eigen only.
add_library(imucal_core
  allan.cc
  chi_square.cc
  adjustment.cc
  correction.cc
  earth.cc
  magnetometer.cc
  messages.cc
  multi_position.cc
  option_bounds.cc
  outliers.cc
  rate_table.cc
  position_summary.cc
  run_to_run.cc
  temperature_trend.cc
  simulator.cc
  sensor_series.cc
  six_position.cc
  thermal.cc
  triaxial_reader.cc
  uncertainty.cc
  units.cc
  xsens_reader.cc
  xsens_writer.cc
)
target_include_directories(imucal_core PUBLIC ${PROJECT_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(imucal_core PUBLIC Eigen3::Eigen PRIVATE Threads::Threads)
