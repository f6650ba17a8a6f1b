# Thin wrapper around CMake for the README's commands. `make demo` and `make test` install the
# Debian packages droptest needs (as root; otherwise they print the apt-get line and stop).

BUILD      ?= build
BUILD_ASAN ?= build-asan
BUILD_SYS  ?= build-system-sundials
# Every build tree links the one SUNDIALS built from Debian's source in the main tree's cache.
SUNDIALS   = -DDROPTEST_SUNDIALS_DIR=$(abspath $(BUILD))/sundials
JOBS       ?= $(shell nproc 2>/dev/null || echo 2)

# Build and test dependencies, all Debian 12 packages (docs/dependencies.md says why each).
# dpkg-dev: `apt-get source` and dpkg-source, which fetch and unpack Debian's SUNDIALS source
# package for the build (cmake/sundials.cmake); libsundials-dev names its version.
PACKAGES = gcc make libc6-dev cmake pkg-config liblua5.4-dev libsundials-dev libcjson-dev \
           libsqlite3-dev nettle-dev sqlite3 libcmocka-dev libplplot-dev plplot-driver-cairo \
           libnlopt-dev libmodbus-dev dpkg-dev
# Only the test suite's: a real browser for the HTML report (and `report --format pdf`'s printer,
# which a user who wants PDF installs too), libpng to read its screenshot, poppler-utils to read
# the PDFs' text, LaTeX to compile the TeX report's tables, and a one-node Slurm cluster for
# droptest slurm (tests/slurm.sh), and GNU time for the peak memory the tests and benchmarks read.
TEST_PACKAGES = chromium libpng-dev poppler-utils texlive-latex-base slurm-wlm munge time
# Only `make fuzz`'s: clang, and the libFuzzer runtime (libclang_rt.fuzzer) beside it.
FUZZ_PACKAGES = clang libclang-rt-14-dev

.PHONY: all deps deps-test deps-fuzz configure build demo test check check-asan fuzz perf format clean

all: build

deps deps-test deps-fuzz:
	@missing=""; \
	for p in $(PACKAGES) $(if $(filter deps-test,$@),$(TEST_PACKAGES)) \
	           $(if $(filter deps-fuzz,$@),$(FUZZ_PACKAGES)); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" != 0 ]; then \
	    echo "droptest: missing Debian packages:$$missing"; \
	    echo "run as root:  apt-get update && apt-get install -y --no-install-recommends$$missing"; \
	    exit 1; \
	  fi; \
	  echo "droptest: installing$$missing"; \
	  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $$missing; \
	fi

configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo $(SUNDIALS)

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# The main job: the paper campaign (Tables 3-4) into the default droptest.db.
DB ?= droptest.db
demo: build
	$(BUILD)/droptest run campaigns/paper_tables.lua --db $(DB) --param out=$(CURDIR)/report

# The whole suite: the release build, then the same tests under AddressSanitizer and UBSan.
# The tests run JOBS at a time (the processors; each test is one process at a time mostly):
# the suite and its ASan/UBSan run in about 8 minutes on 2 cores, against 14 one by one.
test: deps-test build
	ctest --test-dir $(BUILD) -j $(JOBS) --output-on-failure
	$(MAKE) --no-print-directory check-asan

check: test

check-asan: deps-test
	cmake -S . -B $(BUILD_ASAN) -DCMAKE_BUILD_TYPE=Debug -DDROPTEST_SANITIZE=ON $(SUNDIALS)
	cmake --build $(BUILD_ASAN) -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp:print_suppressions=0 \
	  ctest --test-dir $(BUILD_ASAN) -j $(JOBS) --output-on-failure

# Fuzzing (docs/security.md), not part of `make test`: each target for FUZZ_SECONDS, under
# libFuzzer with ASan and UBSan, in its own build. `make fuzz TARGET=gearfile FUZZ_SECONDS=600`.
# Seeds are read from tests/fuzz/TARGET/ (and the shipped gear and rig files), words from
# tests/fuzz/TARGET.dict; what the fuzzer adds goes to BUILD_FUZZ/corpus/, and a crash to
# BUILD_FUZZ/crashes/TARGET/ (copy it into tests/fuzz/regress/TARGET/).
BUILD_FUZZ   ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZ_TARGETS  = gearfile rigfile replay campaign sql history
TARGET       ?= $(FUZZ_TARGETS)
FUZZ_FLAGS   ?=
fuzz: deps-fuzz deps
	CC=clang cmake -S . -B $(BUILD_FUZZ) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDROPTEST_FUZZ=ON $(SUNDIALS)
	cmake --build $(BUILD_FUZZ) -j $(JOBS) --target $(addprefix fuzz_,$(TARGET))
	@for t in $(TARGET); do \
	  mkdir -p $(BUILD_FUZZ)/corpus/$$t $(BUILD_FUZZ)/crashes/$$t || exit 1; \
	  echo "droptest: fuzzing $$t for $(FUZZ_SECONDS) s"; \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp:print_suppressions=0 \
	  $(BUILD_FUZZ)/tests/fuzz/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -timeout=10 \
	    -rss_limit_mb=2048 -close_fd_mask=1 -print_final_stats=1 \
	    -artifact_prefix=$(BUILD_FUZZ)/crashes/$$t/ -dict=tests/fuzz/$$t.dict $(FUZZ_FLAGS) \
	    $(BUILD_FUZZ)/corpus/$$t tests/fuzz/$$t \
	    $$(case $$t in gearfile) echo campaigns/gears;; rigfile) echo campaigns/rigs;; esac) \
	    || exit 1; \
	done

# Benchmarks, not tests: figures go to docs/performance.md. The drop benchmarks run twice, against
# the SUNDIALS built here and against Debian's (BUILD_SYS), so that the gain is a ratio.
perf: build
	cmake -S . -B $(BUILD_SYS) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDROPTEST_SYSTEM_SUNDIALS=ON
	cmake --build $(BUILD_SYS) -j $(JOBS) --target bench_drop bench_sim
	$(BUILD)/tests/bench_drop
	$(BUILD_SYS)/tests/bench_drop
	$(BUILD)/tests/bench_drop --rig campaigns/rigs/paper_rig.lua
	$(BUILD_SYS)/tests/bench_drop --rig campaigns/rigs/paper_rig.lua
	$(BUILD_SYS)/tests/bench_sim
	$(BUILD)/tests/bench_sim
	$(BUILD)/tests/bench_store $(BUILD)/bench_store.db
	$(BUILD)/tests/bench_campaign $(BUILD)/droptest $(BUILD)
	bash tests/perf/bench_report.sh $(BUILD)/droptest . $(BUILD) 5
	bash tests/perf/bench_merge.sh $(BUILD)/droptest . $(BUILD) 5
	bash tests/perf/bench_jobs.sh $(BUILD)/droptest . $(BUILD)/bench_jobs 5

format:
	clang-format -i core/*.c core/*.h core/bench/*.c core/bench/*.h db/*.c db/*.h lua/*.c lua/*.h tests/*.c tests/*.h tests/perf/*.c tests/fuzz/*.c

clean:
	rm -rf $(BUILD) $(BUILD_ASAN) $(BUILD_FUZZ) $(BUILD_SYS)
