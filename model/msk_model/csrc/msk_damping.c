/* msk_damping.c: the ground springs' forces over one step of MuJoCo's semi-implicit Euler,
 * backward Euler in the springs' velocity terms (their dampers, the friction limit, the
 * no-pulling clip) together with the joint damping of eq. 5 that MuJoCo integrates
 * implicitly (docs/decisions/0006-integrator.md, 0020-stability.md).
 */
#include "msk_internal.h"

#include <string.h>

/* The generalized force of everything but the ground springs that MuJoCo's Euler step
 * applies: passive (joint damping and stiffness, ligaments: qfrc_passive so far), applied
 * and muscle forces (each the force the step applies: with actearly, that one step ahead;
 * docs/decisions/0042), less the bias (gravity, Coriolis; MuJoCo computes it only after
 * the passive forces). */
static void other_forces(const mjModel* m, mjData* d, mjtNum* f) {
  int nv = m->nv;
  mj_rne(m, d, 0, f);
  for (int i = 0; i < nv; i++) f[i] = d->qfrc_passive[i] + d->qfrc_applied[i] - f[i];
  const mjtNum* c = core(m);
  int nmus = (int)c[MSK_C_NMUSCLE], mus0 = (int)c[MSK_C_MUSCLE0];
  for (int id = mus0; id < mus0 + nmus; id++) {
    double force = m->actuator_gainprm[id * mjNGAIN] * msk_muscle_applied_force(m, d, id);
    if (force == 0.0) continue;
    int adr = d->moment_rowadr[id];
    for (int k = 0; k < d->moment_rownnz[id]; k++)
      f[d->moment_colind[adr + k]] += d->actuator_moment[adr + k] * force;
  }
}

/* the dofs that move body b, root first; returns their number */
static int body_chain(const mjModel* m, int b, int* z) {
  while (b > 0 && m->body_dofnum[b] == 0) b = m->body_parentid[b];
  if (b <= 0) return 0;
  int n = 0;
  for (int i = m->body_dofadr[b] + m->body_dofnum[b] - 1; i >= 0; i = m->dof_parentid[i])
    z[n++] = i;
  for (int a = 0; a < n / 2; a++) { int t = z[a]; z[a] = z[n - 1 - a]; z[n - 1 - a] = t; }
  return n;
}

#define MSK_GROUND_NEWTON 8  /* most Newton steps of the implicit ground step */
#define MSK_GROUND_TOL 1e-6  /* N: converged once no spring law is further from its model */
#define MSK_GROUND_UPDATE 3  /* most springs whose law changed, for a low-rank Newton update */

/* spring s's Jacobian rows (x, y, z; gn entries each) */
static inline const mjtNum* spring_rows(const ground_set* w, int s) {
  int g = w->sg[s];
  return w->J + w->goff[g] + 3 * w->sk[s] * w->gn[g];
}

/* u = J_s v for spring s */
static void spring_velocity(const ground_set* w, int s, const mjtNum* v, double u[3]) {
  int n = w->gn[w->sg[s]];
  const mjtNum* row = spring_rows(w, s);
  const int* zg = w->gz + w->sg[s] * w->nv;
  u[0] = u[1] = u[2] = 0.0;
  for (int a = 0; a < w->sn[s]; a++) {
    double va = v[zg[a]];
    u[0] += row[a] * va;
    u[1] += row[n + a] * va;
    u[2] += row[2 * n + a] * va;
  }
}

/* out += scale J_s' f for spring s */
static void spring_force_add(const ground_set* w, int s, const double f[3], double scale,
                             mjtNum* out) {
  if (f[0] == 0.0 && f[1] == 0.0 && f[2] == 0.0) return;
  int n = w->gn[w->sg[s]];
  const mjtNum* row = spring_rows(w, s);
  const int* zg = w->gz + w->sg[s] * w->nv;
  double f0 = scale * f[0], f1 = scale * f[1], f2 = scale * f[2];
  for (int a = 0; a < w->sn[s]; a++)
    out[zg[a]] += f0 * row[a] + f1 * row[n + a] + f2 * row[2 * n + a];
}

/* everything one implicit ground step works with */
typedef struct {
  ground_set w;
  ground_params p;
  int nspring, gadr, tree, dense;
  mjtNum* jac;
  mjtNum *lo, *up; /* the last assembled matrix, factored */
  mjtNum* A;       /* dense, for pivoted elimination */
  mjtNum *S, *C, *diag, *v, *g, *Z;
  double u[MSK_MAX_SPRING][3], f[MSK_MAX_SPRING][3], K[MSK_MAX_SPRING][3][3];
  double K1[MSK_MAX_SPRING][3][3]; /* the laws' derivatives in (lo, up) */
} ground_step;

/* the parameters and the working arrays, on d's stack (marked by the caller) */
static void step_alloc(const mjModel* m, mjData* d, ground_step* st) {
  const mjtNum* c = core(m);
  int nv = m->nv;
  st->p = msk_ground_params(m);
  st->nspring = (int)c[MSK_C_NSPRING];
  st->gadr = m->actuator_actadr[(int)c[MSK_C_GROUNDACT]];
  st->w.nv = nv;
  st->w.ng = 0;
  st->w.gz = mj_stackAllocInt(d, (size_t)st->nspring * nv);
  st->w.J = mj_stackAllocNum(d, (size_t)st->nspring * 3 * nv);
  st->jac = mj_stackAllocNum(d, 3 * nv);
  st->lo = mj_stackAllocNum(d, m->nC);
  st->up = mj_stackAllocNum(d, m->nC);
  st->A = mj_stackAllocNum(d, nv * nv);
  st->S = mj_stackAllocNum(d, nv * nv);
  st->C = mj_stackAllocNum(d, nv * nv);
  st->diag = mj_stackAllocNum(d, nv);
  st->v = mj_stackAllocNum(d, nv);
  st->g = mj_stackAllocNum(d, nv);
  st->Z = mj_stackAllocNum(d, (size_t)3 * MSK_GROUND_UPDATE * nv);
}

/* the springs in groups that share a chain of dofs, and where each group's rows go */
static void group_springs(const mjModel* m, ground_set* w, int nspring) {
  const mjtNum* c = core(m);
  int nv = w->nv;
  int z[MSK_MAX_NV];
  for (int s = 0; s < nspring; s++) {
    int n = body_chain(m, m->site_bodyid[(int)c[MSK_C_SITES + s]], z);
    int gi = 0;
    for (; gi < w->ng; gi++) {
      int k = 0, kmax = n < w->gn[gi] ? n : w->gn[gi];
      while (k < kmax && w->gz[gi * nv + k] == z[k]) k++;
      if (k == kmax) break;
    }
    if (gi == w->ng) { w->ng++; w->gn[gi] = 0; w->gns[gi] = 0; }
    if (n > w->gn[gi]) {
      for (int a = 0; a < n; a++) w->gz[gi * nv + a] = z[a];
      w->gn[gi] = n;
    }
    w->sg[s] = gi;
    w->sk[s] = w->gns[gi];
    w->sn[s] = n;
    w->gsp[gi][w->gns[gi]++] = s;
  }
  for (int gi = 0, off = 0; gi < w->ng; gi++) {
    w->goff[gi] = off;
    off += 3 * w->gns[gi] * w->gn[gi];
  }
}

/* each spring's Jacobian and the parts of its law that do not depend on the velocity */
static void spring_jacobians(const mjModel* m, const mjData* d, ground_step* st) {
  const mjtNum* c = core(m);
  ground_set* w = &st->w;
  int nv = m->nv;
  for (int s = 0; s < st->nspring; s++) {
    int site = (int)c[MSK_C_SITES + s];
    const mjtNum* pos = d->site_xpos + 3 * site;
    mj_jac(m, d, st->jac, NULL, pos, m->site_bodyid[site]);
    int gi = w->sg[s], n = w->gn[gi];
    const int* zg = w->gz + gi * nv;
    mjtNum* rows = (mjtNum*)spring_rows(w, s);
    for (int r = 0; r < 3; r++) {
      mjtNum* row = rows + r * n;
      for (int a = 0; a < w->sn[s]; a++) row[a] = st->jac[r * nv + zg[a]];
      for (int a = w->sn[s]; a < n; a++) row[a] = 0.0;
    }
    w->elastic[s] = msk_ground_elastic(m, &st->p, pos[1]);
    w->cy[s] = st->p.cy * msk_ground_gate(m, &st->p, pos[1]);
    w->sx[s] = -st->p.kh * (pos[0] - d->act[st->gadr + 2 * s]);
    w->sz[s] = -st->p.kh * (pos[2] - d->act[st->gadr + 2 * s + 1]);
  }
}

/* Newton's first step, from v+ = v: the system A dv = dt (f_other + sum J' F(J v)) */
static void newton_start(const mjModel* m, mjData* d, ground_step* st) {
  int nv = m->nv;
  double dt = m->opt.timestep;
  ground_set* w = &st->w;
  mju_copy(st->v, d->qvel, nv);
  other_forces(m, d, st->g);
  for (int i = 0; i < nv; i++) st->g[i] *= dt;
  for (int s = 0; s < st->nspring; s++) {
    spring_velocity(w, s, st->v, st->u[s]);
    msk_spring_law(&st->p, w->elastic[s], w->cy[s], w->sx[s], w->sz[s], st->u[s], st->f[s],
                   st->K[s]);
    spring_force_add(w, s, st->f[s], dt, st->g);
  }
  st->tree = msk_tree_layout(m);
  memcpy(st->K1, st->K, sizeof(double) * 9 * st->nspring);
  st->dense = !msk_ground_factor(m, d, w, st->K1, st->lo, st->up, st->S, st->C, st->diag,
                                 st->tree);
}

/* g = A_it^-1 g for A_it = A + U' D U, U the changed springs' rows (3 nupd x nv),
 * D = -dt (K - K1) per spring, by Woodbury: dv = y - Z (I + D U Z)^-1 D U y, y = A^-1 g,
 * Z = A^-1 U'. Returns 0 if the small system is singular (not reached). */
static int woodbury_solve(const mjModel* m, ground_step* st, const int* upd, int nupd) {
  int nv = m->nv, nr = 3 * nupd;
  double dt = m->opt.timestep;
  double P[9 * MSK_GROUND_UPDATE * MSK_GROUND_UPDATE], h[3 * MSK_GROUND_UPDATE];
  double Uy[3 * MSK_GROUND_UPDATE];
  msk_tree_solve(m, st->lo, st->up, st->g);
  for (int a = 0; a < nupd; a++) {
    int s = upd[a];
    double Uz[3];
    spring_velocity(&st->w, s, st->g, Uz);
    for (int r = 0; r < 3; r++) {
      Uy[3 * a + r] = Uz[r];
      mjtNum* zc = st->Z + (size_t)(3 * a + r) * nv;
      mju_zero(zc, nv);
      double e[3] = {r == 0, r == 1, r == 2};
      spring_force_add(&st->w, s, e, 1.0, zc);
      msk_tree_solve(m, st->lo, st->up, zc);
    }
  }
  for (int a = 0; a < nupd; a++) { /* P = I + D U Z, h = D U y */
    int s = upd[a];
    double Dk[3][3];
    for (int r = 0; r < 3; r++)
      for (int q = 0; q < 3; q++) Dk[r][q] = -dt * (st->K[s][r][q] - st->K1[s][r][q]);
    for (int col = 0; col < nr; col++) {
      double uz[3];
      spring_velocity(&st->w, s, st->Z + (size_t)col * nv, uz);
      for (int r = 0; r < 3; r++)
        P[(3 * a + r) * nr + col] = (3 * a + r == col) +
                                    Dk[r][0] * uz[0] + Dk[r][1] * uz[1] + Dk[r][2] * uz[2];
    }
    for (int r = 0; r < 3; r++)
      h[3 * a + r] = Dk[r][0] * Uy[3 * a] + Dk[r][1] * Uy[3 * a + 1] + Dk[r][2] * Uy[3 * a + 2];
  }
  if (!msk_lu_solve(P, h, nr)) return 0;
  for (int col = 0; col < nr; col++) {
    const mjtNum* zc = st->Z + (size_t)col * nv;
    for (int i = 0; i < nv; i++) st->g[i] -= zc[i] * h[col];
  }
  return 1;
}

/* g = A_it^-1 g, A_it = A + the change of the laws' derivatives since K1; returns 0 if
 * the iterate is to stand (a singular system, not reached in practice) */
static int newton_solve(const mjModel* m, const mjData* d, ground_step* st) {
  int upd[MSK_MAX_SPRING], nupd = 0;
  for (int s = 0; s < st->nspring; s++) {
    int same = 1;
    for (int r = 0; r < 3; r++)
      for (int q = 0; q < 3; q++) same &= st->K[s][r][q] == st->K1[s][r][q];
    if (!same) upd[nupd++] = s;
  }
  if (st->dense || nupd > MSK_GROUND_UPDATE) { /* a new matrix */
    memcpy(st->K1, st->K, sizeof(double) * 9 * st->nspring);
    st->dense = !msk_ground_factor(m, d, &st->w, st->K1, st->lo, st->up, st->S, st->C,
                                   st->diag, st->tree);
    nupd = 0;
  }
  if (st->dense) { /* pivoted elimination (not reached in practice) */
    msk_tree_dense(m, st->lo, st->up, st->A);
    return msk_lu_solve(st->A, st->g, m->nv);
  }
  if (!nupd) {
    msk_tree_solve(m, st->lo, st->up, st->g);
    return 1;
  }
  return woodbury_solve(m, st, upd, nupd);
}

/* v += g; the laws at the new v, and the residual there into g,
 * R = -dt sum J' (F - its linear model); returns the largest law's mismatch (N) */
static double newton_update(const mjModel* m, ground_step* st) {
  int nv = m->nv;
  double dt = m->opt.timestep;
  ground_set* w = &st->w;
  for (int i = 0; i < nv; i++) st->v[i] += st->g[i];
  double mismatch = 0.0;
  mju_zero(st->g, nv);
  for (int s = 0; s < st->nspring; s++) {
    double un[3], fn[3], Kn[3][3], e[3];
    spring_velocity(w, s, st->v, un);
    msk_spring_law(&st->p, w->elastic[s], w->cy[s], w->sx[s], w->sz[s], un, fn, Kn);
    for (int r = 0; r < 3; r++) {
      double lin = st->f[s][r];
      for (int q = 0; q < 3; q++) lin += st->K[s][r][q] * (un[q] - st->u[s][q]);
      e[r] = fn[r] - lin;
      if (fabs(e[r]) > mismatch) mismatch = fabs(e[r]);
    }
    spring_force_add(w, s, e, dt, st->g);
    memcpy(st->u[s], un, sizeof(un));
    memcpy(st->f[s], fn, sizeof(fn));
    memcpy(st->K[s], Kn, sizeof(Kn));
  }
  return mismatch;
}

/* apply the forces at v+; a sliding anchor moves to where its spring and damper at u
 * give the limit */
static void apply_forces(const mjModel* m, mjData* d, const ground_step* st) {
  const mjtNum* c = core(m);
  double fy_total = 0.0, fy_elastic = 0.0;
  for (int s = 0; s < st->nspring; s++) {
    const mjtNum* pos = d->site_xpos + 3 * (int)c[MSK_C_SITES + s];
    double x0 = d->act[st->gadr + 2 * s], z0 = d->act[st->gadr + 2 * s + 1];
    if (st->K[s][0][0] == 0.0) x0 = pos[0] + (st->f[s][0] + st->p.ch * st->u[s][0]) / st->p.kh;
    if (st->K[s][2][2] == 0.0) z0 = pos[2] + (st->f[s][2] + st->p.ch * st->u[s][2]) / st->p.kh;
    spring_force_add(&st->w, s, st->f[s], 1.0, d->qfrc_passive);
    msk_record_spring(d, s, x0, z0, st->f[s]);
    fy_total += st->f[s][1];
    fy_elastic += st->w.elastic[s];
  }
  d->userdata[MSK_U_FY] = fy_total;
  d->userdata[MSK_U_FY_ELASTIC] = fy_elastic;
}

/* The implicit ground step (docs/decisions/0020-stability.md). Each spring's force is its
 * law (msk_spring_law) at its point's velocity at the END of the step, u = J v+, where v+
 * is the velocity that the semi-implicit Euler step reaches with those forces and every
 * other force as MuJoCo applies it:
 *   R(v+) = (M + dt B)(v+ - v) - dt (f_other + sum_s J_s' F_s(J_s v+)) = 0,
 * B the joint damping (eq. 5) that MuJoCo's Euler treats implicitly. Backward Euler for
 * the dampers, the friction limit and the no-pulling clip alike: whether a spring sticks,
 * slides or pushes is decided on the forces that act over the step, not on those at v,
 * which about the light toes flip sign from step to step.
 * R is piecewise linear. Newton's method starts from v+ = v and ends once its linear model
 * of every spring law holds at the new iterate to MSK_GROUND_TOL (exactly, unless a law
 * changed pieces on the way): mostly after one step, after at most MSK_GROUND_NEWTON. A
 * later step whose matrix differs from the first one's in at most MSK_GROUND_UPDATE springs
 * reuses its factors (Woodbury). The same state always takes the same path. */
void msk_ground_implicit(const mjModel* m, mjData* d) {
  mj_markStack(d);
  ground_step st;
  step_alloc(m, d, &st);
  group_springs(m, &st.w, st.nspring);
  spring_jacobians(m, d, &st);
  newton_start(m, d, &st);
  for (int it = 1;; it++) {
    if (!newton_solve(m, d, &st)) break;
    double mismatch = newton_update(m, &st);
    if (mismatch <= MSK_GROUND_TOL || it == MSK_GROUND_NEWTON) break;
  }
  apply_forces(m, d, &st);
  mj_freeStack(d);
}
