/* Hand-written baseline of the SEFF spring step (current-estimate Kalman filter + state
 * feedback + force limit + time update), plain dense loops, for the instruction-count
 * comparison of benchmarks/bench_step.py. The matrices come from baseline_matrices.h,
 * which the benchmark writes from the same StepDesign as the generated code. */
#include <math.h>

#include "baseline_matrices.h" /* BL_N, BL_A[N][N], BL_B[N], BL_C[2][N], BL_M[N][2], real */

int baseline_step(real x_pred[BL_N], const real y[2], const real K[BL_N], real u_max,
                  real *u, real x_post[BL_N]) {
    real r[2];
    real uu = 0;
    int i, j;
    for (i = 0; i < 2; ++i) {
        real c = y[i];
        for (j = 0; j < BL_N; ++j) {
            c -= BL_C[i][j] * x_pred[j];
        }
        r[i] = c;
    }
    for (i = 0; i < BL_N; ++i) {
        x_post[i] = x_pred[i] + BL_M[i][0] * r[0] + BL_M[i][1] * r[1];
        uu -= K[i] * x_post[i];
    }
    if (uu > u_max) {
        uu = u_max;
    } else if (uu < -u_max) {
        uu = -u_max;
    }
    for (i = 0; i < BL_N; ++i) {
        real a = BL_B[i] * uu;
        for (j = 0; j < BL_N; ++j) {
            a += BL_A[i][j] * x_post[j];
        }
        x_pred[i] = a;
    }
    *u = uu;
    return 0;
}
