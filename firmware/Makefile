# The Eyes OF firmware core: plain make, the system C compiler.
#
#   make            the host library (build/host/libeyes_host.so) for the tests and the emulator
#   make san        the self-test under AddressSanitizer + UBSan (build/san/eyes_selftest)
#   make check      build and run the sanitized self-test (FUZZ_BYTES=... for a longer fuzz)
#   make report     static RAM, code size and worst stack of the core built for the 18x18
#                   platform (-fstack-usage, size), as docs/firmware.md quotes them
#   make clean
#
# Warnings are errors. -ffp-contract=off: no fused multiply-add, so that the float arithmetic
# (refined flow, attitude quaternion) rounds as eyes_of_gui.flow's and sim/imu.py's do.

CC ?= cc
CSTD = -std=c99
WARN = -Wall -Wextra -Wconversion -Wsign-conversion -Wshadow -Wstrict-prototypes \
       -Wmissing-prototypes -Wcast-align -Wvla -Werror
FP = -ffp-contract=off -fno-fast-math
INCLUDES = -Icore/include -Icore/src -Iport/host
CFLAGS_COMMON = $(CSTD) $(WARN) $(FP) $(INCLUDES)

CORE_SRC = core/src/codec.c core/src/messages.c core/src/params.c core/src/flow.c \
           core/src/tracking.c core/src/target.c \
           core/src/refined.c core/src/emath.c core/src/control.c core/src/storage.c \
           core/src/commands.c core/src/device.c
CORE_HDR = $(wildcard core/include/eyes/*.h) $(wildcard core/src/*.h)
HOST_SRC = port/host/host_port.c port/host/host_messages.c
HOST_HDR = port/host/host_port.h

BUILD = build
HOST_LIB = $(BUILD)/host/libeyes_host.so
SAN_BIN = $(BUILD)/san/eyes_selftest
SAN_FLAGS = -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all \
            -fno-omit-frame-pointer
FUZZ_BYTES ?= 2000000

.PHONY: all host san check report clean

all: host

host: $(HOST_LIB)

$(HOST_LIB): $(CORE_SRC) $(CORE_HDR) $(HOST_SRC) $(HOST_HDR) Makefile
	@mkdir -p $(dir $@)
	$(CC) $(CSTD) $(WARN) $(FP) $(INCLUDES) -O2 -fPIC -shared -o $@.tmp.$$$$ $(CORE_SRC) \
	    $(HOST_SRC) && mv -f $@.tmp.$$$$ $@

san: $(SAN_BIN)

$(SAN_BIN): $(CORE_SRC) $(CORE_HDR) tests/selftest.c tests/stub_port.c tests/stub_port.h Makefile
	@mkdir -p $(dir $@)
	$(CC) $(CSTD) $(WARN) $(FP) $(INCLUDES) -Itests $(SAN_FLAGS) -o $@.tmp.$$$$ $(CORE_SRC) \
	    tests/stub_port.c tests/selftest.c && mv -f $@.tmp.$$$$ $@

check: $(SAN_BIN)
	$(SAN_BIN) $(FUZZ_BYTES)

# The core alone, for the 18x18 platform, as an object per source: code and data sizes
# (size), and each function's stack frame (-fstack-usage, .su files).
REPORT_DIR = $(BUILD)/report
REPORT_FLAGS = $(CSTD) $(WARN) $(FP) -Icore/include -Icore/src -O2 -fstack-usage \
               -fcallgraph-info=su -fno-pie -DEYES_MAX_WIDTH=18 -DEYES_MAX_HEIGHT=18
REPORT_OBJ = $(patsubst core/src/%.c,$(REPORT_DIR)/%.o,$(CORE_SRC)) $(REPORT_DIR)/footprint.o
PYTHON ?= python3

$(REPORT_DIR)/%.o: core/src/%.c $(CORE_HDR) Makefile
	@mkdir -p $(dir $@)
	$(CC) $(REPORT_FLAGS) -c -o $@ $<

$(REPORT_DIR)/footprint.o: tests/footprint.c $(CORE_HDR) Makefile
	@mkdir -p $(dir $@)
	$(CC) $(REPORT_FLAGS) -c -o $@ $<

report: $(REPORT_OBJ)
	@$(PYTHON) tools/footprint.py $(REPORT_DIR)

clean:
	rm -rf $(BUILD)
