# imucald: the service. libimucal_server holds everything but main, for the tests.
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)

file(GLOB IMUCAL_MIGRATIONS CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/migrations/*.sql")
set(IMUCAL_OPENAPI "${PROJECT_SOURCE_DIR}/api/openapi.json")
file(GLOB IMUCAL_WEB CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/web/*.html"
     "${PROJECT_SOURCE_DIR}/web/*.js" "${PROJECT_SOURCE_DIR}/web/*.css")
foreach(item IN ITEMS "kMigrations|migrations" "kOpenApi|openapi" "kWeb|web")
  string(REPLACE "|" ";" parts "${item}")
  list(GET parts 0 name)
  list(GET parts 1 stem)
  if(stem STREQUAL "migrations")
    set(inputs ${IMUCAL_MIGRATIONS})
  elseif(stem STREQUAL "web")
    set(inputs ${IMUCAL_WEB})
  else()
    set(inputs ${IMUCAL_OPENAPI})
  endif()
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
  service.cc
  sqlite_store.cc
  stderr_writer.cc
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_migrations.cc
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_openapi.cc
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_web.cc
)
target_link_libraries(imucal_server PUBLIC imucal_api PRIVATE SQLite::SQLite3 ZLIB::ZLIB)

add_executable(imucald main.cc)
target_link_libraries(imucald PRIVATE imucal_server)
