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
            if (current[k] >= EYES_TARGET_FULL_SCALE
                || warped[k] > (EYES_TARGET_FULL_SCALE - 1) * Q) {
                continue; /* saturated: how much brighter it got is not known */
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
    return memory->has_previous ? memory->t_us + eyes_round_divide(t_us - memory->t_us, 2)
                                : t_us;
}

void eyes_target_find(const eyes_target_memory *memory,
                      const uint8_t *const pixels[EYES_SENSORS], const eyes_target_frame *frame,
                      eyes_target_fix *fix)
{
    memset(fix, 0, sizeof(*fix));
    if (!memory->has_previous) {
        return;
    }
    int64_t fov = frame->fov_cdeg, w = frame->width, h = frame->height;
    int32_t shift_x_q[EYES_MAX_HEIGHT], shift_y_q[EYES_MAX_HEIGHT];
    int rows = frame->rows != NULL && frame->rows->ok && memory->rows.ok;
    for (unsigned r = 0; r < frame->height; r++) {
        int64_t d_yaw = rows ? (int64_t)frame->rows->yaw_cdeg[r] - memory->rows.yaw_cdeg[r]
                             : frame->yaw_cdeg - memory->yaw_cdeg;
        int64_t d_pitch = rows ? (int64_t)frame->rows->pitch_cdeg[r] - memory->rows.pitch_cdeg[r]
                               : frame->pitch_cdeg - memory->pitch_cdeg;
        /* turning right moves the background left, turning up moves it down */
        int64_t sx = -eyes_cdeg_to_flow_q(d_yaw, fov, w);
        int64_t sy = eyes_cdeg_to_flow_q(d_pitch, fov, w);
        if (sx >= (w - 3) * Q || -sx >= (w - 3) * Q || sy >= (h - 3) * Q || -sy >= (h - 3) * Q) {
            return; /* the two frames share too little */
        }
        shift_x_q[r] = (int32_t)sx;
        shift_y_q[r] = (int32_t)sy;
    }
    int64_t centre_x_q = (w - 1) * Q / 2, centre_y_q = (h - 1) * Q / 2;
    int64_t total = 0, yaw_sum = 0, pitch_sum = 0;
    for (unsigned side = 0; side < EYES_SENSORS; side++) {
        if (pixels[side] == NULL || !memory->previous_ok[side]) {
            continue;
        }
        int64_t toe = side == 0 ? -EYES_TARGET_TOE_CDEG : EYES_TARGET_TOE_CDEG;
        int64_t gate_col_q = centre_x_q
                             + eyes_cdeg_to_flow_q(frame->gate_yaw_cdeg - frame->yaw_cdeg - toe,
                                                   fov, w);
        region_sums s;
        region_of(memory->previous[side], pixels[side], frame->width, frame->height, shift_x_q,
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
    if (total < EYES_TARGET_MIN_WEIGHT_Q8) {
        return;
    }
    fix->valid = 1;
    fix->t_us = eyes_target_fix_time(memory, frame->t_us);
    fix->yaw_cdeg = frame->yaw_cdeg + eyes_round_divide(yaw_sum, total);
    fix->pitch_cdeg = frame->pitch_cdeg + eyes_round_divide(pitch_sum, total);
    fix->weight_q8 = total;
}

void eyes_target_remember(eyes_target_memory *memory,
                          const uint8_t *const pixels[EYES_SENSORS], unsigned count,
                          const eyes_target_frame *frame)
{
    for (unsigned side = 0; side < EYES_SENSORS; side++) {
        memory->previous_ok[side] = pixels[side] != NULL;
        if (pixels[side] != NULL) {
            memcpy(memory->previous[side], pixels[side], count);
        }
    }
    memory->t_us = frame->t_us;
    memory->yaw_cdeg = frame->yaw_cdeg;
    memory->pitch_cdeg = frame->pitch_cdeg;
    if (frame->rows != NULL) {
        memory->rows = *frame->rows;
    } else {
        memory->rows.ok = 0;
    }
    memory->has_previous = 1;
}
