# Cortex-M4F cross build of the firmware core: a static library and a linked STM32L476 image.
# Run from the repository root as `make firmware-arm` (or `make -C firmware/arm`).
CC := arm-none-eabi-gcc
AR := arm-none-eabi-ar
SIZE := arm-none-eabi-size
OUT := ../build-arm
ARCH := -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
# float32 only: single-precision literals and no silent double promotion on a single-precision FPU.
CFLAGS := $(ARCH) -Os -std=c99 -Wall -Wextra -Werror -Wdouble-promotion -Wfloat-conversion -Wshadow -Wvla \
	-fsingle-precision-constant -fno-math-errno -ffunction-sections -fdata-sections -fno-common \
	-I../include -I../hal
LDFLAGS := $(ARCH) --specs=nano.specs --specs=nosys.specs -nostartfiles -Wl,--gc-sections \
	-Wl,-T,stm32l476.ld -Wl,-Map,$(OUT)/quadsim.map

CORE := kinematics servo robot walkscript sag fw_state protocol app
CORE_OBJ := $(CORE:%=$(OUT)/%.o)
IMAGE_OBJ := $(OUT)/startup.o $(OUT)/main.o $(OUT)/hal_stm32l476.o

.PHONY: all size clean
all: $(OUT)/libquadsim_core.a $(OUT)/quadsim.elf size

$(OUT):
	mkdir -p $@

$(OUT)/%.o: ../src/%.c ../include/*.h | $(OUT)
	$(CC) $(CFLAGS) -c $< -o $@
$(OUT)/startup.o: startup.c | $(OUT)
	$(CC) $(CFLAGS) -c $< -o $@
$(OUT)/main.o: main.c ../include/*.h | $(OUT)
	$(CC) $(CFLAGS) -c $< -o $@
$(OUT)/hal_stm32l476.o: ../hal/stm32l476/hal_stm32l476.c ../hal/hal.h | $(OUT)
	$(CC) $(CFLAGS) -c $< -o $@

$(OUT)/libquadsim_core.a: $(CORE_OBJ)
	rm -f $@
	$(AR) rcs $@ $^

$(OUT)/quadsim.elf: $(IMAGE_OBJ) $(OUT)/libquadsim_core.a stm32l476.ld
	$(CC) $(LDFLAGS) $(IMAGE_OBJ) $(OUT)/libquadsim_core.a -lm -o $@

size: $(OUT)/quadsim.elf $(OUT)/libquadsim_core.a
	@echo "== core library (per object; text = flash code+rodata, data+bss = static RAM) =="
	@$(SIZE) -t $(OUT)/libquadsim_core.a
	@echo "== linked image (startup + HAL + core + libm/libc from newlib-nano) =="
	@$(SIZE) $(OUT)/quadsim.elf

clean:
	rm -rf $(OUT)
