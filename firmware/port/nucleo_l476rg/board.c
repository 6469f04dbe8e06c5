/* Clock, time base and the main loop of the NUCLEO-L476RG port.
 *
 * Clock: MSI 4 MHz locked to the LSE -> PLL (M 1, N 40, R 2) = 80 MHz SYSCLK (HSI16, N 10,
 * without the LSE), flash at 4 wait states with prefetch
 * and caches (RM0351 3.3.3: range 1, 80 MHz needs 4 WS). Time: TIM2 counts microseconds
 * (prescaler 80), its overflow every 2^32 us extends it to 64 bit. The main loop hands the
 * host's bytes to the core, runs what is due, checks twice a second that both sensors answer
 * (the core reports a missing one in STATUS) and serves the STorM32 link. */
#include "board.h"

#include "eyes/eyes.h"
#include "port.h"
#include "stm32l476.h"

/* The clock's source: the MSI at 4 MHz in PLL mode, locked to the NUCLEO's 32.768 kHz LSE
 * crystal (RM0351, MSI PLL mode: steadier than HSI16, whose drift over temperature eats into
 * 921600 baud's margin), then PLL M 1, N 40, R 2 = 80 MHz. The LSE takes up to about 2 s
 * to start; without it (no crystal, or it does not start within LSE_WAIT_LOOPS) the clock
 * comes from HSI16, N 10, as before. */
#define LSE_WAIT_LOOPS 3000000u /* about 3 s at the MSI's 4 MHz out of reset */

void board_clock_80mhz(void)
{
    RCC_APB1ENR1 |= RCC_APB1ENR1_PWREN;
    PWR_CR1 |= PWR_CR1_DBP; /* the backup domain, where the LSE's controls are, is writable */
    RCC_BDCR |= RCC_BDCR_LSEON;
    for (uint32_t n = LSE_WAIT_LOOPS; n && !(RCC_BDCR & RCC_BDCR_LSERDY); n--) {
    }
    uint32_t source, multiplier;
    if (RCC_BDCR & RCC_BDCR_LSERDY) {
        RCC_CR |= RCC_CR_MSIPLLEN;
        source = RCC_PLLCFGR_SRC_MSI;
        multiplier = 40u;
    } else {
        RCC_CR |= RCC_CR_HSION;
        while (!(RCC_CR & RCC_CR_HSIRDY)) {
        }
        source = RCC_PLLCFGR_SRC_HSI16;
        multiplier = 10u;
    }
    FLASH_ACR = FLASH_ACR_LATENCY_4WS | FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN;
    while ((FLASH_ACR & 7u) != FLASH_ACR_LATENCY_4WS) {
    }
    RCC_CR &= ~RCC_CR_PLLON;
    while (RCC_CR & RCC_CR_PLLRDY) {
    }
    /* PLLM = 1 (field 0), PLLR = 2 (field 0): 4 MHz * 40 / 2 or 16 MHz * 10 / 2 = 80 MHz. */
    RCC_PLLCFGR = source | RCC_PLLCFGR_PLLN(multiplier) | RCC_PLLCFGR_PLLREN;
    RCC_CR |= RCC_CR_PLLON;
    while (!(RCC_CR & RCC_CR_PLLRDY)) {
    }
    RCC_CFGR = (RCC_CFGR & ~3u) | RCC_CFGR_SW_PLL;
    while ((RCC_CFGR & RCC_CFGR_SWS_MASK) != RCC_CFGR_SWS_PLL) {
    }
}

static volatile uint32_t time_high; /* TIM2 overflows */

void board_time_init(void)
{
    RCC_APB1ENR1 |= RCC_APB1ENR1_TIM2EN;
    TIM_PSC(TIM2) = SYSCLK_HZ / 1000000u - 1u;
    TIM_ARR(TIM2) = 0xFFFFFFFFu;
    TIM_EGR(TIM2) = TIM_EGR_UG;
    TIM_SR(TIM2) = 0;
    TIM_DIER(TIM2) = TIM_DIER_UIE;
    nvic_enable(IRQ_TIM2);
    TIM_CR1(TIM2) = TIM_CR1_CEN;
}

void TIM2_IRQHandler(void)
{
    if (TIM_SR(TIM2) & TIM_SR_UIF) {
        TIM_SR(TIM2) = ~TIM_SR_UIF;
        time_high++;
    }
}

uint64_t board_now_us(void)
{
    uint32_t high, low;
    do { /* an overflow between the two reads is seen as a change of time_high */
        high = time_high;
        low = TIM_CNT(TIM2);
    } while (high != time_high || ((TIM_SR(TIM2) & TIM_SR_UIF) && low < 0x80000000u));
    return ((uint64_t)high << 32) | low;
}

uint32_t board_micros(void)
{
    return TIM_CNT(TIM2);
}

/* At least us microseconds: the 1 MHz count may tick right after it is first read, so one
 * count more is waited (with "< us", a 1 us wait could end at once). */
void board_delay_us(uint32_t us)
{
    uint32_t start = TIM_CNT(TIM2);
    while (TIM_CNT(TIM2) - start <= us) {
    }
}

#define SENSOR_CHECK_PERIOD_US 500000u

static eyes_core core;
static struct eyes_port port;

int main(void)
{
    board_time_init();
    RCC_AHB2ENR |= RCC_AHB2ENR_GPIOAEN | RCC_AHB2ENR_GPIOBEN | RCC_AHB2ENR_GPIOCEN;
    gpio_mode(GPIOA, 5, GPIO_MODE_OUTPUT); /* LD2 */
    host_uart_init();
    adns_init();
    storm32_init();
    const eyes_config config = {
        .width = 18, .height = 18,
        /* t1 and t3 are the paper's Table I; a pixel every 700 us instead of its 650 because
         * the sensor's grabber gives one pixel per 667 us frame (1500 frames/s): at 650 the
         * readout fell 4.6 ms behind in every frame, and a readout late by a few ms (after a
         * STORE, say) must catch up: 5 % over the sensor's frame does it within a frame. */
        .t1_ns = 50000u, .t2_ns = 650000u, .t3_ns = 700000u,
        .protocol_minor = 1, .power_on_mode = 1, /* STREAMING, as the paper's platform */
        .firmware_version = "eyes-of-nucleo 1.1", .device_name = "Eyes OF NUCLEO-L476RG",
    };
    eyes_init(&core, &config, &port);
    uint8_t received[64];
    uint64_t next_check_us = 0;
    for (;;) {
        size_t n = host_uart_read(received, sizeof received);
        if (n) {
            eyes_receive(&core, board_now_us() * 1000u, received, n);
        }
        eyes_poll(&core);
        if (board_now_us() >= next_check_us) { /* a sensor unplugged or plugged in */
            eyes_check_sensors(&core, board_now_us() * 1000u);
            next_check_us = board_now_us() + SENSOR_CHECK_PERIOD_US;
        }
        storm32_poll(board_now_us());
        gpio_write(GPIOA, 5, eyes_mode(&core) != 0);
    }
}
