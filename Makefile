# neckmon: top-level build.  make run | make test | make bench | make fuzz | make install
#
# Dependencies are Debian packages; `make deps` installs the missing ones with apt-get.
# SAN=1 builds everything with -fsanitize=address,undefined into build-san/.

PREFIX ?= /usr/local
CC ?= cc
SAN ?= 0
MPI ?= 0

ifeq ($(SAN),1)
BUILD := build-san
SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
OPT := -O1 -g
else
BUILD := build
SANFLAGS :=
OPT := -O3 -g
endif

DEB_PACKAGES := build-essential pkg-config zlib1g-dev libmatio-dev libhdf5-dev libsundials-dev libcjson-dev libcmocka-dev
# the packages `make fuzz` needs on top
DEB_FUZZ := clang libclang-rt-14-dev
# the packages `make test` needs on top: headless Chromium and python3 (tools/png_check.py)
# for the browser test of report.html (tests/cli/html.sh)
DEB_TEST := chromium python3
# MPI=1: `neckmon batch --mpi` built with Debian's OpenMPI (mpicc, -DNM_MPI) into build-mpi/
# (build-mpi-san/ with SAN=1); the packages it needs on top
DEB_MPI := openmpi-bin libopenmpi-dev
ifeq ($(MPI),1)
BUILD := $(subst build,build-mpi,$(BUILD))
CC := mpicc
CPPFLAGS += -DNM_MPI
DEB_PACKAGES += $(DEB_MPI)
endif

# PGO=1 (the default; off under SAN=1): a profile-guided build. Every object is first compiled
# instrumented, in its own place (GCC finds a static function's counts by a key made with the
# object's path), linked into $(BUILD)/pgo-gen/neckmon and run on a few bundled tests
# (tools/pgo_train.sh; not the benchmark's); then compiled again with the counts beside it:
# branches, inlining and loop unrolling as the real work takes them. No number changes (no
# floating-point reassociation; the files of a run are the same byte for byte). A change of any
# source makes a new profile (the objects depend on its stamp), so a rebuild compiles twice:
# PGO=0 for quick edit-compile turns.
PGO ?= 1

# ARCH: the instruction set the objects are compiled for. Where the building machine has
# x86-64-v3 (AVX2, BMI, FMA, LZCNT, MOVBE ...: Intel Haswell, AMD Excavator and later; asked of
# the compiler's -march=native), x86-64-v3 without FMA: GCC vectorises the element loops four
# doubles wide instead of two (3 ms less simulation in bench_run). -mno-fma keeps every result
# the same to the last bit as a baseline x86-64 build: GCC 12 fuses a multiply and an
# alternating add/subtract into vfmaddsub even under -ffp-contract=off, which rounds
# differently. The binary then runs only on such CPUs: `make ARCH=` builds one for any x86-64.
V3_MACROS := __AVX__ __AVX2__ __BMI__ __BMI2__ __F16C__ __FMA__ __LZCNT__ __MOVBE__ __XSAVE__
ifeq ($(origin ARCH),undefined)
ARCH := $(if $(filter $(words $(V3_MACROS)),$(words $(sort $(filter $(V3_MACROS),$(shell \
          $(CC) -march=native -dM -E -x c /dev/null 2>/dev/null | cut -d' ' -f2))))),\
          -march=x86-64-v3 -mno-fma)
endif
OPT += $(ARCH)
# sqrt() without errno (neckmon never reads errno after a math function): GCC can then take the
# square roots of a loop four at a time (the muscles' segment lengths); the same numbers
OPT += -fno-math-errno

ifneq ($(SAN),0)
PGO := 0
endif
ifeq ($(PGO),gen) # NM_PROFILE_GEN: `neckmon run` then leaves by exit(), which writes the counts
OPT += -fprofile-generate -fprofile-update=atomic -DNM_PROFILE_GEN
LDFLAGS += -fprofile-generate
else ifeq ($(PGO),1)
PGO_STAMP := $(BUILD)/pgo.stamp
PGO_CFLAGS := -fprofile-use -fprofile-partial-training -Wno-missing-profile
endif

PKGS := hdf5-serial matio libcjson zlib
PKG_CFLAGS = $(shell pkg-config --cflags $(PKGS) 2>/dev/null)
PKG_LIBS = $(shell pkg-config --libs $(PKGS) 2>/dev/null) \
           -L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5_hl -lhdf5

# the neckmon executable links HDF5 and matio statically when Debian ships the archives (it
# does, in libhdf5-dev and libmatio-dev): the shared libhdf5 pulls in some 30 libraries (curl,
# TLS, Kerberos) for drivers neckmon never uses, and loading them is half of a short run's
# start-up (`make bench`, bench_run). HDF5's own szip, aec and zlib and SUNDIALS' CVODE come
# from their archives too where present (libaec-dev, zlib1g-dev, libsundials-dev ship them):
# four shared objects fewer to map and relocate, 27 page faults and some 0.6 ms fewer for
# `neckmon --version` on this machine. Only cJSON (no archive in Debian), libm and libc stay
# shared. Tests and benchmarks link the shared libraries.
LIB_A := /usr/lib/x86_64-linux-gnu
HDF5_A := $(LIB_A)/hdf5/serial
STATIC_A := $(wildcard $(LIB_A)/libmatio.a $(HDF5_A)/libhdf5_hl.a $(HDF5_A)/libhdf5.a)
STATIC_DEPS := $(wildcard $(LIB_A)/libsz.a $(LIB_A)/libaec.a $(LIB_A)/libz.a)
STATIC_CVODE := $(wildcard $(LIB_A)/libsundials_cvode.a)
ifeq ($(words $(STATIC_A)),3)
BIN_LIBS = $(STATIC_A) $(shell pkg-config --libs libcjson 2>/dev/null) \
           $(if $(filter 3,$(words $(STATIC_DEPS))),$(STATIC_DEPS),-lsz -lz) -ldl -lpthread \
           $(or $(STATIC_CVODE),-lsundials_cvode) -lm
else
BIN_LIBS = $(LDLIBS)
endif

CPPFLAGS += -Iinclude -Isrc -Itests -D_POSIX_C_SOURCE=200809L -DNM_SHARED_DEFAULT='"../shared"'
CFLAGS += -std=c11 -Wall -Wextra -Wpedantic $(OPT) $(SANFLAGS) $(PKG_CFLAGS)
LDFLAGS += $(SANFLAGS)
LDLIBS += $(PKG_LIBS) -lsundials_cvode -lm

LIB_SRC := $(filter-out src/cli/%,$(wildcard src/*/*.c))
CLI_SRC := $(wildcard src/cli/*.c)
TEST_SRC := $(wildcard tests/unit/test_*.c)
VAL_SRC := $(wildcard tests/validation/test_*.c)
FUZZ_SRC := $(wildcard fuzz/fuzz_*.c)
BENCH_SRC := $(wildcard bench/bench_*.c)
HEADERS := $(wildcard include/neckmon/*.h src/*/*.h tests/*.h fuzz/*.h)

LIB := $(BUILD)/libneckmon.a
BIN := $(BUILD)/neckmon
LIB_OBJ := $(LIB_SRC:%.c=$(BUILD)/obj/%.o)
CLI_OBJ := $(CLI_SRC:%.c=$(BUILD)/obj/%.o)
TEST_BIN := $(TEST_SRC:tests/unit/%.c=$(BUILD)/tests/%)
VAL_BIN := $(VAL_SRC:tests/validation/%.c=$(BUILD)/tests/validation/%)
BENCH_BIN := $(BENCH_SRC:bench/%.c=$(BUILD)/bench/%)
FUZZ_BIN := $(FUZZ_SRC:fuzz/%.c=$(BUILD)/fuzz/%)

ifeq ($(PGO),gen) # the instrumented library and executable, beside the real ones
LIB := $(BUILD)/pgo-gen/libneckmon.a
BIN := $(BUILD)/pgo-gen/neckmon
endif

EXAMPLE ?= dummy_inputs/isomme/NBDL_12g_1607
OUT ?= out

.PHONY: all deps run test test-unit test-cli bench fuzz fuzz-build install clean check-deps check-test-deps test-mpi test-mpi-run
.DELETE_ON_ERROR:

all: check-deps $(BIN)

# ---------------------------------------------------------------- dependencies

deps:
	@tools/deps.sh $(DEB_PACKAGES) $(DEB_TEST)

check-deps:
	@tools/deps.sh --check $(DEB_PACKAGES) || tools/deps.sh $(DEB_PACKAGES)

check-test-deps: | check-deps
	@tools/deps.sh --check $(DEB_TEST) || tools/deps.sh $(DEB_TEST)

# ---------------------------------------------------------------- build

# the packages are checked (and installed) before anything compiles, also under make -j
$(BUILD)/obj/%.o: %.c $(HEADERS) $(PGO_STAMP) | check-deps
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(PGO_CFLAGS) -c $< -o $@

ifeq ($(PGO),1)
# the profile: every object compiled instrumented (-B: whatever is there), the old counts
# cleared, the training runs (each object's counts, .gcda, land beside it); the stamp goes first
# so that a failure half way leaves no instrumented object looking final
$(PGO_STAMP): $(LIB_SRC) $(CLI_SRC) $(HEADERS) tools/pgo_train.sh | check-deps
	@rm -f $@
	@echo "== profile-guided build: an instrumented neckmon ($(BUILD)/pgo-gen), trained by tools/pgo_train.sh"
	@$(MAKE) --no-print-directory -B PGO=gen $(BUILD)/pgo-gen/neckmon
	@find $(BUILD)/obj -name '*.gcda' -delete
	@tools/pgo_train.sh $(BUILD)/pgo-gen/neckmon $(BUILD)/pgo-gen/train
	@touch $@
endif

$(LIB): $(LIB_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@
	ar rcs $@ $^

# the executable's relative relocations packed (DT_RELR, binutils 2.38 and glibc 2.36 on): a
# table of 760 bytes instead of 54 KB to read at start-up, 0.1 ms of `neckmon --version`
RELR := $(if $(shell $(CC) -Wl,-z,pack-relative-relocs -shared -x c /dev/null -o /dev/null 2>&1),,\
          -Wl,-z,pack-relative-relocs)
$(BIN): $(CLI_OBJ) $(LIB)
	$(CC) $(LDFLAGS) $(RELR) $(CLI_OBJ) $(LIB) $(BIN_LIBS) -o $@

$(BUILD)/tests/%: tests/unit/%.c tests/nm_test.h $(LIB) $(HEADERS) | check-test-deps
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(LDFLAGS) $< $(LIB) $(LDLIBS) -lcmocka -o $@

# validation against the human experiments in ../shared/reference/validation; each writes its
# comparison table to $(BUILD)/validation/<name>.md
$(BUILD)/tests/validation/%: tests/validation/%.c tests/nm_test.h $(wildcard tests/validation/*.h) $(LIB) $(HEADERS) | check-test-deps
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) -DNM_VALIDATION_DIR='"$(BUILD)/validation"' $(CFLAGS) $(LDFLAGS) $< $(LIB) $(LDLIBS) -lcmocka -o $@

$(BUILD)/bench/%: bench/%.c $(LIB) $(HEADERS)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) $(LDFLAGS) $< $(LIB) $(LDLIBS) -o $@

# ---------------------------------------------------------------- run, test, bench

run: all
	@tools/run_example.sh $(BIN) $(EXAMPLE) $(OUT)

test: all check-test-deps $(TEST_BIN) $(VAL_BIN)
	@tools/run_tests.sh $(BUILD) $(TEST_BIN) $(VAL_BIN)

bench: all $(BENCH_BIN)
	@set -e; for b in $(BENCH_BIN); do echo "== $$b"; $$b; done
	@echo "== bench/bench_batch.sh"; bench/bench_batch.sh $(BIN)

# the MPI batch (2 ranks on this machine) against a single-machine batch of the same inputs
test-mpi:
	@$(MAKE) --no-print-directory MPI=1 test-mpi-run

test-mpi-run: all
	@tests/mpi/batch_mpi.sh $(BIN)

# ---------------------------------------------------------------- fuzzing (clang + libFuzzer)

FUZZ_CC := clang
FUZZ_FLAGS := -g -O1 -fsanitize=fuzzer,address,undefined -std=c11 -Iinclude -Isrc \
              -D_POSIX_C_SOURCE=200809L $(PKG_CFLAGS)
FUZZ_SECONDS ?= 60

$(BUILD)/fuzz/%: fuzz/%.c $(LIB_SRC) $(HEADERS)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_FLAGS) $< $(LIB_SRC) $(PKG_LIBS) -lsundials_cvode -lm -o $@

fuzz-build:
	@tools/deps.sh --check $(DEB_PACKAGES) $(DEB_FUZZ) || tools/deps.sh $(DEB_PACKAGES) $(DEB_FUZZ)
	@$(MAKE) --no-print-directory $(FUZZ_BIN)

fuzz: fuzz-build
	@tools/run_fuzz.sh $(FUZZ_SECONDS) $(FUZZ_BIN)

# ---------------------------------------------------------------- install, clean

install: all
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/lib $(DESTDIR)$(PREFIX)/include/neckmon
	install -d $(DESTDIR)$(PREFIX)/share/neckmon
	install -m 755 $(BIN) $(DESTDIR)$(PREFIX)/bin/neckmon
	install -m 644 $(LIB) $(DESTDIR)$(PREFIX)/lib/libneckmon.a
	install -m 644 include/neckmon/*.h $(DESTDIR)$(PREFIX)/include/neckmon/
	cp -r neckmodel injury $(DESTDIR)$(PREFIX)/share/neckmon/ 2>/dev/null || true

clean:
	rm -rf build build-san build-mpi build-mpi-san out
