/* Cortex-M4F cost of the run-time helpers of issue 30 (benchmarks/bench_firmware.py,
 * "API functions"): N_API calls each of <prefix>_gains (with its sampled-loop test), and of
 * <prefix>_blend and <prefix>_shift, of the step chosen by -DIMPL_SEFF_SPRING,
 * -DIMPL_SEFF_VOIGT or -DIMPL_BIC; instructions are counted from QEMU's execution trace by
 * the function they run in. */
#include "semihost.h"

#define N_API 16

#if defined(IMPL_BIC)
#include "bic_f32_api.h"
#define P(x) bic_f32_##x
#define NG BIC_F32_N_GAINS
#define TUNING0 {2.0f, 0.01f, 1929.0f, 0.0f, 1.0f, 0.0f, 0.0f}
#define TUNING1 {2.0f, 0.01f, 3858.0f, 0.0f, 1.0f, 0.0f, 0.0f}
#define INIT(s) bic_f32_init(&(s), 1.0f, 1.0f, 1.0f)
#elif defined(IMPL_SEFF_VOIGT)
#include "seff_voigt_f32_api.h"
#define P(x) seff_voigt_f32_##x
#define NG SEFF_VOIGT_F32_N_GAINS
#define TUNING0 {1929.0f, 4000.0f, 60.0f, 4.933f}
#define TUNING1 {7716.0f, 4000.0f, 60.0f, 4.933f}
#define INIT(s) seff_voigt_f32_init(&(s))
#else
#include "seff_spring_f32_api.h"
#define P(x) seff_spring_f32_##x
#define NG SEFF_SPRING_F32_N_GAINS
#define TUNING0 {1929.0f, 4000.0f, 60.0f}
#define TUNING1 {7716.0f, 4000.0f, 60.0f}
#define INIT(s) seff_spring_f32_init(&(s))
#endif

void SysTick_Handler(void);
void Fault_Handler(void);
void SysTick_Handler(void) {}
void Fault_Handler(void) { sh_exit(6); }

int main(void) {
    const float t0[] = TUNING0;
    const float t1[] = TUNING1;
    float K0[NG], K1[NG], K[NG];
    P(state) s;
    int i, bad = 0;
    INIT(s);
    for (i = 0; i < N_API; ++i) {
        bad += P(gains)((i & 1) ? t1 : t0, (i & 1) ? K1 : K0);
    }
    for (i = 0; i < N_API; ++i) {
        bad += P(blend)(K0, K1, (float)(i + 1) * (1.0f / (float)N_API), K);
    }
    for (i = 0; i < N_API; ++i) {
        bad += P(shift)(&s, 1e-3f * (float)(i & 3));
    }
    for (i = 0; i < N_API; ++i) { /* the force the plant got (issue 30, item 1) */
        bad += P(applied)(&s, 0.25f * (float)(i & 3));
    }
    for (i = 0; i < N_API; ++i) { /* a tick without a reading (item 4); a start every 8:
                                   * the fault latches on the 10th in a row */
        if ((i & 7) == 0) {
            INIT(s);
        }
        bad += P(predict)(&s, 0.5f);
    }
    sh_exit(bad == 0 ? 0 : 1);
    return 0;
}
