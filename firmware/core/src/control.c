/* Control: the RC line to the STorM32 and the paper's tracking law (TRACK_CONTROL 0).
 *
 * Setpoints reach the STorM32 through its RC inputs on the next 50 Hz PWM frame (the
 * predictive law's, tracking.c, on every frame); the core clamps them to the angle limits
 * (GIMBAL_LIMIT while the last one sent to any axis was clamped or at the stop). With
 * TRACK_TARGET 1 the predictive law is fed by the moving region of each frame (target.c,
 * eyes_track_region here). The paper's law (TRACKING, fused flow valid; docs/tracking.md): the
 * new pitch/yaw setpoint is the IMU attitude at mid-readout plus TRACK_GAIN_PERMILLE / 1000
 * times the fused flow at the lens model's pixel angle LENS_FOV_CDEG / width. Content moved
 * right (+dx) turns the platform right (+yaw), content moved down (+dy) tilts it down. Integer
 * arithmetic except for the degrees in doubles of the setpoints handed to the gimbal. */
#include "eyes/emath.h"
#include "internal.h"

#define PERMILLE 1000

void eyes_rc_reset(eyes_rc_line *rc)
{
    memset(rc, 0, sizeof(*rc));
}

uint64_t eyes_next_rc_frame_ns(uint64_t t_ns)
{
    return (t_ns / EYES_RC_PERIOD_NS + 1) * EYES_RC_PERIOD_NS;
}

static int pending_index(const eyes_rc_line *rc, unsigned axis)
{
    for (unsigned i = 0; i < rc->count; i++) {
        if (rc->order[i] == axis) {
            return (int)i;
        }
    }
    return -1;
}

static void rc_pending(eyes_rc_line *rc, unsigned axis, double angle_deg)
{
    if (pending_index(rc, axis) < 0) {
        rc->order[rc->count++] = (uint8_t)axis;
    }
    rc->pending[axis] = angle_deg;
}

double eyes_rc_commanded_deg(eyes_core *core, unsigned axis)
{
    if (pending_index(&core->rc, axis) >= 0) {
        return core->rc.pending[axis];
    }
    return eyes_port_gimbal_target(core->port, axis);
}

void eyes_rc_command(eyes_core *core, uint64_t t_ns, unsigned axis, double angle_deg)
{
    eyes_rc_line *rc = &core->rc;
    rc_pending(rc, axis, angle_deg);
    if (!rc->scheduled) {
        rc->scheduled = 1;
        rc->next_ns = eyes_next_rc_frame_ns(t_ns);
    }
}

static int32_t limit_of(const eyes_core *core, unsigned axis)
{
    if (axis == EYES_AXIS_PITCH) {
        return PARAM(core, PITCH_LIMIT_DEG);
    }
    return axis == EYES_AXIS_ROLL ? PARAM(core, ROLL_LIMIT_DEG) : PARAM(core, YAW_LIMIT_DEG);
}

void eyes_rc_send_now(eyes_core *core, double pitch_deg, double yaw_deg, int has_roll,
                      double roll_deg)
{
    rc_pending(&core->rc, EYES_AXIS_PITCH, pitch_deg);
    rc_pending(&core->rc, EYES_AXIS_YAW, yaw_deg);
    if (has_roll) {
        rc_pending(&core->rc, EYES_AXIS_ROLL, roll_deg);
    }
    eyes_rc_send(core);
}

void eyes_rc_send(eyes_core *core)
{
    eyes_rc_line *rc = &core->rc;
    for (unsigned i = 0; i < rc->count; i++) {
        unsigned axis = rc->order[i];
        double angle = rc->pending[axis];
        double limit = (double)limit_of(core, axis);
        /* max(-limit, min(limit, angle)), with Python's choice between equal operands */
        double lower = angle < limit ? angle : limit;
        double clamped = lower > -limit ? lower : -limit;
        /* at the stop: clamped, or asked for the stop itself (a law bounded by the limits asks
         * for no more); each axis keeps its own flag until its next set-point */
        int at_stop = clamped != angle || (limit > 0 && (angle >= limit || angle <= -limit));
        unsigned bit = 1u << axis;
        core->at_limit_axes = (uint8_t)(at_stop ? (core->at_limit_axes | bit)
                                                : (core->at_limit_axes & ~bit));
        eyes_port_gimbal_setpoint(core->port, axis, clamped);
    }
    rc->count = 0;
    rc->scheduled = 0;
}

void eyes_image_correction(int32_t fused_dx_q, int32_t fused_dy_q, int32_t gain_permille,
                           int32_t *dx_q, int32_t *dy_q)
{
    *dx_q = (int32_t)-eyes_round_divide((int64_t)fused_dx_q * gain_permille, PERMILLE);
    *dy_q = (int32_t)-eyes_round_divide((int64_t)fused_dy_q * gain_permille, PERMILLE);
}

void eyes_track(eyes_core *core, int32_t fused_dx_q, int32_t fused_dy_q, int32_t *d_pitch_cdeg,
                int32_t *d_yaw_cdeg)
{
    *d_pitch_cdeg = *d_yaw_cdeg = 0;
    if (core->mid_status < 0 || !core->mid_sampled) {
        return; /* no attitude for this frame's exposure */
    }
    int64_t gain = PARAM(core, TRACK_GAIN_PERMILLE);
    int64_t fov_cdeg = PARAM(core, LENS_FOV_CDEG);
    int64_t denominator = (int64_t)core->config.width * PERMILLE * EYES_FLOW_SCALE;
    int64_t yaw_step = eyes_round_divide(fused_dx_q * gain * fov_cdeg, denominator);
    int64_t pitch_step = -eyes_round_divide(fused_dy_q * gain * fov_cdeg, denominator);
    int64_t seen_yaw = eyes_round_half_away(core->mid_attitude.yaw_deg * 100);
    int64_t seen_pitch = eyes_round_half_away(core->mid_attitude.pitch_deg * 100);
    int64_t old_yaw = eyes_round_half_away(eyes_rc_commanded_deg(core, EYES_AXIS_YAW) * 100);
    int64_t old_pitch = eyes_round_half_away(eyes_rc_commanded_deg(core, EYES_AXIS_PITCH) * 100);
    int64_t new_yaw = seen_yaw + yaw_step;
    int64_t new_pitch = seen_pitch + pitch_step;
    eyes_rc_command(core, core->t_ns, EYES_AXIS_YAW, (double)new_yaw / 100.0);
    eyes_rc_command(core, core->t_ns, EYES_AXIS_PITCH, (double)new_pitch / 100.0);
    *d_pitch_cdeg = (int32_t)(new_pitch - old_pitch);
    *d_yaw_cdeg = (int32_t)(new_yaw - old_yaw);
}

/* Row r's attitude, between the first row's, the middle pixel's and the last row's (the
 * attitude changes smoothly over a readout; three samples cost the port three reads). */
static int32_t row_between(int64_t k, int64_t k_mid, int64_t k_last, int64_t first, int64_t mid,
                           int64_t last)
{
    if (k <= k_mid) {
        return (int32_t)(first + eyes_round_divide((mid - first) * k, k_mid > 0 ? k_mid : 1));
    }
    return (int32_t)(mid + eyes_round_divide((last - mid) * (k - k_mid),
                                             k_last > k_mid ? k_last - k_mid : 1));
}

static void complete_rows(eyes_core *core, int64_t mid_yaw, int64_t mid_pitch)
{
    eyes_target_rows *rows = &core->target_rows;
    unsigned w = core->config.width, h = core->config.height;
    if (!rows->ok || h < 3 || h > EYES_MAX_HEIGHT) {
        rows->ok = 0;
        return;
    }
    int64_t k_mid = (int64_t)w * h / 2, k_last = (int64_t)(h - 1) * w;
    int64_t yaw_first = rows->yaw_cdeg[0], yaw_last = rows->yaw_cdeg[h - 1];
    int64_t pitch_first = rows->pitch_cdeg[0], pitch_last = rows->pitch_cdeg[h - 1];
    for (unsigned r = 1; r + 1 < h; r++) {
        int64_t k = (int64_t)r * w;
        rows->yaw_cdeg[r] = row_between(k, k_mid, k_last, yaw_first, mid_yaw, yaw_last);
        rows->pitch_cdeg[r] = row_between(k, k_mid, k_last, pitch_first, mid_pitch, pitch_last);
    }
}

static void target_view(eyes_core *core, eyes_target_frame *view)
{
    memset(view, 0, sizeof(*view));
    view->t_us = (int64_t)(core->mid_ns / NS_PER_US);
    view->yaw_cdeg = eyes_round_half_away(core->mid_attitude.yaw_deg * 100);
    view->pitch_cdeg = eyes_round_half_away(core->mid_attitude.pitch_deg * 100);
    complete_rows(core, view->yaw_cdeg, view->pitch_cdeg);
    view->rows = &core->target_rows;
    view->fov_cdeg = PARAM(core, LENS_FOV_CDEG);
    view->width = core->config.width;
    view->height = core->config.height;
}

static void frame_pixels(const eyes_core *core, const uint8_t *pixels[EYES_SENSORS])
{
    for (unsigned side = 0; side < EYES_SENSORS; side++) {
        int lost = core->sensor_dead[side] || core->timed_out[side];
        pixels[side] = lost ? NULL : core->pixels[side];
    }
}

void eyes_track_region(eyes_core *core, const eyes_measurement *frame,
                       const eyes_tracking_gains *gains)
{
    eyes_target_frame view;
    const uint8_t *pixels[EYES_SENSORS];
    eyes_target_fix fix;
    memset(&fix, 0, sizeof(fix));
    if (core->mid_status >= 0 && core->mid_sampled) {
        target_view(core, &view);
        frame_pixels(core, pixels);
        int64_t t_fix = eyes_target_fix_time(&core->target, view.t_us);
        view.gated = (uint8_t)eyes_predictive_expected_yaw(&core->predictive, t_fix,
                                                           &view.gate_yaw_cdeg);
        eyes_target_find(&core->target, pixels, &view, &fix);
    }
    core->target_found = fix.valid;
    eyes_predictive_observe(&core->predictive, &fix, frame, gains);
}

void eyes_target_keep(eyes_core *core)
{
    int found = core->target_found;
    core->target_found = 0;
    if (!(core->mid_status >= 0 && core->mid_sampled)) {
        eyes_target_reset(&core->target); /* no attitude: nothing to derotate with */
        return;
    }
    eyes_target_frame view;
    const uint8_t *pixels[EYES_SENSORS];
    target_view(core, &view);
    frame_pixels(core, pixels);
    eyes_target_remember(&core->target, pixels, (unsigned)core->config.width * core->config.height,
                         &view, found);
}

void eyes_target_sample_row(eyes_core *core, unsigned row, uint64_t t_ns)
{
    eyes_attitude a;
    eyes_target_rows *rows = &core->target_rows;
    if (row == 0) {
        rows->ok = 1;
    } else if (row + 1 != core->config.height) {
        return; /* the rows between are interpolated through the middle pixel's attitude */
    }
    if (row >= EYES_MAX_HEIGHT
        || eyes_port_read_attitude(core->port, t_ns, EYES_ATT_ANGLES, &a) < 0) {
        rows->ok = 0;
        return;
    }
    rows->yaw_cdeg[row] = (int32_t)eyes_round_half_away(a.yaw_deg * 100);
    rows->pitch_cdeg[row] = (int32_t)eyes_round_half_away(a.pitch_deg * 100);
}
