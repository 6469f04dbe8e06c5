/* Control: the RC line to the STorM32 and the paper's tracking law (TRACK_CONTROL 0).
 *
 * Setpoints reach the STorM32 through its RC inputs on the next 50 Hz PWM frame (the
 * predictive law's, tracking.c, on every frame); the core clamps them to the angle limits
 * (GIMBAL_LIMIT while the last one sent was clamped). The paper's law (TRACKING, fused flow
 * valid; docs/tracking.md): the new pitch/yaw setpoint is the IMU attitude at
 * mid-readout plus TRACK_GAIN_PERMILLE / 1000 times the fused flow at the lens model's pixel
 * angle LENS_FOV_CDEG / width. Content moved right (+dx) turns the platform right (+yaw), content
 * moved down (+dy) tilts it down. Integer arithmetic except for the degrees in doubles of the
 * setpoints handed to the gimbal. */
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
        core->at_limit = clamped != angle;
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
