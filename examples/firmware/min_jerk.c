/* Minimum-jerk trajectory generator: see min_jerk.h. */
#include "min_jerk.h"

static int finite_f(float x) {
    return x - x == 0.0f; /* false for inf (inf - inf = NaN) and NaN */
}

int min_jerk_init(min_jerk *m, float a, float b, float t_move, float t_start) {
    float inv_t, h, d1, d2, d3;
    if (!finite_f(a) || !finite_f(b) || !finite_f(t_start) || !finite_f(t_move) ||
        !(t_move > 0.0f)) {
        return 1;
    }
    inv_t = 1.0f / t_move;
    h = b - a;
    d1 = h * inv_t;
    d2 = d1 * inv_t;
    d3 = d2 * inv_t;
    if (!finite_f(inv_t) || !finite_f(d1) || !finite_f(d2) || !finite_f(d3)) {
        return 1;
    }
    m->a = a;
    m->b = b;
    m->t_start = t_start;
    m->inv_t = inv_t;
    m->d1 = d1;
    m->d2 = d2;
    m->d3 = d3;
    return 0;
}

void min_jerk_sample(const min_jerk *m, float t, float *r, int n) {
    const float s = (t - m->t_start) * m->inv_t;
    float x, v = 0.0f, acc = 0.0f, jerk = 0.0f;
    if (!(s > 0.0f)) { /* before the start, or t NaN */
        x = m->a;
    } else if (s >= 1.0f) {
        x = m->b;
    } else {
        const float q = s * (1.0f - s); /* s (1 - s): 1 - s is exact for s >= 0.5 */
        const float p = s * s * s * (10.0f + s * (6.0f * s - 15.0f)); /* 0 .. 1 */
        x = (1.0f - p) * m->a + p * m->b; /* exactly A at p = 0, exactly B at p = 1 */
        v = 30.0f * m->d1 * q * q;
        acc = 60.0f * m->d2 * q * (1.0f - 2.0f * s);
        jerk = 60.0f * m->d3 * (1.0f - 6.0f * q);
    }
    if (n > 0) {
        r[0] = x;
    }
    if (n > 1) {
        r[1] = v;
    }
    if (n > 2) {
        r[2] = acc;
    }
    if (n > 3) {
        r[3] = jerk;
    }
}
