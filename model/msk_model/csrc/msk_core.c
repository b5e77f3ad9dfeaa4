/* msk_core.c: the Anderson & Pandy (1999) model as MuJoCo callbacks: act_dyn (muscles,
 * eqs. 6-7, msk_muscle.c; ground anchors, msk_ground.c) and passive (ground springs,
 * eqs. 1-3, msk_ground.c / msk_damping.c; ligaments, eq. 4, msk_ligaments.c), the sizes
 * of a model's state and record, and the layout table the Python side checks on load.
 *
 * State held by MuJoCo: each muscle actuator has act = [a, F]; the ground actuator's act
 * holds the spring anchors [x0, z0] per spring. The integrator is MuJoCo's semi-implicit
 * Euler; act_dot is chosen so that one Euler step of act gives the updates of
 * msk_muscle.c and msk_ground.c. Muscle actuators are actearly: the step applies the
 * force one step ahead (docs/decisions/0042-early-muscle-force.md).
 */
#include "msk_internal.h"

#include <stddef.h>

MSK_API int msk_is_msk_model(const mjModel* m) {
  return m->nnumeric > 0 && m->numeric_size[0] >= MSK_C_LIG &&
         core(m)[MSK_C_MAGIC] == MSK_MAGIC && m->nuserdata >= MSK_NUSERDATA;
}

MSK_API mjtNum msk_act_dyn(const mjModel* m, const mjData* d, int id) {
  if (!msk_is_msk_model(m)) return 0.0;
  const mjtNum* c = core(m);
  if (id == (int)c[MSK_C_GROUNDACT]) return msk_anchor_dyn(m, d, id);
  return msk_muscle_dyn(m, d, id);
}

/* ground springs (eqs. 1-3) and ligament torques (eq. 4), into qfrc_passive */
MSK_API void msk_passive(const mjModel* m, mjData* d) {
  if (!msk_is_msk_model(m)) return;
  if (core(m)[MSK_C_IMPLICIT_GROUND] != 0.0 && d->userdata[MSK_U_STATE_FORCES] == 0.0) {
    msk_ligaments(m, d); /* first: the implicit ground step needs every other force */
    msk_ground_implicit(m, d);
  } else {
    msk_ground_explicit(m, d);
    msk_ligaments(m, d);
  }
}

static mjfAct prev_act_dyn = 0;
static mjfGeneric prev_passive = 0;

MSK_API void msk_install(void) {
  if (mjcb_act_dyn != msk_act_dyn) prev_act_dyn = mjcb_act_dyn;
  if (mjcb_passive != msk_passive) prev_passive = mjcb_passive;
  mjcb_act_dyn = msk_act_dyn;
  mjcb_passive = msk_passive;
}

MSK_API void msk_uninstall(void) {
  mjcb_act_dyn = prev_act_dyn;
  mjcb_passive = prev_passive;
}

MSK_API int msk_state_size(const mjModel* m) { return m->nq + m->nv + m->na; }

MSK_API int msk_record_size(const mjModel* m) {
  const mjtNum* c = core(m);
  return MSK_REC_FIELDS(m->nq, m->nv, (int)c[MSK_C_NMUSCLE], (int)c[MSK_C_NSPRING],
                        (int)c[MSK_C_NLIG]);
}

/* ------------------------------ the layout ------------------------------- */

#define ENTRY(name, value) {name, (long)(value)}
#define RESULT(field) ENTRY("result." #field, offsetof(msk_result, field))
#define OPTIONS(field) ENTRY("options." #field, offsetof(msk_options, field))

typedef struct {
  const char* name;
  long value;
} layout_entry;

/* every index and size the Python side writes or reads (msk_model/layout.py, the ctypes
 * mirrors in native.py), by name */
static const layout_entry LAYOUT[] = {
  ENTRY("numeric.magic", MSK_C_MAGIC), ENTRY("numeric.version", MSK_C_VERSION),
  ENTRY("numeric.nmuscle", MSK_C_NMUSCLE), ENTRY("numeric.muscle0", MSK_C_MUSCLE0),
  ENTRY("numeric.groundact", MSK_C_GROUNDACT), ENTRY("numeric.nspring", MSK_C_NSPRING),
  ENTRY("numeric.nlig", MSK_C_NLIG), ENTRY("numeric.ground", MSK_C_GROUND),
  ENTRY("numeric.curves", MSK_C_CURVES), ENTRY("numeric.exp_clamp", MSK_C_EXPCLAMP),
  ENTRY("numeric.liftoff_fy", MSK_C_LIFTOFF_FY),
  ENTRY("numeric.implicit_ground", MSK_C_IMPLICIT_GROUND),
  ENTRY("numeric.clear_fy", MSK_C_CLEAR_FY), ENTRY("numeric.ground_pull", MSK_C_GROUND_PULL),
  ENTRY("numeric.euler_lock", MSK_C_EULER_LOCK),
  ENTRY("numeric.sites", MSK_C_SITES), ENTRY("numeric.size", MSK_C_LIG),
  ENTRY("userdata.anchor", MSK_U_ANCHOR), ENTRY("userdata.grf", MSK_U_GRF),
  ENTRY("userdata.ligament", MSK_U_LIG), ENTRY("userdata.ligament_sq", MSK_U_LIGSQ),
  ENTRY("userdata.fy", MSK_U_FY), ENTRY("userdata.fy_elastic", MSK_U_FY_ELASTIC),
  ENTRY("userdata.state_forces", MSK_U_STATE_FORCES),
  ENTRY("userdata.muscle_next", MSK_U_MUSCLE_NEXT), ENTRY("userdata.size", MSK_NUSERDATA),
  ENTRY("dynprm.f0", MSK_P_F0), ENTRY("dynprm.l0", MSK_P_L0), ENTRY("dynprm.lst", MSK_P_LST),
  ENTRY("dynprm.pennation", MSK_P_PENN), ENTRY("dynprm.vmax", MSK_P_VMAX),
  ENTRY("dynprm.tau_rise", MSK_P_TRISE), ENTRY("dynprm.tau_fall", MSK_P_TFALL),
  ENTRY("dynprm.tendon_strain", MSK_P_EPS0), ENTRY("dynprm.a_min", MSK_P_AMIN),
  ENTRY("dynprm.implicit", MSK_P_IMPLICIT),
  ENTRY("const.max_spring", MSK_MAX_SPRING), ENTRY("const.max_lig", MSK_MAX_LIG),
  ENTRY("const.max_muscle", MSK_MAX_MUSCLE), ENTRY("const.muscle_next_row", MSK_MUSCLE_NEXT_ROW),
  ENTRY("const.lig_row", MSK_LIG_ROW), ENTRY("const.save_extra", MSK_SAVE_EXTRA),
  ENTRY("const.version", MSK_VERSION), ENTRY("const.magic", MSK_MAGIC),
  ENTRY("result.size", sizeof(msk_result)), RESULT(status), RESULT(steps), RESULT(t_final),
  RESULT(t_liftoff), RESULT(com_y), RESULT(com_vy), RESULT(penalty_integral),
  RESULT(peak_fy), RESULT(height), RESULT(discounted), RESULT(t_clear), RESULT(relanded),
  RESULT(t_reland), RESULT(peak_reland), RESULT(com_y_min), RESULT(nrec), RESULT(nsaved),
  RESULT(diverged_step), RESULT(message),
  ENTRY("options.size", sizeof(msk_options)), OPTIONS(t_end), OPTIONS(max_steps),
  OPTIONS(nnode), OPTIONS(node_t), OPTIONS(liftoff_min_t), OPTIONS(record_every),
  OPTIONS(max_rec), OPTIONS(nsave), OPTIONS(save_t), OPTIONS(follow_flight),
};

MSK_API int msk_layout_size(void) { return (int)(sizeof(LAYOUT) / sizeof(LAYOUT[0])); }

MSK_API const char* msk_layout_name(int i) {
  return i >= 0 && i < msk_layout_size() ? LAYOUT[i].name : NULL;
}

MSK_API long msk_layout_value(int i) {
  return i >= 0 && i < msk_layout_size() ? LAYOUT[i].value : -1;
}
