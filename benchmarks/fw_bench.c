/* Cortex-M4F cost benchmark: N calls of one step on a fixed input, then exit (semihosting).
 * The SEFF steps' motor encoder reads 1 um past the model's own x_m (s.x_pred[1]), so that
 * every tick passes the innovation gate (API 3) and the good tick's path is measured; the
 * exit code is 2 if a tick was rejected (a status other than OK and SATURATED).
 * Compiled by benchmarks/bench_firmware.py with -DIMPL_SEFF_SPRING, -DIMPL_SEFF_VOIGT,
 * -DIMPL_BIC, -DIMPL_BASELINE, -DIMPL_HAND or -DIMPL_HAND3 (the hand-written step with
 * API 3's supervision, on the generated SEFF spring state, run as the generated step is:
 * the same gains, reference and readings); instructions are counted from QEMU's
 * execution trace. With -DMOVING_REF=1 the reference moves every call (a ramp of x_lr with
 * its velocity and a changing acceleration), otherwise it stays at 0. */
#include "semihost.h"

#define N_CALLS 64
#ifndef MOVING_REF
#define MOVING_REF 0
#endif

/* The reference of call i: at rest, or moving. */
#if !defined(IMPL_BASELINE)
static void set_ref(float *r, int n_ref, int i) {
    int j;
    for (j = 0; j < n_ref; ++j) {
        r[j] = 0.0f;
    }
    if (MOVING_REF) {
        r[0] = 1e-5f * (float)i;
        r[1] = 1e-2f;
        if (n_ref > 2) {
            r[2] = 0.05f * (float)(i % 7) - 0.15f;
        }
    }
}
#endif

#if defined(IMPL_BASELINE)
#include "baseline_matrices.h"
int baseline_step(real x_pred[BL_N], const real y[2], const real K[BL_N], real u_max,
                  real *u, real x_post[BL_N]);
#elif defined(IMPL_HAND)
#include "hand_seff_spring.h"
#include "seff_spring_f32_api.h" /* its gains: the same K as the generated step's run */
#elif defined(IMPL_SEFF_VOIGT)
#include "seff_voigt_f32_api.h"
#elif defined(IMPL_BIC)
#include "bic_f32_api.h"
#elif defined(IMPL_HAND3)
#include "hand_seff_spring_api3.h"
#else
#include "seff_spring_f32_api.h"
#endif

void SysTick_Handler(void);
void Fault_Handler(void);
void SysTick_Handler(void) {}
void Fault_Handler(void) { sh_exit(6); }

int main(void) {
    float y[4] = {1e-5f, 0.1f, 0.0f, 0.0f}; /* the paper's two; up to four of a sensor set */
    float u = 0.0f;
    float acc = 0.0f;
    int i;
    int st;
    int bad = 0;
#if defined(IMPL_BASELINE)
    float K[BL_N] = {60.0f, 19544.7f, 42.13f, -3828.7f, -4.03f};
    float x_pred[BL_N] = {0.0f};
    float x_post[BL_N];
    for (i = 0; i < N_CALLS; ++i) {
        y[0] = x_pred[1] + 1e-6f;
        (void)baseline_step(x_pred, y, K, 60.0f, &u, x_post);
        acc += u;
    }
#elif defined(IMPL_HAND)
    const float tuning[3] = {7716.0f, 4000.0f, 60.0f}; /* as the generated run below */
    float K[HAND_N_GAINS];
    float r[HAND_N_REF];
    float x_post[HAND_N];
    hand_state s = {{0.0f, 0.0f, 0.0f, 0.0f, 0.0f}};
    if (seff_spring_f32_gains(tuning, K) != 0) {
        sh_exit(2); /* a refused tuning: no gains to measure with */
    }
    for (i = 0; i < N_CALLS; ++i) {
        set_ref(r, HAND_N_REF, i);
        y[0] = s.x_pred[1] + 1e-6f;
        (void)hand_step(&s, y, r, K, 60.0f, &u, x_post);
        acc += u;
    }
#elif defined(IMPL_BIC)
    float K[BIC_F32_N_GAINS];
    float r[BIC_F32_N_REF];
    /* Lambda_D 0.02 s: BIC-AF at 0.01 s is unstable at 0.5k (radius 1.0018, issue 30) */
    const float tuning[7] = {2.0f, 0.02f, 1929.0f, 0.0f, 0.0f, 0.0f, TUNING_AF};
    bic_f32_state s;
    if (bic_f32_gains(tuning, K) != 0) {
        sh_exit(2); /* a refused tuning: no gains to measure with */
    }
    bic_f32_init(&s, y[0], y[1], 0.0f); /* at rest at the readings: every tick passes */
    for (i = 0; i < N_CALLS; ++i) {
        set_ref(r, BIC_F32_N_REF, i);
        st = bic_f32_step(&s, y, r, K, 60.0f, &u);
        bad |= st != 0 && st != 16;
        acc += u;
    }
#else
#if defined(IMPL_SEFF_VOIGT)
#define P(x) seff_voigt_f32_##x
#define NS SEFF_VOIGT_F32_N
#define NG SEFF_VOIGT_F32_N_GAINS
#define NR SEFF_VOIGT_F32_N_REF
#ifdef SEFF_VOIGT_F32_N_Y
#define NY SEFF_VOIGT_F32_N_Y
#define KS SEFF_VOIGT_F32_K_N_PER_M
#endif
    const float tuning[4] = {7716.0f, 4000.0f, 60.0f, 9.866f};
#else
#define P(x) seff_spring_f32_##x
#define NS SEFF_SPRING_F32_N
#define NG SEFF_SPRING_F32_N_GAINS
#define NR SEFF_SPRING_F32_N_REF
#ifdef SEFF_SPRING_F32_N_Y
#define NY SEFF_SPRING_F32_N_Y
#define KS SEFF_SPRING_F32_K_N_PER_M
#endif
    const float tuning[3] = {7716.0f, 4000.0f, 60.0f};
#endif
#if defined(IMPL_HAND3)
#define P_STEP hand3_step
#else
#define P_STEP P(step)
#endif
    float K[NG];
    float r[NR];
    float x_post[NS];
    P(state) s;
    if (P(gains)(tuning, K) != 0) {
        sh_exit(2); /* a refused tuning: no gains to measure with */
    }
    P(init)(&s);
    for (i = 0; i < N_CALLS; ++i) {
        set_ref(r, NR, i);
        y[0] = s.x_pred[1] + 1e-6f;
#ifdef NY /* another sensor set than the paper's: each reading near its prediction */
        {
            int j = 1;
#if defined(SEFF_SPRING_F32_REJECT_A_L) || defined(SEFF_VOIGT_F32_REJECT_A_L)
            y[j++] = 0.1f; /* the accelerometer [m/s^2] */
#endif
#if defined(SEFF_SPRING_F32_REJECT_X_L_ENC) || defined(SEFF_VOIGT_F32_REJECT_X_L_ENC)
            y[j++] = s.x_pred[3] - 1e-6f; /* the load encoder, near x_l [m] */
#endif
#if defined(SEFF_SPRING_F32_REJECT_TAU_S) || defined(SEFF_VOIGT_F32_REJECT_TAU_S)
            y[j++] = KS * (s.x_pred[1] - s.x_pred[3]); /* the spring force [N] */
#endif
            (void)j;
        }
#endif
        st = P_STEP(&s, y, r, K, 60.0f, &u, x_post);
        bad |= st != 0 && st != 16;
        acc += u;
    }
#endif
    (void)st;
    sh_exit(bad ? 2 : (acc == acc ? 0 : 1));
    return 0;
}
