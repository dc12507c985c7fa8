#include "support.h"

int test_failures = 0;

void expect(int condition, const char *what)
{
    if (!condition) {
        fprintf(stderr, "FAILED: %s\n", what);
        ++test_failures;
    }
}

int is_nan(double x) { return x != x; }

int read_numbers(FILE *f, const char *name, double *values, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (fscanf(f, "%lf", &values[i]) != 1) {
            fprintf(stderr, "%s: value %d of the header is missing\n", name, i + 1);
            return 2;
        }
    }
    return 0;
}
