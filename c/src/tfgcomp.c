/* libtfgcomp: see tfgcomp.h. The algorithm is written once (tfgcomp_impl.h), instantiated per precision. */
#include "tfgcomp.h"

#include <float.h>
#include <math.h> /* HUGE_VAL only: no libm function is called */

#define TFG_T float
#define TFG_NAME(x) x##_f32
#define TFG_EPS FLT_EPSILON
#include "tfgcomp_impl.h"
#undef TFG_T
#undef TFG_NAME
#undef TFG_EPS

#define TFG_T double
#define TFG_NAME(x) x##_f64
#define TFG_EPS DBL_EPSILON
#include "tfgcomp_impl.h"
#undef TFG_T
#undef TFG_NAME
#undef TFG_EPS
