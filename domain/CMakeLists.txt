# The domain library: the model over the core, no HTTP. It is two link units so
# that the offline CLI (linked statically, and cross-built for arm64) carries no
# cairo and no OpenSSL:
# libimucal_domain: a module per run kind (kinds/: its field table, Compute, its
# typed result), the fields of an upload, the JSON of results, exports, lab
# records, profiles, the store's interface (store.h).
add_library(imucal_domain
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
  rfc3339.cc
  run_fields.cc
  run_kind.cc
  store.cc
  thermal_json.cc
  utf8.cc
)
target_link_libraries(imucal_domain PUBLIC imucal_core nlohmann_json::nlohmann_json)

# libimucal_domain_store: what the service reads from stored runs: each device's
# lookup, drift, the fleet, due dates, certificates (HTML, and PDF by cairo), and
# SHA-256 digests (OpenSSL).
if(IMUCAL_SERVICE)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo cairo-pdf)
  find_package(OpenSSL REQUIRED)
  add_library(imucal_domain_store
    calibration_due.cc
    certificate.cc
    certificate_pdf.cc
    digest.cc
    drift.cc
    fleet.cc
    lookup.cc
    run_digest.cc
  )
  target_link_libraries(imucal_domain_store
    PUBLIC imucal_domain
    PRIVATE OpenSSL::Crypto PkgConfig::CAIRO)
endif()

# libimucal_field_model: the World Magnetic Model 2025 (domain/data/WMM2025.COF,
# compiled in) on GeographicLib's MagneticModel, for the magnetometer's field.
if(IMUCAL_SERVICE)
  find_library(IMUCAL_GEOGRAPHICLIB GeographicLib REQUIRED)
  file(READ "${CMAKE_CURRENT_SOURCE_DIR}/data/WMM2025.COF" IMUCAL_WMM2025_COF)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS data/WMM2025.COF)
  configure_file(field_model_data.cc.in "${CMAKE_CURRENT_BINARY_DIR}/field_model_data.cc" @ONLY)
  add_library(imucal_field_model field_model.cc "${CMAKE_CURRENT_BINARY_DIR}/field_model_data.cc")
  target_link_libraries(imucal_field_model PUBLIC imucal_core PRIVATE ${IMUCAL_GEOGRAPHICLIB})
endif()
