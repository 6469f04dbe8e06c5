/* The moving target told from the background: derotated frame differencing and the moving
 * region's centroid (eyes/target.h, docs/tracking.md "Telling the target from the
 * background"). Integers only; every division rounds half away from zero. */
#include "eyes/target.h"

#include <string.h>

#include "eyes/flow.h"
#include "eyes/tracking.h"

#define Q 256          /* 1/256 px, 1/256 level */
#define GAIN_ONE 4096  /* the brightness ratio's unit */

typedef struct {
    int64_t weight, sum_col, sum_row; /* summed excess difference, and times column and row */
} region_sums;

static int64_t floor_q(int64_t v)
{
    return v >= 0 ? v / Q : -((Q - 1 - v) / Q);
}

static int32_t abs32(int32_t v)
{
    return v < 0 ? -v : v;
}

/* Where the previous frame's pixels land in this one: the source of pixel `i` (row or column)
 * for a shift of `shift_q`, its two neighbours and the second one's weight (1/256). */
static int source_of(unsigned i, int64_t shift_q, unsigned size, unsigned *i0, unsigned *i1,
                     int32_t *weight)
{
    int64_t position = (int64_t)i * Q - shift_q;
    int64_t first = floor_q(position);
    int64_t fraction = position - first * Q;
    if (first < 0 || first > (int64_t)size - 1 || (first == (int64_t)size - 1 && fraction)) {
        return 0;
    }
    *i0 = (unsigned)first;
    *i1 = fraction ? (unsigned)first + 1u : (unsigned)first;
    *weight = (int32_t)fraction;
    return 1;
}

/* One sensor: the previous frame derotated (bilinear, each row by its own shift), its
 * brightness matched to this frame's, and the excess of each pixel's difference over its
 * allowance summed into `out`. */
static void region_of(const uint8_t *previous, const uint8_t *current, unsigned width,
                      unsigned height, const int32_t *shift_x_q, const int32_t *shift_y_q,
                      int gated, int64_t gate_col_q, region_sums *out)
{
    int16_t warped[EYES_MAX_PIXELS]; /* 1/256 level; -1 where the previous frame has nothing */
    int64_t sum_current = 0, sum_warped = 0;
    memset(out, 0, sizeof(*out));
    for (unsigned r = 0; r < height; r++) {
        unsigned r0 = 0, r1 = 0, c0 = 0, c1 = 0;
        int32_t b = 0, a = 0;
        int row_ok = source_of(r, shift_y_q[r], height, &r0, &r1, &b);
        for (unsigned c = 0; c < width; c++) {
            unsigned k = r * width + c;
            if (!row_ok || !source_of(c, shift_x_q[r], width, &c0, &c1, &a)) {
                warped[k] = -1;
                continue;
            }
            int32_t top = previous[r0 * width + c0] * (Q - a) + previous[r0 * width + c1] * a;
            int32_t bottom = previous[r1 * width + c0] * (Q - a) + previous[r1 * width + c1] * a;
            int32_t value = (top * (Q - b) + bottom * b + Q / 2) / Q;
            warped[k] = (int16_t)value;
            sum_warped += value;
            sum_current += (int64_t)current[k] * Q;
        }
    }
    if (sum_warped <= 0) {
        return;
    }
    /* the sensors' auto-exposure changes the shutter by up to 8 % a frame */
    int32_t gain = (int32_t)eyes_round_divide(sum_current * GAIN_ONE, sum_warped);
    gain = gain < GAIN_ONE / 2 ? GAIN_ONE / 2 : (gain > 2 * GAIN_ONE ? 2 * GAIN_ONE : gain);
    for (unsigned r = 1; r + 1 < height; r++) {
        for (unsigned c = 1; c + 1 < width; c++) {
            unsigned k = r * width + c;
            if (warped[k] < 0 || warped[k - 1] < 0 || warped[k + 1] < 0 || warped[k - width] < 0
                || warped[k + width] < 0) {
                continue;
            }
            if (gated && abs32((int32_t)((int64_t)c * Q - gate_col_q)) > EYES_TARGET_GATE_PX * Q) {
                continue;
            }
            if (current[k] >= EYES_TARGET_FULL_SCALE || current[k] == 0
                || warped[k] > (EYES_TARGET_FULL_SCALE - 1) * Q || warped[k] < Q) {
                continue; /* clipped (saturated or black): how much it changed is not known */
            }
            int32_t predicted = (warped[k] * gain + GAIN_ONE / 2) / GAIN_ONE;
            int32_t difference = abs32((int32_t)current[k] * Q - predicted);
            int32_t grad_current = (abs32((int32_t)current[k + 1] - current[k - 1])
                                    + abs32((int32_t)current[k + width] - current[k - width]))
                                   * Q;
            int32_t grad_warped = abs32(warped[k + 1] - warped[k - 1])
                                  + abs32(warped[k + width] - warped[k - width]);
            int32_t gradient = grad_current > grad_warped ? grad_current : grad_warped;
            int32_t allowance = EYES_TARGET_NOISE_Q8 + gradient * EYES_TARGET_SLOPE_Q8 / Q;
            int32_t excess = difference - allowance;
            if (excess > 0) {
                out->weight += excess;
                out->sum_col += (int64_t)excess * c;
                out->sum_row += (int64_t)excess * r;
            }
        }
    }
}

void eyes_target_reset(eyes_target_memory *memory)
{
    memset(memory, 0, sizeof(*memory));
}

int64_t eyes_target_fix_time(const eyes_target_memory *memory, int64_t t_us)
{
    const eyes_target_shot *previous = &memory->previous;
    return previous->valid ? previous->t_us + eyes_round_divide(t_us - previous->t_us, 2) : t_us;
}

/* Each row's ego-motion from `shot` to `frame` (1/256 px); 0 when they share too little, or
 * when any row moved more than `most_q`. */
static int ego_shifts(const eyes_target_shot *shot, const eyes_target_frame *frame,
                      int64_t most_q, int32_t *shift_x_q, int32_t *shift_y_q)
{
    int64_t fov = frame->fov_cdeg, w = frame->width, h = frame->height;
    int rows = frame->rows != NULL && frame->rows->ok && shot->rows.ok;
    for (unsigned r = 0; r < frame->height; r++) {
        int64_t d_yaw = rows ? (int64_t)frame->rows->yaw_cdeg[r] - shot->rows.yaw_cdeg[r]
                             : frame->yaw_cdeg - shot->yaw_cdeg;
        int64_t d_pitch = rows ? (int64_t)frame->rows->pitch_cdeg[r] - shot->rows.pitch_cdeg[r]
                               : frame->pitch_cdeg - shot->pitch_cdeg;
        /* turning right moves the background left, turning up moves it down */
        int64_t sx = -eyes_cdeg_to_flow_q(d_yaw, fov, w);
        int64_t sy = eyes_cdeg_to_flow_q(d_pitch, fov, w);
        if (sx >= (w - 3) * Q || -sx >= (w - 3) * Q || sy >= (h - 3) * Q || -sy >= (h - 3) * Q
            || sx > most_q || -sx > most_q || sy > most_q || -sy > most_q) {
            return 0;
        }
        shift_x_q[r] = (int32_t)sx;
        shift_y_q[r] = (int32_t)sy;
    }
    return 1;
}

/* The moving region between `shot` and this frame. */
static void find_against(const eyes_target_shot *shot, const uint8_t *const pixels[EYES_SENSORS],
                         const eyes_target_frame *frame, int64_t most_q, int64_t least_q8,
                         eyes_target_fix *fix)
{
    int64_t fov = frame->fov_cdeg, w = frame->width, h = frame->height;
    int32_t shift_x_q[EYES_MAX_HEIGHT], shift_y_q[EYES_MAX_HEIGHT];
    memset(fix, 0, sizeof(*fix));
    if (!shot->valid || !ego_shifts(shot, frame, most_q, shift_x_q, shift_y_q)) {
        return;
    }
    int64_t centre_x_q = (w - 1) * Q / 2, centre_y_q = (h - 1) * Q / 2;
    int64_t total = 0, yaw_sum = 0, pitch_sum = 0;
    for (unsigned side = 0; side < EYES_SENSORS; side++) {
        if (pixels[side] == NULL || !shot->pixels_ok[side]) {
            continue;
        }
        int64_t toe = side == 0 ? -EYES_TARGET_TOE_CDEG : EYES_TARGET_TOE_CDEG;
        int64_t gate_col_q = centre_x_q
                             + eyes_cdeg_to_flow_q(frame->gate_yaw_cdeg - frame->yaw_cdeg - toe,
                                                   fov, w);
        region_sums s;
        region_of(shot->pixels[side], pixels[side], frame->width, frame->height, shift_x_q,
                  shift_y_q, frame->gated, gate_col_q, &s);
        if (s.weight <= 0) {
            continue;
        }
        int64_t col_q = eyes_round_divide(s.sum_col * Q, s.weight) - centre_x_q;
        int64_t row_q = eyes_round_divide(s.sum_row * Q, s.weight) - centre_y_q;
        /* content right of the middle is to the right (+yaw), below it is lower (-pitch) */
        yaw_sum += s.weight * (eyes_flow_q_to_cdeg(col_q, fov, w) + toe);
        pitch_sum -= s.weight * eyes_flow_q_to_cdeg(row_q, fov, w);
        total += s.weight;
    }
    if (total < least_q8) {
        return;
    }
    fix->valid = 1;
    fix->t_us = shot->t_us + eyes_round_divide(frame->t_us - shot->t_us, 2);
    fix->yaw_cdeg = frame->yaw_cdeg + eyes_round_divide(yaw_sum, total);
    fix->pitch_cdeg = frame->pitch_cdeg + eyes_round_divide(pitch_sum, total);
    fix->weight_q8 = total;
}

void eyes_target_find(const eyes_target_memory *memory,
                      const uint8_t *const pixels[EYES_SENSORS], const eyes_target_frame *frame,
                      eyes_target_fix *fix)
{
    find_against(&memory->previous, pixels, frame, INT64_MAX, EYES_TARGET_MIN_WEIGHT_Q8, fix);
    if (!fix->valid && memory->anchor.valid && memory->anchor.t_us != memory->previous.t_us) {
        find_against(&memory->anchor, pixels, frame, EYES_TARGET_ANCHOR_SHIFT_Q,
                     EYES_TARGET_ANCHOR_WEIGHT_Q8, fix);
    }
}

static void keep(eyes_target_shot *shot, const uint8_t *const pixels[EYES_SENSORS],
                 unsigned count, const eyes_target_frame *frame)
{
    for (unsigned side = 0; side < EYES_SENSORS; side++) {
        shot->pixels_ok[side] = pixels[side] != NULL;
        if (pixels[side] != NULL) {
            memcpy(shot->pixels[side], pixels[side], count);
        }
    }
    shot->t_us = frame->t_us;
    shot->yaw_cdeg = frame->yaw_cdeg;
    shot->pitch_cdeg = frame->pitch_cdeg;
    if (frame->rows != NULL) {
        shot->rows = *frame->rows;
    } else {
        shot->rows.ok = 0;
    }
    shot->valid = 1;
}

void eyes_target_remember(eyes_target_memory *memory,
                          const uint8_t *const pixels[EYES_SENSORS], unsigned count,
                          const eyes_target_frame *frame, int found)
{
    int32_t shift_x_q[EYES_MAX_HEIGHT], shift_y_q[EYES_MAX_HEIGHT];
    keep(&memory->previous, pixels, count, frame);
    eyes_target_shot *anchor = &memory->anchor;
    if (found || !anchor->valid || frame->t_us - anchor->t_us > EYES_TARGET_ANCHOR_US
        || !ego_shifts(anchor, frame, EYES_TARGET_ANCHOR_SHIFT_Q, shift_x_q, shift_y_q)) {
        keep(anchor, pixels, count, frame);
    }
}
