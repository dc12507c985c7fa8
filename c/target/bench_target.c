/* What the library costs on the target, in instructions executed, counted by target/count_instructions.py
 * from QEMU's trace: each section runs between tfg_begin() and tfg_end(), and its name and sample count
 * are printed ("section NAME SAMPLES"), in the order the sections run. A per-sample figure comes from two
 * sections of the same code with different sample counts (their difference cancels the call overhead);
 * a per-call figure from one call less the empty section. The first sections calibrate the method: a
 * loop of exactly 4 instructions per iteration. */
#include <stdio.h>

#include "tfgcomp.h"
#include "tfgcomp_triad.h"

#define SMALL 64
#define LARGE 320

/* the markers: calls the trace can find, that the compiler cannot remove */
__attribute__((noinline)) void tfg_begin(void) { __asm__ volatile(""); }
__attribute__((noinline)) void tfg_end(void) { __asm__ volatile(""); }

/* adds, adds, subs, bne: 4 instructions per iteration */
__attribute__((noinline)) static unsigned known_loop(unsigned n)
{
    unsigned acc = 0;
    __asm__ volatile("1:\n adds %0, %0, #3\n adds %0, %0, #1\n subs %1, %1, #1\n bne 1b\n" : "+r"(acc), "+r"(n));
    return acc;
}

/* The peer: PX4's thermal compensation of a gyro, a cubic in temperature per axis evaluated every sample
 * (docs.px4.io, "Thermal Calibration and Compensation": offset = X3·ΔT³ + X2·ΔT² + X1·ΔT + X0, ΔT from
 * TREF with the temperature held within [TMIN, TMAX]; the offset is subtracted from the sample). Written
 * here from that description, compiled with the same flags as the library. */
typedef struct {
    float x[3][4];              /* X0..X3 per axis */
    float tref, tmin, tmax;     /* °C */
} px4_cubic;

__attribute__((noinline)) static void px4_cubic_f32(const px4_cubic *p, const float *gyro, const float *temp_c,
                                                     float *out, size_t n)
{
    size_t i;
    int axis;
    for (i = 0; i < n; ++i) {
        float t = temp_c[i];
        t = t < p->tmin ? p->tmin : (t > p->tmax ? p->tmax : t);
        t -= p->tref;
        for (axis = 0; axis < 3; ++axis) {
            const float *x = p->x[axis];
            out[3 * i + axis] = gyro[3 * i + axis] - (((x[3] * t + x[2]) * t + x[1]) * t + x[0]);
        }
    }
}

static float gyro[3 * LARGE], temp[LARGE], fx[LARGE], fz[LARGE], dtdt[LARGE], rate[3 * LARGE];
static double gyro64[LARGE], temp64[LARGE], fx64[LARGE], fz64[LARGE], rate64[LARGE];
static const float acc[3] = {10.0f, -35.0f, 1045.0f};
static tfg_comp_instance_f32 s;
static tfg_comp_instance_f64 s64;
static tfg_comp_state_f32 state;
static tfg_comp_state_f64 state64;
static tfg_triad_instance_f32 triad;
static tfg_triad_state_f32 triad_state;
static unsigned check;
static const px4_cubic px4 = {{{0.01f, 1e-3f, 1e-5f, 1e-7f}, {0.02f, 2e-3f, 2e-5f, 2e-7f}, {0.03f, 3e-3f, 3e-5f, 3e-7f}},
                              25.0f, -20.0f, 70.0f};

/* what each section runs: the same code for both sample counts, so only the samples differ */
static void run_empty(unsigned n) { (void)n; }
static void run_known_loop(unsigned n) { check += known_loop(n); }
static void run_update_f32(unsigned n) { (void)n; tfg_comp_update_f32(&s, temp[0], fx[0], fz[0], dtdt[0], &state); }
static void run_fast_f32(unsigned n) { tfg_comp_fast_f32(&state, gyro, rate, n); }
static void run_process_f32(unsigned n) { tfg_comp_process_f32(&s, gyro, temp, fx, fz, dtdt, rate, n); }
static void run_triad_update_f32(unsigned n) { (void)n; tfg_triad_update_f32(&triad, acc, &triad_state); }
static void run_triad_fast_f32(unsigned n) { tfg_triad_fast_f32(&triad, &triad_state, gyro, rate, n); }
static void run_px4_cubic_f32(unsigned n) { px4_cubic_f32(&px4, gyro, temp, rate, n); }
static void run_update_f64(unsigned n) { (void)n; tfg_comp_update_f64(&s64, temp64[0], fx64[0], fz64[0], 0.0, &state64); }
static void run_fast_f64(unsigned n) { tfg_comp_fast_f64(&state64, gyro64, rate64, n); }
static void run_process_f64(unsigned n) { tfg_comp_process_f64(&s64, gyro64, temp64, fx64, fz64, NULL, rate64, n); }

__attribute__((noinline)) static void measure(const char *name, void (*run)(unsigned), unsigned samples)
{
    printf("section %s %u\n", name, samples);
    tfg_begin();
    run(samples);
    tfg_end();
}

int main(void)
{
    /* the default device's coefficients (tests/vectors/compensation.txt, line 1), SI */
    static const float c[TFG_NUM_COEFFS] = {-1.5029e-3f, -1.7527e-5f, -4.5818e-10f, 8.7266e-5f, 3.1843e-12f,
                                            1.9625e-8f, -1.3992e-14f, 1.3581e-10f, 5.4549e-5f, 2.0385e-9f,
                                            9.0e-6f, 4.4584e-9f, 5.0e-5f};
    /* the simulated triad of tests/vectors/triad.txt, rounded */
    static const float scale[9] = {5729.5f, 17.18f, 5.75f, -5.65f, 5643.6f, -8.46f, 11.63f, -5.83f, 5815.5f};
    static const float gbias[3] = {-8.61f, -8.48f, -8.74f}, abias[3] = {12.0f, -30.0f, 45.0f};
    static const float gsens[9] = {-3.4e-7f, 1.12e-4f, 2.4e-7f, 2.9e-7f, 1.7e-7f, 1.11e-4f, 1.14e-4f, -2.1e-7f,
                                   -2.3e-7f};
    static const float ascale[9] = {102.0f, 0.3f, -0.2f, 0.0f, 101.2f, 0.4f, 0.0f, 0.0f, 101.9f};
    static double c64[TFG_NUM_COEFFS];
    unsigned i;
    for (i = 0; i < TFG_NUM_COEFFS; ++i) {
        c64[i] = c[i];
    }
    for (i = 0; i < LARGE; ++i) {
        /* rates across ±2 rad/s (±115 deg/s), every sample different */
        gyro[i] = 0.0125f * (float)(i % 320) - 2.0f;
        gyro[LARGE + i] = 0.7f * gyro[i];
        gyro[2 * LARGE + i] = -0.4f * gyro[i];
        temp[i] = 25.0f + 0.001f * (float)i;
        fx[i] = 0.5f;
        fz[i] = 9.80665f;
        dtdt[i] = 0.001f;
        gyro64[i] = gyro[i];
        temp64[i] = temp[i];
        fx64[i] = fx[i];
        fz64[i] = fz[i];
    }
    if (tfg_comp_init_f32(&s, c, 25.0f) != TFG_OK || tfg_comp_init_f64(&s64, c64, 25.0) != TFG_OK
        || tfg_triad_init_f32(&triad, scale, gbias, gsens, ascale, abias) != TFG_OK) {
        printf("init failed\n");
        return 1;
    }
    measure("known_loop", run_known_loop, 1000);
    measure("known_loop", run_known_loop, 3000);
    measure("empty", run_empty, 0);
    measure("update_f32", run_update_f32, 1);
    measure("fast_f32", run_fast_f32, SMALL);
    measure("fast_f32", run_fast_f32, LARGE);
    measure("process_f32", run_process_f32, SMALL);
    measure("process_f32", run_process_f32, LARGE);
    measure("triad_update_f32", run_triad_update_f32, 1);
    measure("triad_fast_f32", run_triad_fast_f32, SMALL);
    measure("triad_fast_f32", run_triad_fast_f32, LARGE);
    measure("px4_cubic_f32", run_px4_cubic_f32, SMALL);
    measure("px4_cubic_f32", run_px4_cubic_f32, LARGE);
    /* float64 has no hardware on the M4F: each operation is a library call */
    measure("update_f64", run_update_f64, 1);
    measure("fast_f64", run_fast_f64, SMALL);
    measure("fast_f64", run_fast_f64, LARGE);
    measure("process_f64", run_process_f64, SMALL);
    measure("process_f64", run_process_f64, LARGE);
    printf("done %u %g %g\n", check, (double)rate[0], rate64[0]);
    return 0;
}
