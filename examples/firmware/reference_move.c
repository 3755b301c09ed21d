/* Example SEA firmware: a moving equilibrium and a run-time change of k_des.
 *
 * The enable sequence (docs/embedding.md, "Start-up"): the first tick whose readings are
 * finite starts the filter from them (<prefix>_start: the actuator at rest where the motor
 * encoder reads) with the reference at that position (the first move starts there), and
 * the force limit ramps in, u_max (k + 1) / RAMP_TICKS on the k-th tick from the start,
 * the full u_max from RAMP_TICKS on (the step's limit: the filter's time update gets the
 * force the limit lets through). Until the start the force is 0.
 *
 * The 1 kHz SysTick interrupt (a) reads the sensors, (b) samples a minimum-jerk reference
 * (min_jerk.h: two chained moves, from the start position -> MOVE1_B, then -> MOVE2_B), (c) calls the
 * generated SEFF step with that reference and the active gains, (d) writes the motor
 * force. The main loop changes k_des while the interrupt runs (schedule below): it computes
 * the gains with <prefix>_gains into the spare buffer, checks the status, and publishes
 * the buffer for a given tick; the interrupt takes it at that tick. A refused tuning
 * (status != 0) is not published: the old gains stay.
 *
 * A tick the step rejects (a reading outside its gate, a NaN: docs/embedding.md, "Status
 * codes") applies the step's u, the held force of the last good tick (the default safe
 * state, right for a load that gravity or a person holds against the device), and the
 * step predicts with it; SATURATED is a good tick. After FAULT_TICKS rejected ticks in a
 * row the step latches its FAULT (u = 0 from then on); the firmware then latches its own
 * safe state: the motor stays off (u = 0) until reset, whatever the later ticks give.
 *
 * The gain swap. Two buffers and three shared variables:
 *   active        the gains the interrupt uses; written only by the interrupt;
 *   pending       NULL, or a buffer of new gains; written by main (NULL -> buffer, one
 *                 32-bit store, after the gains and pending_tick are complete) and by the
 *                 interrupt (buffer -> NULL, when it takes it);
 *   pending_tick  the first tick that uses the pending gains (written before pending).
 * The interrupt reads pending once at the start of each tick, before the step; if it is
 * set and the tick has come, active = pending, pending = NULL. Main writes only the buffer
 * that is neither active nor pending (it waits while a request is pending), so a tick
 * sees either the whole old K or the whole new K (feedback and reference gains together:
 * one array), never a half-written one, and the change happens exactly at pending_tick if
 * main published it before that tick (later: at the first tick after the publication).
 * Why this is race-free, and under which conditions (docs/embedding.md, "Changing k_des at
 * run time"): one writer of a request (main, at a lower priority than the interrupt; two
 * writers would need a lock); an aligned 32-bit store is atomic on a Cortex-M; the
 * compiler barrier before the publishing store keeps the stores of <prefix>_gains into the
 * buffer before it (without it the compiler may move non-volatile stores past a volatile
 * one, e.g. once link-time optimisation inlines <prefix>_gains; C11:
 * atomic_signal_fence(memory_order_release)); a single core sees its own stores in
 * program order, so no DMB is needed. On a multi-core part, or when another bus master
 * (DMA) reads the gains, use a DMB there instead (dmb ish: __DMB() of CMSIS). The tick
 * test (int32_t)(n - pending_tick) >= 0 stays right across the wrap of the 32-bit tick
 * count (49.7 days at 1 kHz) for requests less than 2^31 ticks ahead.
 *
 * Controller: -DCTRL_SEFF_SPRING (default) or -DCTRL_SEFF_VOIGT. Board: board.h (the QEMU
 * board, firmware/board_qemu.c, reads the sensors from fw_in.bin and writes to fw_out.bin;
 * tests/test_example_reference.py runs it in closed loop with a simulated plant).
 * Per tick the board receives u, the status and x_post (board_write_motor_force), then
 * the telemetry (board_log): x_pred[N], r[N_REF], the K[N_GAINS] of this tick, the status
 * of the last gains request. */
#include <stddef.h>
#include <stdint.h>

#include "board.h"
#include "min_jerk.h"

#if defined(CTRL_SEFF_VOIGT)
#include "seff_voigt_f32_api.h"
#define STEP_PREFIX(x) seff_voigt_f32_##x
#define N_STATE SEFF_VOIGT_F32_N
#define N_TUNING SEFF_VOIGT_F32_N_TUNING
#define STEP_BAD_INPUT SEFF_VOIGT_F32_BAD_INPUT
#define STEP_FAULT SEFF_VOIGT_F32_FAULT
#define N_REF SEFF_VOIGT_F32_N_REF
#define N_GAINS SEFF_VOIGT_F32_N_GAINS
#else
#include "seff_spring_f32_api.h"
#define STEP_PREFIX(x) seff_spring_f32_##x
#define N_STATE SEFF_SPRING_F32_N
#define N_TUNING SEFF_SPRING_F32_N_TUNING
#define STEP_BAD_INPUT SEFF_SPRING_F32_BAD_INPUT
#define STEP_FAULT SEFF_SPRING_F32_FAULT
#define N_REF SEFF_SPRING_F32_N_REF
#define N_GAINS SEFF_SPRING_F32_N_GAINS
#endif
#if defined(CTRL_SEFF_VOIGT) && defined(SEFF_VOIGT_F32_N_Y)
#define N_Y SEFF_VOIGT_F32_N_Y
#elif !defined(CTRL_SEFF_VOIGT) && defined(SEFF_SPRING_F32_N_Y)
#define N_Y SEFF_SPRING_F32_N_Y /* a design of another sensor set */
#else
#define N_Y 2 /* the paper's sensors (x_m_enc, a_l) */
#endif

#define CORE_CLOCK_HZ 25000000u /* mps2-an386 */
#define TICK_HZ 1000u
#define TS 0.001f /* s, 1 / TICK_HZ */

/* The moves (the first starts where the load is at the start, the position the motor
 * encoder reads: no jump of the reference at power-up, wherever that is). Each is
 * sampled at its own time since its start tick, (float)(tick - start) * TS, not at the
 * time since boot: a float32 clock of the uptime loses resolution (its rounding is 0.12 ms
 * at 1000 s, a quarter of a tick at one hour), an integer tick count does not. */
#define MOVE1_B 0.02f          /* m */
#define MOVE1_T 0.4f           /* s */
#define MOVE1_START_TICK 200u  /* 0.2 s */
#define MOVE2_B 0.005f         /* m (from MOVE1_B) */
#define MOVE2_T 0.5f           /* s */
#define MOVE2_START_TICK 2300u /* 2.3 s */

/* The k_des schedule: at STIFFEN_TICK k_des becomes STIFFEN_FACTOR times the start-up
 * value (the rest of the tuning kept); at REFUSE_TICK a request for k_des = REFUSE_K_DES,
 * which <prefix>_gains refuses (k_des <= 0), leaves the gains as they are. Main prepares
 * each request GAINS_LEAD_TICKS ticks ahead. */
#define STIFFEN_TICK 1500u
#define STIFFEN_FACTOR 2.0f
#define REFUSE_TICK 1800u
#define REFUSE_K_DES (-1.0f) /* N/m */
#define GAINS_LEAD_TICKS 5u

/* The tick count at boot: 0 (another value starts the count elsewhere, e.g. just before
 * its wrap at 2^32; every tick below is counted from it, every comparison of ticks is
 * wrap-safe: (int32_t)(a - b) < 0 for a before b). */
#define TICK0 0u
#define AT(t) (TICK0 + (t)) /* the tick count at `t` ticks from boot */

#define RAMP_TICKS 64u    /* force ramp-in [ticks]; a power of two: its limits are exact */

static STEP_PREFIX(state) ctrl;
static float u_max;
static min_jerk move1, move2;
static float gains_buf[2][N_GAINS];
static const float *volatile active;  /* written by the interrupt only (after start-up) */
static const float *volatile pending; /* main: NULL -> buffer; interrupt: buffer -> NULL */
static volatile uint32_t pending_tick;
static volatile uint32_t tick = TICK0;      /* the tick count; written by the interrupt */
static volatile int32_t last_gains_status; /* status of main's last request */
static int motor_off;         /* 1: the safe state, latched (the step's FAULT) */
static int started;          /* 0 until <prefix>_start accepted the readings */
static uint32_t start_tick;  /* the tick of the start */

/* The force limit of the k-th tick from the start [N]: u_max (k + 1) / RAMP_TICKS, then
 * u_max (a ramp from u_max / RAMP_TICKS; no ramp for u_max = FLT_MAX, "none"). */
static float ramp_limit(uint32_t k) {
    return (k < RAMP_TICKS) ? u_max * ((float)(k + 1u) * (1.0f / (float)RAMP_TICKS)) : u_max;
}

/* The start from this tick's readings y [SI] (0: started): the filter at rest where the
 * motor encoder reads, the reference at that position, the first move from there. */
static int enable(const float y[N_Y], uint32_t n) {
    float r0[N_REF] = {0.0f};
    r0[0] = y[0];
    if (STEP_PREFIX(start)(&ctrl, y, r0) != 0 ||
        min_jerk_init(&move1, y[0], MOVE1_B, MOVE1_T, 0.0f) != 0) {
        return STEP_BAD_INPUT; /* a non-finite reading: try again at the next tick */
    }
    started = 1;
    start_tick = n;
    return 0;
}

void SysTick_Handler(void);

void SysTick_Handler(void) {
    const uint32_t n = tick;
    const float *p = pending; /* read once per tick */
    const float *K;
    float y[N_Y], r[N_REF], u; /* y: the readings, in the order of the step's y */
    float x_post[N_STATE] = {0.0f};
    float log[N_STATE + N_REF + N_GAINS + 1];
    int status, i;
    if (p != NULL && (int32_t)(n - pending_tick) >= 0) { /* wrap-safe: n >= pending_tick */
        active = p;
        pending = NULL;
    }
    K = active;
    board_read_sensors(y, N_Y);                                   /* (a) */
    if (!started && enable(y, n) != 0) {
        for (i = 0; i < N_REF; ++i) {
            r[i] = 0.0f;
        }
        u = 0.0f; /* not started: no force */
        status = STEP_BAD_INPUT;
    } else {
        if ((int32_t)(n - AT(MOVE2_START_TICK)) < 0) { /* (b): A before its start, B after */
            min_jerk_sample(&move1, (float)(int32_t)(n - AT(MOVE1_START_TICK)) * TS, r, N_REF);
        } else {
            min_jerk_sample(&move2, (float)(int32_t)(n - AT(MOVE2_START_TICK)) * TS, r, N_REF);
        }
        status = STEP_PREFIX(step)(&ctrl, y, r, K, ramp_limit(n - start_tick), &u,
                                   x_post);                    /* (c) */
    }
    if ((status & STEP_FAULT) != 0) { /* the step gave up (FAULT_TICKS rejected in a row) */
        motor_off = 1;
    }
    if (motor_off) {
        u = 0.0f; /* the safe state: motor off until reset */
    }
    board_write_motor_force(u, status, x_post, N_STATE);       /* (d) */
    for (i = 0; i < N_STATE; ++i) {
        log[i] = ctrl.x_pred[i];
    }
    for (i = 0; i < N_REF; ++i) {
        log[N_STATE + i] = r[i];
    }
    for (i = 0; i < N_GAINS; ++i) {
        log[N_STATE + N_REF + i] = K[i];
    }
    log[N_STATE + N_REF + N_GAINS] = (float)last_gains_status;
    board_log(log, N_STATE + N_REF + N_GAINS + 1);
    tick = n + 1u;
}

/* Main loop: new gains for `tuning`, used from tick `at` on. Returns the status of
 * <prefix>_gains (0: published; else nothing changes). */
static int request_gains(const float tuning[N_TUNING], uint32_t at) {
    float *spare;
    int status;
    while (pending != NULL) { /* the last request's buffer is not taken yet */
        __asm__ volatile("wfi");
    }
    spare = (active == gains_buf[0]) ? gains_buf[1] : gains_buf[0];
    status = STEP_PREFIX(gains)(tuning, spare);
    last_gains_status = status;
    if (status == 0) {
        pending_tick = at;
        /* release: the buffer's stores before the publishing one (a compiler barrier;
         * C11 atomic_signal_fence(memory_order_release); a multi-core part: a DMB) */
        __asm__ volatile("" ::: "memory");
        pending = spare; /* the publication: one 32-bit store */
    }
    return status;
}

static void wait_for_tick(uint32_t n) {
    while ((int32_t)(tick - n) < 0) { /* wrap-safe: tick < n */
        __asm__ volatile("wfi");
    }
}

int main(void) {
    float tuning[N_TUNING];
    board_init(tuning, N_TUNING, &u_max);
    if (STEP_PREFIX(gains)(tuning, gains_buf[0]) != 0 ||
        min_jerk_init(&move2, MOVE1_B, MOVE2_B, MOVE2_T, 0.0f) != 0) {
        return 1;
    }
    active = gains_buf[0]; /* the filter starts at the first tick (enable) */
    board_start_tick(CORE_CLOCK_HZ, TICK_HZ);

    wait_for_tick(AT(STIFFEN_TICK - GAINS_LEAD_TICKS));
    tuning[0] *= STIFFEN_FACTOR;
    (void)request_gains(tuning, AT(STIFFEN_TICK));

    wait_for_tick(AT(REFUSE_TICK - GAINS_LEAD_TICKS));
    tuning[0] = REFUSE_K_DES;
    (void)request_gains(tuning, AT(REFUSE_TICK)); /* refused: the gains of STIFFEN_TICK stay */

    for (;;) {
        __asm__ volatile("wfi");
    }
}
