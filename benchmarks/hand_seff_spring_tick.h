/* The arithmetic of the hand-written SEFF spring steps, written once: hand_seff_spring.c
 * (API 2's checks) and hand_seff_spring_api3.c (API 3's supervision) call it, forced
 * inline, so that each step is one function on its good path with the state in registers.
 *
 * The constants of the design are folded in (the compiler reads BL_* of
 * baseline_matrices.h, written by benchmarks/bench_firmware.py from the same StepDesign,
 * as literals), and the model's structure is used (bench_firmware.check_hand_structure
 * checks it on the design before it builds):
 *   - the encoder row of C is the unit vector on x_m: e0 = y0 - x_m;
 *   - the accelerometer row is c1 (x_m - x_l) + c2 xdot_l + c4 f_ext (c0 = 0, c3 = -c1):
 *     the spring deflection d = x_m - x_l is formed once;
 *   - rows 0 and 2 of A_d act on the deflection too (A01 = -A03, A21 = -A23 in float32);
 *   - f_ext is a random walk (row 4 of A_d is the unit vector, B_4 = 0): no arithmetic;
 *   - u = K_r r - K x_post with the run-time gains.
 * State order: xdot_m, x_m, xdot_l, x_l, f_ext. Each function's first line is the comment
 * that names its section for bench_firmware.py --sections. */
#ifndef HAND_SEFF_SPRING_TICK_H
#define HAND_SEFF_SPRING_TICK_H

/* real, BL_A, BL_B, BL_C, BL_M: include baseline_matrices.h (which has no include
 * guard) before this header. */

#if defined(__GNUC__)
#define HAND_TICK static inline __attribute__((always_inline))
#else
#define HAND_TICK static inline
#endif

HAND_TICK void hand_innovation(const real x[5], const real y[2], real e[2]) {
    /* measurement update: the innovation e = y - C x */
    e[0] = y[0] - x[1];
    e[1] = y[1] - (BL_C[1][1] * (x[1] - x[3]) + BL_C[1][2] * x[2] + BL_C[1][4] * x[4]);
}

HAND_TICK void hand_update(const real x[5], const real e[2], real h[5]) {
    /* measurement update: h = x + M e */
    h[0] = x[0] + BL_M[0][0] * e[0] + BL_M[0][1] * e[1];
    h[1] = x[1] + BL_M[1][0] * e[0] + BL_M[1][1] * e[1];
    h[2] = x[2] + BL_M[2][0] * e[0] + BL_M[2][1] * e[1];
    h[3] = x[3] + BL_M[3][0] * e[0] + BL_M[3][1] * e[1];
    h[4] = x[4] + BL_M[4][0] * e[0] + BL_M[4][1] * e[1];
}

HAND_TICK real hand_control(const real h[5], const real r[3], const real K[8]) {
    /* control: u_raw = K_r r - K h (before the limit) */
    return K[5] * r[0] + K[6] * r[1] + K[7] * r[2]
           - (K[0] * h[0] + K[1] * h[1] + K[2] * h[2] + K[3] * h[3] + K[4] * h[4]);
}

HAND_TICK void hand_predict(const real h[5], real u, real n[5]) {
    /* time update: n = A_d h + B_d u */
    const real hd = h[1] - h[3];
    n[0] = BL_A[0][0] * h[0] + BL_A[0][1] * hd + BL_A[0][2] * h[2] + BL_A[0][4] * h[4]
           + BL_B[0] * u;
    n[1] = BL_A[1][0] * h[0] + BL_A[1][1] * h[1] + BL_A[1][2] * h[2] + BL_A[1][3] * h[3]
           + BL_A[1][4] * h[4] + BL_B[1] * u;
    n[2] = BL_A[2][0] * h[0] + BL_A[2][1] * hd + BL_A[2][2] * h[2] + BL_A[2][4] * h[4]
           + BL_B[2] * u;
    n[3] = BL_A[3][0] * h[0] + BL_A[3][1] * h[1] + BL_A[3][2] * h[2] + BL_A[3][3] * h[3]
           + BL_A[3][4] * h[4] + BL_B[3] * u;
    n[4] = h[4];
}

#endif /* HAND_SEFF_SPRING_TICK_H */
