/* The NUCLEO-L476RG board port: what its parts share.
 *
 * Pins (Nucleo-64 morpho/Arduino headers):
 *   USART2  PA2 TX, PA3 RX (AF7)  -> ST-Link virtual COM port (the host link), DMA1 channel 7
 *   USART1  PA9 TX, PA10 RX (AF7) -> STorM32 BGC UART (RC commands: attitude, PIDs, motors)
 *   TIM3    PA6 CH1, PA7 CH2, PB0 CH3 (AF2) -> STorM32 RC inputs pitch, roll, yaw (50 Hz PWM)
 *   ADNS-2610 left:  SCK PB10, SDIO PB4; right: SCK PB3, SDIO PB5 (GPIO, bit-banged)
 *   LD2     PA5 (user LED: on while acquiring)
 * Time: TIM2, 32 bit at 1 MHz, extended to 64 bit by its overflow interrupt.
 */
#ifndef BOARD_H
#define BOARD_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define SYSCLK_HZ 80000000u
#define HOST_BAUD 921600u
#define STORM32_BAUD 115200u

/* clock and time (board.c) */
void board_clock_80mhz(void);
void board_time_init(void);
uint64_t board_now_us(void);
uint32_t board_micros(void); /* the low 32 bits of board_now_us, for short intervals */
void board_delay_us(uint32_t us);

/* host link (uart_host.c) */
void host_uart_init(void);
void host_uart_write(const uint8_t *data, size_t length);
size_t host_uart_backlog(void);
size_t host_uart_read(uint8_t *out, size_t capacity);

/* ADNS-2610 sensors (adns2610.c) */
void adns_init(void);
void adns_begin_frame(unsigned sensor);
int adns_read_pixel(unsigned sensor);
int adns_read_register(unsigned sensor, uint8_t address);
int adns_alive(unsigned sensor);
void adns_reset(unsigned sensor);

/* STorM32 BGC (storm32.c) */
void storm32_init(void);
void storm32_set_angle(unsigned axis, double angle_deg, double range_deg);
int storm32_attitude(double *pitch_deg, double *roll_deg, double *yaw_deg, int16_t gyro[3],
                     int16_t accel[3]);
void storm32_poll(uint64_t now_us);
int storm32_set_pid(unsigned axis, uint16_t kp_centi, uint16_t ki, uint16_t kd_tenthousandths);
int storm32_motor(unsigned axis, int on);
void storm32_zero_attitude(void);

/* interrupt handlers (the vector table in startup.c names them) */
void DMA1_Channel7_IRQHandler(void);
void TIM2_IRQHandler(void);
void USART2_IRQHandler(void);
void USART1_IRQHandler(void);

/* parameter flash (flash_store.c): the last page, as stm32l476rg.ld keeps it free */
#define PARAMS_PAGE_ADDRESS 0x080FF800u
int flash_store_read(uint8_t *buf, size_t capacity);
int flash_store_write(const uint8_t *buf, size_t length);

#endif
