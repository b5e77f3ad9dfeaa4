/* msk_core: the compiled right-hand side and simulation driver of the
 * Anderson & Pandy (1999) jumping model, run by MuJoCo (one file per part of the model:
 * msk_internal.h lists them).
 *
 * Every parameter lives in the mjModel (numeric "msk_core", actuator dynprm,
 * site ids) and every per-simulation value in mjData (act, userdata), so the
 * callbacks hold no state and are safe on many threads at once.
 *
 * The layouts below have a Python twin in msk_model/layout.py (and ctypes mirrors of
 * msk_options / msk_result in native.py); msk_layout_* exports them by name and the
 * Python side refuses a library whose layout differs from its own.
 */
#ifndef MSK_CORE_H
#define MSK_CORE_H

#include <mujoco/mujoco.h>

#define MSK_API __attribute__((visibility("default")))

#define MSK_MAGIC 7357.0
#define MSK_VERSION 1

/* layout of numeric "msk_core" (numeric index 0) */
#define MSK_C_MAGIC 0
#define MSK_C_VERSION 1
#define MSK_C_NMUSCLE 2
#define MSK_C_MUSCLE0 3
#define MSK_C_GROUNDACT 4
#define MSK_C_NSPRING 5
#define MSK_C_NLIG 6
#define MSK_C_GROUND 7    /* 10 values: a b y0 cy g0 ga gb kh ch mu */
#define MSK_C_CURVES 17   /* 6 values: fl_width fpe_k fpe_e0 fv_A fv_ecc fv_c */
#define MSK_C_EXPCLAMP 23
#define MSK_C_LIFTOFF_FY 24 /* total vertical ground force below which the feet bear no load */
#define MSK_C_IMPLICIT_GROUND 25 /* 1: ground dampers integrated implicitly */
#define MSK_C_CLEAR_FY 26 /* F_lo: the feet have cleared once the elastic force fell below */
#define MSK_C_GROUND_PULL 27 /* 1: eq. 1 as printed may pull the foot down */
#define MSK_C_EULER_LOCK 28 /* qpos address of the pelvis rotation, the middle angle of its
                             * XYZ Euler chain: at +-90 deg the chain locks (-1: none) */
#define MSK_C_SITES 29    /* nspring site ids */
#define MSK_MAX_SPRING 10
#define MSK_C_LIG (MSK_C_SITES + MSK_MAX_SPRING) /* nlig rows: dof K1 K2 K3 K4 th1 th2 */
#define MSK_LIG_ROW 7

/* layout of mjData.userdata */
#define MSK_U_ANCHOR 0                               /* 2 per spring: x0, z0 targets */
#define MSK_U_GRF (MSK_U_ANCHOR + 2 * MSK_MAX_SPRING)  /* 3 per spring: world force */
#define MSK_U_LIG (MSK_U_GRF + 3 * MSK_MAX_SPRING)     /* one per ligament row */
#define MSK_MAX_LIG 17
#define MSK_U_LIGSQ (MSK_U_LIG + MSK_MAX_LIG)          /* sum of squared ligament torques */
#define MSK_U_FY (MSK_U_LIGSQ + 1)                     /* total vertical ground force */
#define MSK_U_FY_ELASTIC (MSK_U_FY + 1)  /* its elastic part: what the springs could push */
/* set to 1 by the caller: the ground forces of the state itself, as the equations of
 * motion have them in continuous time (static equilibrium, a reference ODE); 0, the
 * default: the forces the semi-implicit step applies (docs/decisions/0020-stability.md) */
#define MSK_U_STATE_FORCES (MSK_U_FY_ELASTIC + 1)
/* per muscle: the inputs of its update (a, F, u, lmt, vmt, dt) and the update (a+, F+),
 * so that the ground's implicit step and the actuation stage compute it once a step
 * (msk_muscle.c; docs/decisions/0042-early-muscle-force.md) */
#define MSK_MAX_MUSCLE 64
#define MSK_MUSCLE_NEXT_ROW 8
#define MSK_U_MUSCLE_NEXT (MSK_U_STATE_FORCES + 1)
#define MSK_NUSERDATA (MSK_U_MUSCLE_NEXT + MSK_MUSCLE_NEXT_ROW * MSK_MAX_MUSCLE)

/* muscle dynprm layout */
#define MSK_P_F0 0
#define MSK_P_L0 1
#define MSK_P_LST 2
#define MSK_P_PENN 3
#define MSK_P_VMAX 4
#define MSK_P_TRISE 5
#define MSK_P_TFALL 6
#define MSK_P_EPS0 7
#define MSK_P_AMIN 8
#define MSK_P_IMPLICIT 9

/* saved state rows: time, penalty integral so far, peak vertical force so far, lowest
 * centre-of-mass height so far, state. States are saved only during the push-off (before
 * the first lift-off and while the scoring weight below is still 1), so these four carry
 * everything a restart needs. */
#define MSK_SAVE_EXTRA 4
/* The jump's score (docs/decisions/0021-objective.md). E_min(t) is the running minimum,
 * from liftoff_min_t on, of the total elastic ground force. The weight
 * w = clip(ln(E_min / F_lo) / ln(F_hi / F_lo), 0, 1), F_hi = the lift-off force and
 * F_lo = the clear force (MSK_C_CLEAR_FY, below F_hi), is 1 during the push-off and
 * falls to 0 as the feet clear.
 * Ground force counts toward the score only with weight w: the score is
 * H(t) - S(t), H = y + max(vy, 0)^2 / 2g, S = sum over the steps since the feet began to
 * leave of (1 - w) dH, w taken at each step's start, frozen at the first instant w = 0
 * ("clear"). Since dH/dt = vy Fy / (m g) for vy > 0, no force after the feet clear can
 * raise it; and since dH is taken whole (ground work and the integrator's drift of H
 * alike), the step at which the freeze is detected cannot change it: it is continuous in
 * the controls. */

#define MSK_MAX_NV 64

/* rollout status */
#define MSK_ST_RUNNING 0
#define MSK_ST_LIFTOFF 1
#define MSK_ST_TEND 2
#define MSK_ST_DIVERGED 3

/* one recorded frame, in this order */
#define MSK_REC_FIELDS(nq, nv, nmus, nspring, nlig) \
  (1 + (nq) + (nv) + 3 * (nmus) + 3 * (nspring) + 6 + (nlig))

typedef struct {
  int status;           /* MSK_ST_* */
  int steps;            /* integration steps taken */
  double t_final;       /* time at the end of the run */
  double t_liftoff;     /* first time the feet bore no load (below MSK_C_LIFTOFF_FY); -1 */
  double com_y;         /* whole-body centre-of-mass height at t_final */
  double com_vy;        /* its vertical velocity at t_final */
  double penalty_integral; /* integral of w times the summed squared ligament torques */
  double peak_fy;       /* peak of w times the total vertical ground force: the push-off */
  double height;        /* the score: H - S at the clear instant (or at t_final), m */
  double discounted;    /* S there: the change of H after the feet began to leave that did not count, m */
  double t_clear;       /* the clear instant (w reached 0); -1 if never */
  int relanded;         /* 1 if the feet bore load again after the clear instant */
  double t_reland;      /* first instant of that renewed contact; -1 */
  double peak_reland;   /* peak total vertical ground force after the clear instant */
  double com_y_min;     /* lowest whole-body centre-of-mass height before the score froze
                           (from t0 on, and the carried com_min0): a countermovement's bottom */
  int nrec;             /* frames recorded */
  int nsaved;           /* states saved at save_times */
  int diverged_step;    /* step at which divergence was detected, -1 if none */
  char message[120];
} msk_result;

typedef struct {
  double t_end;            /* time limit */
  int max_steps;           /* hard cap on steps */
  int nnode;               /* number of control nodes */
  const double* node_t;    /* (nnode) node times, increasing */
  double liftoff_min_t;    /* lift-off is not declared before this time */
  int record_every;        /* record a frame every this many steps; 0: never */
  int max_rec;             /* capacity of the record buffer in frames */
  int nsave;               /* number of save times */
  const double* save_t;    /* (nsave) increasing times at which to save the state */
  int follow_flight;       /* 0: stop once the score is frozen (feet clear) or at the
                              apex; 1: go on to t_end, reporting renewed contact */
} msk_options;

MSK_API void msk_install(void);
MSK_API void msk_uninstall(void);
MSK_API int msk_is_msk_model(const mjModel* m);
MSK_API int msk_state_size(const mjModel* m);
MSK_API int msk_record_size(const mjModel* m);

/* the layout table: entry i's name ("numeric.sites", "result.height", ...) and value (an
 * index, offset or size); msk_layout_name gives NULL past the end */
MSK_API int msk_layout_size(void);
MSK_API const char* msk_layout_name(int i);
MSK_API long msk_layout_value(int i);

MSK_API mjtNum msk_act_dyn(const mjModel* m, const mjData* d, int id);
MSK_API void msk_passive(const mjModel* m, mjData* d);

/* normalized muscle curves, exposed for tests */
MSK_API double msk_fl(const mjModel* m, double lnorm);
MSK_API double msk_fpe(const mjModel* m, double lnorm);
MSK_API double msk_fv(const mjModel* m, double vnorm);
MSK_API double msk_fv_inv(const mjModel* m, double f);
MSK_API double msk_force_rate(const mjModel* m, int id, double a, double F, double lmt, double vmt);
MSK_API double msk_force_rate_slope(const mjModel* m, int id, double a, double F, double lmt,
                                    double vmt);
MSK_API double msk_isometric_force(const mjModel* m, int id, double a, double lmt);
MSK_API void msk_fiber_state(const mjModel* m, int id, double F, double lmt,
                           double* lm, double* cos_alpha);

/* penalty0, peak0 and com_min0 continue the eq. 11 integral, the peak force and the lowest
 * centre of mass of a run that reached t0 (0, 0 and INFINITY for a run from the start) */
MSK_API void msk_rollout(const mjModel* m, mjData* d, const double* state0, double t0,
                         double penalty0, double peak0, double com_min0, const double* node_u,
                         const msk_options* opt, double* rec, double* saved, msk_result* res);

MSK_API void msk_rollout_batch(const mjModel* m, mjData** datas, int nthread, int nsim,
                               const double* state0, const double* t0, const double* pen0,
                               const double* peak0, const double* com_min0,
                               const double* node_u, const msk_options* opt, double* saved,
                               msk_result* res);

#endif
