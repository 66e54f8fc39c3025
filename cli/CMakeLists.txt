# imucal: the offline command-line tool.
add_executable(imucal
  apply.cc
  args.cc
  calibrate.cc
  drift.cc
  file_io.cc
  main.cc
  report.cc
  simulate.cc
)
target_link_libraries(imucal PRIVATE imucal_api)
