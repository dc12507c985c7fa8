/* The triad path of one precision of libtfgcomp (see tfgcomp_triad.h), included by tfgcomp.c once per
 * precision after tfgcomp_impl.h, with TFG_T, TFG_NAME(x) and TFG_EPS defined. */

static int TFG_NAME(tfg_all_finite)(const TFG_T *x, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!TFG_NAME(tfg_finite)(x[i])) {
            return 0;
        }
    }
    return 1;
}

/* y = m·x for a row-major 3×3 m */
static void TFG_NAME(tfg_apply)(const TFG_T *m, const TFG_T *x, TFG_T *y)
{
    int i;
    for (i = 0; i < 3; ++i) {
        y[i] = m[3 * i] * x[0] + m[3 * i + 1] * x[1] + m[3 * i + 2] * x[2];
    }
}

/* the inverse by the adjugate; 0 where m is singular to working precision (Hadamard: |det| ≤ Π‖row‖) */
static int TFG_NAME(tfg_invert3)(const TFG_T *m, TFG_T *inverse)
{
    TFG_T adjugate[9], det, rows = 1;
    int i, j;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            /* cofactor of m[j][i], from the cyclic successors of row j and column i */
            const int r1 = (j + 1) % 3, r2 = (j + 2) % 3, c1 = (i + 1) % 3, c2 = (i + 2) % 3;
            adjugate[3 * i + j] = m[3 * r1 + c1] * m[3 * r2 + c2] - m[3 * r1 + c2] * m[3 * r2 + c1];
        }
        rows *= m[3 * i] * m[3 * i] + m[3 * i + 1] * m[3 * i + 1] + m[3 * i + 2] * m[3 * i + 2];
    }
    det = m[0] * adjugate[0] + m[1] * adjugate[3] + m[2] * adjugate[6];
    if (!TFG_NAME(tfg_finite)(det) || !(det * det > (64 * TFG_EPS) * (64 * TFG_EPS) * rows)) {
        return 0;
    }
    for (i = 0; i < 9; ++i) {
        inverse[i] = adjugate[i] / det;
    }
    return TFG_NAME(tfg_all_finite)(inverse, 9);
}

tfg_status TFG_NAME(tfg_triad_init)(TFG_NAME(tfg_triad_instance) *s, const TFG_T gyro_scale[9],
                                    const TFG_T gyro_bias[3], const TFG_T g_sensitivity[9], const TFG_T acc_scale[9],
                                    const TFG_T acc_bias[3])
{
    TFG_NAME(tfg_triad_instance) filled;
    int i;
    if (!s || !gyro_scale || !gyro_bias || !g_sensitivity || !acc_scale || !acc_bias) {
        return TFG_ERROR_NULL;
    }
    if (!TFG_NAME(tfg_all_finite)(gyro_scale, 9) || !TFG_NAME(tfg_all_finite)(gyro_bias, 3)
        || !TFG_NAME(tfg_all_finite)(g_sensitivity, 9) || !TFG_NAME(tfg_all_finite)(acc_scale, 9)
        || !TFG_NAME(tfg_all_finite)(acc_bias, 3)) {
        return TFG_ERROR_NONFINITE;
    }
    if (!TFG_NAME(tfg_invert3)(gyro_scale, filled.gyro_inverse) || !TFG_NAME(tfg_invert3)(acc_scale, filled.acc_inverse)) {
        return TFG_ERROR_DOMAIN;
    }
    for (i = 0; i < 9; ++i) {
        filled.g_sensitivity[i] = g_sensitivity[i];
    }
    for (i = 0; i < 3; ++i) {
        filled.gyro_bias[i] = gyro_bias[i];
        filled.acc_bias[i] = acc_bias[i];
    }
    *s = filled;
    return TFG_OK;
}

tfg_status TFG_NAME(tfg_triad_force)(const TFG_NAME(tfg_triad_instance) *s, const TFG_T acc_raw[3], TFG_T force[3])
{
    TFG_T centred[3];
    int i;
    if (!s || !acc_raw || !force) {
        return TFG_ERROR_NULL;
    }
    if (!TFG_NAME(tfg_all_finite)(acc_raw, 3)) {
        force[0] = force[1] = force[2] = (TFG_T)0 * (TFG_T)HUGE_VAL;
        return TFG_ERROR_NONFINITE;
    }
    for (i = 0; i < 3; ++i) {
        centred[i] = acc_raw[i] - s->acc_bias[i];
    }
    TFG_NAME(tfg_apply)(s->acc_inverse, centred, force);
    return TFG_OK;
}

tfg_status TFG_NAME(tfg_triad_update)(const TFG_NAME(tfg_triad_instance) *s, const TFG_T acc_raw[3],
                                      TFG_NAME(tfg_triad_state) *state)
{
    TFG_T force[3], raw[3];
    tfg_status status;
    int i;
    if (!state) {
        return TFG_ERROR_NULL;
    }
    status = TFG_NAME(tfg_triad_force)(s, acc_raw, force);
    if (status != TFG_OK) {
        return status;
    }
    TFG_NAME(tfg_apply)(s->g_sensitivity, force, raw);
    for (i = 0; i < 3; ++i) {
        raw[i] += s->gyro_bias[i];
    }
    TFG_NAME(tfg_apply)(s->gyro_inverse, raw, state->offset);
    return TFG_OK;
}

tfg_status TFG_NAME(tfg_triad_fast)(const TFG_NAME(tfg_triad_instance) *s, const TFG_NAME(tfg_triad_state) *state,
                                    const TFG_T *gyro_raw, TFG_T *rate, size_t n)
{
    TFG_T m0, m1, m2, m3, m4, m5, m6, m7, m8, o0, o1, o2, check = 0;
    tfg_status status = TFG_OK;
    size_t i;
    if (!s || !state || !gyro_raw || !rate) {
        return TFG_ERROR_NULL;
    }
    if (n == 0) {
        return TFG_ERROR_SIZE;
    }
    m0 = s->gyro_inverse[0]; m1 = s->gyro_inverse[1]; m2 = s->gyro_inverse[2];
    m3 = s->gyro_inverse[3]; m4 = s->gyro_inverse[4]; m5 = s->gyro_inverse[5];
    m6 = s->gyro_inverse[6]; m7 = s->gyro_inverse[7]; m8 = s->gyro_inverse[8];
    o0 = state->offset[0]; o1 = state->offset[1]; o2 = state->offset[2];
    for (i = 0; i < n; ++i) {
        const TFG_T x = gyro_raw[3 * i], y = gyro_raw[3 * i + 1], z = gyro_raw[3 * i + 2];
        const TFG_T r0 = m0 * x + m1 * y + m2 * z - o0;
        const TFG_T r1 = m3 * x + m4 * y + m5 * z - o1;
        const TFG_T r2 = m6 * x + m7 * y + m8 * z - o2;
        rate[3 * i] = r0;
        rate[3 * i + 1] = r1;
        rate[3 * i + 2] = r2;
        /* a NaN or an infinity anywhere in the block leaves the sum non-finite: checked once, after the loop */
        check += r0 + r1 + r2;
    }
    if (TFG_NAME(tfg_finite)(check)) {
        return status;
    }
    for (i = 0; i < n; ++i) {
        /* the rare case: find the refused samples */
        TFG_T *r = rate + 3 * i;
        if (!TFG_NAME(tfg_all_finite)(r, 3)) {
            r[0] = r[1] = r[2] = (TFG_T)0 * (TFG_T)HUGE_VAL;
            status = TFG_ERROR_NONFINITE;
        }
    }
    return status;
}
