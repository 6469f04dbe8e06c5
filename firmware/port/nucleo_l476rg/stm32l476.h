/* The STM32L476RG registers this port uses, written from the reference manual (RM0351):
 * base addresses (section 2.2.2) and offsets (each peripheral's register map). Only what the
 * port touches; no vendor headers. */
#ifndef STM32L476_H
#define STM32L476_H

#include <stdint.h>

#define REG(address) (*(volatile uint32_t *)(address))

/* RCC (0x4002 1000), RM0351 6.4 */
#define RCC_BASE 0x40021000u
#define RCC_CR REG(RCC_BASE + 0x00u)
#define RCC_CFGR REG(RCC_BASE + 0x08u)
#define RCC_PLLCFGR REG(RCC_BASE + 0x0Cu)
#define RCC_AHB1ENR REG(RCC_BASE + 0x48u)
#define RCC_AHB2ENR REG(RCC_BASE + 0x4Cu)
#define RCC_APB1ENR1 REG(RCC_BASE + 0x58u)
#define RCC_APB2ENR REG(RCC_BASE + 0x60u)
#define RCC_BDCR REG(RCC_BASE + 0x90u)
#define RCC_CR_MSIPLLEN (1u << 2)
#define RCC_BDCR_LSEON (1u << 0)
#define RCC_BDCR_LSERDY (1u << 1)
#define RCC_PLLCFGR_SRC_MSI 1u
#define RCC_APB1ENR1_PWREN (1u << 28)
#define PWR_CR1 REG(0x40007000u)
#define PWR_CR1_DBP (1u << 8)
#define RCC_CR_HSION (1u << 8)
#define RCC_CR_HSIRDY (1u << 10)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)
#define RCC_CFGR_SW_PLL 3u
#define RCC_CFGR_SWS_MASK (3u << 2)
#define RCC_CFGR_SWS_PLL (3u << 2)
#define RCC_PLLCFGR_SRC_HSI16 2u
#define RCC_PLLCFGR_PLLN(n) ((uint32_t)(n) << 8)
#define RCC_PLLCFGR_PLLREN (1u << 24)
#define RCC_AHB1ENR_DMA1EN (1u << 0)
#define RCC_AHB2ENR_GPIOAEN (1u << 0)
#define RCC_AHB2ENR_GPIOBEN (1u << 1)
#define RCC_AHB2ENR_GPIOCEN (1u << 2)
#define RCC_APB1ENR1_TIM2EN (1u << 0)
#define RCC_APB1ENR1_TIM3EN (1u << 1)
#define RCC_APB1ENR1_USART2EN (1u << 17)
#define RCC_APB2ENR_USART1EN (1u << 14)

/* FLASH (0x4002 2000), RM0351 3.7 */
#define FLASH_BASE_REG 0x40022000u
#define FLASH_ACR REG(FLASH_BASE_REG + 0x00u)
#define FLASH_KEYR REG(FLASH_BASE_REG + 0x08u)
#define FLASH_SR REG(FLASH_BASE_REG + 0x10u)
#define FLASH_CR REG(FLASH_BASE_REG + 0x14u)
#define FLASH_ACR_LATENCY_4WS 4u
#define FLASH_ACR_PRFTEN (1u << 8)
#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)
#define FLASH_ACR_DCRST (1u << 12)
#define FLASH_KEY1 0x45670123u
#define FLASH_KEY2 0xCDEF89ABu
#define FLASH_SR_BSY (1u << 16)
#define FLASH_SR_ERRORS 0x0000C3FAu /* OPERR PROGERR WRPERR PGAERR SIZERR PGSERR MISERR FASTERR RDERR OPTVERR */
#define FLASH_SR_EOP (1u << 0)
#define FLASH_CR_PG (1u << 0)
#define FLASH_CR_PER (1u << 1)
#define FLASH_CR_PNB(page) ((uint32_t)(page) << 3)
#define FLASH_CR_BKER (1u << 11)
#define FLASH_CR_STRT (1u << 16)
#define FLASH_CR_LOCK (1u << 31)

/* GPIO (A 0x4800 0000, B 0x4800 0400, C 0x4800 0800), RM0351 8.5 */
#define GPIOA 0x48000000u
#define GPIOB 0x48000400u
#define GPIOC 0x48000800u
#define GPIO_MODER(port) REG((port) + 0x00u)
#define GPIO_OTYPER(port) REG((port) + 0x04u)
#define GPIO_OSPEEDR(port) REG((port) + 0x08u)
#define GPIO_PUPDR(port) REG((port) + 0x0Cu)
#define GPIO_IDR(port) REG((port) + 0x10u)
#define GPIO_BSRR(port) REG((port) + 0x18u)
#define GPIO_AFRL(port) REG((port) + 0x20u)
#define GPIO_AFRH(port) REG((port) + 0x24u)
#define GPIO_MODE_INPUT 0u
#define GPIO_MODE_OUTPUT 1u
#define GPIO_MODE_AF 2u

/* USART (1 0x4001 3800, 2 0x4000 4400), RM0351 40.8 */
#define USART1 0x40013800u
#define USART2 0x40004400u
#define USART_CR1(u) REG((u) + 0x00u)
#define USART_CR3(u) REG((u) + 0x08u)
#define USART_BRR(u) REG((u) + 0x0Cu)
#define USART_ISR(u) REG((u) + 0x1Cu)
#define USART_ICR(u) REG((u) + 0x20u)
#define USART_RDR(u) REG((u) + 0x24u)
#define USART_TDR(u) REG((u) + 0x28u)
#define USART_CR1_UE (1u << 0)
#define USART_CR1_RE (1u << 2)
#define USART_CR1_TE (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_TXEIE (1u << 7)
#define USART_CR3_DMAT (1u << 7)
#define USART_ISR_ORE (1u << 3)
#define USART_ISR_RXNE (1u << 5)
#define USART_ISR_TXE (1u << 7)
#define USART_ICR_ALL 0x00121B5Fu

/* DMA1 (0x4002 0000), RM0351 11.6; USART2_TX is channel 7, request 2 */
#define DMA1_BASE 0x40020000u
#define DMA1_ISR REG(DMA1_BASE + 0x00u)
#define DMA1_IFCR REG(DMA1_BASE + 0x04u)
#define DMA1_CCR(ch) REG(DMA1_BASE + 0x08u + 0x14u * ((ch) - 1u))
#define DMA1_CNDTR(ch) REG(DMA1_BASE + 0x0Cu + 0x14u * ((ch) - 1u))
#define DMA1_CPAR(ch) REG(DMA1_BASE + 0x10u + 0x14u * ((ch) - 1u))
#define DMA1_CMAR(ch) REG(DMA1_BASE + 0x14u + 0x14u * ((ch) - 1u))
#define DMA1_CSELR REG(DMA1_BASE + 0xA8u)
#define DMA_CCR_EN (1u << 0)
#define DMA_CCR_TCIE (1u << 1)
#define DMA_CCR_TEIE (1u << 3)
#define DMA_CCR_DIR (1u << 4)
#define DMA_CCR_MINC (1u << 7)
#define DMA_ISR_TCIF(ch) (1u << (4u * ((ch) - 1u) + 1u))
#define DMA_ISR_TEIF(ch) (1u << (4u * ((ch) - 1u) + 3u))
#define DMA_IFCR_ALL(ch) (0xFu << (4u * ((ch) - 1u)))

/* General-purpose timers (TIM2 0x4000 0000, 32 bit; TIM3 0x4000 0400), RM0351 31.4 */
#define TIM2 0x40000000u
#define TIM3 0x40000400u
#define TIM_CR1(t) REG((t) + 0x00u)
#define TIM_DIER(t) REG((t) + 0x0Cu)
#define TIM_SR(t) REG((t) + 0x10u)
#define TIM_EGR(t) REG((t) + 0x14u)
#define TIM_CCMR1(t) REG((t) + 0x18u)
#define TIM_CCMR2(t) REG((t) + 0x1Cu)
#define TIM_CCER(t) REG((t) + 0x20u)
#define TIM_CNT(t) REG((t) + 0x24u)
#define TIM_PSC(t) REG((t) + 0x28u)
#define TIM_ARR(t) REG((t) + 0x2Cu)
#define TIM_CCR(t, n) REG((t) + 0x34u + 4u * ((n) - 1u))
#define TIM_CR1_CEN (1u << 0)
#define TIM_CR1_ARPE (1u << 7)
#define TIM_DIER_UIE (1u << 0)
#define TIM_SR_UIF (1u << 0)
#define TIM_EGR_UG (1u << 0)
#define TIM_OC_PWM1_PRELOAD 0x68u /* OCxM = 110 (PWM mode 1), OCxPE */

/* Cortex-M4 core */
#define NVIC_ISER(n) REG(0xE000E100u + 4u * (n))
#define SCB_CPACR REG(0xE000ED88u)
#define IRQ_DMA1_CH7 17u
#define IRQ_TIM2 28u
#define IRQ_USART1 37u
#define IRQ_USART2 38u

static inline void nvic_enable(uint32_t irq)
{
    NVIC_ISER(irq / 32u) = 1u << (irq % 32u);
}

static inline void gpio_mode(uint32_t port, unsigned pin, uint32_t mode)
{
    GPIO_MODER(port) = (GPIO_MODER(port) & ~(3u << (2u * pin))) | (mode << (2u * pin));
}

static inline void gpio_af(uint32_t port, unsigned pin, uint32_t af)
{
    gpio_mode(port, pin, GPIO_MODE_AF);
    if (pin < 8u) {
        GPIO_AFRL(port) = (GPIO_AFRL(port) & ~(0xFu << (4u * pin))) | (af << (4u * pin));
    } else {
        unsigned shift = 4u * (pin - 8u);
        GPIO_AFRH(port) = (GPIO_AFRH(port) & ~(0xFu << shift)) | (af << shift);
    }
}

static inline void gpio_write(uint32_t port, unsigned pin, int high)
{
    GPIO_BSRR(port) = high ? (1u << pin) : (1u << (pin + 16u));
}

static inline int gpio_read(uint32_t port, unsigned pin)
{
    return (int)((GPIO_IDR(port) >> pin) & 1u);
}

#endif
