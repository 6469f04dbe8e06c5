/* The host port: the port interface implemented by callbacks, for the tests and the emulator.
 *
 * A host_instance holds one core and its port. The sensors' pixels are delivered in batches:
 * when the core reads a pixel the host has not delivered yet, the port calls `render` once,
 * which delivers every pixel latched by the core's current time (host_set_pixels), so the
 * emulator renders a frame in one pass. Everything else is one callback per port function.
 * The callbacks run on the thread that called into the instance.
 */
#ifndef EYES_HOST_PORT_H
#define EYES_HOST_PORT_H

#include <stdint.h>
#include <string.h>

#include "eyes/eyes.h"

typedef struct {
    void (*sensor_trigger)(uint64_t t_ns);
    void (*sensor_reset)(void);
    /* Deliver (host_set_pixels) the pixels of the frame latched by t_ns. */
    void (*render)(uint64_t t_ns);
    /* The frame is over: deliver both sensors' registers (host_set_registers). */
    void (*end_frame)(void);
    /* The attitude at t_ns into the port's `attitude` (host_attitude_buffer). */
    int (*attitude)(uint64_t t_ns, unsigned what);
    void (*imu_calibrate)(void);
    void (*gimbal_setpoint)(unsigned axis, double angle_deg);
    double (*gimbal_target)(unsigned axis);
    void (*gimbal_pid)(unsigned axis, unsigned kp_centi, unsigned ki, unsigned kd);
    void (*gimbal_config)(unsigned setting, unsigned axis, int32_t value);
    void (*uart_write)(const uint8_t *data, size_t length);
    long (*uart_backlog)(void);
    int (*flash_read)(uint8_t *buf, size_t capacity);
    int (*flash_write)(const uint8_t *buf, size_t length);
} host_callbacks;

struct eyes_port {
    host_callbacks cb;
    uint64_t now_ns;
    uint8_t dead[EYES_SENSORS];
    uint32_t ready; /* pixels of the frame delivered */
    uint8_t have_registers;
    uint8_t squal[EYES_SENSORS], pixel_sum[EYES_SENSORS];
    uint8_t pixels[EYES_SENSORS][EYES_MAX_PIXELS];
    eyes_attitude attitude;
};

typedef struct {
    struct eyes_port port;
    eyes_core core;
} host_instance;

size_t host_instance_size(void);
/* The sizes this library was built with: EYES_MAX_WIDTH, EYES_MAX_HEIGHT, sizeof(eyes_core). */
void host_build_info(uint32_t out[4]);
void host_init(host_instance *h, const host_callbacks *callbacks, const eyes_config *config);
uint64_t host_next_event_ns(const host_instance *h);
uint64_t host_gimbal_horizon_ns(const host_instance *h);
void host_handle_events(host_instance *h, uint64_t t_ns);
/* The board's main loop once at t_ns (eyes_poll): what is due, and the pixels latched by then. */
void host_poll(host_instance *h, uint64_t t_ns);
void host_receive(host_instance *h, uint64_t t_ns, const uint8_t *data, size_t length);
void host_set_sensor_dead(host_instance *h, unsigned sensor, int dead);
void host_check_sensors(host_instance *h, uint64_t t_ns);
/* From the render callback: `count` pixels of `sensor` from index `first`. */
void host_set_pixels(host_instance *h, unsigned sensor, uint32_t first, const uint8_t *values,
                     uint32_t count);
void host_set_ready(host_instance *h, uint32_t count);
void host_set_registers(host_instance *h, unsigned sensor, unsigned squal, unsigned pixel_sum);
/* Where the attitude callback writes its answer. */
eyes_attitude *host_attitude_buffer(host_instance *h);

/* Inspection: a number about the core (HOST_*). */
enum {
    HOST_MODE, HOST_FLAGS, HOST_ERROR_BITS, HOST_RUNNING, HOST_TRACKING, HOST_REFERENCE_SET,
    HOST_FRAME_ID, HOST_FRAMES_CAPTURED, HOST_FRAMES_DROPPED, HOST_COMMANDS_RECEIVED,
    HOST_FRAME_START_NS, HOST_FRAME_NS, HOST_PIXELS_READ, HOST_TX_SEQ, HOST_DUP_COUNT,
    HOST_DECODER_BYTES, HOST_DECODER_FRAMES, HOST_DECODER_CRC_ERRORS,
    HOST_DECODER_FRAMING_ERRORS, HOST_DECODER_OVERSIZE, HOST_DECODER_SYNC_BYTES,
    HOST_FLOW_ON, HOST_CALIBRATED, HOST_AT_LIMIT
};
int64_t host_inspect(const host_instance *h, int what);
int32_t host_param(const host_instance *h, unsigned id);
/* Set parameter `id` as SET_PARAM does (0), or -1 for an unknown id or a value out of range. */
int host_set_param(host_instance *h, unsigned id, int32_t value);
/* Sensor `sensor`'s flow accumulator: pixels pushed and partial sums done into out; its
 * reference frame (width x height bytes) into `reference`, and that size, or 0 without one. */
size_t host_flow_state(const host_instance *h, unsigned sensor, uint8_t *reference,
                       uint32_t out[2]);
/* The last FLOW report's payload (57 bytes), 0 when there was none. */
size_t host_last_flow(const host_instance *h, uint8_t *out);

/* Pure functions of the core, for the tests. */
uint32_t host_crc32(int impl, uint32_t crc, const uint8_t *data, size_t length);
size_t host_cobs_encode(const uint8_t *in, size_t length, uint8_t *out);
long host_cobs_decode(uint8_t *buf, size_t length);
size_t host_frame(uint8_t type, uint16_t seq, uint8_t flags, const uint8_t *payload,
                  size_t length, uint8_t *wire);
void host_flow_fixed(const uint8_t *reference, const uint8_t *current, unsigned width,
                     unsigned height, unsigned dref, int32_t aperture_k, int64_t out[9]);
/* The flow pushed pixel by pixel into one accumulator, checked after every pixel against
 * its own schedule: out = dx_q, dy_q, code, partial sums done, first pixel that added one. */
void host_flow_streaming(const uint8_t *reference, const uint8_t *current, unsigned width,
                         unsigned height, unsigned dref, int32_t aperture_k, int64_t out[5]);
void host_flow_shifted(const uint8_t *reference, const uint8_t *current, unsigned width,
                       unsigned height, unsigned dref, int kx, int ky, int32_t aperture_k,
                       int64_t out[3]);
void host_flow_refined(const uint8_t *reference, const uint8_t *current, unsigned width,
                       unsigned height, unsigned dref, int32_t aperture_k, double out[4]);
void host_fuse(int32_t ldx, int32_t ldy, int lvalid, int32_t rdx, int32_t rdy, int rvalid,
               int32_t out[5]);
void host_quaternion(double yaw_deg, double pitch_deg, double roll_deg, float out[4]);
double host_sin(double x);
double host_cos(double x);
int64_t host_round_half_away(double x);
/* For the benchmark: `repeats` frames of the per-frame flow work (reset, push every pixel,
 * solve), or CRC-32 passes over data; a checksum of the results. */
int64_t host_bench_flow(const uint8_t *reference, const uint8_t *current, unsigned width,
                        unsigned height, unsigned dref, int32_t aperture_k, uint32_t repeats);
int64_t host_bench_refined(const uint8_t *reference, const uint8_t *current, unsigned width,
                           unsigned height, uint32_t repeats);
uint32_t host_bench_crc(int impl, const uint8_t *data, size_t length, uint32_t repeats);
/* Encode a device -> host message from its fields (the golden vectors), in layout order: the
 * integers (arrays element by element) in `fields`, the floats in `floats`, the texts in
 * `texts`, the images one after the other in `pixels`. Returns the payload length.
 * This and host_decode_command are generated (host_messages.c, firmware/tools/gen_wire.py). */
size_t host_encode(uint8_t type, const int64_t *fields, const double *floats,
                   const char *const *texts, const uint8_t *pixels, int minor, uint8_t *out);
/* Decode a command payload: out[0] = result (EYES_DECODE_*), then the fields. */
void host_decode_command(uint8_t type, const uint8_t *payload, size_t length, int64_t out[8]);
/* Decode a stream: frames delivered as (type, seq, flags, payload length) into frames[4 * n]
 * (at most max_frames), stats into stats[6]; returns the number of frames. */
size_t host_decode_stream(const uint8_t *data, size_t length, int64_t *frames,
                          size_t max_frames, int64_t stats[6]);

#endif
