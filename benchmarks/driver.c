/* Runs N steps of one implementation (selected at compile time) on a fixed input, for
 * callgrind: the per-step instruction count is (Ir(2N) - Ir(N)) / N. */
#include <stdio.h>
#include <stdlib.h>

#ifdef USE_BASELINE
#include "baseline_matrices.h"
int baseline_step(real x_pred[BL_N], const real y[2], const real K[BL_N], real u_max,
                  real *u, real x_post[BL_N]);
#define N_STATE BL_N
#define N_K BL_N
#else
#include API_HEADER
#define N_STATE STEP_N
#define N_K STEP_NG /* the feedback gains, then the reference gains (r = NULL here) */
#endif

int main(int argc, char **argv) {
    long n = argc > 1 ? atol(argv[1]) : 1000;
    long i;
    real K[N_K];
    real y[2];
    real u = 0, acc = 0;
    real x_post[N_STATE];
#ifdef USE_BASELINE
    real x_pred[N_STATE];
    for (i = 0; i < N_STATE; ++i) x_pred[i] = 0;
#else
    STATE_T s;
    INIT(&s);
#endif
    for (i = 0; i < N_K; ++i) K[i] = (real)(0.1 * (double)(i + 1));
    for (i = 0; i < n; ++i) {
        y[0] = (real)(1e-6 * (double)(i % 7));
        y[1] = (real)(1e-3 * (double)(i % 5));
#ifdef USE_BASELINE
        baseline_step(x_pred, y, K, (real)100, &u, x_post);
#else
        STEP(&s, y, NULL, K, (real)100, &u, x_post);
#endif
        acc += u;
    }
    printf("%g\n", (double)acc);
    return 0;
}
