/* The heligear equations for LANES cases at once, in C: the batch that a
 * sweep integrates, written the way a C programmer would for a vectorising
 * compiler. Structure of arrays (`y[entry][lane]`), the excitation of each
 * lane tabulated on the RK4 half-step grid of one mesh period, every
 * right-hand-side operation a loop over lanes. The lanes are the base case
 * of params.h with pitch-error scales 1, 2, ..., LANES (so that they differ
 * and the teeth of some separate).
 *
 * Built by run.sh twice: `-O3 -march=native` (IEEE arithmetic, the same
 * operations as heligear), and with `-ffast-math` added (the compiler may
 * reassociate and fuse, so it is not the same arithmetic: a bound, not a
 * peer). Prints ns per RK4 step per case: the median and the fastest of
 * repeated whole runs (transient and record, with the torsional
 * acceleration's online sums over the record as heligear's summary path
 * keeps them). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "params.h"

#ifndef LANES
#define LANES 16
#endif
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define G (2 * SPP)

/* Per lane: stiffness, error, error rate at each half step, e'' at each step. */
static double tk[G + 1][LANES], te[G + 1][LANES], ted[G + 1][LANES], tea[SPP][LANES];
static double er[LANES];
static double cb, sb, inv_mp, inv_mg, inv_me, fm, omega, h;

static void table(void) {
    for (int l = 0; l < LANES; l++) er[l] = ER * (l + 1);
    for (int j = 0; j <= G; j++) {
        double phase = 2.0 * M_PI * (j % G) / G;
        double k = KM;
        for (int n = 0; n < NH; n++) k += AC[n] * cos((n + 1) * phase) + AS[n] * sin((n + 1) * phase);
        for (int l = 0; l < LANES; l++) {
            tk[j][l] = k;
            te[j][l] = E0 + er[l] * sin(phase + PHI);
            ted[j][l] = er[l] * omega * cos(phase + PHI);
            if (j < G && j % 2 == 0) tea[j / 2][l] = -er[l] * omega * omega * sin(phase + PHI);
        }
    }
}

typedef double lane[LANES];

static inline void rhs(int j, const lane *y, lane *a, lane *d_out) {
    for (int l = 0; l < LANES; l++) {
        double d = (y[4][l] - y[0][l] + y[1][l] - te[j][l]) * cb + (y[2][l] - y[3][l]) * sb;
        double r = (y[9][l] - y[5][l] + y[6][l] - ted[j][l]) * cb + (y[7][l] - y[8][l]) * sb;
        double lo = -HB > d ? -HB : d;
        double c = HB < lo ? HB : lo;
        double f = tk[j][l] * (d - c) + CM * r;
        double fy = f * cb, fz = f * sb;
        a[0][l] = (fy - CPY * y[5][l] - KPY * y[0][l]) * inv_mp;
        a[1][l] = (-fy - CGY * y[6][l] - KGY * y[1][l]) * inv_mg;
        a[2][l] = (-fz - CPZ * y[7][l] - KPZ * y[2][l]) * inv_mp;
        a[3][l] = (fz - CGZ * y[8][l] - KGZ * y[3][l]) * inv_mg;
        a[4][l] = (fm - fy) * inv_me;
        if (d_out) (*d_out)[l] = d;
    }
}

static inline void stage(const lane *y, const lane *v, const lane *a, double w, lane *out) {
    for (int i = 0; i < 5; i++)
        for (int l = 0; l < LANES; l++) {
            out[i][l] = y[i][l] + v[5 + i][l] * w;
            out[5 + i][l] = y[5 + i][l] + a[i][l] * w;
        }
}

static void step(int p, lane *y, lane *a1) {
    lane a2[5], a3[5], a4[5], y2[10], y3[10], y4[10];
    rhs(2 * p, y, a1, NULL);
    stage(y, y, a1, 0.5 * h, y2);
    rhs(2 * p + 1, y2, a2, NULL);
    stage(y, y2, a2, 0.5 * h, y3);
    rhs(2 * p + 1, y3, a3, NULL);
    stage(y, y3, a3, h, y4);
    rhs(2 * p + 2, y4, a4, NULL);
    double w = h / 6.0;
    for (int i = 0; i < 5; i++)
        for (int l = 0; l < LANES; l++) {
            y[i][l] += (y[5 + i][l] + (y2[5 + i][l] + y3[5 + i][l]) * 2.0 + y4[5 + i][l]) * w;
            y[5 + i][l] += (a1[i][l] + (a2[i][l] + a3[i][l]) * 2.0 + a4[i][l]) * w;
        }
}

/* One batch: transient, record; returns the torsional RMS of lane 0, g. */
static double run(void) {
    lane y[10], a1[5];
    memset(y, 0, sizeof y);
    double fz = fm * sb / cb;
    for (int l = 0; l < LANES; l++) {
        y[0][l] = fm / KPY; y[1][l] = -fm / KGY; y[2][l] = -fz / KPZ; y[3][l] = fz / KGZ;
        double delta = HB + fm / cb / KM;
        y[4][l] = (delta - (y[2][l] - y[3][l]) * sb) / cb + y[0][l] - y[1][l] + te[0][l];
    }
    for (int period = 0; period < TRANSIENT; period++)
        for (int p = 0; p < SPP; p++) step(p, y, a1);
    lane s1, s2;
    memset(s1, 0, sizeof s1);
    memset(s2, 0, sizeof s2);
    for (int period = 0; period < RECORDED; period++)
        for (int p = 0; p < SPP; p++) {
            step(p, y, a1);
            for (int l = 0; l < LANES; l++) {
                double v = a1[4][l] - tea[p][l];
                s1[l] += v;
                s2[l] += v * v;
            }
        }
    double n = (double)SPP * RECORDED, m = s1[0] / n;
    return sqrt(s2[0] / n - m * m) / 9.80665;
}

static int cmp(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    int reps = argc > 1 ? atoi(argv[1]) : 7;
    if (reps > 64) reps = 64;
    cb = cos(BETA_B); sb = sin(BETA_B);
    inv_mp = 1.0 / MP; inv_mg = 1.0 / MG;
    inv_me = RBP * RBP / IP + RBG * RBG / IG;
    fm = TP / RBP;
    omega = 2.0 * M_PI * ZP * RPM / 60.0;
    h = 60.0 / (ZP * RPM) / SPP;
    table();
    double ns[64], rms = 0;
    long steps = (long)SPP * (TRANSIENT + RECORDED) * LANES;
    for (int r = 0; r < reps; r++) {
        struct timespec a, b;
        clock_gettime(CLOCK_MONOTONIC, &a);
        rms = run();
        clock_gettime(CLOCK_MONOTONIC, &b);
        ns[r] = ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / steps;
    }
    qsort(ns, reps, sizeof(double), cmp);
    printf("{\"lanes\": %d, \"ns_per_step_per_case_median\": %.2f, \"ns_per_step_per_case_min\": %.2f, \"torsional_rms_g_lane0\": %.12g}\n",
           LANES, ns[reps / 2], ns[0], rms);
    return 0;
}
