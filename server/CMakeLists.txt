# imucald: the service. libimucal_server holds everything but main, for the tests.
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)

file(GLOB IMUCAL_SQLITE_MIGRATIONS CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/migrations/sqlite/*.sql")
file(GLOB IMUCAL_POSTGRES_MIGRATIONS CONFIGURE_DEPENDS
     "${PROJECT_SOURCE_DIR}/migrations/postgresql/*.sql")
set(IMUCAL_OPENAPI "${PROJECT_SOURCE_DIR}/http/openapi.json")
file(GLOB IMUCAL_WEB CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/web/*.html"
     "${PROJECT_SOURCE_DIR}/web/*.js" "${PROJECT_SOURCE_DIR}/web/*.css"
     "${PROJECT_SOURCE_DIR}/web/*.svg")
# Each set of files compiled in: the C++ name, the generated file's stem, the files.
foreach(item IN ITEMS "kSqliteMigrations|sqlite_migrations|IMUCAL_SQLITE_MIGRATIONS"
                      "kPostgresMigrations|postgres_migrations|IMUCAL_POSTGRES_MIGRATIONS"
                      "kOpenApi|openapi|IMUCAL_OPENAPI" "kWeb|web|IMUCAL_WEB")
  string(REPLACE "|" ";" parts "${item}")
  list(GET parts 0 name)
  list(GET parts 1 stem)
  list(GET parts 2 files)
  set(inputs ${${files}})
  add_custom_command(
    OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/embedded_${stem}.cc"
    COMMAND ${CMAKE_COMMAND} -DNAME=${name} "-DINPUTS=${inputs}"
            -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/embedded_${stem}.cc
            -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
    DEPENDS ${inputs} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
    VERBATIM)
endforeach()

add_library(imucal_server
  config.cc
  event_server.cc
  http_library.cc
  open_store.cc
  postgres_store.cc
  raw_file_codec.cc
  service.cc
  sqlite_store.cc
  stderr_writer.cc
  store_copy.cc
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_sqlite_migrations.cc
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_postgres_migrations.cc
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_openapi.cc
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_web.cc
)
target_link_libraries(imucal_server PUBLIC imucal_http
  PRIVATE SQLite::SQLite3 PkgConfig::LIBPQ ZLIB::ZLIB)

add_executable(imucald main.cc)
target_link_libraries(imucald PRIVATE imucal_server)
