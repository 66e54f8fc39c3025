# libFuzzer targets (clang only: configure with CXX=clang++ -DIMUCAL_FUZZ=ON).
# Seed corpora are in corpus/; `make fuzz` runs each target for a while.
foreach(target xsens_reader_fuzz triaxial_reader_fuzz json_upload_fuzz)
  add_executable(${target} ${target}.cc)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(xsens_reader_fuzz PRIVATE imucal_core)
target_link_libraries(triaxial_reader_fuzz PRIVATE imucal_core)
target_link_libraries(json_upload_fuzz PRIVATE imucal_http)
