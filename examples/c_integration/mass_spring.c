/* mass_spring.c: the exported hybrid controller (hybrid_controller.h/.c) against a plant
 * written here: a mass m on a spring k_e (the 1-DOF contact of rigid-1dof*, thesis 2.35),
 *     m xddot = F + F_ext,   F_ext = -k_e (x - x_rest),
 * advanced EXACTLY under the command held over each sample (zero-order hold: the closed
 * form of the harmonic oscillator, no numerical integration), with a sensor delay of
 * HC_DELAY_SAMPLES samples.  The mass, the stiffness and the sample time are the ones the
 * library was generated with (HC_PARAM_M, HC_K_E, HC_SAMPLE_TIME).
 *
 * Prints, once per switching period, the change of the plant state over the period,
 * |z(k delta) - z((k-1) delta)|: for a loop that converges it decays like rho(Phi)^k
 * (HC_RHO_PHI, the spectral radius of the lifted one-period map), and the observed rate.
 *
 * Build (after `hybrid-opt export rigid-1dof-pd ... --out hc`):
 *     cc -std=c99 -O2 -Ihc mass_spring.c hc/hybrid_controller.c -lm -o mass_spring
 * Usage: ./mass_spring [PERIODS]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "hybrid_controller.h"

#define X_REST 0.0 /* rest position of the environment's spring */
#define X_INIT 0.0 /* start at rest here */

/* one sample of the mass-spring under the held force u: exact solution */
static void plant_step(double* x, double* v, double u, double m, double k, double T) {
  double w = sqrt(k / m), c = cos(w * T), s = sin(w * T);
  double xe = X_REST + u / k; /* equilibrium under u */
  double dx = *x - xe;
  *x = xe + dx * c + *v / w * s;
  *v = -dx * w * s + *v * c;
}

int main(int argc, char** argv) {
  long periods = argc > 1 ? atol(argv[1]) : 40;
  const double m = HC_PARAM_M, k = HC_K_E, T = HC_SAMPLE_TIME;
  hc_params_t par;
  hc_state_t st;
  hc_output_t out;
  hc_measurement_t ring[HC_DELAY_SAMPLES + 1];
  double x = X_INIT, v = 0.0, x_prev = X_INIT, v_prev = 0.0, first = 0.0, last = 0.0;
  long p, i, head = 0, n_rate = 0;
  if (!(k > 0.0)) {
    fprintf(stderr, "mass_spring: needs a library exported with k_e > 0 (got %g)\n", k);
    return 2;
  }
  hc_default_params(&par);
  if (hc_init(&st, &par) != HC_OK) return 1;
  for (i = 0; i <= HC_DELAY_SAMPLES; ++i) { /* the sensor starts with the state at rest */
    ring[i].position[0] = x;
    ring[i].velocity[0] = v;
    ring[i].force[0] = -k * (x - X_REST);
  }
  printf("# model %s, T_s = %g s, period %d samples, delay %d samples, rho(Phi) = %.10g\n",
         HC_MODEL, T, HC_PERIOD_SAMPLES, HC_DELAY_SAMPLES, HC_RHO_PHI);
  printf("# period t_s x xdot change\n");
  for (p = 1; p <= periods; ++p) {
    for (i = 0; i < HC_PERIOD_SAMPLES; ++i) {
      hc_measurement_t now;
      now.position[0] = x;
      now.velocity[0] = v;
      now.force[0] = -k * (x - X_REST);
      ring[head] = now; /* the controller reads the oldest entry: HC_DELAY_SAMPLES old */
      head = (head + 1) % (HC_DELAY_SAMPLES + 1);
      if (hc_step(&st, &ring[head], &out) != HC_OK) return 1;
      plant_step(&x, &v, out.command[0], m, k, T);
    }
    {
      double change = sqrt((x - x_prev) * (x - x_prev) + (v - v_prev) * (v - v_prev));
      printf("%ld %.6f %.17g %.17g %.17g\n", p, p * HC_PERIOD_SAMPLES * T, x, v, change);
      if (p == 5) first = change;
      if (p >= 5 && change > 1e-12) { last = change; n_rate = p - 5; }
    }
    x_prev = x;
    v_prev = v;
  }
  if (n_rate > 0)
    printf("# observed rate per period %.6g (periods 5..%ld), rho(Phi) %.6g\n",
           pow(last / first, 1.0 / (double)n_rate), 5 + n_rate, HC_RHO_PHI);
  return 0;
}
