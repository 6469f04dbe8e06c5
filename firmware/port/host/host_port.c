/* The host port (see host_port.h) and the library's exported test entry points. */
#include "host_port.h"

#include "eyes/emath.h"
#include "eyes/messages.h"
#include "eyes/protocol.h"
#include "internal.h"

/* ---------------------------------------------------------------- the port interface */

uint64_t eyes_port_clock_ns(eyes_port *port)
{
    return port->now_ns;
}

void eyes_port_sensor_trigger(eyes_port *port, uint64_t t_ns)
{
    port->ready = 0;
    port->have_registers = 0;
    port->cb.sensor_trigger(t_ns);
}

void eyes_port_sensor_reset(eyes_port *port)
{
    port->cb.sensor_reset();
}

int eyes_port_sensor_read_pixel(eyes_port *port, unsigned sensor, unsigned index, uint64_t t_ns)
{
    (void)t_ns;
    if (index >= port->ready) {
        port->cb.render(port->now_ns);
        if (index >= port->ready) {
            return EYES_PORT_TIMEOUT; /* not latched yet: the core never asks for those */
        }
    }
    if (port->dead[sensor]) {
        return EYES_PORT_TIMEOUT;
    }
    unsigned reg = port->pixels[sensor][index] | EYES_PIXEL_VALID;
    return (int)(index == 0 ? reg | EYES_PIXEL_SOF : reg);
}

int eyes_port_sensor_read_registers(eyes_port *port, unsigned sensor, uint8_t *squal,
                                    uint8_t *pixel_sum)
{
    if (!port->have_registers) {
        port->cb.end_frame();
        port->have_registers = 1;
    }
    if (port->dead[sensor]) {
        return EYES_PORT_TIMEOUT;
    }
    *squal = port->squal[sensor];
    *pixel_sum = port->pixel_sum[sensor];
    return 0;
}

int eyes_port_sensor_alive(eyes_port *port, unsigned sensor)
{
    return !port->dead[sensor];
}

int eyes_port_read_attitude(eyes_port *port, uint64_t t_ns, unsigned what, eyes_attitude *out)
{
    int status = port->cb.attitude(t_ns, what);
    *out = port->attitude;
    return status;
}

void eyes_port_imu_calibrate(eyes_port *port)
{
    port->cb.imu_calibrate();
}

void eyes_port_gimbal_setpoint(eyes_port *port, unsigned axis, double angle_deg)
{
    port->cb.gimbal_setpoint(axis, angle_deg);
}

double eyes_port_gimbal_target(eyes_port *port, unsigned axis)
{
    return port->cb.gimbal_target(axis);
}

void eyes_port_gimbal_pid(eyes_port *port, unsigned axis, uint16_t kp_centi, uint16_t ki,
                          uint16_t kd_tenthousandths)
{
    port->cb.gimbal_pid(axis, kp_centi, ki, kd_tenthousandths);
}

void eyes_port_gimbal_config(eyes_port *port, unsigned setting, unsigned axis, int32_t value)
{
    port->cb.gimbal_config(setting, axis, value);
}

void eyes_port_uart_write(eyes_port *port, const uint8_t *data, size_t length)
{
    port->cb.uart_write(data, length);
}

size_t eyes_port_uart_backlog(eyes_port *port)
{
    long backlog = port->cb.uart_backlog();
    return backlog > 0 ? (size_t)backlog : 0;
}

int eyes_port_flash_read(eyes_port *port, uint8_t *buf, size_t capacity)
{
    return port->cb.flash_read(buf, capacity);
}

int eyes_port_flash_write(eyes_port *port, const uint8_t *buf, size_t length)
{
    return port->cb.flash_write(buf, length);
}

/* ---------------------------------------------------------------- the instance */

size_t host_instance_size(void)
{
    return sizeof(host_instance);
}

void host_build_info(uint32_t out[4])
{
    out[0] = EYES_MAX_WIDTH;
    out[1] = EYES_MAX_HEIGHT;
    out[2] = (uint32_t)sizeof(eyes_core);
    out[3] = EYES_DUP_MEMORY;
}

void host_init(host_instance *h, const host_callbacks *callbacks, const eyes_config *config)
{
    memset(&h->port, 0, sizeof(h->port));
    h->port.cb = *callbacks;
    eyes_init(&h->core, config, &h->port);
}

uint64_t host_next_event_ns(const host_instance *h)
{
    return eyes_next_event_ns(&h->core);
}

uint64_t host_gimbal_horizon_ns(const host_instance *h)
{
    return eyes_gimbal_horizon_ns(&h->core);
}

void host_handle_events(host_instance *h, uint64_t t_ns)
{
    h->port.now_ns = t_ns;
    eyes_handle_events(&h->core, t_ns);
}

void host_poll(host_instance *h, uint64_t t_ns)
{
    h->port.now_ns = t_ns;
    eyes_poll(&h->core);
}

void host_receive(host_instance *h, uint64_t t_ns, const uint8_t *data, size_t length)
{
    h->port.now_ns = t_ns;
    eyes_receive(&h->core, t_ns, data, length);
}

void host_set_sensor_dead(host_instance *h, unsigned sensor, int dead)
{
    if (sensor < EYES_SENSORS) {
        h->port.dead[sensor] = dead ? 1 : 0;
    }
}

void host_check_sensors(host_instance *h, uint64_t t_ns)
{
    h->port.now_ns = t_ns;
    eyes_check_sensors(&h->core, t_ns);
}

void host_set_pixels(host_instance *h, unsigned sensor, uint32_t first, const uint8_t *values,
                     uint32_t count)
{
    if (sensor < EYES_SENSORS && first <= EYES_MAX_PIXELS && count <= EYES_MAX_PIXELS - first) {
        memcpy(h->port.pixels[sensor] + first, values, count);
    }
}

void host_set_ready(host_instance *h, uint32_t count)
{
    h->port.ready = count < EYES_MAX_PIXELS ? count : EYES_MAX_PIXELS;
}

void host_set_registers(host_instance *h, unsigned sensor, unsigned squal, unsigned pixel_sum)
{
    if (sensor < EYES_SENSORS) {
        h->port.squal[sensor] = (uint8_t)squal;
        h->port.pixel_sum[sensor] = (uint8_t)pixel_sum;
    }
}

eyes_attitude *host_attitude_buffer(host_instance *h)
{
    return &h->port.attitude;
}

int64_t host_inspect(const host_instance *h, int what)
{
    const eyes_core *c = &h->core;
    switch (what) {
    case HOST_MODE:
        return eyes_mode(c);
    case HOST_FLAGS:
        return eyes_status_flags(c);
    case HOST_ERROR_BITS:
        return eyes_error_bits(c);
    case HOST_RUNNING:
        return c->running;
    case HOST_TRACKING:
        return c->tracking;
    case HOST_REFERENCE_SET:
        return c->reference_set;
    case HOST_FRAME_ID:
        return c->frame_id;
    case HOST_FRAMES_CAPTURED:
        return c->frames_captured;
    case HOST_FRAMES_DROPPED:
        return c->frames_dropped;
    case HOST_COMMANDS_RECEIVED:
        return c->commands_received;
    case HOST_FRAME_START_NS:
        return (int64_t)c->frame_start_ns;
    case HOST_FRAME_NS:
        return (int64_t)c->frame_ns;
    case HOST_PIXELS_READ:
        return c->pixels_read;
    case HOST_TX_SEQ:
        return c->tx_seq;
    case HOST_DUP_COUNT:
        return c->dup_count;
    case HOST_DECODER_BYTES:
        return c->decoder.stats.bytes;
    case HOST_DECODER_FRAMES:
        return c->decoder.stats.frames;
    case HOST_DECODER_CRC_ERRORS:
        return c->decoder.stats.crc_errors;
    case HOST_DECODER_FRAMING_ERRORS:
        return c->decoder.stats.framing_errors;
    case HOST_DECODER_OVERSIZE:
        return c->decoder.stats.oversize;
    case HOST_DECODER_SYNC_BYTES:
        return c->decoder.stats.sync_bytes;
    case HOST_FLOW_ON:
        return c->flow_on;
    case HOST_CALIBRATED:
        return c->calibrated;
    case HOST_AT_LIMIT:
        return c->at_limit_axes != 0;
    default:
        return -1;
    }
}

int32_t host_param(const host_instance *h, unsigned id)
{
    return eyes_param(&h->core, id);
}

int host_set_param(host_instance *h, unsigned id, int32_t value)
{
    int index = eyes_param_index(id);
    if (index < 0 || value < eyes_params[index].minimum || value > eyes_params[index].maximum) {
        return -1;
    }
    eyes_set_param(&h->core, (unsigned)index, value);
    return 0;
}

size_t host_flow_state(const host_instance *h, unsigned sensor, uint8_t *reference,
                       uint32_t out[2])
{
    const eyes_flow *f = &h->core.flow[sensor];
    out[0] = f->pixels_read;
    out[1] = f->sums_done;
    if (!h->core.has_reference) {
        return 0;
    }
    size_t count = (size_t)h->core.config.width * h->core.config.height;
    memcpy(reference, f->f0, count);
    return count;
}

size_t host_last_flow(const host_instance *h, uint8_t *out)
{
    if (!h->core.last_flow_valid) {
        return 0;
    }
    memcpy(out, h->core.last_flow, 57);
    return 57;
}

/* ---------------------------------------------------------------- pure functions, for tests */

uint32_t host_crc32(int impl, uint32_t crc, const uint8_t *data, size_t length)
{
    if (impl == 0) {
        return eyes_crc32_bitwise(crc, data, length);
    }
    if (impl == 1) {
        return eyes_crc32_table(crc, data, length);
    }
    if (impl == 2) {
        return eyes_crc32_slice4(crc, data, length);
    }
    return eyes_crc32(crc, data, length);
}

size_t host_cobs_encode(const uint8_t *in, size_t length, uint8_t *out)
{
    return eyes_cobs_encode(in, length, out);
}

long host_cobs_decode(uint8_t *buf, size_t length)
{
    return eyes_cobs_decode_in_place(buf, length);
}

size_t host_frame(uint8_t type, uint16_t seq, uint8_t flags, const uint8_t *payload,
                  size_t length, uint8_t *wire)
{
    static uint8_t body[EYES_TX_MAX_BODY];
    if (length > EYES_TX_MAX_PAYLOAD) {
        return 0;
    }
    memcpy(body + EYES_HEADER_BYTES, payload, length);
    return eyes_frame_finish(body, length, type, seq, flags, wire);
}

void host_flow_fixed(const uint8_t *reference, const uint8_t *current, unsigned width,
                     unsigned height, unsigned dref, int32_t aperture_k, int64_t out[9])
{
    static eyes_flow work;
    eyes_flow_result r;
    eyes_flow_fixed(&work, reference, current, width, height, dref, aperture_k, &r);
    out[0] = r.dx_q;
    out[1] = r.dy_q;
    out[2] = r.code;
    out[3] = r.a;
    out[4] = r.b;
    out[5] = r.c;
    out[6] = r.d;
    out[7] = r.e;
    out[8] = r.det;
}

void host_flow_streaming(const uint8_t *reference, const uint8_t *current, unsigned width,
                         unsigned height, unsigned dref, int32_t aperture_k, int64_t out[5])
{
    static eyes_flow flow;
    eyes_flow_result r;
    int64_t first = -1;
    eyes_flow_set_reference(&flow, reference, width, height, dref);
    size_t count = (size_t)width * height;
    for (size_t i = 0; i < count && flow.has_reference; i++) {
        uint32_t before = flow.sums_done;
        eyes_flow_push(&flow, current[i]);
        if (first < 0 && flow.sums_done > before) {
            first = (int64_t)i;
        }
    }
    eyes_flow_solve(&flow, aperture_k, &r);
    out[0] = r.dx_q;
    out[1] = r.dy_q;
    out[2] = r.code;
    out[3] = flow.sums_done;
    out[4] = first;
}

void host_flow_shifted(const uint8_t *reference, const uint8_t *current, unsigned width,
                       unsigned height, unsigned dref, int kx, int ky, int32_t aperture_k,
                       int64_t out[3])
{
    eyes_flow_result r;
    eyes_flow_shifted(reference, current, width, height, dref, kx, ky, aperture_k, &r);
    out[0] = r.dx_q;
    out[1] = r.dy_q;
    out[2] = r.code;
}

void host_flow_refined(const uint8_t *reference, const uint8_t *current, unsigned width,
                       unsigned height, unsigned dref, int32_t aperture_k, double out[4])
{
    static eyes_refined_work work;
    eyes_refined_result r;
    eyes_flow_refined(&work, reference, current, width, height, dref, aperture_k, &r);
    out[0] = r.dx;
    out[1] = r.dy;
    out[2] = r.code;
    out[3] = r.iterations;
}

void host_fuse(int32_t ldx, int32_t ldy, int lvalid, int32_t rdx, int32_t rdy, int rvalid,
               int32_t out[5])
{
    eyes_stereo_result r;
    eyes_fuse_stereo(ldx, ldy, lvalid, rdx, rdy, rvalid, &r);
    out[0] = r.dx_q;
    out[1] = r.dy_q;
    out[2] = r.rotation_q;
    out[3] = r.valid;
    out[4] = r.both;
}

void host_quaternion(double yaw_deg, double pitch_deg, double roll_deg, float out[4])
{
    eyes_euler_to_quaternion(yaw_deg, pitch_deg, roll_deg, out);
}

double host_sin(double x)
{
    return eyes_sin(x);
}

double host_cos(double x)
{
    return eyes_cos(x);
}

int64_t host_round_half_away(double x)
{
    return eyes_round_half_away(x);
}

int64_t host_bench_flow(const uint8_t *reference, const uint8_t *current, unsigned width,
                        unsigned height, unsigned dref, int32_t aperture_k, uint32_t repeats)
{
    static eyes_flow flow;
    eyes_flow_result r;
    int64_t sum = 0;
    size_t count = (size_t)width * height;
    eyes_flow_set_reference(&flow, reference, width, height, dref);
    for (uint32_t n = 0; n < repeats; n++) {
        eyes_flow_reset(&flow);
        for (size_t i = 0; i < count; i++) {
            eyes_flow_push(&flow, current[i]);
        }
        eyes_flow_solve(&flow, aperture_k, &r);
        sum += r.dx_q + r.dy_q;
    }
    return sum;
}

int64_t host_bench_refined(const uint8_t *reference, const uint8_t *current, unsigned width,
                           unsigned height, uint32_t repeats)
{
    static eyes_refined_work work;
    eyes_refined_result r;
    int64_t sum = 0;
    for (uint32_t n = 0; n < repeats; n++) {
        eyes_flow_refined(&work, reference, current, width, height, 1, 10, &r);
        sum += r.iterations;
    }
    return sum;
}

uint32_t host_bench_crc(int impl, const uint8_t *data, size_t length, uint32_t repeats)
{
    uint32_t crc = 0;
    for (uint32_t n = 0; n < repeats; n++) {
        crc ^= host_crc32(impl, n, data, length);
    }
    return crc;
}

size_t host_decode_stream(const uint8_t *data, size_t length, int64_t *frames,
                          size_t max_frames, int64_t stats[6])
{
    static eyes_decoder decoder;
    eyes_frame frame;
    size_t count = 0;
    eyes_decoder_init(&decoder);
    for (size_t i = 0; i < length; i++) {
        if (eyes_decoder_byte(&decoder, data[i], &frame) && count < max_frames) {
            frames[4 * count] = frame.type;
            frames[4 * count + 1] = frame.seq;
            frames[4 * count + 2] = frame.ver_flags & 0x0F;
            frames[4 * count + 3] = (int64_t)frame.length;
            count++;
        }
    }
    stats[0] = decoder.stats.bytes;
    stats[1] = decoder.stats.frames;
    stats[2] = decoder.stats.crc_errors;
    stats[3] = decoder.stats.framing_errors;
    stats[4] = decoder.stats.oversize;
    stats[5] = decoder.stats.sync_bytes;
    return count;
}
