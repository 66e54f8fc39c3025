# imucal: `make run` builds and runs, `make test` builds and runs every test.
# Both install missing Debian packages first when run as root.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
# python3-pandas and python3-scipy run the seed's own script, which a test and the
# benchmark compare imucal with.
DEB_PACKAGES := cmake make g++ pkg-config libeigen3-dev nlohmann-json3-dev \
                libcpp-httplib-dev libssl-dev zlib1g-dev libsqlite3-dev sqlite3 libpq-dev \
                libgtest-dev libbenchmark-dev python3 python3-pandas python3-scipy \
                libcairo2-dev fonts-dejavu-core libgeographiclib-dev
# The tests' own PostgreSQL server and load balancer (started and stopped by them),
# poppler-utils to read back the certificates' PDF, curl for the documented examples,
# prometheus for promtool, which lints the metrics.
TEST_PACKAGES := postgresql-15 haproxy poppler-utils curl prometheus
# What `make check` needs beyond the build: poppler-utils reads the certificates'
# PDF back.
CHECK_PACKAGES := poppler-utils
BENCH_PACKAGES := time hyperfine wrk nginx curl
FUZZ_PACKAGES := clang libclang-rt-14-dev
ARM64_PACKAGES := g++-aarch64-linux-gnu qemu-user-static file
FUZZ_SECONDS ?= 30

.PHONY: deps test-deps bench-deps e2e-deps configure programs build install test check sanitize tsan fuzz run bench arm64 clean

define install_missing
	@missing=$$(for p in $(1); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing Debian packages:" $$missing; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	  else \
	    echo "missing Debian packages:" $$missing "(run as root or: sudo apt-get install" $$missing")"; \
	    exit 1; \
	  fi; \
	fi
endef

deps:
	$(call install_missing,$(DEB_PACKAGES))

test-deps:
	$(call install_missing,$(TEST_PACKAGES))

bench-deps:
	$(call install_missing,$(BENCH_PACKAGES))

configure: deps
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release

# The service and the command-line tool only: what `make run` and `make install` need.
programs: configure
	cmake --build $(BUILD_DIR) --parallel $(JOBS) --target imucald imucal imucal-upload

# Everything: the programs, the tests and the benchmarks.
build: configure
	cmake --build $(BUILD_DIR) --parallel $(JOBS)

# imucald, imucal and imucal-upload into $(PREFIX)/bin (/usr/local/bin).
PREFIX ?= /usr/local
install: programs
	install -d $(DESTDIR)$(PREFIX)/bin
	install -m 755 $(BUILD_DIR)/server/imucald $(BUILD_DIR)/cli/imucal $(BUILD_DIR)/cli/imucal-upload \
	  $(DESTDIR)$(PREFIX)/bin/

# The browser tests of the dashboard need Debian's chromium, node and npm (node
# may come with its own npm, as nodesource's does), and the packages pinned in
# tests/e2e/package-lock.json. `npm ci` runs only when the lockfile is newer than
# what it installed last.
E2E_MODULES := tests/e2e/node_modules/.package-lock.json
e2e-deps:
	$(call install_missing,chromium)
	@command -v npm >/dev/null || { \
	  if [ "$$(id -u)" = 0 ]; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq nodejs npm; \
	  else echo "missing node and npm (sudo apt-get install nodejs npm)"; exit 1; fi; }
	@$(MAKE) --no-print-directory $(E2E_MODULES)

$(E2E_MODULES): tests/e2e/package-lock.json
	cd tests/e2e && npm ci --no-audit --no-fund --loglevel=error
	@touch $@

# Every test (ctest labels: unit, service, postgres, fleet, spec, browser, docs,
# container).
test: test-deps e2e-deps build
	ctest --test-dir $(BUILD_DIR) --output-on-failure --parallel $(JOBS)

# The fast subset: the unit and service tests (real SQLite files, the real server
# on loopback). Needs neither root, nor network, nor PostgreSQL, nor chromium.
check: configure
	$(call install_missing,$(CHECK_PACKAGES))
	cmake --build $(BUILD_DIR) --parallel $(JOBS) --target core_tests domain_tests http_tests cli_tests server_tests
	ctest --test-dir $(BUILD_DIR) --output-on-failure --parallel $(JOBS) -L '^(unit|service)$$'

# The suite less the browser and container tests under AddressSanitizer and
# UndefinedBehaviorSanitizer. -O1, as the sanitizers' authors advise: assertions
# stay on, and Eigen's code runs some ten times faster than at -O0.
sanitize: deps test-deps
	cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-g -O1" \
	  -DIMUCAL_SANITIZE=address,undefined \
	  -DIMUCAL_BUILD_BENCH=OFF -DIMUCAL_E2E=OFF -DIMUCAL_CONTAINER_TESTS=OFF
	cmake --build build-sanitize --parallel $(JOBS)
	LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp \
	  ctest --test-dir build-sanitize --output-on-failure --parallel $(JOBS)

# The tests that run threads, under ThreadSanitizer: the server's (labels
# service, postgres, fleet), whose event and worker threads, store connection
# pools and caches they drive, and through uploads and the fleet list the core's
# parallel loops (every caller of ParallelFor). Left out: the unit tests, which
# but for the CLI's reads of its files in SummarizeRecordings' workers (the loop
# uploads run too) are single-threaded.
tsan: deps test-deps
	cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DIMUCAL_SANITIZE=thread \
	  -DIMUCAL_BUILD_BENCH=OFF -DIMUCAL_E2E=OFF -DIMUCAL_CONTAINER_TESTS=OFF
	cmake --build build-tsan --parallel $(JOBS) --target server_tests
	ctest --test-dir build-tsan --output-on-failure --parallel $(JOBS) --timeout 900 \
	  -L '^(service|postgres|fleet)$$'

# Each libFuzzer target for FUZZ_SECONDS on its seed corpus (a copy: the corpus
# in the repo is not grown by CI).
fuzz: deps
	$(call install_missing,$(FUZZ_PACKAGES))
	CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DIMUCAL_FUZZ=ON \
	  -DIMUCAL_SANITIZE=address,undefined -DIMUCAL_BUILD_TESTS=OFF -DIMUCAL_BUILD_BENCH=OFF
	cmake --build build-fuzz --parallel $(JOBS) --target xsens_reader_fuzz triaxial_reader_fuzz \
	  json_upload_fuzz
	for pair in xsens_reader:xsens triaxial_reader:triaxial json_upload:json; do \
	  target=$${pair%%:*}_fuzz; corpus=build-fuzz/corpus-$${pair#*:}; \
	  rm -rf $$corpus && cp -r tests/fuzz/corpus/$${pair#*:} $$corpus && \
	  build-fuzz/tests/fuzz/$$target -max_total_time=$(FUZZ_SECONDS) -max_len=65536 \
	    -print_final_stats=1 $$corpus || exit 1; \
	done

# The service on its embedded default: var/imucal.db, 127.0.0.1:8080. LISTEN, DB
# and MAX_UPLOAD_MB change them (or IMUCAL_LISTEN, IMUCAL_DB, IMUCAL_MAX_UPLOAD_MB
# in the environment). An admin key for DB is kept in ADMIN_KEY.
LISTEN ?= $(or $(IMUCAL_LISTEN),127.0.0.1:8080)
DB ?= $(or $(IMUCAL_DB),var/imucal.db)
MAX_UPLOAD_MB ?= $(or $(IMUCAL_MAX_UPLOAD_MB),64)
ADMIN_KEY ?= var/admin.key
run: programs
	@deploy/run_local.sh $(BUILD_DIR) "$(DB)" "$(LISTEN)" "$(MAX_UPLOAD_MB)" "$(ADMIN_KEY)"

# The core and the offline CLI cross-built for arm64 (Debian's cross compiler,
# GoogleTest from the sources libgtest-dev ships), their tests run under qemu-user.
arm64: deps
	$(call install_missing,$(ARM64_PACKAGES))
	cmake -S . -B build-arm64 -DCMAKE_BUILD_TYPE=Release -DCMAKE_SYSTEM_NAME=Linux \
	  -DCMAKE_SYSTEM_PROCESSOR=aarch64 -DCMAKE_CXX_COMPILER=aarch64-linux-gnu-g++ \
	  "-DCMAKE_CROSSCOMPILING_EMULATOR=qemu-aarch64-static;-L;/usr/aarch64-linux-gnu" \
	  -DIMUCAL_SERVICE=OFF -DIMUCAL_BUILD_BENCH=OFF
	cmake --build build-arm64 --parallel $(JOBS)
	file build-arm64/cli/imucal | grep -q aarch64
	ctest --test-dir build-arm64 --output-on-failure --parallel $(JOBS)

bench: build bench-deps test-deps
	bench/run.sh $(BUILD_DIR)
	bench/load.sh $(BUILD_DIR)
	bench/replicas.sh $(BUILD_DIR)
	bench/allan.sh $(BUILD_DIR)
	bench/multipos.sh $(BUILD_DIR)
	bench/layouts.sh $(BUILD_DIR)
	bench/fleet.sh $(BUILD_DIR)
	bench/flood.sh $(BUILD_DIR)
	bench/samples.sh $(BUILD_DIR)
	bench/refusals.sh $(BUILD_DIR)/server/imucald

clean:
	rm -rf $(BUILD_DIR)
