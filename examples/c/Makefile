# The 1 kHz plant / 100 Hz controller example (README.md). Needs design.json here,
# or DESIGN=path/to/design.json.
PYTHON ?= python3
CC ?= cc
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -Werror -pedantic
DESIGN ?= design.json
BUILD ?= build
SAMPLE_TIME ?= 0.01

$(BUILD)/yaw_loop: main.c $(BUILD)/ahinf.c
	$(CC) $(CFLAGS) -I$(BUILD) main.c $(BUILD)/ahinf.c -lm -o $@

$(BUILD)/ahinf.c: $(DESIGN)
	$(PYTHON) -m adaptive_hinf export $(DESIGN) --out $(BUILD) --sample-time $(SAMPLE_TIME)

run: $(BUILD)/yaw_loop
	$(BUILD)/yaw_loop

clean:
	rm -rf $(BUILD)

.PHONY: run clean
