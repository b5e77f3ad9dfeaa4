/* msk_rollout.c: the stepping driver. It integrates a whole jump with no Python per step:
 * interpolates the control nodes, scores the jump (eqs. 10-11 with the lift-off rule of
 * docs/decisions/0021-objective.md, described at MSK_SAVE_EXTRA in msk_core.h), saves
 * states for perturbations that start at their node, records frames, and detects
 * divergence. msk_rollout_batch runs many on C threads, one MjData each.
 */
#include "msk_internal.h"

#include <pthread.h>
#include <stdio.h>
#include <string.h>

/* divergence by step-to-step oscillation: this many consecutive growing sign flips of a
 * velocity increment larger than MSK_CHATTER_DV (rad/s or m/s), or MSK_CHATTER_PERSIST
 * consecutive ones of any size: a bounded limit cycle (the explicit dampers at 4e-4 s run
 * 26), not a transient (at 6e-4 s a landing rings for up to 16, at 2e-4 s for 1; 0020) */
#define MSK_CHATTER_STEPS 12
#define MSK_CHATTER_PERSIST 20
#define MSK_CHATTER_DV 0.5

/* a divergence within this many degrees of the pelvis's Euler lock (rotation +-90 deg) is
 * reported as the lock: the coordinates, not the motion, fail there (0020) */
#define MSK_EULER_LOCK_DEG 5.0

/* what one run keeps between steps */
typedef struct {
  const msk_options* opt;
  int nmus, mus0, nstate, recsize, nv, isave;
  double dt, fy_liftoff;
  /* the score: weight w from E_min; S, the change of eq. 10 the score leaves out (each
   * step's change weighted by 1 - w of its start, from the first step the feet leave) */
  double g, f_hi, f_lo, log_span, emin, S, h_prev, w_prev;
  int lifted, scored, leaving;
  /* the oscillation detector */
  double prev_v[MSK_MAX_NV], prev_dv[MSK_MAX_NV];
  int flips[MSK_MAX_NV], persist[MSK_MAX_NV];
} rollout;

/* the whole body's centre-of-mass height: body 1 (the pelvis) is the root of every segment */
static inline double body_com_y(const mjData* d) { return d->subtree_com[4]; }

static void set_controls(const mjModel* m, mjData* d, const double* node_u,
                         const msk_options* opt, int nmus, int mus0) {
  double t = d->time;
  int n = opt->nnode;
  const double* nt = opt->node_t;
  int k;
  double w;
  if (t <= nt[0]) { k = 0; w = 0.0; }
  else if (t >= nt[n - 1]) { k = n - 2; w = 1.0; }
  else {
    k = 0;
    while (k < n - 2 && t >= nt[k + 1]) k++;
    w = (t - nt[k]) / (nt[k + 1] - nt[k]);
  }
  if (n == 1) { for (int i = 0; i < nmus; i++) d->ctrl[mus0 + i] = node_u[i]; return; }
  const double* u0 = node_u + k * nmus;
  const double* u1 = node_u + (k + 1) * nmus;
  for (int i = 0; i < nmus; i++) d->ctrl[mus0 + i] = (1.0 - w) * u0[i] + w * u1[i];
}

static int finite_state(const mjModel* m, const mjData* d) {
  for (int i = 0; i < m->nq; i++) if (!isfinite(d->qpos[i])) return 0;
  for (int i = 0; i < m->nv; i++) if (!isfinite(d->qvel[i]) || fabs(d->qvel[i]) > 1e3) return 0;
  for (int i = 0; i < m->na; i++) if (!isfinite(d->act[i])) return 0;
  return 1;
}

static void record_frame(const mjModel* m, const mjData* d, double* row, int nmus, int mus0) {
  const mjtNum* c = core(m);
  int nspring = (int)c[MSK_C_NSPRING], nlig = (int)c[MSK_C_NLIG];
  int o = 0;
  row[o++] = d->time;
  for (int i = 0; i < m->nq; i++) row[o++] = d->qpos[i];
  for (int i = 0; i < m->nv; i++) row[o++] = d->qvel[i];
  for (int i = 0; i < nmus; i++) row[o++] = d->ctrl[mus0 + i];
  for (int i = 0; i < nmus; i++) row[o++] = d->act[m->actuator_actadr[mus0 + i]];
  for (int i = 0; i < nmus; i++) row[o++] = d->act[m->actuator_actadr[mus0 + i] + 1];
  for (int i = 0; i < 3 * nspring; i++) row[o++] = d->userdata[MSK_U_GRF + i];
  for (int i = 0; i < 3; i++) row[o++] = d->subtree_com[3 + i]; /* body 1: pelvis subtree */
  for (int i = 0; i < 3; i++) row[o++] = d->subtree_linvel[3 + i];
  for (int i = 0; i < nlig; i++) row[o++] = d->userdata[MSK_U_LIG + i];
}

/* the state at t0, the result's carried values, the detector and the score's constants */
static void rollout_start(const mjModel* m, mjData* d, const double* state0, double t0,
                          double penalty0, double peak0, double com_min0,
                          const msk_options* opt,
                          msk_result* res, rollout* r) {
  const mjtNum* c = core(m);
  r->opt = opt;
  r->nmus = (int)c[MSK_C_NMUSCLE];
  r->mus0 = (int)c[MSK_C_MUSCLE0];
  r->nstate = m->nq + m->nv + m->na;
  r->recsize = msk_record_size(m);
  r->fy_liftoff = c[MSK_C_LIFTOFF_FY];
  r->dt = m->opt.timestep;

  mj_resetData(m, d);
  memcpy(d->qpos, state0, sizeof(double) * m->nq);
  memcpy(d->qvel, state0 + m->nq, sizeof(double) * m->nv);
  memcpy(d->act, state0 + m->nq + m->nv, sizeof(double) * m->na);
  d->time = t0;

  memset(res, 0, sizeof(*res));
  res->status = MSK_ST_RUNNING;
  res->penalty_integral = penalty0; /* carried from an earlier run that reached t0 */
  res->peak_fy = peak0;
  res->com_y_min = com_min0;
  res->diverged_step = -1;
  res->t_liftoff = -1.0;
  r->isave = 0;
  while (r->isave < opt->nsave && opt->save_t[r->isave] < t0 - 1e-12) r->isave++;

  r->nv = m->nv < MSK_MAX_NV ? m->nv : MSK_MAX_NV;
  for (int i = 0; i < r->nv; i++) {
    r->prev_v[i] = d->qvel[i];
    r->prev_dv[i] = 0.0;
    r->flips[i] = r->persist[i] = 0;
  }

  r->g = -m->opt.gravity[1];
  r->f_hi = r->fy_liftoff;
  r->f_lo = c[MSK_C_CLEAR_FY];
  if (!(r->f_lo > 0.0 && r->f_lo < r->f_hi)) r->f_lo = 0.5 * r->f_hi;
  r->log_span = log(r->f_hi / r->f_lo);
  r->emin = INFINITY;
  r->S = 0.0;
  r->lifted = r->scored = r->leaving = 0;
  r->h_prev = r->w_prev = 0.0;
  res->t_clear = -1.0;
  res->t_reland = -1.0;
}

/* the weight w of the ground force at this instant (E_min updated), with the push-off's
 * peak force before the score froze and renewed contact after it */
static double ground_weight(const mjData* d, rollout* r, msk_result* res, double fy) {
  double elastic = d->userdata[MSK_U_FY_ELASTIC];
  if (d->time >= r->opt->liftoff_min_t && elastic < r->emin) r->emin = elastic;
  double w = 1.0;
  if (r->emin < r->f_hi) w = clamp(log(r->emin / r->f_lo) / r->log_span, 0.0, 1.0); /* 0 */
  if (!r->scored) {
    if (w * fy > res->peak_fy) res->peak_fy = w * fy;
  } else if (fy >= r->f_hi) { /* renewed contact after the feet cleared */
    if (!res->relanded) { res->relanded = 1; res->t_reland = d->time; }
    if (fy > res->peak_reland) res->peak_reland = fy;
  }
  return w;
}

/* the state at the next save time, during the push-off only */
static void save_state(const mjModel* m, const mjData* d, rollout* r, double* saved,
                       msk_result* res) {
  const msk_options* opt = r->opt;
  if (!saved || r->lifted || r->emin < r->f_hi || r->isave >= opt->nsave ||
      d->time < opt->save_t[r->isave] - 1e-12)
    return;
  double* row = saved + (size_t)r->isave * (MSK_SAVE_EXTRA + r->nstate);
  row[0] = d->time;
  row[1] = res->penalty_integral;
  row[2] = res->peak_fy;
  row[3] = res->com_y_min;
  memcpy(row + MSK_SAVE_EXTRA, d->qpos, sizeof(double) * m->nq);
  memcpy(row + MSK_SAVE_EXTRA + m->nq, d->qvel, sizeof(double) * m->nv);
  memcpy(row + MSK_SAVE_EXTRA + m->nq + m->nv, d->act, sizeof(double) * m->na);
  r->isave++;
  res->nsaved = r->isave;
}

/* eq. 10: y + max(vy, 0)^2 / 2g of the whole body's centre of mass */
static double eq10_height(const mjData* d, const rollout* r, double vy) {
  double up = vy > 0.0 ? vy : 0.0;
  return body_com_y(d) + up * up / (2.0 * r->g);
}

/* While the feet leave, the score takes each step's change of eq. 10 with the weight w
 * at the step's start, whatever made it: ground force, or the semi-implicit step's own
 * drift of y + vy^2/2g (a few um a step while the legs still swing after lift-off). So
 * once w = 0 the score no longer moves, and the step at which the freeze is detected
 * cannot change it (0021). */
static void leaving_step(const mjData* d, rollout* r, double w, double vy) {
  double h = eq10_height(d, r, vy);
  if (r->leaving) r->S += (1.0 - r->w_prev) * (h - r->h_prev);
  r->leaving = 1;
  r->h_prev = h;
  r->w_prev = w;
}

/* The score freezes when the feet have cleared (w = 0), or at an apex reached while they
 * were leaving, or at the time limit; from then on no ground force can change it.
 * Returns 1 when the run is to stop here. */
static int freeze_score(const mjData* d, rollout* r, msk_result* res, double w, double vy,
                        int flight, int ending) {
  if (r->scored || !(w <= 0.0 || (flight && vy <= 0.0) || ending)) return 0;
  r->scored = 1;
  res->com_y = body_com_y(d);
  res->com_vy = vy;
  res->height = eq10_height(d, r, vy) - r->S; /* eq. 10, less S */
  res->discounted = r->S;
  if (w <= 0.0 || (flight && vy <= 0.0)) {
    res->t_clear = d->time;
    res->status = MSK_ST_LIFTOFF;
    if (!r->lifted) res->t_liftoff = d->time;
    snprintf(res->message, sizeof(res->message), "lift-off at t = %.4f s", res->t_liftoff);
  } else if (r->lifted) { /* in the air at the time limit: eq. 10 holds from here */
    res->status = MSK_ST_LIFTOFF;
    snprintf(res->message, sizeof(res->message), "lift-off at t = %.4f s (time limit "
             "reached in the air)", res->t_liftoff);
  } else {
    res->status = MSK_ST_TEND;
    snprintf(res->message, sizeof(res->message), "time limit t = %.4f s", d->time);
  }
  return !r->opt->follow_flight || ending;
}

/* after mj_step2: a non-finite or runaway state, MuJoCo's bad-qacc warning, or
 * step-to-step oscillation (MSK_CHATTER_*); returns 1 if diverged */
static int diverged(const mjModel* m, const mjData* d, rollout* r, msk_result* res,
                    int step) {
  int bad = d->warning[mjWARN_BADQACC].number > 0 || !finite_state(m, d);
  int chatter_dof = -1;
  for (int i = 0; i < r->nv && !bad; i++) {
    double dv = d->qvel[i] - r->prev_v[i];
    int flip = dv * r->prev_dv[i] < 0.0 && fabs(dv) > MSK_CHATTER_DV;
    r->flips[i] = flip && fabs(dv) >= fabs(r->prev_dv[i]) ? r->flips[i] + 1 : 0;
    r->persist[i] = flip ? r->persist[i] + 1 : 0;
    if (r->flips[i] >= MSK_CHATTER_STEPS || r->persist[i] >= MSK_CHATTER_PERSIST)
      chatter_dof = i;
    r->prev_dv[i] = dv;
    r->prev_v[i] = d->qvel[i];
  }
  if (!bad && chatter_dof < 0) return 0;
  res->status = MSK_ST_DIVERGED;
  res->diverged_step = step;
  res->t_final = d->time;
  int lock = (int)core(m)[MSK_C_EULER_LOCK];
  double turn = lock >= 0 && lock < m->nq ? d->qpos[lock] * (180.0 / mjPI) : 0.0; /* deg */
  if (isfinite(turn) && fabs(fabs(remainder(turn, 180.0)) - 90.0) < MSK_EULER_LOCK_DEG)
    snprintf(res->message, sizeof(res->message),
             "simulation diverged at t = %.4f s (step %d): pelvis rotation %.1f deg: its "
             "Euler angles lock at 90 deg", d->time, step, turn);
  else if (chatter_dof >= 0)
    snprintf(res->message, sizeof(res->message),
             "simulation diverged at t = %.4f s (step %d): step-to-step "
             "oscillation of dof %d; reduce the timestep", d->time, step, chatter_dof);
  else
    snprintf(res->message, sizeof(res->message),
             "simulation diverged at t = %.4f s (step %d)%s", d->time, step,
             d->warning[mjWARN_BADQACC].number > 0 ? ": MuJoCo reported bad accelerations"
                                                  : "");
  return 1;
}

/* the result of a run that diverged before its score froze, renewed contact in the
 * message, and the last frame */
static void rollout_end(const mjModel* m, const mjData* d, const rollout* r, double* rec,
                        msk_result* res) {
  const msk_options* opt = r->opt;
  if (!r->scored) { /* diverged before the score froze */
    res->com_y = body_com_y(d);
    res->com_vy = d->subtree_linvel[4];
    res->height = res->com_y;
  }
  if (res->relanded && res->status == MSK_ST_LIFTOFF) {
    size_t len = strlen(res->message);
    snprintf(res->message + len, sizeof(res->message) - len,
             "; renewed contact at t = %.4f s (%.0f N)", res->t_reland, res->peak_reland);
  }
  if (rec && opt->record_every > 0 && res->nrec < opt->max_rec &&
      res->status != MSK_ST_DIVERGED &&
      (res->nrec == 0 || rec[(size_t)(res->nrec - 1) * r->recsize] < d->time))
    record_frame(m, d, rec + (size_t)(res->nrec++) * r->recsize, r->nmus, r->mus0);
}

MSK_API void msk_rollout(const mjModel* m, mjData* d, const double* state0, double t0,
                         double penalty0, double peak0, double com_min0, const double* node_u,
                         const msk_options* opt, double* rec, double* saved, msk_result* res) {
  rollout r;
  rollout_start(m, d, state0, t0, penalty0, peak0, com_min0, opt, res, &r);
  for (int step = 0;; step++) {
    /* positions and velocities at time t, with ground and ligament forces */
    set_controls(m, d, node_u, opt, r.nmus, r.mus0);
    mj_step1(m, d);
    double fy = d->userdata[MSK_U_FY];
    double w = ground_weight(d, &r, res, fy);
    if (!r.scored && body_com_y(d) < res->com_y_min) res->com_y_min = body_com_y(d);
    save_state(m, d, &r, saved, res);
    int recording = rec && opt->record_every > 0 && step % opt->record_every == 0 &&
                    res->nrec < opt->max_rec;
    int ending = d->time >= opt->t_end - 0.5 * r.dt || step >= opt->max_steps;
    int candidate = d->time >= opt->liftoff_min_t && fy < r.fy_liftoff;
    int flight = r.emin < r.f_hi; /* the feet are leaving: the score needs vy every step */
    if (recording || ending || candidate || r.lifted || flight) mj_subtreeVel(m, d);
    if (recording) record_frame(m, d, rec + (size_t)(res->nrec++) * r.recsize, r.nmus, r.mus0);
    double vy = d->subtree_linvel[4];

    res->t_final = d->time;
    res->steps = step;
    /* lift-off, t_f: the first instant the total vertical force is below the
     * threshold while the centre of mass rises (reported; the score uses w) */
    if (!r.lifted && candidate && vy > 0.0) {
      r.lifted = 1;
      res->t_liftoff = d->time;
    }
    if (!r.scored && flight) leaving_step(d, &r, w, vy);
    if (freeze_score(d, &r, res, w, vy, flight, ending) || ending) break;
    if (!r.scored) /* eq. 11's integrand, weighted */
      res->penalty_integral += w * d->userdata[MSK_U_LIGSQ] * r.dt;
    mj_step2(m, d);
    if (diverged(m, d, &r, res, step)) break;
  }
  rollout_end(m, d, &r, rec, res);
}

typedef struct {
  const mjModel* m;
  mjData* d;
  int nsim;
  const double* state0;
  const double* t0;
  const double* pen0;
  const double* peak0;
  const double* com_min0;
  const double* node_u;
  const msk_options* opt;
  double* saved;
  msk_result* res;
  int* next;
  pthread_mutex_t* lock;
} batch_job;

static void* batch_worker(void* arg) {
  batch_job* job = (batch_job*)arg;
  const mjModel* m = job->m;
  int nstate = m->nq + m->nv + m->na;
  int nmus = (int)core(m)[MSK_C_NMUSCLE];
  size_t nu_stride = (size_t)job->opt->nnode * nmus;
  size_t save_stride = (size_t)job->opt->nsave * (MSK_SAVE_EXTRA + nstate);
  for (;;) {
    pthread_mutex_lock(job->lock);
    int i = (*job->next)++;
    pthread_mutex_unlock(job->lock);
    if (i >= job->nsim) break;
    msk_rollout(m, job->d, job->state0 + (size_t)i * nstate, job->t0[i],
                job->pen0 ? job->pen0[i] : 0.0, job->peak0 ? job->peak0[i] : 0.0,
                job->com_min0 ? job->com_min0[i] : INFINITY,
                job->node_u + (size_t)i * nu_stride, job->opt, NULL,
                job->saved ? job->saved + (size_t)i * save_stride : NULL, job->res + i);
  }
  return NULL;
}

MSK_API void msk_rollout_batch(const mjModel* m, mjData** datas, int nthread, int nsim,
                               const double* state0, const double* t0, const double* pen0,
                               const double* peak0, const double* com_min0,
                               const double* node_u, const msk_options* opt, double* saved,
                               msk_result* res) {
  int next = 0;
  pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
  if (nthread < 1) nthread = 1;
  if (nthread > 256) nthread = 256;
  batch_job jobs[256];
  pthread_t threads[256];
  for (int t = 0; t < nthread; t++) {
    jobs[t] = (batch_job){m, datas[t], nsim, state0, t0, pen0, peak0, com_min0, node_u, opt,
                         saved, res, &next, &lock};
  }
  for (int t = 1; t < nthread; t++) pthread_create(&threads[t], NULL, batch_worker, &jobs[t]);
  batch_worker(&jobs[0]);
  for (int t = 1; t < nthread; t++) pthread_join(threads[t], NULL);
}
