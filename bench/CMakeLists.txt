# Google Benchmark programs (run them with `make bench`, which also runs run.sh).
add_executable(parse_bench parse_bench.cc)
target_link_libraries(parse_bench PRIVATE imucal_core benchmark::benchmark)

add_executable(service_latency service_latency.cc)
target_link_libraries(service_latency PRIVATE imucal_http)

add_executable(service_load service_load.cc)
target_link_libraries(service_load PRIVATE imucal_http)
