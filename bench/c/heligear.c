/* The heligear equations (docs/model/02-equations.md) in plain C, fixed-step RK4,
 * for the ns/step comparison. Parameters come from params.h, which run.sh
 * generates from `heligear params CONFIG --json`.
 *
 * Mode "table" (default): stiffness and pitch error tabulated on the RK4
 * half-step grid of one mesh period, as heligear does. Mode "trig": the
 * Fourier series and the sinusoid evaluated at every stage.
 *
 * Prints ns per RK4 step (median of repeated whole cases) and the torsional
 * RMS of the record, g. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "params.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

typedef struct { double k, e, ed; } Ex;

static double cb, sb, inv_mp, inv_mg, inv_me, fm, omega, h;

static Ex excitation(double phase) {
    Ex x;
    x.k = KM;
    for (int n = 0; n < NH; n++) {
        double a = (n + 1) * phase;
        x.k += AC[n] * cos(a) + AS[n] * sin(a);
    }
    x.e = E0 + ER * sin(phase + PHI);
    x.ed = ER * omega * cos(phase + PHI);
    return x;
}

static inline void rhs(const Ex *x, const double *y, double *dy) {
    double d = (y[4] - y[0] + y[1] - x->e) * cb + (y[2] - y[3]) * sb;
    double r = (y[9] - y[5] + y[6] - x->ed) * cb + (y[7] - y[8]) * sb;
    double c = d < -HB ? -HB : (d > HB ? HB : d);
    double f = x->k * (d - c) + CM * r;
    double fy = f * cb, fz = f * sb;
    for (int i = 0; i < 5; i++) dy[i] = y[5 + i];
    dy[5] = (fy - CPY * y[5] - KPY * y[0]) * inv_mp;
    dy[6] = (-fy - CGY * y[6] - KGY * y[1]) * inv_mg;
    dy[7] = (-fz - CPZ * y[7] - KPZ * y[2]) * inv_mp;
    dy[8] = (fz - CGZ * y[8] - KGZ * y[3]) * inv_mg;
    dy[9] = (fm - fy) * inv_me;
}

static void rk4(const Ex *x0, const Ex *x1, const Ex *x2, double *y, double *k1) {
    double k2[10], k3[10], k4[10], t[10];
    rhs(x0, y, k1);
    for (int i = 0; i < 10; i++) t[i] = y[i] + k1[i] * (0.5 * h);
    rhs(x1, t, k2);
    for (int i = 0; i < 10; i++) t[i] = y[i] + k2[i] * (0.5 * h);
    rhs(x1, t, k3);
    for (int i = 0; i < 10; i++) t[i] = y[i] + k3[i] * h;
    rhs(x2, t, k4);
    for (int i = 0; i < 10; i++) y[i] += (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (h / 6.0);
}

static double run_case(int trig, double *acc) {
    int grid = 2 * SPP;
    Ex *table = malloc(sizeof(Ex) * (grid + 1));
    for (int j = 0; j <= grid; j++) table[j] = excitation(2.0 * M_PI * (j % grid) / grid);
    double y[10] = {0}, k1[10];
    double fz = fm * sb / cb;
    y[0] = fm / KPY; y[1] = -fm / KGY; y[2] = -fz / KPZ; y[3] = fz / KGZ;
    double delta = HB + fm / cb / KM;
    y[4] = (delta - (y[2] - y[3]) * sb) / cb + y[0] - y[1] + table[0].e;
    long n = 0;
    for (int period = 0; period < TRANSIENT + RECORDED; period++) {
        for (int p = 0; p < SPP; p++) {
            if (trig) {
                double t = ((double)period * SPP + p) * h;
                Ex a = excitation(omega * t), b = excitation(omega * (t + 0.5 * h)), c = excitation(omega * (t + h));
                rk4(&a, &b, &c, y, k1);
            } else {
                rk4(&table[2 * p], &table[2 * p + 1], &table[2 * p + 2], y, k1);
            }
            if (period >= TRANSIENT)
                acc[n++] = k1[9] + ER * omega * omega * sin(2.0 * M_PI * (2 * p) / grid + PHI);
        }
    }
    free(table);
    double mean = 0, var = 0;
    for (long i = 0; i < n; i++) mean += acc[i];
    mean /= n;
    for (long i = 0; i < n; i++) var += (acc[i] - mean) * (acc[i] - mean);
    return sqrt(var / n) / 9.80665;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    int trig = argc > 1 && strcmp(argv[1], "trig") == 0;
    int reps = argc > 2 ? atoi(argv[2]) : 7;
    cb = cos(BETA_B); sb = sin(BETA_B);
    inv_mp = 1.0 / MP; inv_mg = 1.0 / MG;
    inv_me = RBP * RBP / IP + RBG * RBG / IG;
    fm = TP / RBP;
    omega = 2.0 * M_PI * ZP * RPM / 60.0;
    h = 60.0 / (ZP * RPM) / SPP;
    double *acc = malloc(sizeof(double) * SPP * RECORDED);
    double ns[64], rms = 0;
    long steps = (long)SPP * (TRANSIENT + RECORDED);
    if (reps > 64) reps = 64;
    for (int r = 0; r < reps; r++) {
        struct timespec a, b;
        clock_gettime(CLOCK_MONOTONIC, &a);
        rms = run_case(trig, acc);
        clock_gettime(CLOCK_MONOTONIC, &b);
        ns[r] = ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / steps;
    }
    qsort(ns, reps, sizeof(double), cmp);
    printf("{\"mode\": \"%s\", \"ns_per_step_median\": %.1f, \"ns_per_step_min\": %.1f, \"torsional_rms_g\": %.15g}\n",
           trig ? "trig" : "table", ns[reps / 2], ns[0], rms);
    free(acc);
    return 0;
}
