/* A 1 kHz plant loop calling the generated 100 Hz controller.
 *
 * The plant is the nominal linear yaw model of Zhao & Han (x = [phi; r], eq 23 with
 * theta = 0: A0, B0 and the yaw-torque disturbance input B_w0 = [0; 1]), integrated with
 * the classical fourth-order Runge-Kutta step at PLANT_DT = 1 ms. Every
 * AHINF_SAMPLE_TIME / PLANT_DT plant steps (10 for T_s = 10 ms) the controller samples
 * x, computes u and the input is held until the next sample (zero-order hold). The
 * scenario is the paper's Section IV: phi_d = 20 from t = 0, disturbance 5 on
 * 3 s <= t <= 4 s, 10 s.
 *
 * Prints one CSV row per controller sample: t, phi, r, u.
 * Build (see README.md): make, or
 *   adaptive-hinf export design.json --out build --sample-time 0.01 &&
 *   cc -std=c99 -O2 -Wall -Wextra -Werror -pedantic -Ibuild main.c build/ahinf.c -lm -o build/yaw_loop
 */
#include <stdio.h>

#include "ahinf.h"

#if AHINF_N_STATES != 2 || AHINF_N_INPUTS != 1 || AHINF_N_OUTPUTS != 1
#error "this example simulates the yaw plant: export a design with n = 2, m = 1, p = 1"
#endif

#define PLANT_DT 0.001 /* s: the plant loop runs at 1 kHz */
#define T_END 10.0     /* s */
#define PHI_REF 20.0   /* phi_d */

/* nominal yaw plant (paper_yaw_system(): A0, B0, B_w0) */
static const double A0[2][2] = {{0.0, 1.0}, {-3.33, -1.38}};
static const double B0[2] = {0.0, 72.32};
static const double BW0[2] = {0.0, 1.0};

static double disturbance(double t)
{
    return (t >= 3.0 && t <= 4.0) ? 5.0 : 0.0;
}

static void derivative(const double x[2], double u, double w, double dx[2])
{
    int i;
    for (i = 0; i < 2; ++i) {
        dx[i] = A0[i][0] * x[0] + A0[i][1] * x[1] + B0[i] * u + BW0[i] * w;
    }
}

/* one RK4 step of length PLANT_DT from time t, input u held */
static void rk4_step(double t, double x[2], double u)
{
    double k1[2], k2[2], k3[2], k4[2], tmp[2];
    int i;
    derivative(x, u, disturbance(t), k1);
    for (i = 0; i < 2; ++i) tmp[i] = x[i] + 0.5 * PLANT_DT * k1[i];
    derivative(tmp, u, disturbance(t + 0.5 * PLANT_DT), k2);
    for (i = 0; i < 2; ++i) tmp[i] = x[i] + 0.5 * PLANT_DT * k2[i];
    derivative(tmp, u, disturbance(t + 0.5 * PLANT_DT), k3);
    for (i = 0; i < 2; ++i) tmp[i] = x[i] + PLANT_DT * k3[i];
    derivative(tmp, u, disturbance(t + PLANT_DT), k4);
    for (i = 0; i < 2; ++i) {
        x[i] += PLANT_DT / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

int main(void)
{
    ahinf_state ctrl;
    ahinf_real xs[AHINF_N_STATES], ref[AHINF_N_OUTPUTS], us[AHINF_N_INPUTS];
    double x[2] = {0.0, 0.0}, u = 0.0;
    const long steps = (long)(T_END / PLANT_DT + 0.5);
    const long every = (long)(AHINF_SAMPLE_TIME / PLANT_DT + 0.5);
    long k;

    if (every < 1 || (double)every * PLANT_DT - AHINF_SAMPLE_TIME > 1e-12
        || AHINF_SAMPLE_TIME - (double)every * PLANT_DT > 1e-12) {
        fprintf(stderr, "the controller's T_s = %g s is not a multiple of %g s\n",
                AHINF_SAMPLE_TIME, PLANT_DT);
        return 1;
    }
    ahinf_init(&ctrl);
    printf("t,phi,r,u\n");
    for (k = 0; k < steps; ++k) {
        const double t = (double)k * PLANT_DT;
        if (k % every == 0) { /* controller sample: 100 Hz */
            xs[0] = (ahinf_real)x[0];
            xs[1] = (ahinf_real)x[1];
            ref[0] = (ahinf_real)PHI_REF;
            if (ahinf_step(&ctrl, xs, ref, us) != AHINF_OK) {
                fprintf(stderr, "non-finite measurement at t = %g s\n", t);
                return 1;
            }
            u = (double)us[0];
            printf("%.17g,%.17g,%.17g,%.17g\n", t, x[0], x[1], u);
        }
        rk4_step(t, x, u); /* plant: 1 kHz, u held */
    }
    return 0;
}
