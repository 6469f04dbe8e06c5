/* The paper's flow in integers, accumulated during the readout; stereo fusion. */
#include "eyes/flow.h"

#define INT32_MAX_ ((int64_t)0x7FFFFFFF)
#define INT64_MAX_ ((uint64_t)0x7FFFFFFFFFFFFFFFull)

int eyes_flow_size_ok(unsigned width, unsigned height, unsigned dref)
{
    return dref >= 1 && width >= 2 * dref + 1 && height >= 2 * dref + 1
           && (unsigned long)width * height <= EYES_MAX_PIXELS;
}

void eyes_flow_set_reference(eyes_flow *f, const uint8_t *reference, unsigned width,
                             unsigned height, unsigned dref)
{
    f->width = (uint16_t)width;
    f->height = (uint16_t)height;
    f->dref = (uint8_t)dref;
    f->has_reference = 1;
    size_t count = (size_t)width * height;
    if (!eyes_flow_size_ok(width, height, dref)) {
        f->has_reference = 0;
        eyes_flow_reset(f);
        return;
    }
    if (reference != f->f0) {
        memcpy(f->f0, reference, count);
    }
    memset(f->gx, 0, count * sizeof(f->gx[0]));
    memset(f->gy, 0, count * sizeof(f->gy[0]));
    uint8_t lo = 255, hi = 0;
    for (size_t i = 0; i < count; i++) {
        lo = reference[i] < lo ? reference[i] : lo;
        hi = reference[i] > hi ? reference[i] : hi;
    }
    f->ref_min = lo;
    f->ref_max = hi;
    for (unsigned r = dref; r + dref < height; r++) {
        for (unsigned c = dref; c + dref < width; c++) {
            size_t k = (size_t)r * width + c;
            f->gx[k] = (int16_t)((int)reference[k - dref] - (int)reference[k + dref]);
            f->gy[k] = (int16_t)((int)reference[k - (size_t)dref * width]
                                 - (int)reference[k + (size_t)dref * width]);
        }
    }
    eyes_flow_reset(f);
}

void eyes_flow_reset(eyes_flow *f)
{
    f->row = 0;
    f->col = 0;
    f->pixels_read = 0;
    f->sums_done = 0;
    f->a = f->b = f->c = f->d = f->e = 0;
    f->cur_min = 255;
    f->cur_max = 0;
}

void eyes_flow_push(eyes_flow *f, uint8_t value)
{
    unsigned width = f->width, dref = f->dref;
    unsigned row = f->row, col = f->col;
    if (!f->has_reference || f->pixels_read >= (uint32_t)width * f->height) {
        return;
    }
    size_t k = f->pixels_read;
    f->current[k] = value;
    int in_columns = col >= dref && col + dref < width;
    if (in_columns && row >= dref && row + dref < f->height) {
        f->cur_min = value < f->cur_min ? value : f->cur_min;
        f->cur_max = value > f->cur_max ? value : f->cur_max;
    }
    /* This pixel is the last of the neighbourhood of the centre dref rows above it. */
    if (in_columns && row >= 2 * dref) {
        size_t centre = k - (size_t)dref * width;
        int32_t gx = f->gx[centre], gy = f->gy[centre];
        int32_t dt = (int32_t)f->current[centre] - (int32_t)f->f0[centre];
        f->a += gx * gx;
        f->b += gx * gy;
        f->c += dt * gx;
        f->d += gy * gy;
        f->e += dt * gy;
        f->sums_done++;
    }
    f->pixels_read++;
    if (++col == width) {
        col = 0;
        row++;
    }
    f->row = (uint16_t)row;
    f->col = (uint16_t)col;
}

int64_t eyes_round_divide(int64_t numerator, int64_t denominator)
{
    int64_t half = denominator / 2;
    if (numerator >= 0) {
        return (numerator + half) / denominator;
    }
    return -((half - numerator) / denominator);
}

/* a * b as a 128-bit number (hi, lo), from 32-bit halves: no compiler extension. */
static void mul_u64(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo)
{
    uint64_t a0 = a & 0xFFFFFFFFu, a1 = a >> 32, b0 = b & 0xFFFFFFFFu, b1 = b >> 32;
    uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    uint64_t mid = (p00 >> 32) + (p01 & 0xFFFFFFFFu) + (p10 & 0xFFFFFFFFu);
    *lo = (mid << 32) | (p00 & 0xFFFFFFFFu);
    *hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
}

/* (k + 1)^2 det < k trace^2, exactly (docs/flow.md), for det > 0. */
static int aperture_wide(uint64_t k, uint64_t det, uint64_t trace)
{
    uint64_t lhs_hi, lhs_lo, rhs_hi, rhs_lo;
    mul_u64((k + 1) * (k + 1), det, &lhs_hi, &lhs_lo);
    mul_u64(k * trace, trace, &rhs_hi, &rhs_lo);
    return lhs_hi < rhs_hi || (lhs_hi == rhs_hi && lhs_lo < rhs_lo);
}

static int32_t saturate32(int64_t v)
{
    if (v > INT32_MAX_) {
        return (int32_t)INT32_MAX_;
    }
    if (v < -INT32_MAX_ - 1) {
        return (int32_t)(-INT32_MAX_ - 1);
    }
    return (int32_t)v;
}

/* eyes_of_gui.flow.fixed.check_fixed_range: n span^2 < 2^31 and 4 dref 256 (n span^2)^2 < 2^63. */
static int range_ok(unsigned span, uint64_t n_window, unsigned dref)
{
    uint64_t term = n_window * span * span;
    if (term > (uint64_t)INT32_MAX_) {
        return 0;
    }
    return term == 0 || term * term <= INT64_MAX_ / (4u * dref * 256u);
}

static void solve(int32_t a, int32_t b, int32_t c, int32_t d, int32_t e, unsigned dref,
                  int current_flat, int32_t aperture_k, eyes_flow_result *out)
{
    int64_t det = (int64_t)a * d - (int64_t)b * b;
    int64_t trace = (int64_t)a + d;
    out->a = a;
    out->b = b;
    out->c = c;
    out->d = d;
    out->e = e;
    out->det = det;
    out->dx_q = out->dy_q = 0;
    if (trace <= 0) {
        out->code = EYES_FLOW_UNIFORM;
        return;
    }
    if (current_flat) {
        out->code = EYES_FLOW_UNIFORM_CURRENT;
        return;
    }
    int aperture = det <= 0;
    if (!aperture && aperture_k > 0) {
        aperture = aperture_wide((uint64_t)aperture_k, (uint64_t)det, (uint64_t)trace);
    }
    if (aperture) {
        out->code = EYES_FLOW_APERTURE;
        return;
    }
    int64_t gain = 2 * (int64_t)dref * 256;
    int64_t num_x = (int64_t)c * d - (int64_t)b * e;
    int64_t num_y = (int64_t)a * e - (int64_t)b * c;
    out->dx_q = saturate32(eyes_round_divide(gain * num_x, det));
    out->dy_q = saturate32(eyes_round_divide(gain * num_y, det));
    out->code = EYES_FLOW_VALID;
}

void eyes_flow_solve(const eyes_flow *f, int32_t aperture_k, eyes_flow_result *out)
{
    memset(out, 0, sizeof(*out));
    if (!f->has_reference) {
        out->code = EYES_FLOW_BAD_SIZE;
        return;
    }
    unsigned dref = f->dref;
    uint64_t n_window = (uint64_t)(f->width - 2 * dref) * (uint64_t)(f->height - 2 * dref);
    unsigned hi = f->ref_max > f->cur_max ? f->ref_max : f->cur_max;
    unsigned lo = f->ref_min < f->cur_min ? f->ref_min : f->cur_min;
    if (!range_ok(hi - lo, n_window, dref)) {
        out->code = EYES_FLOW_RANGE;
        return;
    }
    solve(f->a, f->b, f->c, f->d, f->e, dref, f->cur_min == f->cur_max, aperture_k, out);
}

void eyes_flow_fixed(eyes_flow *work, const uint8_t *reference, const uint8_t *current,
                     unsigned width, unsigned height, unsigned dref, int32_t aperture_k,
                     eyes_flow_result *out)
{
    eyes_flow_set_reference(work, reference, width, height, dref);
    if (work->has_reference) {
        size_t count = (size_t)width * height;
        for (size_t i = 0; i < count; i++) {
            eyes_flow_push(work, current[i]);
        }
    }
    eyes_flow_solve(work, aperture_k, out);
}

void eyes_flow_shifted(const uint8_t *reference, const uint8_t *current, unsigned width,
                       unsigned height, unsigned dref, int kx, int ky, int32_t aperture_k,
                       eyes_flow_result *out)
{
    memset(out, 0, sizeof(*out));
    long d = (long)dref, w = (long)width, h = (long)height;
    long r0 = d + ky > 0 ? d + ky : 0, r1 = h - d + ky < h ? h - d + ky : h;
    long c0 = d + kx > 0 ? d + kx : 0, c1 = w - d + kx < w ? w - d + kx : w;
    if (dref < 1 || r1 <= r0 || c1 <= c0) {
        out->code = EYES_FLOW_BAD_SIZE; /* the shift leaves no window */
        return;
    }
    int64_t a = 0, b = 0, c = 0, dd = 0, e = 0;
    unsigned lo = 255, hi = 0, cur_lo = 255, cur_hi = 0;
    for (size_t i = 0; i < (size_t)(w * h); i++) {
        lo = reference[i] < lo ? reference[i] : lo;
        hi = reference[i] > hi ? reference[i] : hi;
    }
    for (long r = r0; r < r1; r++) {
        for (long col = c0; col < c1; col++) {
            long k = (r - ky) * w + (col - kx); /* the displaced reference pixel */
            int32_t gx = (int32_t)reference[k - d] - (int32_t)reference[k + d];
            int32_t gy = (int32_t)reference[k - d * w] - (int32_t)reference[k + d * w];
            unsigned value = current[r * w + col];
            int32_t dt = (int32_t)value - (int32_t)reference[k];
            cur_lo = value < cur_lo ? value : cur_lo;
            cur_hi = value > cur_hi ? value : cur_hi;
            a += gx * gx;
            b += gx * gy;
            c += dt * gx;
            dd += gy * gy;
            e += dt * gy;
        }
    }
    lo = cur_lo < lo ? cur_lo : lo;
    hi = cur_hi > hi ? cur_hi : hi;
    if (!range_ok(hi - lo, (uint64_t)((r1 - r0) * (c1 - c0)), dref)) {
        out->code = EYES_FLOW_RANGE;
        return;
    }
    solve((int32_t)a, (int32_t)b, (int32_t)c, (int32_t)dd, (int32_t)e, dref, cur_lo == cur_hi,
          aperture_k, out);
    if (out->code == EYES_FLOW_VALID) {
        out->dx_q = saturate32((int64_t)out->dx_q + (int64_t)kx * 256);
        out->dy_q = saturate32((int64_t)out->dy_q + (int64_t)ky * 256);
    }
}

/* ---------------------------------------------------------------- stereo */

static int32_t half_away(int64_t sum)
{
    int64_t q = sum / 2;
    if (sum % 2 != 0) {
        q += sum > 0 ? 1 : -1;
    }
    return saturate32(q);
}

void eyes_fuse_stereo(int32_t left_dx, int32_t left_dy, int left_valid, int32_t right_dx,
                      int32_t right_dy, int right_valid, eyes_stereo_result *out)
{
    memset(out, 0, sizeof(*out));
    if (left_valid && right_valid) {
        out->dx_q = half_away((int64_t)left_dx + right_dx);
        out->dy_q = half_away((int64_t)left_dy + right_dy);
        out->rotation_q = saturate32((int64_t)left_dy - right_dy);
        out->valid = 1;
        out->both = 1;
    } else if (left_valid) {
        out->dx_q = left_dx;
        out->dy_q = left_dy;
        out->valid = 1;
    } else if (right_valid) {
        out->dx_q = right_dx;
        out->dy_q = right_dy;
        out->valid = 1;
    }
}
