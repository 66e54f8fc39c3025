# Two libraries. libimucal_json: JSON mapping of the core's results, the run kinds
# (api/kinds/) and exports; no HTTP, no TLS, so the offline CLI links it alone.
# libimucal_api: the HTTP API over a Store (routes, auth, framing), on cpp-httplib.
add_library(imucal_json
  calibration_json.cc
  exports.cc
  kinds/allan.cc
  kinds/kind_fields.cc
  kinds/multi_position.cc
  kinds/rate_table.cc
  kinds/six_position.cc
  kinds/thermal.cc
  lab_record.cc
  noise_json.cc
  profiles.cc
  rate_table_manifest.cc
  thermal_json.cc
  utf8.cc
  rfc3339.cc
  run_fields.cc
  run_kind.cc
)
target_link_libraries(imucal_json PUBLIC imucal_core nlohmann_json::nlohmann_json)

if(IMUCAL_SERVICE)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
  pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo cairo-pdf)
  find_package(OpenSSL REQUIRED)

  add_library(imucal_api
    access_log.cc
    auth.cc
    calibration_due.cc
    certificate.cc
    certificate_pdf.cc
    drift.cc
    fleet.cc
    http_api.cc
    http_head.cc
    keys.cc
    log.cc
    lookup.cc
    metrics.cc
    paging.cc
    problem.cc
    query.cc
    router.cc
    routes_devices.cc
    routes_records.cc
    routes_runs.cc
    routes_service.cc
    run_json.cc
    upload_form.cc
  )
  target_link_libraries(imucal_api
    PUBLIC imucal_json PkgConfig::HTTPLIB
    PRIVATE OpenSSL::Crypto PkgConfig::CAIRO)
endif()
