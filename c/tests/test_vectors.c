/* Compare libtfgcomp with the shared vectors that tfgyro's Python model generated.
 * Usage: test_vectors FILE RELATIVE_TOLERANCE
 * FILE: line 1 "reference_temperature_c c0 … c12"; then "gyro temp_c fx fz dtdt expected_rate" per row. */
#include <stdio.h>
#include <stdlib.h>

#include "tfgcomp.h"

#define MAX_ROWS 4096

int main(int argc, char **argv)
{
    static tfg_real gyro[MAX_ROWS], temp[MAX_ROWS], fx[MAX_ROWS], fz[MAX_ROWS], dtdt[MAX_ROWS], rate[MAX_ROWS];
    static double expected[MAX_ROWS];
    double coeff[TFG_NUM_COEFFS], t_ref, tolerance, worst = 0.0;
    tfg_real c[TFG_NUM_COEFFS];
    tfg_comp_instance s;
    size_t n = 0, i;
    int j;
    FILE *f;
    if (argc != 3) {
        fprintf(stderr, "usage: %s VECTORS_FILE RELATIVE_TOLERANCE\n", argv[0]);
        return 2;
    }
    tolerance = atof(argv[2]);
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
        c[j] = (tfg_real)coeff[j];
    }
    while (n < MAX_ROWS) {
        double v[6];
        if (fscanf(f, "%lf %lf %lf %lf %lf %lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5]) != 6) {
            break;
        }
        gyro[n] = (tfg_real)v[0]; temp[n] = (tfg_real)v[1]; fx[n] = (tfg_real)v[2]; fz[n] = (tfg_real)v[3];
        dtdt[n] = (tfg_real)v[4]; expected[n] = v[5];
        ++n;
    }
    fclose(f);
    if (n == 0) {
        fprintf(stderr, "%s: no rows\n", argv[1]);
        return 2;
    }
    tfg_comp_init(&s, c, (tfg_real)t_ref);
    tfg_comp_process(&s, gyro, temp, fx, fz, dtdt, rate, n);
    for (i = 0; i < n; ++i) {
        double scale = expected[i] < 0 ? -expected[i] : expected[i];
        double err = (double)rate[i] - expected[i];
        double rel = (err < 0 ? -err : err) / (scale > 1e-12 ? scale : 1e-12);
        if (rel > worst) {
            worst = rel;
        }
    }
    printf("%zu rows, largest relative difference %.3e (tolerance %.1e)\n", n, worst, tolerance);
    return worst <= tolerance ? 0 : 1;
}
