/* The paper's optical flow (eqs. 1-14) as the microcontroller runs it: accumulated pixel by
 * pixel during the sensor readout (Fig. 6), solved in integers (1/256 px), and its refined,
 * iterated variant; plus the fusion of the two cameras (section IV-C).
 *
 * The integer arithmetic is that of eyes_of_gui.flow.fixed.estimate_flow_fixed, bit for bit:
 * differences and products in int32, the sums A..E in int32, the determinant and numerators in
 * int64, one division per axis rounded half away from zero, the degeneracy tests in integers
 * (docs/flow.md). The refined method is eyes_of_gui.flow.refined in IEEE double precision,
 * operation for operation (numpy's pairwise summation included), so it too gives its
 * numbers; see docs/firmware.md.
 */
#ifndef EYES_FLOW_H
#define EYES_FLOW_H

#include <stdint.h>
#include <string.h>

#include "eyes/config.h"

/* degeneracy codes (eyes_of_gui.flow.degeneracy) */
#define EYES_FLOW_VALID 0
#define EYES_FLOW_UNIFORM 1         /* no gradient at the reference shift: A + D == 0 */
#define EYES_FLOW_UNIFORM_CURRENT 2 /* the current window is flat */
#define EYES_FLOW_APERTURE 3        /* one-dimensional features */
#define EYES_FLOW_NO_CONVERGENCE 4  /* refined: diverged, left the frame, or 20 iterations */
#define EYES_FLOW_BAD_SIZE 5        /* frame too small for dref (no window) */
#define EYES_FLOW_RANGE 6           /* pixel values that could overflow the int32/int64 registers
                                       (never for 6-bit pixels and EYES_MAX_PIXELS) */

#define EYES_FLOW_SHIFT 8 /* results in 1/256 px */

typedef struct {
    int32_t dx_q, dy_q; /* 1/256 px; 0 when invalid */
    uint8_t code;       /* EYES_FLOW_VALID or why not */
    int32_t a, b, c, d, e;
    int64_t det;
} eyes_flow_result;

/* One sensor's accumulator: the reference's differences, the current frame as it arrives,
 * and the partial sums A..E. */
typedef struct {
    uint16_t width, height;
    uint8_t dref;
    uint8_t has_reference;
    uint16_t row, col;  /* of the next pixel to arrive */
    uint32_t pixels_read;
    uint32_t sums_done;
    int32_t a, b, c, d, e;
    uint8_t cur_min, cur_max; /* over the current frame's window pixels so far */
    uint8_t ref_min, ref_max; /* over the whole reference */
    int16_t gx[EYES_MAX_PIXELS]; /* f_r - f_l = f0(r, c - dref) - f0(r, c + dref), window only */
    int16_t gy[EYES_MAX_PIXELS]; /* f_u - f_d = f0(r - dref, c) - f0(r + dref, c) */
    uint8_t f0[EYES_MAX_PIXELS];
    uint8_t current[EYES_MAX_PIXELS];
} eyes_flow;

/* Whether a width x height frame has a window at dref (2 dref + 1 pixels per side). */
int eyes_flow_size_ok(unsigned width, unsigned height, unsigned dref);
/* Take `reference` (row-major, width x height) and the shift dref; starts a frame. */
void eyes_flow_set_reference(eyes_flow *flow, const uint8_t *reference, unsigned width,
                             unsigned height, unsigned dref);
/* Start a new current frame against the same reference. */
void eyes_flow_reset(eyes_flow *flow);
/* The next pixel of the current frame, in readout order: adds the partial sum of the window
 * pixel whose neighbourhood it completes (the centre dref rows above it). */
void eyes_flow_push(eyes_flow *flow, uint8_t value);
/* The solve of the complete frame (eqs. 8-9) with the aperture threshold k (FLOW_APERTURE_K;
 * 0: only a zero determinant). */
void eyes_flow_solve(const eyes_flow *flow, int32_t aperture_k, eyes_flow_result *out);

/* The whole computation from two frames at once, in `work` (estimate_flow_fixed). */
void eyes_flow_fixed(eyes_flow *work, const uint8_t *reference, const uint8_t *current,
                     unsigned width, unsigned height, unsigned dref, int32_t aperture_k,
                     eyes_flow_result *out);

/* The paper's method with the reference read (kx, ky) whole pixels displaced, from whole
 * frames (eyes_of_gui.flow.fixed.estimate_flow_fixed_shifted): each window centre (r, c) of the
 * current frame is compared with reference pixel (r - ky, c - kx), over the centres whose
 * displaced neighbourhood lies in the frame; the result is the shift plus the remainder
 * measured (1/256 px). (0, 0) gives the unshifted sums. */
void eyes_flow_shifted(const uint8_t *reference, const uint8_t *current, unsigned width,
                       unsigned height, unsigned dref, int kx, int ky, int32_t aperture_k,
                       eyes_flow_result *out);

/* round(numerator / denominator), halves away from zero; denominator > 0. */
int64_t eyes_round_divide(int64_t numerator, int64_t denominator);

/* ---------------------------------------------------------------- refined (FLOW_METHOD 1) */

typedef struct {
    double dx, dy; /* pixels; 0 when invalid */
    uint8_t code;
    uint8_t iterations;
    double a, b, c, d, e;
} eyes_refined_result;

/* Work space of the refined method (static in the core: no stack arrays). */
typedef struct {
    double ref[EYES_MAX_PIXELS];  /* smoothed reference */
    double rows[EYES_MAX_HEIGHT * (EYES_MAX_WIDTH + 2)]; /* smoothing's first pass */
    double gx[EYES_MAX_PIXELS], gy[EYES_MAX_PIXELS], ref_window[EYES_MAX_PIXELS];
    double terms[5][EYES_MAX_PIXELS]; /* the five products per window pixel, summed pairwise
                                         (the first also holds the smoothed current) */
    double column_weight[EYES_MAX_WIDTH];
    double padded[(EYES_MAX_WIDTH + 2 * (EYES_MAX_WIDTH / 4 + 3))
                  * (EYES_MAX_HEIGHT + 2 * (EYES_MAX_HEIGHT / 4 + 3))];
} eyes_refined_work;

void eyes_flow_refined(eyes_refined_work *work, const uint8_t *reference,
                       const uint8_t *current, unsigned width, unsigned height, unsigned dref,
                       int32_t aperture_k, eyes_refined_result *out);

/* numpy's pairwise summation of n doubles (what ndarray.sum does along a contiguous axis). */
double eyes_pairwise_sum(const double *values, size_t n);

/* ---------------------------------------------------------------- stereo fusion */

typedef struct {
    int32_t dx_q, dy_q; /* fused: the mean of both valid sides (halves away from zero), or the
                           valid side's vector */
    int32_t rotation_q; /* left dy - right dy when both are valid, else 0 */
    uint8_t valid;      /* at least one side valid */
    uint8_t both;       /* both sides valid (FUSED_VALID and the rotation) */
} eyes_stereo_result;

void eyes_fuse_stereo(int32_t left_dx, int32_t left_dy, int left_valid, int32_t right_dx,
                      int32_t right_dy, int right_valid, eyes_stereo_result *out);

#endif
