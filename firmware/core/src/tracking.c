/* The predictive tracking law (docs/tracking.md): the alpha-beta filters, fed by the flow or by
 * the moving region (target.c), bounded by the gimbal's stops. */
#include "eyes/tracking.h"

#include <string.h>

#include "eyes/flow.h"
#include "eyes/protocol.h"

#define PERMILLE 1000
#define US_PER_S 1000000

static int64_t abs64(int64_t v)
{
    return v < 0 ? -v : v;
}

int64_t eyes_flow_q_to_cdeg(int64_t flow_q, int64_t fov_cdeg, int64_t width)
{
    return eyes_round_divide(flow_q * fov_cdeg, width * EYES_FLOW_SCALE);
}

int64_t eyes_cdeg_to_flow_q(int64_t angle_cdeg, int64_t fov_cdeg, int64_t width)
{
    return eyes_round_divide(angle_cdeg * width * EYES_FLOW_SCALE, fov_cdeg);
}

static int64_t clamp64(int64_t v, int64_t limit)
{
    return v > limit ? limit : (v < -limit ? -limit : v);
}

static int64_t filter_at(const eyes_axis_filter *f, int64_t t_us)
{
    int64_t dt = t_us - f->t_us;
    int64_t at = f->bearing_cdeg + eyes_round_divide(f->rate_cdeg_s * dt, US_PER_S);
    if (f->accel_cdeg_s2 != 0) {
        int64_t reach = dt > EYES_TRACK_ACCEL_HORIZON_US ? EYES_TRACK_ACCEL_HORIZON_US : dt;
        /* a dt^2 / 2, in two steps so that the products stay within int64 */
        at += eyes_round_divide(eyes_round_divide(f->accel_cdeg_s2 * reach, US_PER_S) * reach,
                                2 * US_PER_S);
    }
    return at;
}

/* One measurement; rate increments wait one frame for a residual of the same sign and at
 * least half the size to confirm them (so a step is not taken for motion). */
static void filter_update(eyes_axis_filter *f, int64_t measured_cdeg, int64_t t_us,
                          int64_t alpha_permille, int64_t beta_permille)
{
    if (!f->ready) {
        f->bearing_cdeg = measured_cdeg;
        f->rate_cdeg_s = 0;
        f->t_us = t_us;
        f->ready = 1;
        f->pending_cdeg_s = f->residual_cdeg = 0;
        return;
    }
    int64_t dt_us = t_us - f->t_us;
    int64_t predicted = filter_at(f, t_us);
    int64_t residual = measured_cdeg - predicted;
    f->bearing_cdeg = predicted + eyes_round_divide(alpha_permille * residual, PERMILLE);
    int64_t previous = f->residual_cdeg;
    int same_sign = (residual > 0 && previous > 0) || (residual < 0 && previous < 0);
    if (same_sign && 2 * abs64(residual) >= abs64(previous)) {
        int64_t rate = f->rate_cdeg_s + f->pending_cdeg_s;
        rate = rate > EYES_TRACK_MAX_RATE_CDEG_S ? EYES_TRACK_MAX_RATE_CDEG_S : rate;
        rate = rate < -EYES_TRACK_MAX_RATE_CDEG_S ? -EYES_TRACK_MAX_RATE_CDEG_S : rate;
        f->rate_cdeg_s = rate;
    }
    f->pending_cdeg_s = dt_us > 0 ? eyes_round_divide(beta_permille * residual * US_PER_S,
                                                      PERMILLE * dt_us)
                                  : 0;
    f->residual_cdeg = residual;
    f->t_us = t_us;
}

static void filter_hold(eyes_axis_filter *f, int64_t t_us)
{
    if (f->ready) {
        f->bearing_cdeg = filter_at(f, t_us);
        f->rate_cdeg_s = f->pending_cdeg_s = f->residual_cdeg = f->accel_cdeg_s2 = 0;
        f->t_us = t_us;
    }
}

/* A bearing past the gimbal's stop is held at the stop, with no rate further out: the filter
 * does not wind up against a limit, and follows at once when the target comes back. */
static void filter_bound(eyes_axis_filter *f, int64_t limit_cdeg)
{
    if (!f->ready || limit_cdeg <= 0) {
        return;
    }
    if (f->bearing_cdeg > limit_cdeg || f->bearing_cdeg < -limit_cdeg) {
        int outward = f->bearing_cdeg > 0 ? 1 : -1;
        f->bearing_cdeg = outward * limit_cdeg;
        if (f->rate_cdeg_s * outward > 0) {
            f->rate_cdeg_s = 0;
        }
        if (f->pending_cdeg_s * outward > 0) {
            f->pending_cdeg_s = 0;
        }
        if (f->accel_cdeg_s2 * outward > 0) {
            f->accel_cdeg_s2 = 0;
        }
        f->residual_cdeg = 0;
    }
}

static void bound_axes(eyes_predictive *law, const eyes_tracking_gains *gains)
{
    filter_bound(&law->pitch, gains->pitch_limit_cdeg);
    filter_bound(&law->yaw, gains->yaw_limit_cdeg);
}

/* Roll from the two sensors' rotation, whichever way the target is found. */
static void measure_roll(eyes_predictive *law, const eyes_measurement *frame,
                         const eyes_tracking_gains *gains)
{
    if (frame->rotation_valid) {
        int64_t rotation_cdeg = eyes_flow_q_to_cdeg(law->offset_rotation_q + frame->rotation_q,
                                                    gains->fov_cdeg, gains->width);
        /* a plate rolled clockwise (+roll) moves the left image down and the right one up */
        int64_t roll = frame->roll_cdeg
                       - eyes_round_divide(rotation_cdeg * PERMILLE,
                                           EYES_TRACK_ROLL_LEVER_PERMILLE);
        filter_update(&law->roll, roll, frame->t_exposure_us, gains->roll_permille, 0);
    }
}

static void coast(eyes_predictive *law, int64_t t_us)
{
    law->invalid_frames++;
    if (law->invalid_frames >= EYES_TRACK_COAST_FRAMES) {
        filter_hold(&law->pitch, t_us);
        filter_hold(&law->yaw, t_us);
        filter_hold(&law->roll, t_us);
    }
}

void eyes_predictive_reset(eyes_predictive *law)
{
    memset(law, 0, sizeof(*law));
}

int eyes_predictive_measure(eyes_predictive *law, const eyes_measurement *frame,
                            const eyes_tracking_gains *gains)
{
    int64_t fov = gains->fov_cdeg, width = gains->width;
    if (!frame->fused_valid) {
        coast(law, frame->t_exposure_us);
        law->has_position = 0;
        law->motion_dx_q = law->motion_dy_q = 0;
        /* start again from this frame, with the target where the filter expects it */
        law->has_next_offsets = 0;
        if (law->yaw.ready && law->pitch.ready) {
            int64_t t = frame->t_exposure_us;
            law->next_dx_q = eyes_cdeg_to_flow_q(filter_at(&law->yaw, t) - frame->yaw_cdeg, fov,
                                                 width);
            law->next_dy_q = -eyes_cdeg_to_flow_q(filter_at(&law->pitch, t) - frame->pitch_cdeg,
                                                  fov, width);
            law->has_next_offsets = 1;
        }
        return law->has_next_offsets;
    }
    law->invalid_frames = 0;
    int64_t position_dx = law->offset_dx_q + frame->fused_dx_q;
    int64_t position_dy = law->offset_dy_q + frame->fused_dy_q;
    if (law->has_position) {
        law->motion_dx_q = position_dx - law->position_dx_q;
        law->motion_dy_q = position_dy - law->position_dy_q;
    }
    law->has_position = 1;
    law->position_dx_q = position_dx;
    law->position_dy_q = position_dy;
    law->has_next_offsets = 1;
    law->next_dx_q = position_dx;
    law->next_dy_q = position_dy;
    /* content moved right (+dx): the target is to the right (+yaw); down (+dy): below */
    int64_t yaw = frame->yaw_cdeg
                  + eyes_flow_q_to_cdeg(law->offset_dx_q + frame->fused_dx_q, fov, width);
    int64_t pitch = frame->pitch_cdeg
                    - eyes_flow_q_to_cdeg(law->offset_dy_q + frame->fused_dy_q, fov, width);
    filter_update(&law->yaw, yaw, frame->t_exposure_us, gains->alpha_permille,
                  gains->beta_permille);
    filter_update(&law->pitch, pitch, frame->t_exposure_us, gains->alpha_permille,
                  gains->beta_permille);
    measure_roll(law, frame, gains);
    bound_axes(law, gains);
    int64_t limit = eyes_round_divide(frame->range_q * gains->renew_permille, PERMILLE);
    int64_t reach = abs64(frame->fused_dx_q) > abs64(frame->fused_dy_q) ? abs64(frame->fused_dx_q)
                                                                        : abs64(frame->fused_dy_q);
    return gains->renew_permille > 0 && reach > limit;
}

/* The moving region's bearing: an alpha-beta-gamma filter (bearing, rate, acceleration). A
 * walker's bearing accelerates as they come closest; a constant-rate filter lags there and
 * overshoots where they slow down. */
static void filter_track(eyes_axis_filter *f, int64_t measured_cdeg, int64_t t_us)
{
    int64_t dt = t_us - f->t_us;
    if (!f->ready || dt <= 0) {
        f->bearing_cdeg = measured_cdeg;
        f->rate_cdeg_s = f->accel_cdeg_s2 = f->pending_cdeg_s = f->residual_cdeg = 0;
        f->t_us = t_us;
        f->ready = 1;
        return;
    }
    int64_t predicted = filter_at(f, t_us);
    int64_t rate = f->rate_cdeg_s + eyes_round_divide(f->accel_cdeg_s2 * dt, US_PER_S);
    int64_t residual = measured_cdeg - predicted;
    f->bearing_cdeg = predicted + eyes_round_divide(EYES_TRACK_REGION_ALPHA * residual, PERMILLE);
    rate += eyes_round_divide(EYES_TRACK_REGION_BETA * residual * US_PER_S, PERMILLE * dt);
    f->rate_cdeg_s = clamp64(rate, EYES_TRACK_MAX_RATE_CDEG_S);
    /* 2 gamma r / dt^2, in two steps */
    int64_t accel = eyes_round_divide(2 * EYES_TRACK_REGION_GAMMA * residual * US_PER_S,
                                      PERMILLE * dt);
    accel = f->accel_cdeg_s2 + eyes_round_divide(accel * US_PER_S, dt);
    f->accel_cdeg_s2 = clamp64(accel, EYES_TRACK_MAX_ACCEL_CDEG_S2);
    f->t_us = t_us;
}

void eyes_predictive_observe(eyes_predictive *law, const eyes_target_fix *fix,
                             const eyes_measurement *frame, const eyes_tracking_gains *gains)
{
    /* roll holds: the sensors' rotation is measured against the flow's reference, which the
     * region never renews, and a roll between two frames would turn the one it is found against */
    if (!law->yaw.ready || !law->pitch.ready) {
        /* before anything moved: aim where the platform looks (so roll goes out too) */
        filter_update(&law->yaw, frame->yaw_cdeg, frame->t_exposure_us, 0, 0);
        filter_update(&law->pitch, frame->pitch_cdeg, frame->t_exposure_us, 0, 0);
        law->restart = 1;
    }
    if (!fix->valid) {
        /* nothing moved: the target stopped (or left); hold where it was last seen, and start
         * afresh from the next fix */
        law->invalid_frames++;
        filter_hold(&law->yaw, frame->t_exposure_us);
        filter_hold(&law->pitch, frame->t_exposure_us);
        law->restart = 1;
        return;
    }
    if (law->restart) {
        law->yaw.ready = 0;
        law->restart = 0;
    }
    law->invalid_frames = 0;
    filter_track(&law->yaw, fix->yaw_cdeg, fix->t_us);
    /* pitch stays where the platform looked when the target was found: a person's moving
     * parts (legs, arms) are not where their face is, and at 1 m they fill the view's height */
    filter_update(&law->pitch, frame->pitch_cdeg, fix->t_us, 0, 0);
    bound_axes(law, gains);
}

int eyes_predictive_expected_yaw(const eyes_predictive *law, int64_t t_us, int64_t *yaw_cdeg)
{
    *yaw_cdeg = law->yaw.ready ? filter_at(&law->yaw, t_us) : 0;
    return law->yaw.ready;
}

void eyes_predictive_rebase(eyes_predictive *law, const eyes_measurement *frame)
{
    if (law->has_next_offsets) {
        law->offset_dx_q = law->next_dx_q;
        law->offset_dy_q = law->next_dy_q;
    }
    if (frame->rotation_valid) {
        law->offset_rotation_q += frame->rotation_q;
    }
}

static int shift_of(int64_t expected_q)
{
    int64_t px = eyes_round_divide(expected_q, EYES_FLOW_SCALE);
    px = px > EYES_TRACK_MAX_SHIFT_PX ? EYES_TRACK_MAX_SHIFT_PX : px;
    px = px < -EYES_TRACK_MAX_SHIFT_PX ? -EYES_TRACK_MAX_SHIFT_PX : px;
    return (int)px;
}

void eyes_predictive_shift(const eyes_predictive *law, int *kx, int *ky)
{
    *kx = *ky = 0;
    if (!law->has_position) {
        return;
    }
    *kx = shift_of(law->position_dx_q + law->motion_dx_q - law->offset_dx_q);
    *ky = shift_of(law->position_dy_q + law->motion_dy_q - law->offset_dy_q);
}

int eyes_predictive_setpoints(const eyes_predictive *law, int64_t t_us,
                              const eyes_tracking_gains *gains, int64_t *pitch, int64_t *roll,
                              int *has_roll, int64_t *yaw)
{
    if (!(law->yaw.ready && law->pitch.ready)) {
        return 0;
    }
    int64_t lead = t_us + gains->lead_us;
    *has_roll = law->roll.ready;
    *roll = law->roll.ready ? law->roll.bearing_cdeg : 0;
    *pitch = filter_at(&law->pitch, lead);
    *yaw = filter_at(&law->yaw, lead);
    return 1;
}

void eyes_predictive_image_correction(const eyes_predictive *law,
                                      const eyes_measurement *frame, int64_t t_us,
                                      const eyes_tracking_gains *gains, int64_t *dx_q,
                                      int64_t *dy_q)
{
    int64_t pitch, roll, yaw;
    int has_roll;
    *dx_q = *dy_q = 0;
    if (!eyes_predictive_setpoints(law, t_us, gains, &pitch, &roll, &has_roll, &yaw)) {
        return;
    }
    /* turning right moves the content left, turning up moves it down */
    *dx_q = -eyes_cdeg_to_flow_q(yaw - frame->yaw_cdeg, gains->fov_cdeg, gains->width);
    *dy_q = eyes_cdeg_to_flow_q(pitch - frame->pitch_cdeg, gains->fov_cdeg, gains->width);
}
