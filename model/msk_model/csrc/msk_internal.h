/* msk_internal.h: what the core's translation units share and do not export (the library
 * is built with -fvisibility=hidden; only MSK_API functions are visible).
 *
 *   msk_muscle.c     eqs. 6-7: muscle curves, tendon force and activation rates
 *   msk_ground.c     eqs. 1-3: the ground springs at a given velocity, anchors
 *   msk_damping.c    the implicit step of the ground dampers with eq. 5's joint damping
 *   msk_tree.c       the linear algebra of that step (the mass matrix's tree layout)
 *   msk_ligaments.c  eq. 4: ligament torques
 *   msk_rollout.c    the stepping driver: controls, lift-off and score, divergence
 *   msk_core.c       the MuJoCo callbacks, sizes and the exported layout table
 */
#ifndef MSK_INTERNAL_H
#define MSK_INTERNAL_H

#include "msk_core.h"

#include <math.h>

static inline const mjtNum* core(const mjModel* m) {
  return m->numeric_data + m->numeric_adr[0];
}

static inline double clamp(double x, double lo, double hi) {
  return x < lo ? lo : (x > hi ? hi : x);
}

static inline double exp_clamped(const mjModel* m, double x) {
  double c = core(m)[MSK_C_EXPCLAMP];
  return exp(x > c ? c : x);
}

/* ------------------------------ msk_muscle.c ------------------------------ */

/* act_dot of a muscle actuator (eqs. 6-7); returns that of its force */
mjtNum msk_muscle_dyn(const mjModel* m, const mjData* d, int id);
/* the tendon force MuJoCo's Euler step applies for muscle id: the state's, or for an
 * actearly actuator (outside statics) the force one step ahead, as msk_muscle_dyn sets it */
double msk_muscle_applied_force(const mjModel* m, const mjData* d, int id);

/* ------------------------------ msk_ground.c ------------------------------ */

/* constants of eqs. 1-3 */
typedef struct {
  double ga, gb, y0, cy, g0, dga, dgb, kh, ch, mu;
  int pull; /* eq. 1 as printed: the damping may pull the foot down */
} ground_params;

ground_params msk_ground_params(const mjModel* m);
/* eq. 1's gate: the vertical damping fades in near the ground */
double msk_ground_gate(const mjModel* m, const ground_params* p, double y);
/* eq. 1's elastic part */
double msk_ground_elastic(const mjModel* m, const ground_params* p, double y);
/* one spring's law at its point's velocity u: force f and K = df/du (piecewise linear) */
void msk_spring_law(const ground_params* p, double elastic, double cy, double sx, double sz,
                    const double u[3], double f[3], double K[3][3]);
/* keep spring s's anchor targets and world force in userdata */
void msk_record_spring(mjData* d, int s, double x0, double z0, const double f[3]);
/* the springs' forces at the state's own velocities, into qfrc_passive */
void msk_ground_explicit(const mjModel* m, mjData* d);
/* act_dot of the anchor actuator: one Euler step lands the anchors on their targets */
mjtNum msk_anchor_dyn(const mjModel* m, const mjData* d, int id);

/* ------------------------------ msk_damping.c ----------------------------- */

/* the ground step's working set */
typedef struct {
  int nv, ng;
  /* springs in groups that share a chain of dofs: a group's dofs gz (a root path) start
   * with those of each of its springs; J holds, per group, the Jacobians of its springs on
   * them, a row per spring and direction (3 ns rows of gn entries, zero past a shorter
   * chain) */
  int gn[MSK_MAX_SPRING], gns[MSK_MAX_SPRING], gsp[MSK_MAX_SPRING][MSK_MAX_SPRING];
  int goff[MSK_MAX_SPRING];
  int sg[MSK_MAX_SPRING], sk[MSK_MAX_SPRING], sn[MSK_MAX_SPRING];
  int* gz;
  mjtNum* J;
  double elastic[MSK_MAX_SPRING], cy[MSK_MAX_SPRING], sx[MSK_MAX_SPRING], sz[MSK_MAX_SPRING];
} ground_set;

/* the springs' forces of one backward-Euler step, into qfrc_passive (0020) */
void msk_ground_implicit(const mjModel* m, mjData* d);

/* ------------------------------- msk_tree.c ------------------------------- */

/* a x = b in place for the dense n x n row-major a (destroyed); 0 if a pivot vanished */
int msk_lu_solve(mjtNum* a, mjtNum* b, int n);
/* whether the mass matrix's rows list every dof's whole chain of ancestors */
int msk_tree_layout(const mjModel* m);
/* LU factors of (lo, up), in the mass matrix's layout, in place; 0 on a small pivot */
int msk_tree_factor(const mjModel* m, mjtNum* restrict lo, mjtNum* restrict up,
                    mjtNum* restrict diag);
/* b = a^-1 b, a factored by msk_tree_factor */
void msk_tree_solve(const mjModel* m, const mjtNum* lo, const mjtNum* up, mjtNum* b);
/* the dense nv x nv row-major matrix of (lo, up) */
void msk_tree_dense(const mjModel* m, const mjtNum* lo, const mjtNum* up, mjtNum* A);
/* (lo, up) = M + dt B - dt sum_s J_s' K_s J_s for the laws' derivatives K, factored if
 * the tree elimination can (returns 1), else as assembled (returns 0) */
int msk_ground_factor(const mjModel* m, const mjData* d, const ground_set* w,
                      double K[][3][3], mjtNum* lo, mjtNum* up, mjtNum* S, mjtNum* C,
                      mjtNum* diag, int tree);

/* ----------------------------- msk_ligaments.c ---------------------------- */

/* eq. 4 into qfrc_passive; each torque and their summed squares into userdata */
void msk_ligaments(const mjModel* m, mjData* d);

#endif
