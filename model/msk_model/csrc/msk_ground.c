/* msk_ground.c: the ground springs of Anderson & Pandy (1999), eqs. 1-3
 * (docs/decisions/0004-ground-springs.md): five exponential spring-dampers under each foot,
 * vertical force eq. 1 (no pulling unless ModelOptions.ground_can_pull), linear horizontal
 * springs eqs. 2-3 to anchors that slide at the friction limit. The anchors are the act
 * states of the ground actuator. Here: the laws, and the forces of the state itself; the
 * forces of one implicit step are msk_damping.c's.
 */
#include "msk_internal.h"

ground_params msk_ground_params(const mjModel* m) {
  const mjtNum* g = core(m) + MSK_C_GROUND;
  ground_params p = {g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8], g[9],
                     core(m)[MSK_C_GROUND_PULL] != 0.0};
  return p;
}

/* eq. 1's gate: the vertical damping fades in near the ground */
double msk_ground_gate(const mjModel* m, const ground_params* p, double y) {
  return 1.0 / (1.0 + p->dga * exp_clamped(m, p->dgb * (y - p->g0)));
}

/* eq. 1's elastic part */
double msk_ground_elastic(const mjModel* m, const ground_params* p, double y) {
  return p->ga * exp_clamped(m, -p->gb * (y - p->y0));
}

void msk_record_spring(mjData* d, int s, double x0, double z0, const double f[3]) {
  d->userdata[MSK_U_ANCHOR + 2 * s] = x0;
  d->userdata[MSK_U_ANCHOR + 2 * s + 1] = z0;
  for (int r = 0; r < 3; r++) d->userdata[MSK_U_GRF + 3 * s + r] = f[r];
}

/* The forces of the state itself, at the velocities it has: the continuous-time equations
 * of motion (userdata[MSK_U_STATE_FORCES] = 1: statics, a reference ODE), and the step with
 * explicit dampers (ModelOptions.implicit_ground_damping=False). */
void msk_ground_explicit(const mjModel* m, mjData* d) {
  const mjtNum* c = core(m);
  ground_params p = msk_ground_params(m);
  int nspring = (int)c[MSK_C_NSPRING];
  int gadr = m->actuator_actadr[(int)c[MSK_C_GROUNDACT]];
  double fy_total = 0.0, fy_elastic = 0.0;
  for (int s = 0; s < nspring; s++) {
    int site = (int)c[MSK_C_SITES + s];
    const mjtNum* pos = d->site_xpos + 3 * site;
    mjtNum vel6[6];
    mj_objectVelocity(m, d, mjOBJ_SITE, site, vel6, 0);
    const mjtNum* v = vel6 + 3;
    double elastic = msk_ground_elastic(m, &p, pos[1]);
    double fy = elastic - p.cy * v[1] * msk_ground_gate(m, &p, pos[1]);
    fy_elastic += elastic;
    if (fy < 0.0 && !p.pull) fy = 0.0; /* the ground pushes, it does not hold the foot */
    /* eqs. 2-3: linear springs to anchors that slide at |F| = mu Fy */
    double x0 = d->act[gadr + 2 * s], z0 = d->act[gadr + 2 * s + 1];
    double fx = -p.kh * (pos[0] - x0) - p.ch * v[0];
    double fz = -p.kh * (pos[2] - z0) - p.ch * v[2];
    double lim = p.mu * (fy > 0.0 ? fy : 0.0);
    if (fabs(fx) > lim) {
      fx = copysign(lim, fx);
      x0 = pos[0] + (fx + p.ch * v[0]) / p.kh;
    }
    if (fabs(fz) > lim) {
      fz = copysign(lim, fz);
      z0 = pos[2] + (fz + p.ch * v[2]) / p.kh;
    }
    double f[3] = {fx, fy, fz};
    mjtNum torque[3] = {0.0, 0.0, 0.0};
    mjtNum point[3] = {pos[0], pos[1], pos[2]};
    mj_applyFT(m, d, f, torque, point, m->site_bodyid[site], d->qfrc_passive);
    msk_record_spring(d, s, x0, z0, f);
    fy_total += fy;
  }
  d->userdata[MSK_U_FY] = fy_total;
  d->userdata[MSK_U_FY_ELASTIC] = fy_elastic;
}

/* One spring's law at its point's velocity u (world frame): eqs. 1-3 with the friction
 * limit and no pulling, piecewise linear in u. Writes the force f and its derivative
 * K = df/du (K[r][q]: force component r, velocity component q). */
void msk_spring_law(const ground_params* p, double elastic, double cy, double sx,
                       double sz, const double u[3], double f[3], double K[3][3]) {
  for (int r = 0; r < 3; r++) K[r][0] = K[r][1] = K[r][2] = 0.0;
  f[1] = elastic - cy * u[1];
  if (p->pull || f[1] >= 0.0) K[1][1] = -cy;
  else f[1] = 0.0; /* the ground pushes, it does not hold the foot */
  double lim = 0.0, dlim = 0.0; /* the friction limit and its derivative in u[1] */
  if (f[1] > 0.0) {
    lim = p->mu * f[1];
    dlim = p->mu * K[1][1];
  }
  const double trial[2] = {sx - p->ch * u[0], sz - p->ch * u[2]};
  for (int k = 0; k < 2; k++) {
    int r = 2 * k; /* x, z */
    if (fabs(trial[k]) <= lim) {
      f[r] = trial[k];
      K[r][r] = -p->ch;
    } else { /* at the limit: the anchor slides */
      double sgn = trial[k] >= 0.0 ? 1.0 : -1.0;
      f[r] = sgn * lim;
      K[r][1] = sgn * dlim;
    }
  }
}

/* The anchors: act_dot = (target - anchor) / dt, so one Euler step lands each anchor
 * where the last force evaluation slid it (userdata MSK_U_ANCHOR). */
mjtNum msk_anchor_dyn(const mjModel* m, const mjData* d, int id) {
  int adr = m->actuator_actadr[id];
  int n = m->actuator_actnum[id];
  double dt = m->opt.timestep;
  for (int j = 0; j < n; j++)
    d->act_dot[adr + j] = (d->userdata[MSK_U_ANCHOR + j] - d->act[adr + j]) / dt;
  return d->act_dot[adr + n - 1];
}
