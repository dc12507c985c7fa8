/* libtfgcomp: see tfgcomp.h. The algorithms are written once (tfgcomp_impl.h: the exact inverse;
 * tfgcomp_fast_impl.h: the slow and fast paths; tfgcomp_dtdt_impl.h: the temperature rate; tfgcomp_triad_impl.h: the triad path), instantiated per
 * precision. */
#include "tfgcomp.h"
#include "tfgcomp_triad.h"

#include <float.h>
#include <math.h> /* HUGE_VAL, and fabs and fabsf, which compilers inline: no libm function is called */

#define TFG_T float
#define TFG_NAME(x) x##_f32
#define TFG_EPS FLT_EPSILON
#define TFG_MIN FLT_MIN
#define TFG_FABS fabsf
#define TFG_SERIES_LIMIT 1.5e-3f /* 12·ε³ = 4.1e-8 < FLT_EPSILON/2 */
#include "tfgcomp_impl.h"
#include "tfgcomp_fast_impl.h"
#include "tfgcomp_dtdt_impl.h"
#include "tfgcomp_triad_impl.h"
#undef TFG_SERIES_LIMIT
#undef TFG_T
#undef TFG_NAME
#undef TFG_EPS
#undef TFG_MIN
#undef TFG_FABS

#define TFG_T double
#define TFG_NAME(x) x##_f64
#define TFG_EPS DBL_EPSILON
#define TFG_MIN DBL_MIN
#define TFG_FABS fabs
#define TFG_SERIES_LIMIT 1.5e-6 /* 12·ε³ = 4.1e-17 < DBL_EPSILON/2 */
#include "tfgcomp_impl.h"
#include "tfgcomp_fast_impl.h"
#include "tfgcomp_dtdt_impl.h"
#include "tfgcomp_triad_impl.h"
#undef TFG_SERIES_LIMIT
#undef TFG_T
#undef TFG_NAME
#undef TFG_EPS
#undef TFG_MIN
#undef TFG_FABS
