/* The refined flow method (eyes_of_gui.flow.refined), in IEEE double precision, with the same
 * operations in the same order as numpy's, so that the results are eyes_of_gui.flow's.
 *
 * Build with -ffp-contract=off: a fused multiply-add would round once where numpy rounds twice.
 */
#include "eyes/flow.h"

#define MAX_ITERATIONS 20
#define TOLERANCE_PX 1e-3
#define PW_BLOCKSIZE 128

double eyes_pairwise_sum(const double *a, size_t n)
{
    /* numpy's DOUBLE_pairwise_sum: 8 running sums per block of up to 128, halves above. */
    if (n < 8) {
        double res = 0.0;
        for (size_t i = 0; i < n; i++) {
            res += a[i];
        }
        return res;
    }
    if (n <= PW_BLOCKSIZE) {
        double r[8];
        size_t i;
        for (int j = 0; j < 8; j++) {
            r[j] = a[j];
        }
        for (i = 8; i < n - (n % 8); i += 8) {
            for (int j = 0; j < 8; j++) {
                r[j] += a[i + (size_t)j];
            }
        }
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++) {
            res += a[i];
        }
        return res;
    }
    size_t n2 = n / 2;
    n2 -= n2 % 8;
    return eyes_pairwise_sum(a, n2) + eyes_pairwise_sum(a + n2, n - n2);
}

static unsigned clamp_index(long i, unsigned size)
{
    if (i < 0) {
        return 0;
    }
    if (i >= (long)size) {
        return size - 1;
    }
    return (unsigned)i;
}

/* Binomial [1 2 1]/4 x [1 2 1]/4 with edges replicated, as _smooth: rows first, then columns. */
static void smooth(const uint8_t *frame, unsigned width, unsigned height, double *rows,
                   double *out)
{
    unsigned wide = width + 2;
    for (unsigned r = 0; r < height; r++) {
        for (unsigned c = 0; c < wide; c++) {
            unsigned col = clamp_index((long)c - 1, width);
            double top = frame[(size_t)clamp_index((long)r - 1, height) * width + col];
            double mid = frame[(size_t)r * width + col];
            double bottom = frame[(size_t)clamp_index((long)r + 1, height) * width + col];
            rows[(size_t)r * wide + c] = top + 2.0 * mid + bottom;
        }
    }
    for (unsigned r = 0; r < height; r++) {
        const double *row = rows + (size_t)r * wide;
        for (unsigned c = 0; c < width; c++) {
            out[(size_t)r * width + c] = (row[c] + 2.0 * row[c + 1] + row[c + 2]) * (1.0 / 16.0);
        }
    }
}

/* _axis_weight for one position: 1 inside, fading to 0 over the last pixel, 0 beyond. */
static double axis_weight(unsigned p, unsigned size, double shift)
{
    double position = (double)p + shift;
    double other = (double)(size - 1) - position;
    double m = position < other ? position : other;
    if (m < 0.0) {
        return 0.0;
    }
    return m > 1.0 ? 1.0 : m;
}

static double floor_double(double x)
{
    /* |x| stays within a quarter of the frame here, far inside the int64 range. */
    double t = (double)(int64_t)x;
    return t > x ? t - 1.0 : t;
}

static double abs_double(double x)
{
    return x < 0.0 ? -x : x;
}

static int classify(double a, double d, double det, int current_flat, int32_t k)
{
    double trace = a + d;
    if (trace <= 0.0) {
        return EYES_FLOW_UNIFORM;
    }
    if (current_flat) {
        return EYES_FLOW_UNIFORM_CURRENT;
    }
    int aperture = k == 0 ? det <= 0.0
                          : (double)((int64_t)(k + 1) * (k + 1)) * det < (double)k * trace * trace;
    return aperture ? EYES_FLOW_APERTURE : EYES_FLOW_VALID;
}

void eyes_flow_refined(eyes_refined_work *wk, const uint8_t *reference, const uint8_t *current,
                       unsigned width, unsigned height, unsigned dref, int32_t aperture_k,
                       eyes_refined_result *out)
{
    memset(out, 0, sizeof(*out));
    if (!eyes_flow_size_ok(width, height, dref)) {
        out->code = EYES_FLOW_BAD_SIZE;
        return;
    }
    unsigned h = height - 2 * dref, w = width - 2 * dref, step = 2 * dref;
    size_t n = (size_t)h * w;
    smooth(reference, width, height, wk->rows, wk->ref);
    uint8_t lo = 255, hi = 0;
    for (unsigned i = 0; i < h; i++) {
        for (unsigned j = 0; j < w; j++) {
            size_t k = (size_t)i * w + j;
            const double *ref = wk->ref;
            wk->gx[k] = ref[(size_t)(dref + i) * width + j] - ref[(size_t)(dref + i) * width + j + step];
            wk->gy[k] = ref[(size_t)i * width + dref + j] - ref[(size_t)(i + step) * width + dref + j];
            wk->ref_window[k] = ref[(size_t)(dref + i) * width + dref + j];
            uint8_t v = current[(size_t)(dref + i) * width + dref + j];
            lo = v < lo ? v : lo;
            hi = v > hi ? v : hi;
        }
    }
    int current_flat = lo == hi;
    unsigned smaller = width < height ? width : height;
    double limit_px = (double)smaller / 4.0;
    unsigned pad = (smaller + 3) / 4 + 2; /* ceil(limit) + 2 */
    unsigned stride = width + 2 * pad;
    size_t padded_count = (size_t)stride * (height + 2 * pad);
    double *smoothed = wk->terms[0]; /* the smoothed current, before the terms need it */
    smooth(current, width, height, wk->rows, smoothed);
    memset(wk->padded, 0, padded_count * sizeof(double));
    for (unsigned r = 0; r < height; r++) {
        memcpy(wk->padded + (size_t)(r + pad) * stride + pad, smoothed + (size_t)r * width,
               width * sizeof(double));
    }
    double u[2] = {0.0, 0.0};
    double scale = 2.0 * (double)dref;
    int code = EYES_FLOW_VALID;
    int live = 1;
    for (int iteration = 0; iteration < MAX_ITERATIONS && live; iteration++) {
        double whole_x = floor_double(u[0]), whole_y = floor_double(u[1]);
        double fx = u[0] - whole_x, fy = u[1] - whole_y;
        long offset = (long)whole_y * (long)stride + (long)whole_x;
        /* each window pixel's weight, warped sample and five products, in numpy's order of
         * operations; then the five sums, pairwise as ndarray.sum adds */
        for (unsigned j = 0; j < w; j++) {
            wk->column_weight[j] = axis_weight(dref + j, width, u[0]);
        }
        for (unsigned i = 0; i < h; i++) {
            double rows_in = axis_weight(dref + i, height, u[1]);
            long base = (long)(i + dref + pad) * (long)stride + (long)(dref + pad) + offset;
            for (unsigned j = 0; j < w; j++) {
                size_t k = (size_t)i * w + j;
                double weight = rows_in * wk->column_weight[j];
                double gx = wk->gx[k], gy = wk->gy[k];
                const double *s = wk->padded + base + (long)j;
                double top = (1.0 - fx) * s[0] + fx * s[1];
                double bottom = (1.0 - fx) * s[stride] + fx * s[stride + 1];
                double warped = (1.0 - fy) * top + fy * bottom;
                double residual = weight * (warped - wk->ref_window[k]);
                wk->terms[0][k] = weight * (gx * gx);
                wk->terms[1][k] = weight * (gx * gy);
                wk->terms[2][k] = weight * (gy * gy);
                wk->terms[3][k] = residual * gx;
                wk->terms[4][k] = residual * gy;
            }
        }
        double a = eyes_pairwise_sum(wk->terms[0], n);
        double b = eyes_pairwise_sum(wk->terms[1], n);
        double d = eyes_pairwise_sum(wk->terms[2], n);
        double c = eyes_pairwise_sum(wk->terms[3], n);
        double e = eyes_pairwise_sum(wk->terms[4], n);
        double det = a * d - b * b;
        out->iterations++;
        int step_code = classify(a, d, det, current_flat, aperture_k);
        if (iteration > 0 && step_code != EYES_FLOW_VALID) {
            step_code = EYES_FLOW_NO_CONVERGENCE;
        }
        code = step_code;
        out->a = a;
        out->b = b;
        out->c = c;
        out->d = d;
        out->e = e;
        if (step_code != EYES_FLOW_VALID) {
            live = 0;
            break;
        }
        double du_x = scale * (c * d - b * e) / det;
        double du_y = scale * (a * e - b * c) / det;
        u[0] += du_x;
        u[1] += du_y;
        double reach = abs_double(u[0]) > abs_double(u[1]) ? abs_double(u[0]) : abs_double(u[1]);
        if (reach > limit_px) {
            code = EYES_FLOW_NO_CONVERGENCE;
            live = 0;
            break;
        }
        double moved = abs_double(du_x) > abs_double(du_y) ? abs_double(du_x) : abs_double(du_y);
        live = moved >= TOLERANCE_PX;
    }
    if (live) {
        code = EYES_FLOW_NO_CONVERGENCE; /* still moving after the last iteration */
    }
    out->code = (uint8_t)code;
    if (code == EYES_FLOW_VALID) {
        out->dx = u[0];
        out->dy = u[1];
    }
}
