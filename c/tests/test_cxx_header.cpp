// The C header from C++: the extern "C" guards give unmangled names that link against the C library.
#include "tfgcomp.h"

int main()
{
    double c[TFG_NUM_COEFFS] = {0};
    tfg_comp_instance_f64 s;
    return tfg_comp_init_f64(&s, c, 25.0) == TFG_OK ? 0 : 1;
}
