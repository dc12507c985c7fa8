/* The triad path of libtfgcomp, both precisions, against the shared vectors of tfgyro's Python triad
 * model (TriadCalibration.rate), with one update per row; then its refusals.
 * Usage: test_triad FILE TOLERANCE_F64 TOLERANCE_F32 (relative to the row's |ω|)
 * FILE: line 1 "gyro_scale(9) gyro_bias(3) g_sensitivity(9) acc_scale(9) acc_bias(3)"; then
 * "acc_raw(3) gyro_raw(3) expected_rate(3)" per row. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support.h"
#include "tfgcomp_triad.h"

#define MAX_ROWS 2048


static void refusals(const double *h)
{
    double singular[9] = {1, 2, 3, 2, 4, 6, 0, 0, 1}, zero = 0.0, acc[3] = {0, 0, 100}, raw[6] = {1, 2, 3, 4, 5, 6};
    double rate[6], bad[9];
    tfg_triad_instance_f64 s, untouched;
    tfg_triad_state_f64 state;
    expect(tfg_triad_init_f64(&s, h, h + 9, h + 12, h + 21, h + 30) == TFG_OK, "init");
    memcpy(&untouched, &s, sizeof s);
    expect(tfg_triad_init_f64(&s, singular, h + 9, h + 12, h + 21, h + 30) == TFG_ERROR_DOMAIN,
           "init refuses a singular gyro scale matrix");
    expect(tfg_triad_init_f64(&s, h, h + 9, h + 12, singular, h + 30) == TFG_ERROR_DOMAIN,
           "init refuses a singular accelerometer scale matrix");
    memcpy(bad, h + 12, sizeof bad);
    bad[4] = zero / zero;
    expect(tfg_triad_init_f64(&s, h, h + 9, bad, h + 21, h + 30) == TFG_ERROR_NONFINITE, "init refuses a NaN in G");
    expect(tfg_triad_init_f64(&s, h, NULL, h + 12, h + 21, h + 30) == TFG_ERROR_NULL, "init, NULL bias");
    expect(memcmp(&s, &untouched, sizeof s) == 0, "a refused init leaves the instance as it was");
    expect(tfg_triad_update_f64(&s, NULL, &state) == TFG_ERROR_NULL, "update, NULL sample");
    acc[1] = 1.0 / zero;
    expect(tfg_triad_update_f64(&s, acc, &state) == TFG_ERROR_NONFINITE, "update refuses an infinite sample");
    acc[1] = 0;
    expect(tfg_triad_update_f64(&s, acc, &state) == TFG_OK, "update");
    expect(tfg_triad_fast_f64(&s, &state, raw, rate, 0) == TFG_ERROR_SIZE, "fast with n = 0");
    expect(tfg_triad_fast_f64(&s, NULL, raw, rate, 2) == TFG_ERROR_NULL, "fast, NULL state");
    raw[4] = zero / zero;
    expect(tfg_triad_fast_f64(&s, &state, raw, rate, 2) == TFG_ERROR_NONFINITE, "fast reports a NaN sample");
    expect(!is_nan(rate[0]) && !is_nan(rate[1]) && !is_nan(rate[2]) && is_nan(rate[3]) && is_nan(rate[4])
           && is_nan(rate[5]), "only the NaN triad sample is refused, all three of its rates");
    expect(tfg_triad_fast_f64(&s, &state, raw, raw, 2) == TFG_ERROR_NONFINITE && is_nan(raw[3]) && !is_nan(raw[0])
           && raw[0] == rate[0], "in place, the same");
}

int main(int argc, char **argv)
{
    static double acc[MAX_ROWS][3], gyro[MAX_ROWS][3], expected[MAX_ROWS][3], rate[MAX_ROWS][3];
    static float acc32[MAX_ROWS][3], gyro32[MAX_ROWS][3], rate32[MAX_ROWS][3];
    double h[33], tolerance64, tolerance32, worst64 = 0, worst32 = 0;
    float h32[33];
    tfg_triad_instance_f64 s64;
    tfg_triad_instance_f32 s32;
    size_t n = 0, i;
    int j;
    FILE *f;
    if (argc != 4 || !(f = fopen(argv[1], "r"))) {
        fprintf(stderr, "usage: %s VECTORS_FILE TOLERANCE_F64 TOLERANCE_F32\n", argv[0]);
        return 2;
    }
    tolerance64 = atof(argv[2]);
    tolerance32 = atof(argv[3]);
    if (read_numbers(f, argv[1], h, 33)) {
        fclose(f);
        return 2;
    }
    for (j = 0; j < 33; ++j) {
        h32[j] = (float)h[j];
    }
    while (n < MAX_ROWS) {
        double v[9];
        if (fscanf(f, "%lf %lf %lf %lf %lf %lf %lf %lf %lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7],
                   &v[8]) != 9) {
            break;
        }
        for (j = 0; j < 3; ++j) {
            acc[n][j] = v[j];
            gyro[n][j] = v[3 + j];
            expected[n][j] = v[6 + j];
            acc32[n][j] = (float)v[j];
            gyro32[n][j] = (float)v[3 + j];
        }
        ++n;
    }
    fclose(f);
    if (n == 0) {
        fprintf(stderr, "%s: no rows\n", argv[1]);
        return 2;
    }
    if (tfg_triad_init_f64(&s64, h, h + 9, h + 12, h + 21, h + 30) != TFG_OK
        || tfg_triad_init_f32(&s32, h32, h32 + 9, h32 + 12, h32 + 21, h32 + 30) != TFG_OK) {
        fprintf(stderr, "init did not return TFG_OK\n");
        return 1;
    }
    for (i = 0; i < n; ++i) {
        tfg_triad_state_f64 u64;
        tfg_triad_state_f32 u32;
        double norm = 0;
        if (tfg_triad_update_f64(&s64, acc[i], &u64) != TFG_OK || tfg_triad_fast_f64(&s64, &u64, gyro[i], rate[i], 1) != TFG_OK
            || tfg_triad_update_f32(&s32, acc32[i], &u32) != TFG_OK
            || tfg_triad_fast_f32(&s32, &u32, gyro32[i], rate32[i], 1) != TFG_OK) {
            fprintf(stderr, "row %lu: a call did not return TFG_OK\n", (unsigned long)i + 1);
            return 1;
        }
        for (j = 0; j < 3; ++j) {
            norm += expected[i][j] * expected[i][j];
        }
        norm = sqrt(norm);
        for (j = 0; j < 3; ++j) {
            double e64 = fabs(rate[i][j] - expected[i][j]) / norm, e32 = fabs((double)rate32[i][j] - expected[i][j]) / norm;
            worst64 = e64 > worst64 ? e64 : worst64;
            worst32 = e32 > worst32 ? e32 : worst32;
        }
    }
    printf("%lu triad rows, largest difference relative to |rate|: float64 %.3e (tolerance %.1e), float32 %.3e "
           "(tolerance %.1e)\n", (unsigned long)n, worst64, tolerance64, worst32, tolerance32);
    expect(worst64 <= tolerance64 && worst32 <= tolerance32, "the shared triad vectors");
    refusals(h);
    return test_failures ? 1 : 0;
}
