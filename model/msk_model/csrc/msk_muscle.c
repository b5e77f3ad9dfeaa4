/* msk_muscle.c: the musculotendon actuators of Anderson & Pandy (1999), eqs. 6-7
 * (docs/decisions/0005-muscle-model.md, 0017-muscle-curves.md).
 *
 * Each muscle actuator's act is [a, F]: activation and musculotendon force (the tendon
 * force; the actuator force is gain * F with gain -1: a tendon pulls). act_dot is chosen
 * so that one Euler step of act gives an exact update of the activation and a linearly
 * implicit (Rosenbrock-Euler) update of the stiff force state. The actuators are actearly:
 * the step applies the force one step ahead, which msk_muscle_applied_force also gives the
 * ground's implicit step (docs/decisions/0042-early-muscle-force.md).
 */
#include "msk_internal.h"

/* ---------------------------- muscle curves ------------------------------ */

MSK_API double msk_fl(const mjModel* m, double ln) {
  double w = core(m)[MSK_C_CURVES + 0];
  double x = (ln - 1.0) / w;
  return exp(-x * x);
}

MSK_API double msk_fpe(const mjModel* m, double ln) {
  const mjtNum* c = core(m) + MSK_C_CURVES;
  double k = c[1], e0 = c[2];
  if (ln <= 1.0) return 0.0;
  return (exp(k * (ln - 1.0) / e0) - 1.0) / (exp(k) - 1.0);
}

/* force-velocity: v normalized by vmax, lengthening positive */
MSK_API double msk_fv(const mjModel* m, double v) {
  const mjtNum* c = core(m) + MSK_C_CURVES;
  double A = c[3], fecc = c[4], cc = c[5];
  if (v <= -1.0) return 0.0;
  if (v <= 0.0) return (1.0 + v) / (1.0 - v / A);
  return (fecc * v + cc) / (v + cc);
}

/* inverse of msk_fv, extended linearly outside (0, f_hi] so that it is
 * defined for every force ratio */
MSK_API double msk_fv_inv(const mjModel* m, double f) {
  const mjtNum* c = core(m) + MSK_C_CURVES;
  double A = c[3], fecc = c[4], cc = c[5];
  if (f < 0.0) return -1.0 + f * (1.0 + 1.0 / A);
  if (f <= 1.0) return (f - 1.0) / (1.0 + f / A);
  double fhi = fecc - 0.05 * (fecc - 1.0);
  if (f <= fhi) return cc * (f - 1.0) / (fecc - f);
  double vhi = cc * (fhi - 1.0) / (fecc - fhi);
  double slope = cc * (fecc - 1.0) / ((fecc - fhi) * (fecc - fhi));
  return vhi + slope * (f - fhi);
}

/* fibre length and cos(pennation) for tendon force F and musculotendon
 * length lmt; the fibre keeps a constant width l0 sin(alpha0) (Figure 5) */
MSK_API void msk_fiber_state(const mjModel* m, int id, double F, double lmt,
                             double* lm, double* cos_alpha) {
  const mjtNum* p = m->actuator_dynprm + id * mjNDYN;
  double f0 = p[MSK_P_F0], l0 = p[MSK_P_L0], lst = p[MSK_P_LST];
  double kt = f0 / (p[MSK_P_EPS0] * lst);
  double lt = lst + (F > 0.0 ? F / kt : 0.0);
  double w = l0 * sin(p[MSK_P_PENN]);
  double along = lmt - lt;
  double floor_along = 0.05 * l0;
  if (along < floor_along) along = floor_along;
  double l = sqrt(along * along + w * w);
  *lm = l;
  *cos_alpha = along / l;
}

/* derivative of msk_fv_inv */
static double fv_inv_slope(const mjModel* m, double f) {
  const mjtNum* c = core(m) + MSK_C_CURVES;
  double A = c[3], fecc = c[4], cc = c[5];
  if (f < 0.0) return 1.0 + 1.0 / A;
  if (f <= 1.0) { double q = 1.0 + f / A; return (1.0 + 1.0 / A) / (q * q); }
  double fhi = fecc - 0.05 * (fecc - 1.0);
  double x = fecc - (f <= fhi ? f : fhi);
  return cc * (fecc - 1.0) / (x * x);
}

/* dF/dt of eq. 6 and (if slope) its derivative with respect to F, holding the
 * fibre geometry fixed (the tendon's own stretch moves the fibre by F/kT only) */
static double force_rate(const mjModel* m, int id, double a, double F, double lmt,
                         double vmt, double* slope) {
  const mjtNum* p = m->actuator_dynprm + id * mjNDYN;
  double f0 = p[MSK_P_F0], l0 = p[MSK_P_L0], lst = p[MSK_P_LST];
  double vmax = p[MSK_P_VMAX];
  double kt = f0 / (p[MSK_P_EPS0] * lst);
  double lm, ca;
  msk_fiber_state(m, id, F, lmt, &lm, &ca);
  double ln = lm / l0;
  double afl = a * msk_fl(m, ln);
  if (afl < 1e-3) afl = 1e-3;
  double fm = (F > 0.0 ? F : 0.0) / ca;  /* fibre force */
  double fv = (fm / f0 - msk_fpe(m, ln)) / afl;
  double vm = msk_fv_inv(m, fv) * vmax; /* fibre velocity, lengthening + */
  double vt = vmt - vm / ca;            /* tendon stretch rate */
  double rate = kt * vt;
  if (F <= 0.0 && rate < 0.0) {
    if (slope) *slope = 0.0;
    return 0.0; /* a slack tendon pushes nothing */
  }
  if (slope) *slope = -kt * vmax * fv_inv_slope(m, fv) / (ca * ca * f0 * afl);
  return rate;
}

MSK_API double msk_force_rate(const mjModel* m, int id, double a, double F,
                              double lmt, double vmt) {
  return force_rate(m, id, a, F, lmt, vmt, NULL);
}

MSK_API double msk_force_rate_slope(const mjModel* m, int id, double a, double F,
                                    double lmt, double vmt) {
  double slope;
  force_rate(m, id, a, F, lmt, vmt, &slope);
  return slope;
}

/* force in isometric equilibrium (fibre velocity zero) at activation a */
MSK_API double msk_isometric_force(const mjModel* m, int id, double a, double lmt) {
  const mjtNum* p = m->actuator_dynprm + id * mjNDYN;
  double f0 = p[MSK_P_F0], l0 = p[MSK_P_L0];
  /* residual r(F) = F - cos(alpha) F0 (a fl + fpe) is increasing in F */
  double lo = 0.0, hi = 4.0 * f0;
  for (int it = 0; it < 80; it++) {
    double F = 0.5 * (lo + hi);
    double lm, ca;
    msk_fiber_state(m, id, F, lmt, &lm, &ca);
    double ln = lm / l0;
    double afl = a * msk_fl(m, ln);
    if (afl < 1e-3) afl = 1e-3; /* the floor force_rate applies, so this is a rest point */
    double r = F - ca * f0 * (afl + msk_fpe(m, ln));
    if (r > 0.0) hi = F; else lo = F;
  }
  return 0.5 * (lo + hi);
}

/* ------------------------------- eqs. 6-7 --------------------------------- */

/* the activation and force of muscle id one step ahead of the state (eqs. 6-7) */
static void muscle_update(const mjModel* m, const mjData* d, int id, double* a_next,
                          double* F_next) {
  const mjtNum* p = m->actuator_dynprm + id * mjNDYN;
  int adr = m->actuator_actadr[id];
  double dt = m->opt.timestep;
  double a = d->act[adr], F = d->act[adr + 1];
  double u = clamp(d->ctrl[id], 0.0, 1.0);
  double amin = p[MSK_P_AMIN];

  /* eq. 7: adot = (u^2 - u a)/tau_rise + (u - a)/tau_fall, linear in a;
   * the update is implicit (unconditionally stable) and kept in [amin, 1] */
  double k = u / p[MSK_P_TRISE] + 1.0 / p[MSK_P_TFALL];
  double b = u * u / p[MSK_P_TRISE] + u / p[MSK_P_TFALL];
  double a_new = clamp((a + dt * b) / (1.0 + dt * k), amin, 1.0);

  /* eq. 6, linearly implicit in F: F+ = F + dt f / (1 - dt df/dF) */
  double lmt = d->actuator_length[id], vmt = d->actuator_velocity[id];
  double J;
  double f = force_rate(m, id, a_new, F, lmt, vmt, &J);
  double F_new = F + dt * f;
  if (p[MSK_P_IMPLICIT] != 0.0 && J < 0.0) F_new = F + dt * f / (1.0 - dt * J);
  if (F_new < 0.0) F_new = 0.0;
  *a_next = a_new;
  *F_next = F_new;
}

/* the update of muscle id, computed once per set of inputs: the ground's implicit step
 * asks for it in the passive stage and the actuation stage reuses it. The inputs are
 * compared bit for bit, so a caller that changes ctrl, act or the step between the stages
 * (mjd_transitionFD skips the passive stage) gets a fresh update; a NaN never matches.
 * The model's parameters are not in the key: nothing here edits actuator_dynprm in place,
 * and a caller that did would have to clear the mjData's userdata. */
static void muscle_next(const mjModel* m, const mjData* d, int id, double* a_next,
                        double* F_next) {
  int i = id - (int)core(m)[MSK_C_MUSCLE0];
  if (i < 0 || i >= MSK_MAX_MUSCLE) {
    muscle_update(m, d, id, a_next, F_next);
    return;
  }
  int adr = m->actuator_actadr[id];
  const double key[6] = {d->act[adr], d->act[adr + 1], d->ctrl[id], d->actuator_length[id],
                         d->actuator_velocity[id], m->opt.timestep};
  mjtNum* row = d->userdata + MSK_U_MUSCLE_NEXT + MSK_MUSCLE_NEXT_ROW * i;
  int same = 1;
  for (int k = 0; k < 6; k++) same &= row[k] == key[k];
  if (!same) {
    muscle_update(m, d, id, &row[6], &row[7]);
    for (int k = 0; k < 6; k++) row[k] = key[k];
  }
  *a_next = row[6];
  *F_next = row[7];
}

/* in statics (MSK_U_STATE_FORCES) an early muscle applies the state's own force */
static int applies_state_force(const mjModel* m, const mjData* d, int id) {
  return m->actuator_actearly[id] && d->userdata[MSK_U_STATE_FORCES] != 0.0;
}

mjtNum msk_muscle_dyn(const mjModel* m, const mjData* d, int id) {
  int adr = m->actuator_actadr[id];
  double dt = m->opt.timestep;
  double a_new, F_new;
  muscle_next(m, d, id, &a_new, &F_new);
  mjtNum* adot = d->act_dot + adr;
  adot[0] = (a_new - d->act[adr]) / dt;
  adot[1] = applies_state_force(m, d, id) ? 0.0 : (F_new - d->act[adr + 1]) / dt;
  return adot[1];
}

double msk_muscle_applied_force(const mjModel* m, const mjData* d, int id) {
  int adr = m->actuator_actadr[id];
  double F = d->act[adr + 1];
  if (!m->actuator_actearly[id] || applies_state_force(m, d, id)) return F;
  double a_new, F_new;
  muscle_next(m, d, id, &a_new, &F_new);
  /* MuJoCo's next activation of an Euler step, act + dt act_dot, to the bit */
  double dt = m->opt.timestep;
  return F + ((F_new - F) / dt) * dt;
}
