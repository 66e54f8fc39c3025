# libimucal_http: the HTTP edge over the domain library, on cpp-httplib: the
# strict head reader, the route table and router, auth and keys, problem details,
# metrics, the access log and JSON log lines, paging, both upload forms, the
# routes, and the contract (openapi.json).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(OpenSSL REQUIRED)
add_library(imucal_http
  access_log.cc
  auth.cc
  http_api.cc
  http_head.cc
  keys.cc
  log.cc
  metrics.cc
  paging.cc
  problem.cc
  process_metrics.cc
  query.cc
  router.cc
  routes_devices.cc
  routes_records.cc
  routes_runs.cc
  routes_service.cc
  run_json.cc
  upload_form.cc
)
# imucal_build_info's version label.
set_source_files_properties(process_metrics.cc PROPERTIES
  COMPILE_DEFINITIONS "IMUCAL_VERSION=\"${PROJECT_VERSION}\"")
target_link_libraries(imucal_http
  PUBLIC imucal_domain_store PkgConfig::HTTPLIB
  PRIVATE OpenSSL::Crypto)
