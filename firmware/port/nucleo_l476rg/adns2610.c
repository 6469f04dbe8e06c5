/* The two ADNS-2610 image sensors on their two-wire serial port, driven from GPIO.
 *
 * From the ADNS-2610 datasheet: SCK idles high; the host changes SDIO while SCK is low and the
 * sensor samples it on the rising edge, MSB first. A write is the address with bit 7 set and
 * the data byte, then at least 100 us (t_SWW, t_SWR) before the next command. A read is the
 * address with bit 7 clear; the host releases SDIO and waits at least 100 us (t_SRAD) before it
 * clocks the 8 data bits in, sampling after each rising edge. Registers used: Configuration
 * 0x00 (bit 0: force awake, LED always on), SQUAL 0x04, Pixel_Sum 0x07, Pixel_Data 0x08
 * (writing it restarts the pixel dump; each read gives the next pixel: bit 7 start of frame,
 * bit 6 data valid, bits 5..0 the value; one pixel per sensor frame, so a read before the next
 * frame has captured one comes back without Data_Valid and is repeated). A sensor is present
 * when Configuration reads back the force-awake bit written at start; an absent one is not
 * read (its reads fail at once) until a later check finds it. SCK runs at 500 kHz (1 us half
 * periods), well inside the datasheet's limit. */
#include "board.h"
#include "stm32l476.h"

#define REG_CONFIGURATION 0x00u
#define REG_PIXEL_DATA 0x08u
#define CONFIG_FORCE_AWAKE 0x01u
#define CONFIG_RESET 0x80u
#define PIXEL_VALID 0x40u
#define POWER_UP_US 3100u
#define PIXEL_TIMEOUT_US 2000u
#define FRAME_US 667u /* one sensor frame at 1500 frames/s */
#define ARM_MARGIN_US 6u /* the next address ends this long after a whole frame */
#define T_SRAD_US 100u
#define T_SWW_US 100u
#define T_SRR_US 1u
#define HALF_PERIOD_SPINS 16u /* about 1.5 us at 80 MHz: a volatile counter in SRAM */

typedef struct {
    uint32_t sck_port;
    unsigned sck_pin;
    uint32_t sdio_port;
    unsigned sdio_pin;
} adns_pins;

static const adns_pins PINS[2] = {
    {GPIOB, 10u, GPIOB, 4u}, /* left */
    {GPIOB, 3u, GPIOB, 5u},  /* right */
};

/* Half a clock period of SCK: counted in instructions, finer than the 1 MHz time base (a 1 us
 * wait on it lasts anything from a few ns to 1 us). */
static void half_period(void)
{
    for (volatile uint32_t i = 0; i < HALF_PERIOD_SPINS; i++) {
    }
}

/* The MCU takes SDIO only after SCK has fallen: after a read the sensor holds D0 until then.
 * The pin's output latch gets the bit first, so switching it to output makes no glitch. */
static void clock_out(const adns_pins *p, uint8_t byte)
{
    for (int bit = 7; bit >= 0; bit--) {
        gpio_write(p->sck_port, p->sck_pin, 0);
        gpio_write(p->sdio_port, p->sdio_pin, (byte >> bit) & 1u);
        if (bit == 7) {
            gpio_mode(p->sdio_port, p->sdio_pin, GPIO_MODE_OUTPUT);
        }
        half_period();
        gpio_write(p->sck_port, p->sck_pin, 1);
        half_period();
    }
}

/* SDIO is released while SCK is still high after the address's last bit; the sensor drives
 * it from the next falling edge on. */
static uint8_t clock_in(const adns_pins *p)
{
    gpio_mode(p->sdio_port, p->sdio_pin, GPIO_MODE_INPUT);
    uint8_t byte = 0;
    for (int bit = 7; bit >= 0; bit--) {
        gpio_write(p->sck_port, p->sck_pin, 0);
        half_period();
        gpio_write(p->sck_port, p->sck_pin, 1);
        half_period();
        byte = (uint8_t)(byte | (gpio_read(p->sdio_port, p->sdio_pin) << bit));
    }
    return byte;
}

static void write_register(unsigned sensor, uint8_t address, uint8_t value)
{
    const adns_pins *p = &PINS[sensor];
    clock_out(p, (uint8_t)(address | 0x80u));
    clock_out(p, value);
    board_delay_us(T_SWW_US);
}

static uint8_t read_register(unsigned sensor, uint8_t address)
{
    const adns_pins *p = &PINS[sensor];
    clock_out(p, (uint8_t)(address & 0x7Fu));
    board_delay_us(T_SRAD_US);
    uint8_t value = clock_in(p);
    board_delay_us(T_SRR_US);
    return value;
}

/* A sensor is there when Configuration reads back the force-awake bit written at start: an
 * unplugged one's SDIO floats to the pull-up and reads 0xFF. */
static uint8_t present[2];

static int check_present(unsigned sensor)
{
    present[sensor] = read_register(sensor, REG_CONFIGURATION) == CONFIG_FORCE_AWAKE;
    return present[sensor];
}

int adns_read_register(unsigned sensor, uint8_t address)
{
    if (sensor > 1u || !present[sensor]) {
        return -1;
    }
    return read_register(sensor, address);
}

/* Power-up (datasheet): the serial port is usable POWER_UP_US after the supply is up, and a
 * chip reset (Configuration bit 7) needs the same again; then force-awake, read back. */
void adns_init(void)
{
    for (unsigned s = 0; s < 2u; s++) {
        const adns_pins *p = &PINS[s];
        gpio_write(p->sck_port, p->sck_pin, 1);
        gpio_mode(p->sck_port, p->sck_pin, GPIO_MODE_OUTPUT);
        GPIO_PUPDR(p->sdio_port) |= 1u << (2u * p->sdio_pin); /* pull-up while released */
    }
    while (board_now_us() < POWER_UP_US) {
    }
    for (unsigned s = 0; s < 2u; s++) {
        write_register(s, REG_CONFIGURATION, CONFIG_RESET);
    }
    board_delay_us(POWER_UP_US);
    for (unsigned s = 0; s < 2u; s++) {
        write_register(s, REG_CONFIGURATION, CONFIG_FORCE_AWAKE);
        (void)check_present(s);
    }
}

int adns_alive(unsigned sensor)
{
    if (sensor > 1u) {
        return 0;
    }
    if (!present[sensor]) { /* plugged in (again): set it up before asking */
        write_register(sensor, REG_CONFIGURATION, CONFIG_FORCE_AWAKE);
    }
    return check_present(sensor);
}

static uint32_t armed_us[2];   /* when Pixel_Data was last accessed: the grabber armed */
static uint32_t address_us[2]; /* how long the last address byte took to clock out */

void adns_begin_frame(unsigned sensor)
{
    if (present[sensor]) {
        write_register(sensor, REG_PIXEL_DATA, 0x00u);
        armed_us[sensor] = board_micros();
    }
}

/* The grabber holds one pixel per sensor frame (1500 frames/s), from the first frame after it
 * was armed by the previous access (a read's address arms it): so the next address goes out
 * to end just over a frame after that (the time the last address took is known; no wait when
 * the reads keep to the core's 670 us schedule), then reads repeat until Data_Valid (a
 * sensor whose frames are a little longer needs a second one), for at most
 * PIXEL_TIMEOUT_US. */
int adns_read_pixel(unsigned sensor)
{
    if (sensor > 1u || !present[sensor]) {
        return -1;
    }
    const adns_pins *p = &PINS[sensor];
    uint32_t start = board_micros();
    for (;;) {
        while (board_micros() - armed_us[sensor] + address_us[sensor] < FRAME_US + ARM_MARGIN_US) {
        }
        uint32_t address_start = board_micros();
        clock_out(p, REG_PIXEL_DATA);
        armed_us[sensor] = board_micros(); /* the address is in: the grabber is armed again */
        address_us[sensor] = armed_us[sensor] - address_start;
        board_delay_us(T_SRAD_US);
        uint8_t value = clock_in(p);
        board_delay_us(T_SRR_US);
        if (value & PIXEL_VALID) {
            return value;
        }
        if (board_micros() - start >= PIXEL_TIMEOUT_US) {
            return -1;
        }
    }
}

void adns_reset(unsigned sensor)
{
    /* STOP: leave the sensor awake (its LED on) but stop dumping pixels; nothing to send. */
    (void)sensor;
}
