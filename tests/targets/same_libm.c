/*
 * same_libm.c -- one portable exp, expf, sin, cos, sincos and pow for the host and the Cortex-M4F builds of an
 * export (tests/targets/test_cortex_m4f.py links it into both), so that the two run the same operations.
 *
 * glibc's and newlib's versions differ in the last bit for about 10 % of the arguments; with these the two
 * builds differ only if their arithmetic does. Only IEEE +, -, *, / and the exact floor/floorf are used
 * (compile with -ffp-contract=off -fno-builtin). Accuracy: about 1e-16 relative in double, 1e-7 in float,
 * enough for the example loop; pow handles integer exponents only (all the example needs). Test code, not
 * part of an export.
 */
#include <math.h>
#include <string.h>

static double pow2(int k) /* 2^k for -1022 <= k <= 1023 */
{
    unsigned long long bits = (unsigned long long)(k + 1023) << 52;
    double v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

static float pow2f(int k) /* 2^k for -126 <= k <= 127 */
{
    unsigned int bits = (unsigned int)(k + 127) << 23;
    float v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

double exp(double x)
{
    static const double ln2hi = 6.93147180369123816490e-01, ln2lo = 1.90821492927058770002e-10;
    static const double invln2 = 1.44269504088896338700e+00;
    double k, r, p;
    int i, ki;
    if (x != x) return x;
    if (x > 709.782712893384) return HUGE_VAL;
    if (x < -745.1332191019412) return 0.0;
    k = floor(x * invln2 + 0.5);
    r = (x - k * ln2hi) - k * ln2lo;
    p = 1.0 / 6227020800.0; /* 1/13!, then Horner down to 1/0! */
    {
        static const double inv_fact[13] = {1.0, 1.0, 1.0 / 2, 1.0 / 6, 1.0 / 24, 1.0 / 120, 1.0 / 720, 1.0 / 5040,
                                            1.0 / 40320, 1.0 / 362880, 1.0 / 3628800, 1.0 / 39916800,
                                            1.0 / 479001600};
        for (i = 12; i >= 0; --i) p = p * r + inv_fact[i];
    }
    ki = (int)k;
    if (ki > 1023) {
        p *= pow2(1023);
        ki -= 1023;
    }
    while (ki < -1022) {
        p *= pow2(-1022);
        ki += 1022;
    }
    return p * pow2(ki);
}

float expf(float x)
{
    float k, r, p;
    int ki;
    if (x != x) return x;
    if (x > 88.72283f) return HUGE_VALF;
    if (x < -103.97208f) return 0.0f;
    k = floorf(x * 1.44269504f + 0.5f);
    r = (x - k * 0.693145751953125f) - k * 1.428606765330187e-06f;
    p = 1.0f / 5040.0f;
    p = p * r + 1.0f / 720.0f;
    p = p * r + 1.0f / 120.0f;
    p = p * r + 1.0f / 24.0f;
    p = p * r + 1.0f / 6.0f;
    p = p * r + 0.5f;
    p = p * r + 1.0f;
    p = p * r + 1.0f;
    ki = (int)k;
    if (ki > 127) {
        p *= pow2f(127);
        ki -= 127;
    }
    while (ki < -126) {
        p *= pow2f(-126);
        ki += 126;
    }
    return p * pow2f(ki);
}

/* sin and cos on [-pi/4, pi/4] (fdlibm's kernel coefficients), after a three-part Cody-Waite reduction. */
static double ksin(double x)
{
    double z = x * x;
    return x + x * z * (-1.66666666666666324348e-01 + z * (8.33333333332248946124e-03 +
           z * (-1.98412698298579493134e-04 + z * (2.75573137070700676789e-06 +
           z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
}

static double kcos(double x)
{
    double z = x * x;
    return 1.0 - 0.5 * z + z * z * (4.16666666666666019037e-02 + z * (-1.38888888888741095749e-03 +
           z * (2.48015872894767294178e-05 + z * (-2.75573143513906633035e-07 +
           z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
}

static double reduce(double x, int *quadrant)
{
    double k = floor(x * 6.36619772367581382433e-01 + 0.5);
    long q = (long)k;
    *quadrant = (int)(q & 3);
    return ((x - k * 1.57079632673412561417e+00) - k * 6.07710050630396597660e-11) - k * 2.02226624871116645580e-21;
}

double sin(double x)
{
    int q;
    double r;
    if (x != x || x - x != 0.0) return x - x;
    r = reduce(x, &q);
    return q == 0 ? ksin(r) : q == 1 ? kcos(r) : q == 2 ? -ksin(r) : -kcos(r);
}

double cos(double x)
{
    int q;
    double r;
    if (x != x || x - x != 0.0) return x - x;
    r = reduce(x, &q);
    return q == 0 ? kcos(r) : q == 1 ? -ksin(r) : q == 2 ? -kcos(r) : ksin(r);
}

void sincos(double x, double *s, double *c); /* GNU: gcc turns sin(x) and cos(x) into one sincos call */
void sincos(double x, double *s, double *c)
{
    *s = sin(x);
    *c = cos(x);
}

double pow(double x, double y)
{
    double result = 1.0, base = x;
    unsigned long n;
    if (y != floor(y) || fabs(y) > 1024.0) return NAN; /* integer exponents only */
    n = (unsigned long)fabs(y);
    while (n > 0) {
        if (n & 1UL) result *= base;
        base *= base;
        n >>= 1;
    }
    return y < 0 ? 1.0 / result : result;
}
