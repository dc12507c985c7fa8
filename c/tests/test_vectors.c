/* Compare libtfgcomp, both precisions and both paths (the exact process; the slow path's update followed
 * by the fast path, one update per row), with the shared vectors that tfgyro's Python model generated.
 * Usage: test_vectors FILE TOLERANCE_F64 TOLERANCE_F32 (relative)
 * FILE: line 1 "reference_temperature_c c0 … c12"; then "gyro temp_c fx fz dtdt expected_rate" per row. */
#include <stdio.h>
#include <stdlib.h>

#include "support.h"
#include "tfgcomp.h"

#define MAX_ROWS 4096

/* the larger of `so_far` and the relative difference of `got` from `expected` */
static double worst(double so_far, double got, double expected)
{
    double scale = expected < 0 ? -expected : expected;
    double e = got - expected;
    double r = (e < 0 ? -e : e) / (scale > 1e-12 ? scale : 1e-12);
    return r > so_far ? r : so_far;
}

int main(int argc, char **argv)
{
    static double gyro[MAX_ROWS], temp[MAX_ROWS], fx[MAX_ROWS], fz[MAX_ROWS], dtdt[MAX_ROWS], rate[MAX_ROWS];
    static float gyro32[MAX_ROWS], temp32[MAX_ROWS], fx32[MAX_ROWS], fz32[MAX_ROWS], dtdt32[MAX_ROWS], rate32[MAX_ROWS];
    static double expected[MAX_ROWS], fast[MAX_ROWS];
    static float fast32[MAX_ROWS];
    tfg_comp_state_f64 u64;
    tfg_comp_state_f32 u32;
    double header[1 + TFG_NUM_COEFFS], coeff[TFG_NUM_COEFFS], t_ref, tolerance64, tolerance32, worst64, worst32, fast_worst64, fast_worst32;
    float coeff32[TFG_NUM_COEFFS];
    tfg_comp_instance_f64 s64;
    tfg_comp_instance_f32 s32;
    size_t n = 0, i;
    int j;
    FILE *f;
    if (argc != 4) {
        fprintf(stderr, "usage: %s VECTORS_FILE TOLERANCE_F64 TOLERANCE_F32\n", argv[0]);
        return 2;
    }
    tolerance64 = atof(argv[2]);
    tolerance32 = atof(argv[3]);
    f = fopen(argv[1], "r");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", argv[1]);
        return 2;
    }
    if (read_numbers(f, argv[1], header, 1 + TFG_NUM_COEFFS)) {
        fclose(f);
        return 2;
    }
    t_ref = header[0];
    for (j = 0; j < TFG_NUM_COEFFS; ++j) {
        coeff[j] = header[1 + j];
        coeff32[j] = (float)coeff[j];
    }
    while (n < MAX_ROWS) {
        double v[6];
        if (fscanf(f, "%lf %lf %lf %lf %lf %lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5]) != 6) {
            break;
        }
        gyro[n] = v[0]; temp[n] = v[1]; fx[n] = v[2]; fz[n] = v[3]; dtdt[n] = v[4]; expected[n] = v[5];
        gyro32[n] = (float)v[0]; temp32[n] = (float)v[1]; fx32[n] = (float)v[2]; fz32[n] = (float)v[3];
        dtdt32[n] = (float)v[4];
        ++n;
    }
    fclose(f);
    if (n == 0) {
        fprintf(stderr, "%s: no rows\n", argv[1]);
        return 2;
    }
    if (tfg_comp_init_f64(&s64, coeff, t_ref) != TFG_OK || tfg_comp_init_f32(&s32, coeff32, (float)t_ref) != TFG_OK
        || tfg_comp_process_f64(&s64, gyro, temp, fx, fz, dtdt, rate, n) != TFG_OK
        || tfg_comp_process_f32(&s32, gyro32, temp32, fx32, fz32, dtdt32, rate32, n) != TFG_OK) {
        fprintf(stderr, "a call did not return TFG_OK\n");
        return 1;
    }
    for (i = 0; i < n; ++i) {
        if (tfg_comp_update_f64(&s64, temp[i], fx[i], fz[i], dtdt[i], &u64) != TFG_OK
            || tfg_comp_fast_f64(&u64, &gyro[i], &fast[i], 1) != TFG_OK
            || tfg_comp_update_f32(&s32, temp32[i], fx32[i], fz32[i], dtdt32[i], &u32) != TFG_OK
            || tfg_comp_fast_f32(&u32, &gyro32[i], &fast32[i], 1) != TFG_OK) {
            fprintf(stderr, "row %lu: an update or fast call did not return TFG_OK\n", (unsigned long)i + 1);
            return 1;
        }
    }
    worst64 = worst32 = fast_worst64 = fast_worst32 = 0.0;
    for (i = 0; i < n; ++i) {
        worst64 = worst(worst64, rate[i], expected[i]);
        worst32 = worst(worst32, (double)rate32[i], expected[i]);
        fast_worst64 = worst(fast_worst64, fast[i], expected[i]);
        fast_worst32 = worst(fast_worst32, (double)fast32[i], expected[i]);
    }
    printf("%lu rows, largest relative difference: process float64 %.3e, float32 %.3e; update+fast float64 %.3e, "
           "float32 %.3e (tolerances %.1e, %.1e)\n",
           (unsigned long)n, worst64, worst32, fast_worst64, fast_worst32, tolerance64, tolerance32);
    return worst64 <= tolerance64 && worst32 <= tolerance32 && fast_worst64 <= tolerance64
                   && fast_worst32 <= tolerance32 ? 0 : 1;
}
