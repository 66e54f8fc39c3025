# imucal: the offline command-line tool.
add_executable(imucal
  apply.cc
  args.cc
  drift.cc
  export.cc
  file_io.cc
  main.cc
  multipos.cc
  ratetable.cc
  report.cc
  run.cc
  simulate.cc
)
# The offline tool links the core and the JSON mapping only: no HTTP, no TLS.
target_link_libraries(imucal PRIVATE imucal_domain)

# `imucal upload` runs this program, which carries the HTTP client: linked into
# imucal, cpp-httplib and OpenSSL would be loaded by every command, 8 ms of a
# calibrate's start-up (measured: a program that only links them, against one that
# does not, hyperfine).
if(IMUCAL_SERVICE)
  add_executable(imucal-upload upload.cc args.cc file_io.cc)
  target_link_libraries(imucal-upload PRIVATE imucal_http)
  add_dependencies(imucal imucal-upload)
endif()

# A calibrate is a few milliseconds of work: linked statically, the tool starts
# without loading and relocating libstdc++, 2 to 4 ms of each run (measured with
# hyperfine: `imucal --help` 4.4 ms dynamic, 2.4 ms static). Sanitizer runtimes
# cannot be linked statically.
if(NOT IMUCAL_SANITIZE)
  target_link_options(imucal PRIVATE -static)
endif()
