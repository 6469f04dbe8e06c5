/* Start-up of the STM32L476RG: the vector table (the Cortex-M4's 16 entries and the 82
 * interrupts of RM0351 table 58, those this port does not use pointing at Default_Handler),
 * and Reset_Handler: FPU on, .data copied from flash, .bss cleared, the clock to 80 MHz, then
 * main. */
#include <stdint.h>

#include "board.h"
#include "stm32l476.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);

void Reset_Handler(void);
void Default_Handler(void);

void Reset_Handler(void)
{
    SCB_CPACR |= 0xFu << 20; /* CP10, CP11: the FPU */
    __asm volatile("dsb\n\tisb");
    for (uint32_t *from = &_sidata, *to = &_sdata; to < &_edata;) {
        *to++ = *from++;
    }
    for (uint32_t *to = &_sbss; to < &_ebss;) {
        *to++ = 0;
    }
    board_clock_80mhz();
    (void)main();
    for (;;) {
    }
}

/* An unexpected interrupt or a fault: stop here, where a debugger finds it. */
void Default_Handler(void)
{
    for (;;) {
    }
}

typedef void (*vector)(void);
#define IRQ_COUNT 82u

__attribute__((section(".isr_vector"), used)) static const vector VECTORS[16 + IRQ_COUNT] = {
    [0] = (vector)(uintptr_t)&_estack,
    [1] = Reset_Handler,
    [2] = Default_Handler,  [3] = Default_Handler,  [4] = Default_Handler,
    [5] = Default_Handler,  [6] = Default_Handler,  [11] = Default_Handler,
    [12] = Default_Handler, [14] = Default_Handler, [15] = Default_Handler,
    [16 + IRQ_DMA1_CH7] = DMA1_Channel7_IRQHandler,
    [16 + IRQ_TIM2] = TIM2_IRQHandler,
    [16 + IRQ_USART1] = USART1_IRQHandler,
    [16 + IRQ_USART2] = USART2_IRQHandler,
};
