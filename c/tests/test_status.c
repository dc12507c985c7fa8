/* The status returns of libtfgcomp: NULL pointers, n = 0, non-finite coefficients; dtdt may be NULL. */
#include <stdio.h>
#include <string.h>

#include "tfgcomp.h"

static int failures = 0;

static void expect(int condition, const char *what)
{
    if (!condition) {
        fprintf(stderr, "FAILED: %s\n", what);
        ++failures;
    }
}

int main(void)
{
    double c[TFG_NUM_COEFFS] = {0}, gyro[2] = {0.1, -0.2}, temp[2] = {25, 30}, fx[2] = {0, 0}, fz[2] = {9.8, 9.8};
    double rate[2], zero = 0.0;
    float c32[TFG_NUM_COEFFS] = {0};
    tfg_comp_instance_f64 s, untouched;
    tfg_comp_instance_f32 s32;
    c[TFG_BIAS] = 1e-4;
    expect(tfg_comp_init_f64(NULL, c, 25) == TFG_ERROR_NULL, "init with a NULL instance");
    expect(tfg_comp_init_f64(&s, NULL, 25) == TFG_ERROR_NULL, "init with NULL coefficients");
    expect(tfg_comp_init_f32(&s32, NULL, 25) == TFG_ERROR_NULL, "init_f32 with NULL coefficients");
    expect(tfg_comp_init_f64(&s, c, 25) == TFG_OK, "init");
    memcpy(&untouched, &s, sizeof s);
    c[TFG_SF_TEMP] = 1.0 / zero;
    expect(tfg_comp_init_f64(&s, c, 25) == TFG_ERROR_NONFINITE, "init with an infinite coefficient");
    c[TFG_SF_TEMP] = zero / zero;
    expect(tfg_comp_init_f64(&s, c, 25) == TFG_ERROR_NONFINITE, "init with a NaN coefficient");
    expect(memcmp(&s, &untouched, sizeof s) == 0, "a refused init leaves the instance as it was");
    c[TFG_SF_TEMP] = 0;
    expect(tfg_comp_init_f64(&s, c, zero / zero) == TFG_ERROR_NONFINITE, "init with a NaN reference temperature");
    c32[TFG_BIAS_FZ] = (float)(1.0 / zero);
    expect(tfg_comp_init_f32(&s32, c32, 25) == TFG_ERROR_NONFINITE, "init_f32 with an infinite coefficient");
    expect(tfg_comp_process_f64(&s, gyro, temp, fx, fz, NULL, rate, 0) == TFG_ERROR_SIZE, "process with n = 0");
    expect(tfg_comp_process_f64(NULL, gyro, temp, fx, fz, NULL, rate, 2) == TFG_ERROR_NULL, "process, NULL instance");
    expect(tfg_comp_process_f64(&s, gyro, NULL, fx, fz, NULL, rate, 2) == TFG_ERROR_NULL, "process, NULL temp_c");
    expect(tfg_comp_process_f64(&s, gyro, temp, fx, fz, NULL, NULL, 2) == TFG_ERROR_NULL, "process, NULL rate");
    expect(tfg_comp_process_f64(&s, gyro, temp, fx, fz, NULL, rate, 2) == TFG_OK, "process without dtdt");
    expect(rate[0] == gyro[0] - 1e-4 && rate[1] == gyro[1] - 1e-4, "a pure bias is subtracted");
    expect(strcmp(TFGCOMP_VERSION, "1.0.0") == 0 && TFGCOMP_VERSION_MAJOR == 1, "version macros agree");
    if (failures == 0) {
        printf("status checks passed\n");
    }
    return failures ? 1 : 0;
}
