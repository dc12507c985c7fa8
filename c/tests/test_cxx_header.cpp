// The C headers from C++: the extern "C" guards give unmangled names that link against the C library.
#include "tfgcomp.h"
#include "tfgcomp_triad.h"

int main()
{
    double c[TFG_NUM_COEFFS] = {0}, eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, zero3[3] = {0}, zero9[9] = {0};
    tfg_comp_instance_f64 s;
    tfg_comp_state_f64 state;
    tfg_triad_instance_f64 triad;
    return tfg_comp_init_f64(&s, c, 25.0) == TFG_OK && tfg_comp_update_f64(&s, 25.0, 0, 0, 0, &state) == TFG_OK
                   && tfg_triad_init_f64(&triad, eye, zero3, zero9, eye, zero3) == TFG_OK ? 0 : 1;
}
