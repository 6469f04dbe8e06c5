/* The STorM32 BGC: set-points on its RC inputs, attitude and settings over its UART.
 *
 * Set-points: TIM3 drives the STorM32's RC pitch, roll and yaw inputs with 50 Hz PWM, 1500 us
 * at 0 deg and +-500 us at +-range, the axis limit (set the STorM32's RC inputs to absolute
 * mode with the same min/max). Attitude: every 10 ms the port asks for live data with the RC
 * command CMD_GETDATAFIELDS (OlliW's STorM32 serial "RC commands": frames 0xFA len cmd data
 * crc16 to the gimbal, 0xFB ... back, CRC-16/X.25 over len, cmd and data), fields IMU1 gyro,
 * acc and angles (0.01 deg), and keeps the newest. Settings: CMD_SETPARAMETER with the
 * parameter numbers of STORM32_PARAMETER below; those depend on the STorM32 firmware version,
 * so they are 0xFFFF (not sent) until the bring-up checklist has filled them in from the
 * STorM32 GUI. CALIBRATE zeroes the attitude here: the angles at that moment become 0.
 * The link is interrupt-driven both ways (USART1 has a one-byte data register and no FIFO, and
 * a pixel pair blocks the main loop for about 270 us while a byte comes every 87 us): the
 * RXNE interrupt puts each byte in a 256-byte ring that storm32_poll parses, the TXE
 * interrupt sends the commands queued in a 128-byte ring. An overrun (ORE) is counted and the
 * frame being parsed dropped; the attitude goes stale after 100 ms (the core's IMU error). */
#include "board.h"
#include "stm32l476.h"

#define CMD_SETPARAMETER 4u
#define CMD_GETDATAFIELDS 6u
#define FIELDS_IMU1GYRO 0x0004u
#define FIELDS_IMU1ACC 0x0008u
#define FIELDS_IMU1ANGLES 0x0020u
#define REQUEST_PERIOD_US 10000u
#define ATTITUDE_STALE_US 100000u
#define NOT_CONFIGURED 0xFFFFu

/* STorM32 parameter numbers: [axis][P, I, D, motor usage], axis 0 pitch, 1 roll, 2 yaw. */
static const uint16_t STORM32_PARAMETER[3][4] = {
    {NOT_CONFIGURED, NOT_CONFIGURED, NOT_CONFIGURED, NOT_CONFIGURED},
    {NOT_CONFIGURED, NOT_CONFIGURED, NOT_CONFIGURED, NOT_CONFIGURED},
    {NOT_CONFIGURED, NOT_CONFIGURED, NOT_CONFIGURED, NOT_CONFIGURED},
};
#define MOTOR_USAGE_NORMAL 0u
#define MOTOR_USAGE_DISABLED 3u

static const unsigned PWM_CHANNEL[3] = {1u, 2u, 3u}; /* pitch PA6, roll PA7, yaw PB0 */

#define RX_SIZE 256u
#define TX_SIZE 128u
static uint8_t rx_ring[RX_SIZE];
static volatile size_t rx_head, rx_tail;
static uint8_t tx_ring[TX_SIZE];
static volatile size_t tx_head, tx_tail;
static volatile uint32_t overruns;

static struct {
    int16_t gyro[3], accel[3];
    int16_t angles_cdeg[3]; /* pitch, roll, yaw */
    int16_t zero_cdeg[3];
    uint64_t received_us;
    uint64_t requested_us;
    uint8_t frame[64];
    size_t length;
} link;

void storm32_init(void)
{
    RCC_APB1ENR1 |= RCC_APB1ENR1_TIM3EN;
    gpio_af(GPIOA, 6, 2u);
    gpio_af(GPIOA, 7, 2u);
    gpio_af(GPIOB, 0, 2u);
    TIM_PSC(TIM3) = SYSCLK_HZ / 1000000u - 1u; /* 1 us ticks */
    TIM_ARR(TIM3) = 20000u - 1u;               /* 20 ms: 50 Hz */
    TIM_CCMR1(TIM3) = TIM_OC_PWM1_PRELOAD | (TIM_OC_PWM1_PRELOAD << 8);
    TIM_CCMR2(TIM3) = TIM_OC_PWM1_PRELOAD;
    for (unsigned axis = 0; axis < 3u; axis++) {
        TIM_CCR(TIM3, PWM_CHANNEL[axis]) = 1500u;
    }
    TIM_CCER(TIM3) = 0x111u; /* CC1E, CC2E, CC3E */
    TIM_EGR(TIM3) = TIM_EGR_UG;
    TIM_CR1(TIM3) = TIM_CR1_ARPE | TIM_CR1_CEN;

    RCC_APB2ENR |= RCC_APB2ENR_USART1EN;
    gpio_af(GPIOA, 9, 7u);
    gpio_af(GPIOA, 10, 7u);
    USART_BRR(USART1) = (SYSCLK_HZ + STORM32_BAUD / 2u) / STORM32_BAUD;
    USART_CR1(USART1) = USART_CR1_UE | USART_CR1_TE | USART_CR1_RE | USART_CR1_RXNEIE;
    nvic_enable(IRQ_USART1);
}

void USART1_IRQHandler(void)
{
    uint32_t isr = USART_ISR(USART1);
    if (isr & USART_ISR_ORE) {
        USART_ICR(USART1) = USART_ISR_ORE;
        overruns++;
    }
    if (isr & USART_ISR_RXNE) {
        uint8_t byte = (uint8_t)USART_RDR(USART1);
        size_t next = (rx_head + 1u) % RX_SIZE;
        if (next != rx_tail) {
            rx_ring[rx_head] = byte;
            rx_head = next;
        }
    }
    if ((USART_CR1(USART1) & USART_CR1_TXEIE) && (isr & USART_ISR_TXE)) {
        if (tx_tail == tx_head) {
            USART_CR1(USART1) &= ~USART_CR1_TXEIE;
        } else {
            USART_TDR(USART1) = tx_ring[tx_tail];
            tx_tail = (tx_tail + 1u) % TX_SIZE;
        }
    }
}

void storm32_set_angle(unsigned axis, double angle_deg, double range_deg)
{
    if (axis >= 3u || range_deg <= 0.0) {
        return;
    }
    double fraction = angle_deg / range_deg;
    fraction = fraction > 1.0 ? 1.0 : (fraction < -1.0 ? -1.0 : fraction);
    TIM_CCR(TIM3, PWM_CHANNEL[axis]) = (uint32_t)(1500.0 + 500.0 * fraction + 0.5);
}

static uint16_t crc_x25(const uint8_t *data, size_t length)
{
    uint16_t crc = 0xFFFFu;
    for (size_t i = 0; i < length; i++) {
        uint8_t x = (uint8_t)(data[i] ^ (uint8_t)crc);
        x = (uint8_t)(x ^ (uint8_t)(x << 4));
        crc = (uint16_t)((crc >> 8) ^ ((uint16_t)x << 8) ^ ((uint16_t)x << 3) ^ (x >> 4));
    }
    return crc;
}

static void send_command(uint8_t command, const uint8_t *data, uint8_t length)
{
    uint8_t frame[2 + 255 + 2];
    frame[0] = length;
    frame[1] = command;
    for (uint8_t i = 0; i < length; i++) {
        frame[2 + i] = data[i];
    }
    uint16_t crc = crc_x25(frame, 2u + length);
    frame[2 + length] = (uint8_t)crc;
    frame[3 + length] = (uint8_t)(crc >> 8);
    size_t used = (tx_head + TX_SIZE - tx_tail) % TX_SIZE;
    if (used + 5u + length >= TX_SIZE) {
        return; /* the link is stalled: the next request comes in 10 ms */
    }
    size_t head = tx_head;
    tx_ring[head] = 0xFAu;
    head = (head + 1u) % TX_SIZE;
    for (size_t i = 0; i < 4u + length; i++) {
        tx_ring[head] = frame[i];
        head = (head + 1u) % TX_SIZE;
    }
    tx_head = head; /* then the interrupt may take the bytes */
    __asm volatile("cpsid i" ::: "memory");
    USART_CR1(USART1) |= USART_CR1_TXEIE;
    __asm volatile("cpsie i" ::: "memory");
}

static int16_t le16(const uint8_t *p)
{
    return (int16_t)(uint16_t)(p[0] | (p[1] << 8));
}

/* A whole 0xFB frame in link.frame (from its length byte on): keep the attitude it carries. */
static void take_frame(uint64_t now_us)
{
    uint8_t length = link.frame[0];
    uint16_t crc = (uint16_t)(link.frame[2 + length] | (link.frame[3 + length] << 8));
    if (crc != crc_x25(link.frame, 2u + length) || link.frame[1] != CMD_GETDATAFIELDS
        || length != 2u + 18u) {
        return;
    }
    const uint8_t *p = &link.frame[2 + 2]; /* after the echoed field mask */
    for (unsigned i = 0; i < 3u; i++) {
        link.gyro[i] = le16(p + 2u * i);
        link.accel[i] = le16(p + 6u + 2u * i);
        link.angles_cdeg[i] = le16(p + 12u + 2u * i);
    }
    link.received_us = now_us;
}

void storm32_poll(uint64_t now_us)
{
    static uint32_t overruns_seen;
    if (overruns != overruns_seen) { /* bytes were lost: the frame being parsed is broken */
        overruns_seen = overruns;
        link.length = 0;
    }
    while (rx_tail != rx_head) {
        uint8_t byte = rx_ring[rx_tail];
        rx_tail = (rx_tail + 1u) % RX_SIZE;
        if (link.length == 0) {
            link.length = byte == 0xFBu ? 1u : 0u; /* wait for the start sign */
            continue;
        }
        link.frame[link.length - 1u] = byte;
        link.length++;
        size_t need = 1u + 4u + link.frame[0];
        if (link.frame[0] > sizeof link.frame - 4u) {
            link.length = 0;
        } else if (link.length == need) {
            take_frame(now_us);
            link.length = 0;
        }
    }
    if (now_us - link.requested_us >= REQUEST_PERIOD_US) {
        link.requested_us = now_us;
        uint16_t fields = FIELDS_IMU1GYRO | FIELDS_IMU1ACC | FIELDS_IMU1ANGLES;
        const uint8_t data[2] = {(uint8_t)fields, (uint8_t)(fields >> 8)};
        send_command(CMD_GETDATAFIELDS, data, 2u);
    }
}

int storm32_attitude(double *pitch_deg, double *roll_deg, double *yaw_deg, int16_t gyro[3],
                     int16_t accel[3])
{
    if (link.received_us == 0 || board_now_us() - link.received_us > ATTITUDE_STALE_US) {
        return -1;
    }
    *pitch_deg = (link.angles_cdeg[0] - link.zero_cdeg[0]) / 100.0;
    *roll_deg = (link.angles_cdeg[1] - link.zero_cdeg[1]) / 100.0;
    *yaw_deg = (link.angles_cdeg[2] - link.zero_cdeg[2]) / 100.0;
    for (unsigned i = 0; i < 3u; i++) {
        gyro[i] = link.gyro[i];
        accel[i] = link.accel[i];
    }
    return 0;
}

void storm32_zero_attitude(void)
{
    for (unsigned i = 0; i < 3u; i++) {
        link.zero_cdeg[i] = link.angles_cdeg[i];
    }
}

static int set_parameter(uint16_t number, uint16_t value)
{
    if (number == NOT_CONFIGURED) {
        return -1;
    }
    const uint8_t data[4] = {(uint8_t)number, (uint8_t)(number >> 8), (uint8_t)value,
                             (uint8_t)(value >> 8)};
    send_command(CMD_SETPARAMETER, data, 4u);
    return 0;
}

int storm32_set_pid(unsigned axis, uint16_t kp_centi, uint16_t ki, uint16_t kd_tenthousandths)
{
    if (axis >= 3u) {
        return -1;
    }
    int failed = set_parameter(STORM32_PARAMETER[axis][0], kp_centi);
    failed |= set_parameter(STORM32_PARAMETER[axis][1], ki);
    failed |= set_parameter(STORM32_PARAMETER[axis][2], kd_tenthousandths);
    return failed;
}

int storm32_motor(unsigned axis, int on)
{
    if (axis >= 3u) {
        return -1;
    }
    return set_parameter(STORM32_PARAMETER[axis][3],
                         on ? MOTOR_USAGE_NORMAL : MOTOR_USAGE_DISABLED);
}
