/* What the C tests share: counting failed expectations, and reading a vectors file's header. */
#ifndef TFGCOMP_TEST_SUPPORT_H
#define TFGCOMP_TEST_SUPPORT_H

#include <stdio.h>

/** the number of failed expectations so far */
extern int test_failures;

/** count and report a failed expectation */
void expect(int condition, const char *what);

/** whether x is NaN (no libm) */
int is_nan(double x);

/** read n numbers from f into values: 0, or 2 after saying which one of file `name` is missing */
int read_numbers(FILE *f, const char *name, double *values, int n);

#endif
