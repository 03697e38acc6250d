"""The emulated STM32L476 itself (stm32emu), on tiny ARM programs built here with arm-none-eabi-gcc: it
faults a float instruction before CPACR enables the FPU, names the function and the registers of a bad
access, refuses unmodelled registers, saves and restores the interrupted context, and refuses ELFs it
cannot run."""
from __future__ import annotations

import shutil
import struct
import subprocess

import pytest

from stm32emu import EmulationError, ImageError, Machine
from stm32emu.machine import is_fp_instruction

pytestmark = [pytest.mark.skipif(shutil.which("arm-none-eabi-gcc") is None, reason="needs arm-none-eabi-gcc"),
              pytest.mark.slow]  # builds and runs ARM images

LINKER = """
ENTRY(Reset_Handler)
MEMORY { FLASH (rx) : ORIGIN = 0x08000000, LENGTH = 64K  SRAM1 (rwx) : ORIGIN = 0x20000000, LENGTH = 96K }
_estack = ORIGIN(SRAM1) + LENGTH(SRAM1);
SECTIONS { .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : { *(.text*) *(.rodata*) } > FLASH
  .data : { *(.data*) } > SRAM1 AT > FLASH
  .bss (NOLOAD) : { *(.bss*) *(COMMON) _ebss = .; } > SRAM1 }
"""
VECTORS = """
#include <stdint.h>
extern uint32_t _estack;
void Reset_Handler(void);
void SysTick_Handler(void);
static void Default_Handler(void) { for (;;) {} }
__attribute__((section(".isr_vector"), used)) static void (*const vt[16])(void) = {
    (void (*)(void))&_estack, Reset_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, 0, 0, 0, 0, Default_Handler, Default_Handler, 0, Default_Handler, SysTick_Handler};
#define REG(a) (*(volatile uint32_t *)(a))
"""


def build(tmp_path, name: str, body: str):
    src, ld, elf = tmp_path / f"{name}.c", tmp_path / "t.ld", tmp_path / f"{name}.elf"
    src.write_text(VECTORS + body)
    ld.write_text(LINKER)
    subprocess.run(["arm-none-eabi-gcc", "-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard",
                    "-O1", "-g", "-nostdlib", "-nostartfiles", "-T", str(ld), str(src), "-o", str(elf)], check=True)
    return elf


def test_fp_instruction_encodings():
    assert is_fp_instruction(bytes.fromhex("77ee a77a"))   # vadd.f32 s15, s15, s15
    assert is_fp_instruction(bytes.fromhex("d2ed 007a"))   # vldr s15, [r2]
    assert not is_fp_instruction(bytes.fromhex("d3f8 882d"))  # ldr.w r2, [r3, #3464]
    assert not is_fp_instruction(bytes.fromhex("3301"))


def test_a_float_instruction_before_cpacr_faults(tmp_path):
    elf = build(tmp_path, "fp_early", """
volatile float x = 1.5f, y;
void SysTick_Handler(void) {}
void Reset_Handler(void) { y = x * 2.0f; REG(0xE000ED88) |= 0xFu << 20; for (;;) {} }
""")
    with pytest.raises(EmulationError, match=r"FPU is disabled.*NOCP.*in Reset_Handler\(\).*r0=.*pc=0800"):
        Machine(elf).run_for(0.001)


def test_after_cpacr_floats_run(tmp_path):
    elf = build(tmp_path, "fp_late", """
volatile float x = 1.5f, y;
void SysTick_Handler(void) {}
void Reset_Handler(void) { REG(0xE000ED88) |= 0xFu << 20; y = x * 2.0f; for (;;) {} }
""")
    m = Machine(elf)
    m.run_for(0.001)
    assert m.fpu_enabled


def test_a_bad_access_names_the_address_the_function_and_the_registers(tmp_path):
    elf = build(tmp_path, "poke", """
void SysTick_Handler(void) {}
__attribute__((noinline)) void poke_nowhere(uint32_t v) { REG(0x60000000) = v; }
void Reset_Handler(void) { poke_nowhere(0x1234); for (;;) {} }
""")
    with pytest.raises(EmulationError) as exc:
        Machine(elf).run_for(0.001)
    text = str(exc.value)
    assert "0x60000000" in text and "poke_nowhere()" in text and "r0=00001234" in text and "\n" not in text


def test_an_unmodelled_register_is_refused(tmp_path):
    elf = build(tmp_path, "usart1", """
void SysTick_Handler(void) {}
void Reset_Handler(void) { REG(0x40021060) |= 1u << 14; REG(0x40013800) = 1; for (;;) {} }
""")
    with pytest.raises(EmulationError, match=r"unmodelled peripheral address 0x40013800.*Reset_Handler"):
        Machine(elf).run_for(0.001)


def test_a_peripheral_with_its_clock_off_is_refused(tmp_path):
    elf = build(tmp_path, "noclock", """
void SysTick_Handler(void) {}
void Reset_Handler(void) { REG(0x40000800) = 1; for (;;) {} }
""")
    with pytest.raises(EmulationError, match=r"TIM4.CR1 accessed with the peripheral's clock off"):
        Machine(elf).run_for(0.001)


def test_interrupts_preserve_the_interrupted_context(tmp_path):
    # A SysTick every 100 cycles of 4 MHz MSI clobbers r0-r3, r12, lr and s0-s15 while the main loop
    # keeps a float and an integer running sum in them: any error in the frame shows in the result.
    elf = build(tmp_path, "ctx", """
volatile uint32_t ticks, done, isum;
volatile float fsum;
void SysTick_Handler(void) {
    __asm volatile("mov r0, #0\\n mov r1, #1\\n mov r2, #2\\n mov r3, #3\\n mov r12, #12\\n"
                   "vmov s0, r0\\n vmov s1, r1\\n vmov s2, r2\\n vmov s3, r3\\n vmov s15, r12"
                   ::: "r0", "r1", "r2", "r3", "r12", "s0", "s1", "s2", "s3", "s15");
    ticks++;
}
void Reset_Handler(void) {
    REG(0xE000ED88) |= 0xFu << 20;
    __asm volatile("dsb\\n isb");
    REG(0xE000E014) = 99; REG(0xE000E010) = 7;
    uint32_t s = 0; float f = 0.0f;
    for (uint32_t i = 1; i <= 5000; i++) { s += i ^ (s >> 3); f += (float)(i & 7) * 0.5f; }
    isum = s; fsum = f; done = 1;
    for (;;) { __asm volatile("wfi"); }
}
""")
    m = Machine(elf)
    m.run_for(0.05)
    s, f = 0, 0.0
    for i in range(1, 5001):
        s = (s + (i ^ (s >> 3))) & 0xFFFFFFFF
        f = struct.unpack("<f", struct.pack("<f", f + (i & 7) * 0.5))[0]
    sym = lambda name: m.read(m.image.address(name), 4)
    assert struct.unpack("<I", sym("done"))[0] == 1
    assert struct.unpack("<I", sym("ticks"))[0] > 100
    assert struct.unpack("<I", sym("isum"))[0] == s
    assert struct.unpack("<f", sym("fsum"))[0] == pytest.approx(f, rel=0, abs=0)
    assert m.now_s == pytest.approx(0.05)


def test_elfs_it_cannot_run(tmp_path):
    with pytest.raises(ImageError, match="does not exist"):
        Machine(tmp_path / "missing.elf")
    (tmp_path / "text.elf").write_text("not an elf")
    with pytest.raises(ImageError, match="not an ELF"):
        Machine(tmp_path / "text.elf")
    host = tmp_path / "host.o"
    (tmp_path / "host.c").write_text("int f(void) { return 1; }\n")
    subprocess.run(["cc", "-c", str(tmp_path / "host.c"), "-o", str(host)], check=True)
    with pytest.raises(ImageError, match="not a 32-bit little-endian ARM"):
        Machine(host)


def test_uart_bytes_at_the_wrong_baud_are_framing_errors(tmp_path):
    # UART4 on the 4 MHz MSI clock: BRR 35 is 114286 baud (0.8 % off 115200), BRR 40 is 100000 (13 %).
    def program(brr):
        return build(tmp_path, f"uart{brr}", f"""
volatile uint32_t got, last;
void SysTick_Handler(void) {{}}
void Reset_Handler(void) {{
    REG(0x40021058) |= 1u << 19;                       /* RCC APB1ENR1.UART4EN */
    REG(0x40004C0C) = {brr}; REG(0x40004C00) = 0xD;    /* BRR; CR1: UE, RE, TE */
    for (;;) {{ if (REG(0x40004C1C) & 0x20) {{ last = REG(0x40004C24); got++; }} }}
}}
""")
    for brr, want in ((35, 3), (40, 0)):
        m = Machine(program(brr))
        m.run_for(0.001)
        m.uart_send(b"abc")
        m.run_for(0.002)
        assert struct.unpack("<I", m.read(m.image.address("got"), 4))[0] == want, brr
        assert m.uart4.framing_errors == 3 - want


@pytest.mark.parametrize("latency, error", [(4, None), (3, "needs more than 3 flash wait states")])
def test_the_clock_tree_from_what_was_programmed(tmp_path, latency, error):
    elf = build(tmp_path, f"pll{latency}", f"""
void SysTick_Handler(void) {{}}
void Reset_Handler(void) {{
    REG(0x40021000) |= 1u << 16;                          /* HSEON */
    while (!(REG(0x40021000) & (1u << 17))) {{}}          /* HSERDY */
    REG(0x4002100C) = 3u | (0u << 4) | (20u << 8) | (1u << 24);  /* HSE, M = 1, N = 20, R = 2, PLLREN */
    REG(0x40021000) |= 1u << 24;                          /* PLLON */
    while (!(REG(0x40021000) & (1u << 25))) {{}}
    REG(0x40022000) = (REG(0x40022000) & ~7u) | {latency}u;
    REG(0x40021008) = 3u;                                 /* SW = PLL */
    for (;;) {{}}
}}
""")
    m = Machine(elf)
    if error:
        with pytest.raises(EmulationError, match=error):
            m.run_for(0.001)
        return
    m.run_for(0.001)
    assert m.sysclk_hz == 80_000_000 and (m.rcc.regs[m.rcc.CFGR] >> 2 & 3) == 3


def test_a_higher_priority_interrupt_preempts_a_handler_and_returns_into_it(tmp_path):
    # IRQ0 (pended by software, priority 0x80) runs a long float loop; SysTick (priority 0x00) preempts
    # it every 50 cycles and clobbers the caller-saved registers. The loop's result must survive.
    src = tmp_path / "nest.c"
    src.write_text("""
#include <stdint.h>
#define REG(a) (*(volatile uint32_t *)(a))
extern uint32_t _estack;
void Reset_Handler(void);
volatile uint32_t ticks, ticks_in_irq, irq_done, in_irq;
volatile float irq_sum;
static void Default_Handler(void) { for (;;) {} }
void SysTick_Handler(void) {
    __asm volatile("mov r0, #7\\n mov r1, #7\\n mov r2, #7\\n mov r3, #7\\n vmov s0, r0\\n vmov s1, r1"
                   ::: "r0", "r1", "r2", "r3", "s0", "s1");
    ticks++;
    if (in_irq) { ticks_in_irq++; }
}
void IRQ0_Handler(void) {
    in_irq = 1;
    float f = 0.0f;
    for (uint32_t i = 1; i <= 3000; i++) { f += (float)(i & 3) * 0.25f; }
    irq_sum = f; in_irq = 0; irq_done = 1;
}
__attribute__((section(".isr_vector"), used)) static void (*const vt[17])(void) = {
    (void (*)(void))&_estack, Reset_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler,
    Default_Handler, 0, 0, 0, 0, Default_Handler, Default_Handler, 0, Default_Handler, SysTick_Handler,
    IRQ0_Handler};
void Reset_Handler(void) {
    REG(0xE000ED88) |= 0xFu << 20;
    __asm volatile("dsb\\n isb");
    REG(0xE000ED20) = 0x00u << 24;             /* SHPR3: SysTick priority 0 */
    *(volatile uint8_t *)0xE000E400 = 0x80;    /* IPR0: IRQ0 priority 0x80 */
    REG(0xE000E100) = 1; REG(0xE000E200) = 1;  /* enable and pend IRQ0 */
    REG(0xE000E014) = 49; REG(0xE000E010) = 7;
    for (;;) { __asm volatile("wfi"); }
}
""")
    (tmp_path / "t.ld").write_text(LINKER)
    elf = tmp_path / "nest.elf"
    subprocess.run(["arm-none-eabi-gcc", "-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard",
                    "-O1", "-g", "-nostdlib", "-nostartfiles", "-T", str(tmp_path / "t.ld"), str(src), "-o", str(elf)],
                   check=True)
    m = Machine(elf)
    m.run_for(0.1)
    word = lambda name: m.read(m.image.address(name), 4)
    assert struct.unpack("<I", word("irq_done"))[0] == 1
    assert struct.unpack("<I", word("ticks_in_irq"))[0] > 10, "SysTick never preempted the IRQ handler"
    assert struct.unpack("<f", word("irq_sum"))[0] == sum((i & 3) * 0.25 for i in range(1, 3001))
    assert m.active == []
