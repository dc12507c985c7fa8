/* Instruction count of tfg_comp_process_f32/_f64 per sample (run under valgrind --tool=callgrind). */
#include <stdio.h>

#include "tfgcomp.h"

/* -DTFG_BENCH_F32 for float32, else float64 */
#ifdef TFG_BENCH_F32
#define TFG_T float
#define TFG_INSTANCE tfg_comp_instance_f32
#define TFG_INIT tfg_comp_init_f32
#define TFG_PROCESS tfg_comp_process_f32
#else
#define TFG_T double
#define TFG_INSTANCE tfg_comp_instance_f64
#define TFG_INIT tfg_comp_init_f64
#define TFG_PROCESS tfg_comp_process_f64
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
    TFG_PROCESS(&s, gyro, temp, fx, fz, NULL, rate, N);
    for (i = 0; i < N; ++i) {
        check += rate[i];
    }
    printf("%d samples, checksum %.6f\n", N, check);
    return 0;
}
