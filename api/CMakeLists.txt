# libimucal_api: JSON mapping of core results (HTTP routes come with the service).
add_library(imucal_api
  calibration_json.cc
  rfc3339.cc
)
target_link_libraries(imucal_api PUBLIC imucal_core nlohmann_json::nlohmann_json)
