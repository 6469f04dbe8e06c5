/* The device: power-on, modes, the acquisition state machine (paper Fig. 5), what is due when,
 * the frame's end (STEREO_FRAME, the reference or the flow and the tracking law), ATTITUDE,
 * STATUS and the transmit side (sequence numbers, the streams thinned to what the line
 * carries). */
#include "eyes/emath.h"
#include "internal.h"

#define PREDICTIVE 1 /* TRACK_CONTROL of the predictive law (0: the paper's) */

const eyes_pid eyes_default_pid[3] = {{200, 20, 500}, {200, 20, 500}, {200, 20, 575}};

/* ---------------------------------------------------------------- transmit */

eyes_writer eyes_tx_writer(eyes_core *core)
{
    eyes_writer w;
    w.data = core->tx_body + EYES_HEADER_BYTES;
    w.length = 0;
    w.capacity = EYES_TX_MAX_PAYLOAD;
    w.overflow = 0;
    return w;
}

int eyes_tx_send(eyes_core *core, uint8_t type, const eyes_writer *payload, int droppable)
{
    if (payload->overflow) {
        return 0; /* cannot happen with the sizes of config.h */
    }
    size_t length = eyes_frame_finish(core->tx_body, payload->length, type, core->tx_seq, 0,
                                      core->tx_wire);
    if (droppable && eyes_port_uart_backlog(core->port) + length > core->stream_budget) {
        return 0; /* takes no sequence number (protocol.md section 5) */
    }
    core->tx_seq = (uint16_t)(core->tx_seq + 1u);
    eyes_port_uart_write(core->port, core->tx_wire, length);
    return 1;
}

/* ---------------------------------------------------------------- inspection */

uint8_t eyes_mode(const eyes_core *core)
{
    if (!core->running) {
        return EYES_MODE_IDLE;
    }
    if (core->tracking) {
        return EYES_MODE_TRACKING;
    }
    return core->flow_on ? EYES_MODE_FLOW : EYES_MODE_STREAMING;
}

uint8_t eyes_status_flags(const eyes_core *core)
{
    unsigned flags = 0;
    flags |= core->running ? EYES_STATUS_RUNNING : 0u;
    flags |= core->flow_on ? EYES_STATUS_FLOW_ON : 0u;
    flags |= core->tracking ? EYES_STATUS_TRACKING_ON : 0u;
    flags |= core->reference_set ? EYES_STATUS_REFERENCE_SET : 0u;
    flags |= core->calibrated ? EYES_STATUS_CALIBRATED : 0u;
    return (uint8_t)flags;
}

uint16_t eyes_error_bits(const eyes_core *core)
{
    unsigned bits = 0;
    bits |= core->sensor_dead[0] ? EYES_ERROR_SENSOR_LEFT : 0u;
    bits |= core->sensor_dead[1] ? EYES_ERROR_SENSOR_RIGHT : 0u;
    bits |= core->at_limit_axes ? EYES_ERROR_GIMBAL_LIMIT : 0u;
    bits |= core->overrun ? EYES_ERROR_OVERRUN : 0u;
    return (uint16_t)bits;
}

int32_t eyes_param(const eyes_core *core, unsigned id)
{
    int index = eyes_param_index(id);
    return index < 0 ? 0 : core->params[index];
}

void eyes_send_status(eyes_core *core)
{
    eyes_status_report s;
    s.t_us = core->t_ns / NS_PER_US;
    s.mode = eyes_mode(core);
    s.flags = eyes_status_flags(core);
    s.error_bits = eyes_error_bits(core);
    s.frames_captured = core->frames_captured;
    s.frames_dropped = core->frames_dropped;
    s.commands_received = core->commands_received;
    s.frame_period_us = (uint32_t)(core->frame_ns / NS_PER_US);
    eyes_writer w = eyes_tx_writer(core);
    eyes_encode_status(&w, &s);
    eyes_tx_send(core, EYES_STATUS, &w, 0);
    core->reported_mode = s.mode;
    core->reported_flags = s.flags;
    core->reported_errors = s.error_bits;
    core->overrun = 0;
}

/* A STATUS at once when the mode, the flags or an error bit changed since the last one
 * (section 9). OVERRUN is an event, latched until a STATUS carries it: it rides on the next
 * one instead of sending its own (a STATUS for each dropped frame would load the line that
 * was too full). */
void eyes_status_on_change(eyes_core *core)
{
    unsigned errors = eyes_error_bits(core) & ~(unsigned)EYES_ERROR_OVERRUN;
    unsigned reported = core->reported_errors & ~(unsigned)EYES_ERROR_OVERRUN;
    if (eyes_mode(core) != core->reported_mode || eyes_status_flags(core) != core->reported_flags
        || errors != reported) {
        eyes_send_status(core);
    }
}

static void send_attitude(eyes_core *core)
{
    eyes_attitude a;
    memset(&a, 0, sizeof(a));
    if (eyes_port_read_attitude(core->port, core->t_ns, EYES_ATT_ANGLES | EYES_ATT_RAW, &a) < 0) {
        return;
    }
    eyes_attitude_report r;
    float q[4];
    eyes_euler_to_quaternion(a.yaw_deg, a.pitch_deg, a.roll_deg, q);
    r.t_us = core->t_ns / NS_PER_US;
    r.quat_w = q[0];
    r.quat_x = q[1];
    r.quat_y = q[2];
    r.quat_z = q[3];
    r.pitch_cdeg = (int32_t)eyes_round_half_away(a.pitch_deg * 100);
    r.roll_cdeg = (int32_t)eyes_round_half_away(a.roll_deg * 100);
    r.yaw_cdeg = (int32_t)eyes_round_half_away(a.yaw_deg * 100);
    for (int i = 0; i < 3; i++) {
        r.gyro_raw[i] = a.gyro_raw[i];
        r.accel_raw[i] = a.accel_raw[i];
    }
    eyes_writer w = eyes_tx_writer(core);
    eyes_encode_attitude(&w, &r);
    eyes_tx_send(core, EYES_ATTITUDE, &w, 1); /* a sample the line can't carry is left out */
}

/* ---------------------------------------------------------------- parameters and tracking */

/* The predictive law owns the set-points (on every RC frame). */
static int predictive_tracking(const eyes_core *core)
{
    return core->tracking && core->running && PARAM(core, TRACK_CONTROL) == PREDICTIVE;
}

/* The STorM32's RC speed limit: TRACK_SLEW_DPS while the predictive law tracks, SPEED_LIMIT_DPS
 * otherwise (MOVE, the paper's law). */
static void apply_speed_limit(eyes_core *core)
{
    int predictive = core->tracking && PARAM(core, TRACK_CONTROL) == PREDICTIVE;
    int32_t limit = predictive ? PARAM(core, TRACK_SLEW_DPS) : PARAM(core, SPEED_LIMIT_DPS);
    eyes_port_gimbal_config(core->port, EYES_GIMBAL_SPEED_LIMIT, 0, limit);
}

static void schedule_tracking(eyes_core *core)
{
    if (predictive_tracking(core)) {
        if (!core->track_rc_scheduled) {
            core->track_rc_scheduled = 1;
            core->next_track_rc_ns = eyes_next_rc_frame_ns(core->t_ns);
        }
    } else {
        core->track_rc_scheduled = 0;
    }
}

void eyes_set_tracking(eyes_core *core, int on)
{
    if (on && !core->tracking) {
        eyes_predictive_reset(&core->predictive);
    }
    core->reported_valid = 0;
    core->tracking = on ? 1 : 0;
    schedule_tracking(core);
    apply_speed_limit(core);
}

static eyes_tracking_gains tracking_gains(const eyes_core *core)
{
    eyes_tracking_gains g;
    g.alpha_permille = PARAM(core, TRACK_ALPHA_PERMILLE);
    g.beta_permille = PARAM(core, TRACK_BETA_PERMILLE);
    /* the region's filter extrapolates an acceleration too: it wants less lead */
    g.lead_us = (int64_t)(PARAM(core, TRACK_TARGET) == EYES_TARGET_REGION
                              ? PARAM(core, TRACK_REGION_LEAD_MS)
                              : PARAM(core, TRACK_LEAD_MS))
                * 1000;
    g.renew_permille = PARAM(core, TRACK_RENEW_PERMILLE);
    g.roll_permille = PARAM(core, TRACK_ROLL_PERMILLE);
    g.fov_cdeg = PARAM(core, LENS_FOV_CDEG);
    g.width = core->config.width;
    g.pitch_limit_cdeg = (int64_t)PARAM(core, PITCH_LIMIT_DEG) * 100;
    g.yaw_limit_cdeg = (int64_t)PARAM(core, YAW_LIMIT_DEG) * 100;
    return g;
}

/* An RC frame while the predictive law tracks: the set-points for this instant. */
static void track_rc_frame(eyes_core *core, uint64_t t_ns)
{
    eyes_tracking_gains gains = tracking_gains(core);
    int64_t pitch, roll, yaw;
    int has_roll;
    if (!eyes_predictive_setpoints(&core->predictive, (int64_t)(t_ns / NS_PER_US), &gains, &pitch,
                                   &roll, &has_roll, &yaw)) {
        return;
    }
    has_roll = has_roll && PARAM(core, TRACK_ROLL_PERMILLE) > 0;
    eyes_rc_send_now(core, (double)pitch / 100.0, (double)yaw / 100.0, has_roll,
                     (double)roll / 100.0);
}

/* A changed angle limit applies to the setpoint in force: it goes out again on the next RC
 * frame, clamped to the new limit (GIMBAL_LIMIT if it was beyond it). */
static void reclamp(eyes_core *core, unsigned axis)
{
    eyes_rc_command(core, core->t_ns, axis, eyes_rc_commanded_deg(core, axis));
}

void eyes_set_param(eyes_core *core, unsigned index, int32_t value)
{
    int32_t before = core->params[index];
    core->params[index] = value;
    /* The settings the STorM32 applies itself (the STorM32's own parameters). */
    switch (eyes_params[index].id) {
    case EYES_P_TRACK_CONTROL:
        /* a law switched to starts from what it measures next */
        eyes_predictive_reset(&core->predictive);
        core->reported_valid = 0;
        apply_speed_limit(core);
        schedule_tracking(core);
        break;
    case EYES_P_SPEED_LIMIT_DPS:
    case EYES_P_TRACK_SLEW_DPS:
        apply_speed_limit(core);
        schedule_tracking(core);
        break;
    case EYES_P_PITCH_LIMIT_DEG:
        eyes_port_gimbal_config(core->port, EYES_GIMBAL_ANGLE_LIMIT, EYES_AXIS_PITCH, value);
        reclamp(core, EYES_AXIS_PITCH);
        break;
    case EYES_P_ROLL_LIMIT_DEG:
        eyes_port_gimbal_config(core->port, EYES_GIMBAL_ANGLE_LIMIT, EYES_AXIS_ROLL, value);
        reclamp(core, EYES_AXIS_ROLL);
        break;
    case EYES_P_YAW_LIMIT_DEG:
        eyes_port_gimbal_config(core->port, EYES_GIMBAL_ANGLE_LIMIT, EYES_AXIS_YAW, value);
        reclamp(core, EYES_AXIS_YAW);
        break;
    case EYES_P_MOTOR_PITCH_ON:
        eyes_port_gimbal_config(core->port, EYES_GIMBAL_MOTOR, EYES_AXIS_PITCH, value);
        break;
    case EYES_P_MOTOR_ROLL_ON:
        eyes_port_gimbal_config(core->port, EYES_GIMBAL_MOTOR, EYES_AXIS_ROLL, value);
        break;
    case EYES_P_MOTOR_YAW_ON:
        eyes_port_gimbal_config(core->port, EYES_GIMBAL_MOTOR, EYES_AXIS_YAW, value);
        break;
    /* A new period takes effect at once: the next message one new period from now, none
     * made up for the periods the old one (or 0, off) left out (section 9). */
    case EYES_P_ATTITUDE_PERIOD_MS:
        if (value != before) {
            core->next_attitude_ns = core->t_ns + (uint64_t)value * NS_PER_MS;
        }
        break;
    case EYES_P_STATUS_PERIOD_MS:
        if (value != before) {
            core->next_status_ns = core->t_ns + (uint64_t)value * NS_PER_MS;
        }
        break;
    default:
        break;
    }
}

void eyes_set_pid(eyes_core *core, unsigned axis, eyes_pid pid)
{
    core->pid[axis] = pid;
    eyes_port_gimbal_pid(core->port, axis, pid.kp_centi, pid.ki, pid.kd_tenthousandths);
}

/* ---------------------------------------------------------------- frames */

static uint32_t pixel_count(const eyes_core *core)
{
    return (uint32_t)core->config.width * core->config.height;
}

static uint32_t pixels_read_by(const eyes_core *core, uint64_t t_ns)
{
    const eyes_config *c = &core->config;
    uint64_t offset = t_ns - core->frame_start_ns;
    if (t_ns < core->frame_start_ns || offset < (uint64_t)c->t3_ns + c->t1_ns) {
        return 0;
    }
    uint64_t done = (offset - c->t3_ns - c->t1_ns) / ((uint64_t)c->t1_ns + c->t2_ns) + 1;
    return done < pixel_count(core) ? (uint32_t)done : pixel_count(core);
}

/* The readout (REQ READ FRAME / READING FRAME per pixel): every pixel latched by t_ns is read
 * from both sensors and pushed into the flow sums; the middle one also samples the attitude
 * (the frame's exposure time, for the tracking law). */
static void acquire(eyes_core *core, uint64_t t_ns)
{
    const eyes_config *c = &core->config;
    uint32_t done = pixels_read_by(core, t_ns);
    uint32_t middle = pixel_count(core) / 2;
    for (uint32_t k = core->pixels_read; k < done; k++) {
        uint64_t t_pixel = core->frame_start_ns + c->t3_ns + (uint64_t)k * (c->t1_ns + c->t2_ns)
                           + c->t1_ns;
        if (k % c->width == 0) {
            eyes_target_sample_row(core, k / c->width, t_pixel);
        }
        for (unsigned side = 0; side < EYES_SENSORS; side++) {
            int reg = eyes_port_sensor_read_pixel(core->port, side, k, t_pixel);
            uint8_t value = 0;
            if (reg < 0) {
                core->timed_out[side] = 1;
            } else {
                value = (uint8_t)((unsigned)reg & EYES_PIXEL_VALUE);
                if (k == 0 && ((unsigned)reg & EYES_PIXEL_SOF)) {
                    core->sof_seen[side] = 1;
                }
                if (!((unsigned)reg & EYES_PIXEL_VALID)) {
                    core->all_valid[side] = 0;
                }
            }
            core->pixels[side][k] = value;
            if (core->feeding) {
                eyes_flow_push(&core->flow[side], value);
            }
        }
        if (k == middle && !core->mid_sampled) {
            core->mid_sampled = 1;
            core->mid_ns = t_pixel;
            core->mid_status = eyes_port_read_attitude(core->port, t_pixel, EYES_ATT_ANGLES,
                                                       &core->mid_attitude);
        }
    }
    if (done > core->pixels_read) {
        core->pixels_read = done;
    }
}

static void set_reference(eyes_core *core, unsigned dref)
{
    for (unsigned side = 0; side < EYES_SENSORS; side++) {
        eyes_flow_set_reference(&core->flow[side], core->pixels[side], core->config.width,
                                core->config.height, dref);
    }
    core->has_reference = 1;
    core->reference_dref = (uint8_t)dref;
}

static void forget_reference(eyes_core *core)
{
    core->has_reference = 0;
    core->feeding = 0;
}

/* TRIGGER FRAME: a frame starts at t_ns. */
static void begin_frame(eyes_core *core, uint64_t t_ns)
{
    core->frame_start_ns = t_ns;
    core->pixels_read = 0;
    core->mid_sampled = 0;
    for (unsigned side = 0; side < EYES_SENSORS; side++) {
        core->sof_seen[side] = 0;
        core->all_valid[side] = 1;
        core->timed_out[side] = 0;
    }
    eyes_port_sensor_trigger(core->port, t_ns);
    if (core->reference_armed) {
        core->frame_is_reference = 1;
        core->reference_armed = 0;
    }
    unsigned dref = (unsigned)PARAM(core, FLOW_DREF);
    core->feeding = core->flow_on && !core->frame_is_reference && core->has_reference;
    if (!core->feeding) {
        return;
    }
    for (unsigned side = 0; side < EYES_SENSORS; side++) {
        eyes_flow *f = &core->flow[side];
        if (f->dref != dref) {
            eyes_flow_set_reference(f, f->f0, core->config.width, core->config.height, dref);
        } else {
            eyes_flow_reset(f);
        }
    }
}

static void take_reference(eyes_core *core)
{
    core->frame_is_reference = 0;
    set_reference(core, (unsigned)PARAM(core, FLOW_DREF));
    core->reference_set = 1; /* its STATUS: eyes_status_on_change */
}

static void sensor_flow(eyes_core *core, unsigned side, int kx, int ky, int32_t *dx,
                        int32_t *dy, int *valid)
{
    *dx = *dy = 0;
    *valid = 0;
    if (core->sensor_dead[side] || core->timed_out[side]) {
        return;
    }
    int32_t k = PARAM(core, FLOW_APERTURE_K);
    if ((kx != 0 || ky != 0) && PARAM(core, FLOW_METHOD) != 1) {
        eyes_flow_result r;
        eyes_flow_shifted(core->flow[side].f0, core->pixels[side], core->config.width,
                          core->config.height, (unsigned)PARAM(core, FLOW_DREF), kx, ky, k, &r);
        *dx = r.dx_q;
        *dy = r.dy_q;
        *valid = r.code == EYES_FLOW_VALID;
        return;
    }
    if (PARAM(core, FLOW_METHOD) == 1) {
        eyes_refined_result r;
        eyes_flow_refined(&core->refined, core->flow[side].f0, core->pixels[side],
                          core->config.width, core->config.height,
                          (unsigned)PARAM(core, FLOW_DREF), k, &r);
        *dx = (int32_t)eyes_round_half_away(r.dx * EYES_FLOW_SCALE);
        *dy = (int32_t)eyes_round_half_away(r.dy * EYES_FLOW_SCALE);
        *valid = r.code == EYES_FLOW_VALID;
        return;
    }
    eyes_flow_result r;
    eyes_flow_solve(&core->flow[side], k, &r);
    *dx = r.dx_q;
    *dy = r.dy_q;
    *valid = r.code == EYES_FLOW_VALID;
}

static int64_t cdeg(double degrees)
{
    return eyes_round_half_away(degrees * 100);
}

/* The predictive law's view of the frame just measured. */
static void measurement(const eyes_core *core, const eyes_flow_report *f, int fused_valid,
                        int both_valid, eyes_measurement *out)
{
    out->t_exposure_us = (int64_t)(core->mid_ns / NS_PER_US);
    out->pitch_cdeg = cdeg(core->mid_attitude.pitch_deg);
    out->roll_cdeg = cdeg(core->mid_attitude.roll_deg);
    out->yaw_cdeg = cdeg(core->mid_attitude.yaw_deg);
    out->fused_dx_q = f->fused_dx_q;
    out->fused_dy_q = f->fused_dy_q;
    out->rotation_q = f->rotation_q;
    out->fused_valid = (uint8_t)fused_valid;
    out->rotation_valid = (uint8_t)both_valid;
    out->range_q = (int64_t)EYES_FLOW_SCALE * PARAM(core, FLOW_DREF)
                   * (PARAM(core, FLOW_METHOD) == 1 ? 2 : 1);
}

/* The flow of the frame just read, the law's correction, the FLOW report; whether the
 * predictive law renews the reference with this frame. */
static int report_flow(eyes_core *core, uint32_t frame_id, uint64_t t_end_ns)
{
    eyes_flow_report f;
    int left_valid, right_valid, renew = 0;
    memset(&f, 0, sizeof(f));
    /* While the predictive law tracks, the paper's method is linearised around where the law
     * expects the target (a whole-pixel shift of the reference). */
    int kx = 0, ky = 0;
    if (predictive_tracking(core) && PARAM(core, FLOW_METHOD) != 1) {
        eyes_predictive_shift(&core->predictive, &kx, &ky);
    }
    sensor_flow(core, 0, kx, ky, &f.left_dx_q, &f.left_dy_q, &left_valid);
    sensor_flow(core, 1, kx, ky, &f.right_dx_q, &f.right_dy_q, &right_valid);
    eyes_stereo_result fused;
    eyes_fuse_stereo(f.left_dx_q, f.left_dy_q, left_valid, f.right_dx_q, f.right_dy_q,
                     right_valid, &fused);
    f.frame_id = frame_id;
    f.t_us = t_end_ns / NS_PER_US;
    f.fused_dx_q = fused.dx_q;
    f.fused_dy_q = fused.dy_q;
    f.rotation_q = fused.rotation_q;
    unsigned valid = EYES_FLOW_REFERENCE_SET;
    valid |= left_valid ? EYES_FLOW_LEFT_VALID : 0u;
    valid |= right_valid ? EYES_FLOW_RIGHT_VALID : 0u;
    valid |= fused.valid ? EYES_FLOW_FUSED_VALID : 0u;
    f.valid_flags = (uint8_t)valid;
    core->last_measurement_valid = 0;
    if (PARAM(core, TRACK_CONTROL) == PREDICTIVE) {
        eyes_measurement *frame = &core->last_measurement;
        measurement(core, &f, fused.valid, left_valid && right_valid, frame);
        core->last_measurement_valid = 1;
        eyes_tracking_gains gains = tracking_gains(core);
        if (PARAM(core, TRACK_TARGET) == EYES_TARGET_REGION) {
            eyes_track_region(core, frame, &gains);
        } else {
            renew = eyes_predictive_measure(&core->predictive, frame, &gains) && core->tracking;
        }
        int64_t next_rc_us = (int64_t)(eyes_next_rc_frame_ns(t_end_ns) / NS_PER_US);
        if (fused.valid) {
            int64_t dx, dy;
            eyes_predictive_image_correction(&core->predictive, frame, next_rc_us, &gains, &dx,
                                             &dy);
            f.correction_dx_q = (int32_t)dx;
            f.correction_dy_q = (int32_t)dy;
        }
        int64_t pitch, roll, yaw;
        int has_roll;
        if (eyes_predictive_setpoints(&core->predictive, next_rc_us, &gains, &pitch, &roll,
                                      &has_roll, &yaw)
            && predictive_tracking(core)) {
            /* the set-point moves on every RC frame; a report gives how far it moved since the
             * report before (so the changes add up to the set-point's travel) */
            if (!core->reported_valid) {
                core->reported_pitch_cdeg = cdeg(eyes_rc_commanded_deg(core, EYES_AXIS_PITCH));
                core->reported_yaw_cdeg = cdeg(eyes_rc_commanded_deg(core, EYES_AXIS_YAW));
            }
            f.correction_pitch_cdeg = (int32_t)(pitch - core->reported_pitch_cdeg);
            f.correction_yaw_cdeg = (int32_t)(yaw - core->reported_yaw_cdeg);
            core->reported_pitch_cdeg = pitch;
            core->reported_yaw_cdeg = yaw;
            core->reported_valid = 1;
        }
    } else if (fused.valid) {
        eyes_image_correction(fused.dx_q, fused.dy_q, PARAM(core, TRACK_GAIN_PERMILLE),
                              &f.correction_dx_q, &f.correction_dy_q);
        if (core->tracking) {
            eyes_track(core, fused.dx_q, fused.dy_q, &f.correction_pitch_cdeg,
                       &f.correction_yaw_cdeg);
        }
    }
    eyes_writer w = eyes_tx_writer(core);
    eyes_encode_flow(&w, &f);
    memcpy(core->last_flow, w.data, w.length);
    core->last_flow_valid = 1;
    eyes_tx_send(core, EYES_FLOW, &w, 0);
    return renew;
}

/* PROCESSING: the frame out, the reference or the flow, and the next frame. */
static void end_frame(eyes_core *core, uint64_t t_end_ns)
{
    acquire(core, t_end_ns);
    eyes_sensor_frame frames[EYES_SENSORS];
    for (unsigned side = 0; side < EYES_SENSORS; side++) {
        eyes_sensor_frame *s = &frames[side];
        uint8_t squal = 0, pixel_sum = 0;
        if (eyes_port_sensor_read_registers(core->port, side, &squal, &pixel_sum) < 0) {
            squal = pixel_sum = 0;
            core->timed_out[side] = 1;
        }
        s->squal = squal;
        s->pixel_sum = pixel_sum;
        s->pixels = core->pixels[side];
        if (core->timed_out[side]) {
            s->flags = EYES_SENSOR_TIMEOUT;
            core->sensor_dead[side] = 1; /* its STATUS: eyes_status_on_change */
        } else {
            s->flags = (uint8_t)((core->sof_seen[side] ? EYES_SENSOR_SOF_SEEN : 0u)
                                 | (core->all_valid[side] ? EYES_SENSOR_ALL_VALID : 0u));
        }
    }
    core->t_ns = t_end_ns;
    uint32_t frame_id = core->frame_id;
    core->frame_id = frame_id + 1u;
    core->frames_captured++;
    int32_t divider = PARAM(core, FRAME_STREAM_DIVIDER);
    if (divider > 0 && frame_id % (uint32_t)divider == 0) {
        eyes_writer w = eyes_tx_writer(core);
        eyes_encode_stereo_frame(&w, frame_id, core->frame_start_ns / NS_PER_US,
                                 t_end_ns / NS_PER_US, (uint8_t)core->config.width,
                                 (uint8_t)core->config.height, &frames[0], &frames[1]);
        if (!eyes_tx_send(core, EYES_STEREO_FRAME, &w, 1)) {
            core->frames_dropped++;
            core->overrun = 1;
        }
    }
    if (core->frame_is_reference) {
        take_reference(core);
    } else if (core->feeding) {
        int renew = report_flow(core, frame_id, t_end_ns);
        if (renew || PARAM(core, FLOW_REFERENCE) == 1) {
            set_reference(core, (unsigned)PARAM(core, FLOW_DREF));
            if (core->last_measurement_valid) {
                eyes_predictive_rebase(&core->predictive, &core->last_measurement);
            }
        }
    }
    eyes_target_keep(core);
    begin_frame(core, t_end_ns);
}

/* ---------------------------------------------------------------- modes */

void eyes_start(eyes_core *core)
{
    core->running = 1;
    begin_frame(core, core->t_ns);
}

void eyes_stop(eyes_core *core)
{
    core->running = 0;
    core->flow_on = 0;
    eyes_set_tracking(core, 0);
    eyes_predictive_reset(&core->predictive);
    core->reference_set = 0;
    forget_reference(core);
    core->reference_armed = 0;
    core->frame_is_reference = 0;
    eyes_port_sensor_reset(core->port);
}

void eyes_arm_reference(eyes_core *core)
{
    core->reference_armed = 1;
    core->reference_set = 0;
    forget_reference(core);
    eyes_predictive_reset(&core->predictive);
}

/* ---------------------------------------------------------------- power-on and schedule */

static size_t copy_text(char *out, const char *text)
{
    size_t n = 0;
    while (text != NULL && text[n] != '\0' && n < EYES_MAX_TEXT) {
        out[n] = text[n];
        n++;
    }
    out[n] = '\0';
    return n;
}

void eyes_init(eyes_core *core, const eyes_config *config, eyes_port *port)
{
    memset(core, 0, sizeof(*core));
    core->port = port;
    core->config = *config;
    copy_text(core->firmware_version, config->firmware_version);
    copy_text(core->device_name, config->device_name);
    core->config.firmware_version = core->firmware_version;
    core->config.device_name = core->device_name;
    if (core->config.width > EYES_MAX_WIDTH || core->config.height > EYES_MAX_HEIGHT
        || (uint64_t)core->config.t1_ns + core->config.t2_ns == 0) {
        core->config.width = core->config.height = 0; /* refused: nothing to read */
    }
    core->frame_ns = ((uint64_t)config->t1_ns + config->t2_ns) * pixel_count(core)
                     + config->t3_ns;
    uint32_t stereo_body = EYES_STEREO_PAYLOAD(core->config.width, core->config.height)
                           + EYES_HEADER_BYTES + EYES_CRC_BYTES;
    uint32_t budget = EYES_MAX_ENCODED(stereo_body) + 2u + EYES_TX_STREAM_SLACK_BYTES;
    core->stream_budget = budget < EYES_TX_BUFFER_BYTES ? budget : EYES_TX_BUFFER_BYTES;
    eyes_decoder_init(&core->decoder);
    eyes_rc_reset(&core->rc);
    for (unsigned i = 0; i < eyes_param_count; i++) {
        eyes_set_param(core, i, eyes_params[i].default_value);
    }
    apply_speed_limit(core);
    memcpy(core->pid, eyes_default_pid, sizeof(core->pid));
    eyes_storage_boot(core);
    core->next_attitude_ns = core->next_status_ns = 0; /* both streams start at boot */
    uint8_t mode = config->power_on_mode;
    if (mode == EYES_MODE_IDLE || pixel_count(core) == 0) {
        return;
    }
    eyes_start(core);
    if (mode == EYES_MODE_FLOW || mode == EYES_MODE_TRACKING) {
        core->flow_on = 1;
        core->reference_armed = 0;
        core->frame_is_reference = 1;
    }
    if (mode == EYES_MODE_TRACKING) {
        eyes_set_tracking(core, 1);
    }
}

static uint64_t frame_end_ns(const eyes_core *core)
{
    return core->frame_start_ns + core->frame_ns;
}

uint64_t eyes_next_event_ns(const eyes_core *core)
{
    uint64_t next = EYES_NEVER_NS;
    if (core->running && frame_end_ns(core) < next) {
        next = frame_end_ns(core);
    }
    if (PARAM(core, ATTITUDE_PERIOD_MS) > 0 && core->next_attitude_ns < next) {
        next = core->next_attitude_ns;
    }
    if (PARAM(core, STATUS_PERIOD_MS) > 0 && core->next_status_ns < next) {
        next = core->next_status_ns;
    }
    if (core->rc.scheduled && core->rc.next_ns < next) {
        next = core->rc.next_ns;
    }
    if (core->track_rc_scheduled && core->next_track_rc_ns < next) {
        next = core->next_track_rc_ns;
    }
    return next;
}

uint64_t eyes_gimbal_horizon_ns(const eyes_core *core)
{
    /* Setpoints change only on RC frames: one is pending, or a frame end while tracking may
     * queue one for the RC frame after it. Commands arrive between calls. */
    uint64_t horizon = core->rc.scheduled ? core->rc.next_ns : EYES_NEVER_NS;
    if (core->running && core->tracking) {
        uint64_t after = eyes_next_rc_frame_ns(frame_end_ns(core));
        horizon = after < horizon ? after : horizon;
    }
    if (core->track_rc_scheduled && core->next_track_rc_ns < horizon) {
        horizon = core->next_track_rc_ns;
    }
    return horizon;
}

/* The tick after due on a period schedule, never at or before t. */
static uint64_t next_tick(uint64_t due, uint64_t period, uint64_t t)
{
    due += period;
    if (due <= t) {
        due = (t / period + 1) * period;
    }
    return due;
}

void eyes_handle_events(eyes_core *core, uint64_t t_ns)
{
    if (t_ns > core->t_ns) {
        core->t_ns = t_ns; /* a late event is stamped when it is handled, never earlier */
    }
    t_ns = core->t_ns;
    if (core->running && frame_end_ns(core) <= t_ns) {
        end_frame(core, frame_end_ns(core));
    }
    if (core->rc.scheduled && core->rc.next_ns <= t_ns) {
        eyes_rc_send(core);
    }
    if (core->track_rc_scheduled && core->next_track_rc_ns <= t_ns) {
        track_rc_frame(core, core->next_track_rc_ns);
        core->next_track_rc_ns = eyes_next_rc_frame_ns(t_ns);
    }
    uint64_t period = (uint64_t)PARAM(core, ATTITUDE_PERIOD_MS) * NS_PER_MS;
    if (period > 0 && core->next_attitude_ns <= t_ns) {
        send_attitude(core);
        core->next_attitude_ns = next_tick(core->next_attitude_ns, period, t_ns);
    }
    period = (uint64_t)PARAM(core, STATUS_PERIOD_MS) * NS_PER_MS;
    if (period > 0 && core->next_status_ns <= t_ns) {
        eyes_send_status(core);
        core->next_status_ns = next_tick(core->next_status_ns, period, t_ns);
    }
    eyes_status_on_change(core);
}

void eyes_receive(eyes_core *core, uint64_t t_ns, const uint8_t *data, size_t length)
{
    core->t_ns = t_ns;
    eyes_commands_receive(core, data, length);
}

void eyes_check_sensors(eyes_core *core, uint64_t t_ns)
{
    core->t_ns = t_ns;
    for (unsigned side = 0; side < EYES_SENSORS; side++) {
        core->sensor_dead[side] = eyes_port_sensor_alive(core->port, side) ? 0 : 1;
    }
    eyes_status_on_change(core);
}

void eyes_poll(eyes_core *core)
{
    uint64_t now = eyes_port_clock_ns(core->port);
    while (eyes_next_event_ns(core) <= now) {
        eyes_handle_events(core, eyes_next_event_ns(core));
    }
    if (core->running) {
        acquire(core, now); /* pixels as they arrive, the sums with them */
    }
}
