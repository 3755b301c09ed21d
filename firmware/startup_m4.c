/* Minimal Cortex-M4F start-up: vector table, .data/.bss set-up, FPU enable, SysTick. */
#include <stdint.h>

extern uint32_t _stack_top, _etext, _sdata, _edata, _sbss, _ebss;
int main(void);
void SysTick_Handler(void);
void Fault_Handler(void);

void Reset_Handler(void) {
    uint32_t *src = &_etext;
    uint32_t *dst = &_sdata;
    while (dst < &_edata) {
        *dst++ = *src++;
    }
    for (dst = &_sbss; dst < &_ebss; ++dst) {
        *dst = 0u;
    }
    /* CPACR: full access to CP10 and CP11 (the single-precision FPU). */
    *(volatile uint32_t *)0xE000ED88u |= (0xFu << 20);
    __asm__ volatile("dsb\n isb");
    (void)main();
    for (;;) {
    }
}

typedef void (*handler_t)(void);
typedef union {
    uint32_t *stack;
    handler_t handler;
} vector_t;

__attribute__((section(".vectors"), used)) static const vector_t vectors[16] = {
    {.stack = &_stack_top},        /* initial stack pointer */
    {.handler = Reset_Handler},    /* reset */
    {.handler = Fault_Handler},    /* NMI */
    {.handler = Fault_Handler},    /* HardFault */
    {.handler = Fault_Handler},    /* MemManage */
    {.handler = Fault_Handler},    /* BusFault */
    {.handler = Fault_Handler},    /* UsageFault */
    {.handler = 0}, {.handler = 0}, {.handler = 0}, {.handler = 0}, /* reserved */
    {.handler = Fault_Handler},    /* SVCall */
    {.handler = Fault_Handler},    /* DebugMon */
    {.handler = 0},                /* reserved */
    {.handler = Fault_Handler},    /* PendSV */
    {.handler = SysTick_Handler},  /* SysTick */
};
