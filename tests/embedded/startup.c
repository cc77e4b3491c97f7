/* Reset handler for the emulated STM32F405: FPU on, .data copied, .bss zeroed, then
   main(); exit() flushes the semihosting stdout and ends QEMU with main's status. */
#include <stdint.h>
#include <stdlib.h>

extern uint32_t _data_load, _data_start, _data_end, _bss_start, _bss_end, _stack_top;
int main(void);
void reset_handler(void);
void _init(void);
void _fini(void);

/* newlib's exit() calls these without -nostartfiles' crt0. */
void _init(void) {}
void _fini(void) {}

/* The first two words of the vector table: the initial stack pointer and the reset handler. */
__attribute__((section(".vectors"), used)) static const uintptr_t vectors[2] = {
    (uintptr_t)&_stack_top,
    (uintptr_t)reset_handler,
};

void reset_handler(void)
{
    volatile uint32_t *cpacr = (volatile uint32_t *)0xE000ED88u;
    uint32_t *src = &_data_load, *dst = &_data_start;
    *cpacr |= 0xFu << 20; /* CP10 and CP11: full access to the FPU */
    __asm__ volatile("dsb\n\tisb");
    while (dst < &_data_end) {
        *dst++ = *src++;
    }
    for (dst = &_bss_start; dst < &_bss_end; ++dst) {
        *dst = 0;
    }
    exit(main());
}
