/* libtfgcomp: see tfgcomp.h. */
#include "tfgcomp.h"

#include <float.h>

#ifdef TFGCOMP_FLOAT32
#define TFG_EPS FLT_EPSILON
#else
#define TFG_EPS DBL_EPSILON
#endif

static tfg_real tfg_abs(tfg_real x) { return x < 0 ? -x : x; }

void tfg_comp_init(tfg_comp_instance *s, const tfg_real coefficients[TFG_NUM_COEFFS],
                   tfg_real reference_temperature_c)
{
    int i;
    for (i = 0; i < TFG_NUM_COEFFS; ++i) {
        s->c[i] = coefficients[i];
    }
    s->reference_temperature_c = reference_temperature_c;
}

void tfg_comp_process(const tfg_comp_instance *s, const tfg_real *gyro, const tfg_real *temp_c,
                      const tfg_real *fx, const tfg_real *fz, const tfg_real *dtdt, tfg_real *rate, size_t n)
{
    const tfg_real *c = s->c;
    size_t i;
    for (i = 0; i < n; ++i) {
        const tfg_real t = temp_c[i] - s->reference_temperature_c;
        const tfg_real x = fx[i];
        const tfg_real z = fz[i];
        const tfg_real td = dtdt ? dtdt[i] : (tfg_real)0;
        const tfg_real out = gyro[i];
        const tfg_real base = 1 + c[TFG_SF_ERROR] + c[TFG_SF_TEMP] * t + c[TFG_SF_TEMP2] * t * t + c[TFG_SF_FZ] * z;
        const tfg_real b = c[TFG_BIAS] + c[TFG_BIAS_TEMP] * t + c[TFG_BIAS_TEMP2] * t * t + c[TFG_BIAS_TEMP_RATE] * td
                           + c[TFG_BIAS_FX] * x + c[TFG_BIAS_FZ] * z + c[TFG_BIAS_FXFZ] * x * z;
        tfg_real w = (out - b) / base;
        int k;
        /* Newton on w·K(w) + B = out; K depends on w only through sf_rate2·w² and sf_asym·sign(w) */
        for (k = 0; k < 8; ++k) {
            const tfg_real half = c[TFG_SF_ASYM] / 2;
            const tfg_real slope = base + (w > 0 ? half : (w < 0 ? -half : 0));
            const tfg_real w2 = w * w;
            const tfg_real step = (w * (slope + c[TFG_SF_RATE2] * w2) + b - out) / (slope + 3 * c[TFG_SF_RATE2] * w2);
            w -= step;
            if (tfg_abs(step) <= 4 * TFG_EPS * tfg_abs(w)) {
                break;
            }
        }
        rate[i] = w;
    }
}
