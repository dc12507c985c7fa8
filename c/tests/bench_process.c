/* Instruction count of tfg_comp_process per sample (run under valgrind --tool=callgrind). */
#include <stdio.h>

#include "tfgcomp.h"

#define N 100000

int main(void)
{
    static tfg_real gyro[N], temp[N], fx[N], fz[N], rate[N];
    tfg_real c[TFG_NUM_COEFFS] = {-1.5e-3, -1.75e-5, -4.6e-10, 8.7e-5, 3.2e-12, 2.0e-8, -1.4e-14,
                                  1.4e-10, 5.45e-5, 2.0e-9, 9.0e-6, 4.5e-9, 5.0e-5};
    tfg_comp_instance s;
    double check = 0;
    size_t i;
    for (i = 0; i < N; ++i) {
        gyro[i] = (tfg_real)(0.001 * (double)(i % 2000) - 1.0);
        temp[i] = (tfg_real)(25.0 + 0.0001 * (double)i);
        fx[i] = 0;
        fz[i] = (tfg_real)9.80665;
    }
    tfg_comp_init(&s, c, 25);
    tfg_comp_process(&s, gyro, temp, fx, fz, NULL, rate, N);
    for (i = 0; i < N; ++i) {
        check += rate[i];
    }
    printf("%d samples, checksum %.6f\n", N, check);
    return 0;
}
