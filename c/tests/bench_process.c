/* Instruction count per sample of tfg_comp_process_f32/_f64, or with -DTFG_BENCH_FAST of one
 * tfg_comp_update and tfg_comp_fast over the block, or with -DTFG_BENCH_TRIAD of tfg_triad_fast_f32
 * (run under valgrind --tool=callgrind). */
#include <stdio.h>

#include "tfgcomp.h"
#include "tfgcomp_triad.h"

/* -DTFG_BENCH_F32 for float32, else float64 */
#ifdef TFG_BENCH_F32
#define TFG_T float
#define TFG_INSTANCE tfg_comp_instance_f32
#define TFG_INIT tfg_comp_init_f32
#define TFG_PROCESS tfg_comp_process_f32
#define TFG_STATE tfg_comp_state_f32
#define TFG_UPDATE tfg_comp_update_f32
#define TFG_FAST tfg_comp_fast_f32
#else
#define TFG_T double
#define TFG_INSTANCE tfg_comp_instance_f64
#define TFG_INIT tfg_comp_init_f64
#define TFG_PROCESS tfg_comp_process_f64
#define TFG_STATE tfg_comp_state_f64
#define TFG_UPDATE tfg_comp_update_f64
#define TFG_FAST tfg_comp_fast_f64
#endif

#define N 100000

int main(void)
{
    static TFG_T gyro[N], temp[N], fx[N], fz[N], rate[N];
    TFG_T c[TFG_NUM_COEFFS] = {-1.5e-3, -1.75e-5, -4.6e-10, 8.7e-5, 3.2e-12, 2.0e-8, -1.4e-14,
                                  1.4e-10, 5.45e-5, 2.0e-9, 9.0e-6, 4.5e-9, 5.0e-5};
    TFG_INSTANCE s;
    double check = 0;
    size_t i;
    for (i = 0; i < N; ++i) {
        gyro[i] = (TFG_T)(0.001 * (double)(i % 2000) - 1.0);
        temp[i] = (TFG_T)(25.0 + 0.0001 * (double)i);
        fx[i] = 0;
        fz[i] = (TFG_T)9.80665;
    }
    TFG_INIT(&s, c, 25);
#if defined(TFG_BENCH_TRIAD)
    {
        static const float scale[9] = {5729.5f, 17.18f, 5.75f, -5.65f, 5643.6f, -8.46f, 11.63f, -5.83f, 5815.5f};
        static const float zero3[3] = {0}, zero9[9] = {0}, acc_scale[9] = {102, 0, 0, 0, 101, 0, 0, 0, 103};
        static float triad_gyro[3 * N], triad_rate[3 * N];
        tfg_triad_instance_f32 triad;
        tfg_triad_state_f32 offset;
        for (i = 0; i < 3 * N; ++i) {
            triad_gyro[i] = (float)(i % 6000) - 3000.0f;
        }
        tfg_triad_init_f32(&triad, scale, zero3, zero9, acc_scale, zero3);
        tfg_triad_update_f32(&triad, zero3, &offset);
        tfg_triad_fast_f32(&triad, &offset, triad_gyro, triad_rate, N);
        rate[0] = (TFG_T)triad_rate[0];
    }
#elif defined(TFG_BENCH_FAST)
    {
        TFG_STATE state;
        TFG_UPDATE(&s, temp[0], fx[0], fz[0], 0, &state);
        TFG_FAST(&state, gyro, rate, N);
    }
#else
    TFG_PROCESS(&s, gyro, temp, fx, fz, NULL, rate, N);
#endif
    for (i = 0; i < N; ++i) {
        check += rate[i];
    }
    printf("%d samples, checksum %.6f\n", N, check);
    return 0;
}
