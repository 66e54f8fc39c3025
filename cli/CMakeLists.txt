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
# A calibrate call lives a few milliseconds; resolving libstdc++ at start-up cost
# 15 % of it (bench/run.sh), so the C++ runtime is linked in.
if(NOT IMUCAL_SANITIZE)
  target_link_options(imucal PRIVATE -static-libstdc++ -static-libgcc)
endif()
