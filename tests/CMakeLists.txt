# Test suites, mirroring the source folders. Data paths come in as compile definitions.
include(GoogleTest)

# Cross-built (make arm64), the tests run under CMAKE_CROSSCOMPILING_EMULATOR, and
# so do the programs they start.
set(IMUCAL_EMULATOR_PREFIX "")
if(CMAKE_CROSSCOMPILING_EMULATOR)
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " IMUCAL_EMULATOR_PREFIX)
  string(APPEND IMUCAL_EMULATOR_PREFIX " ")
endif()

set(IMUCAL_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the real recordings used by tests (shared/data)")

add_executable(core_tests
  core/allan_test.cc
  core/chi_square_test.cc
  core/earth_test.cc
  core/magnetometer_test.cc
  core/multi_position_test.cc
  core/outliers_test.cc
  core/position_summary_test.cc
  core/rate_table_test.cc
  core/run_to_run_test.cc
  core/temperature_trend_test.cc
  core/seed_report_test.cc
  core/six_position_test.cc
  core/six_position_coverage_test.cc
  core/number_parse_test.cc
  core/thermal_test.cc
  core/triaxial_reader_test.cc
  core/uncertainty_test.cc
  core/rate_table_uncertainty_test.cc
  core/adjustment_test.cc
  core/xsens_reader_test.cc
)
target_link_libraries(core_tests PRIVATE imucal_core GTest::gtest_main)
target_compile_definitions(core_tests PRIVATE
  IMUCAL_SHARED_DATA_DIR="${IMUCAL_SHARED_DATA_DIR}"
  IMUCAL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

add_executable(cli_tests cli/cli_test.cc cli/seed_script_test.cc)
target_link_libraries(cli_tests PRIVATE imucal_domain GTest::gtest_main)
target_compile_definitions(cli_tests PRIVATE
  IMUCAL_CLI="${IMUCAL_EMULATOR_PREFIX}$<TARGET_FILE:imucal>"
  IMUCAL_SHARED_DATA_DIR="${IMUCAL_SHARED_DATA_DIR}"
  IMUCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cli_tests imucal)
gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# The service's tests: the API, the server, its stores, the dashboard, the spec,
# the documented examples and the container (not in the core-and-CLI build).
if(IMUCAL_SERVICE)
  add_executable(domain_tests
    domain/calibration_json_test.cc
    domain/exports_test.cc
    domain/field_model_test.cc
    domain/lookup_test.cc
    domain/rfc3339_test.cc
    domain/run_fields_test.cc
    domain/utf8_test.cc
    domain/versioned_cache_test.cc
  )
  target_link_libraries(domain_tests PRIVATE imucal_domain_store imucal_field_model GTest::gtest_main)
  target_compile_definitions(domain_tests PRIVATE IMUCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(domain_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

  add_executable(http_tests
    http/access_log_test.cc
    http/http_head_test.cc
    http/paging_test.cc
    http/query_test.cc
    http/router_test.cc
  )
  target_link_libraries(http_tests PRIVATE imucal_http GTest::gtest_main)
  gtest_discover_tests(http_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

  add_executable(server_tests
    server/auth_test.cc
    server/bad_request_test.cc
    server/config_test.cc
    server/dashboard_test.cc
    server/disk_full_test.cc
    server/event_server_test.cc
    server/export_test.cc
    server/fleet_test.cc
    server/front_ends_test.cc
    server/hardening_test.cc
    server/http_edge_test.cc
    server/imucald_process_test.cc
    server/lab_records_test.cc
    server/migration_test.cc
    server/noise_runs_test.cc
    server/replica_test.cc
    server/observability_test.cc
    server/service_test.cc
    server/store_copy_test.cc
    server/store_gone_test.cc
    server/store_test.cc
  )
  target_link_libraries(server_tests PRIVATE imucal_server GTest::gtest_main)
  target_compile_definitions(server_tests PRIVATE
    IMUCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    IMUCALD="$<TARGET_FILE:imucald>"
    IMUCAL="$<TARGET_FILE:imucal>")
  add_dependencies(server_tests imucald imucal imucal-upload)
  # The service's tests on SQLite files and the real server on loopback; the fleet's
  # (PostgreSQL, two replicas and haproxy of their own) apart.
  gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-FleetTest.*"
    PROPERTIES LABELS service)
  gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "FleetTest.*"
    PROPERTIES LABELS fleet)
  # The store and service tests again on PostgreSQL: a server of the tests' own
  # (test_postgres.sh), started before them and stopped after (a ctest fixture).
  # In /tmp, not the build directory: as root the server runs as the user postgres,
  # which may not enter a checkout under /root. One per build directory.
  string(MD5 IMUCAL_BUILD_HASH "${CMAKE_CURRENT_BINARY_DIR}")
  string(SUBSTRING "${IMUCAL_BUILD_HASH}" 0 12 IMUCAL_BUILD_HASH)
  set(IMUCAL_TEST_PG_DIR "/tmp/imucal-test-postgresql-${IMUCAL_BUILD_HASH}")
  add_test(NAME postgresql_start
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/server/test_postgres.sh start ${IMUCAL_TEST_PG_DIR})
  add_test(NAME postgresql_stop
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/server/test_postgres.sh stop ${IMUCAL_TEST_PG_DIR})
  set_tests_properties(postgresql_start PROPERTIES FIXTURES_SETUP postgresql LABELS postgres)
  set_tests_properties(postgresql_stop PROPERTIES FIXTURES_CLEANUP postgresql LABELS postgres)
  gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "postgresql."
    TEST_FILTER "ServiceTest.*:HttpEdgeTest.*:StoreTest.*:ReplicaTest.*:CopyStoreTest.*:LabRecordsTest.*:StoreGoneTest.*:MigrationTest.APostgres*"
    PROPERTIES FIXTURES_REQUIRED postgresql LABELS postgres
               ENVIRONMENT "IMUCAL_TEST_POSTGRES=${IMUCAL_TEST_PG_DIR}/uri")

  # The dashboard in a real browser (tests/e2e, `make e2e-deps` installs what it needs).
  if(IMUCAL_E2E)
    find_program(IMUCAL_NODE node REQUIRED)
    add_test(NAME dashboard_e2e
             COMMAND ${IMUCAL_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/dashboard.test.mjs)
    set_tests_properties(dashboard_e2e PROPERTIES
      ENVIRONMENT "IMUCAL_BUILD=${PROJECT_BINARY_DIR};IMUCAL_SCREENSHOTS=${PROJECT_BINARY_DIR}/e2e-screenshots"
      TIMEOUT 300 LABELS browser)
    # The API against its spec: every route and kind, each response validated (ajv).
    add_test(NAME openapi_contract
             COMMAND ${IMUCAL_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/openapi.test.mjs)
    set_tests_properties(openapi_contract PROPERTIES
      ENVIRONMENT "IMUCAL_BUILD=${PROJECT_BINARY_DIR}" TIMEOUT 300 LABELS spec)
    # A TypeScript client generated from the served spec, type-checked strictly, run.
    add_test(NAME typed_client
             COMMAND ${IMUCAL_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/typed_client.test.mjs)
    set_tests_properties(typed_client PROPERTIES
      ENVIRONMENT "IMUCAL_BUILD=${PROJECT_BINARY_DIR}" TIMEOUT 300 LABELS spec)
    # Browsers on other origins (CORS): chromium, a page on an allowed origin and one not.
    add_test(NAME cors_browser
             COMMAND ${IMUCAL_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cors.test.mjs)
    set_tests_properties(cors_browser PROPERTIES
      ENVIRONMENT "IMUCAL_BUILD=${PROJECT_BINARY_DIR}" TIMEOUT 300 LABELS browser)
    # The spec itself, linted clean by Redocly's recommended rules and Spectral's.
    set(IMUCAL_NPM_BIN "${CMAKE_CURRENT_SOURCE_DIR}/e2e/node_modules/.bin")
    add_test(NAME openapi_lint_redocly
             COMMAND ${IMUCAL_NPM_BIN}/redocly lint --format stylish ${PROJECT_SOURCE_DIR}/http/openapi.json)
    set_tests_properties(openapi_lint_redocly PROPERTIES LABELS spec
      FAIL_REGULAR_EXPRESSION "You have [0-9]+ warning|[0-9]+ errors? (was|were) found")
    add_test(NAME openapi_lint_spectral
             COMMAND ${IMUCAL_NPM_BIN}/spectral lint --fail-severity hint
                     --ruleset ${CMAKE_CURRENT_SOURCE_DIR}/e2e/spectral.yaml
                     ${PROJECT_SOURCE_DIR}/http/openapi.json)
    set_tests_properties(openapi_lint_spectral PROPERTIES LABELS spec)
  endif()

  # The shell examples of README.md and docs/ (their `console` blocks), run on this
  # build and their printed lines compared (tests/docs/doc_examples.py).
  add_test(NAME doc_examples
           COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/doc_examples.py
                   --build ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/docs)
  set_tests_properties(doc_examples PROPERTIES LABELS docs TIMEOUT 300)

  # The container image and deploy/compose.yaml, built and used (root: they start a
  # Docker daemon of their own where none answers). One at a time, alone.
  if(IMUCAL_CONTAINER_TESTS)
    foreach(smoke smoke compose_smoke)
      add_test(NAME container_${smoke} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/container/${smoke}.sh)
      set_tests_properties(container_${smoke} PROPERTIES LABELS container RUN_SERIAL ON TIMEOUT 1800)
    endforeach()
  endif()
endif()
