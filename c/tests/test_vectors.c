/* Compare libtfgcomp, both precisions, with the shared vectors that tfgyro's Python model generated.
 * Usage: test_vectors FILE TOLERANCE_F64 TOLERANCE_F32 (relative)
 * FILE: line 1 "reference_temperature_c c0 … c12"; then "gyro temp_c fx fz dtdt expected_rate" per row. */
#include <stdio.h>
#include <stdlib.h>

#include "tfgcomp.h"

#define MAX_ROWS 4096

int main(int argc, char **argv)
{
    static double gyro[MAX_ROWS], temp[MAX_ROWS], fx[MAX_ROWS], fz[MAX_ROWS], dtdt[MAX_ROWS], rate[MAX_ROWS];
    static float gyro32[MAX_ROWS], temp32[MAX_ROWS], fx32[MAX_ROWS], fz32[MAX_ROWS], dtdt32[MAX_ROWS], rate32[MAX_ROWS];
    static double expected[MAX_ROWS];
    double coeff[TFG_NUM_COEFFS], t_ref, tolerance64, tolerance32, worst64, worst32;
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
    if (fscanf(f, "%lf", &t_ref) != 1) {
        fprintf(stderr, "%s: no reference temperature\n", argv[1]);
        fclose(f);
        return 2;
    }
    for (j = 0; j < TFG_NUM_COEFFS; ++j) {
        if (fscanf(f, "%lf", &coeff[j]) != 1) {
            fprintf(stderr, "%s: coefficient %d missing\n", argv[1], j);
            fclose(f);
            return 2;
        }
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
    worst64 = worst32 = 0.0;
    for (i = 0; i < n; ++i) {
        double scale = expected[i] < 0 ? -expected[i] : expected[i];
        double e64 = rate[i] - expected[i], e32 = (double)rate32[i] - expected[i];
        double r64 = (e64 < 0 ? -e64 : e64) / (scale > 1e-12 ? scale : 1e-12);
        double r32 = (e32 < 0 ? -e32 : e32) / (scale > 1e-12 ? scale : 1e-12);
        worst64 = r64 > worst64 ? r64 : worst64;
        worst32 = r32 > worst32 ? r32 : worst32;
    }
    printf("%zu rows, largest relative difference float64 %.3e (tolerance %.1e), float32 %.3e (tolerance %.1e)\n",
           n, worst64, tolerance64, worst32, tolerance32);
    return worst64 <= tolerance64 && worst32 <= tolerance32 ? 0 : 1;
}
