/*
 * libtfgcomp: removal of the tfgyro error model inside a gyro's firmware (C99).
 *
 * The model (tfgyro docs/calibration.md, PHYSICS.md §6), all SI:
 *   Ω_out = Ω·K + B
 *   K = 1 + sf_error + sf_temp·ΔT + sf_temp2·ΔT² + sf_fz·f_z + sf_rate2·Ω² + sf_asym·sign(Ω)/2
 *   B = bias + bias_temp·ΔT + bias_temp2·ΔT² + bias_temp_rate·dT/dt + bias_fx·f_x + bias_fz·f_z
 *       + bias_fxfz·f_x·f_z
 * tfg_comp_process inverts it exactly (Newton to rounding), as tfgyro.errormodel.invert does.
 *
 * No dynamic memory, no libm. Build with TFGCOMP_FLOAT32 defined for float, else double.
 * The coefficients come from a calibration file through `tfgyro export-c CAL.json --out DIR`.
 */
#ifndef TFGCOMP_H
#define TFGCOMP_H

#include <stddef.h>

#ifdef TFGCOMP_FLOAT32
typedef float tfg_real;
#else
typedef double tfg_real;
#endif

/* Order of the coefficient vector (that of tfgyro.errormodel.TERMS). Units: SI, i.e. rad/s for
 * biases, rad/s per K, per K², per (K/s), per (m/s²), per (m/s²)²; dimensionless scale-factor
 * terms, per K, per K², per (m/s²), per (rad/s)². */
typedef enum {
    TFG_BIAS = 0, TFG_BIAS_TEMP, TFG_BIAS_TEMP2, TFG_BIAS_TEMP_RATE, TFG_BIAS_FX, TFG_BIAS_FZ, TFG_BIAS_FXFZ,
    TFG_SF_ERROR, TFG_SF_TEMP, TFG_SF_TEMP2, TFG_SF_FZ, TFG_SF_RATE2, TFG_SF_ASYM, TFG_NUM_COEFFS
} tfg_term;

/* One gyro's compensation: its coefficients and the temperature ΔT is counted from. */
typedef struct {
    tfg_real c[TFG_NUM_COEFFS];
    tfg_real reference_temperature_c;
} tfg_comp_instance;

/* Fill `s` from `coefficients` (SI, order tfg_term) and the reference temperature (°C). */
void tfg_comp_init(tfg_comp_instance *s, const tfg_real coefficients[TFG_NUM_COEFFS],
                   tfg_real reference_temperature_c);

/* Compensate a block of n samples:
 *   gyro     measured rate, rad/s
 *   temp_c   temperature, °C
 *   fx, fz   specific force along the gyro's X (drive) and Z (normal) axes, m/s²
 *   dtdt     temperature rate, K/s (may be NULL: taken as 0)
 *   rate     out: true rate, rad/s (may be the same array as gyro)
 */
void tfg_comp_process(const tfg_comp_instance *s, const tfg_real *gyro, const tfg_real *temp_c,
                      const tfg_real *fx, const tfg_real *fz, const tfg_real *dtdt, tfg_real *rate, size_t n);

#endif
