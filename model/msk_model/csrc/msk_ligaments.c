/* msk_ligaments.c: the ligament torques of Anderson & Pandy (1999), eq. 4, on the 17 joint
 * coordinates q7..q23 (coefficients: msk_model/ligaments.py; rows in numeric "msk_core").
 */
#include "msk_internal.h"

/* eq. 4: T = K1 exp(K2 (q - th2)) + K3 exp(K4 (q - th1)), into qfrc_passive; each torque
 * into userdata MSK_U_LIG and their summed squares (eq. 11's integrand) MSK_U_LIGSQ */
void msk_ligaments(const mjModel* m, mjData* d) {
  const mjtNum* c = core(m);
  int nlig = (int)c[MSK_C_NLIG];
  double sq = 0.0;
  for (int j = 0; j < nlig; j++) {
    const mjtNum* r = c + MSK_C_LIG + MSK_LIG_ROW * j;
    int dof = (int)r[0];
    double q = d->qpos[m->jnt_qposadr[m->dof_jntid[dof]]];
    double t = r[1] * exp_clamped(m, r[2] * (q - r[6])) +
               r[3] * exp_clamped(m, r[4] * (q - r[5]));
    d->qfrc_passive[dof] += t;
    d->userdata[MSK_U_LIG + j] = t;
    sq += t * t;
  }
  d->userdata[MSK_U_LIGSQ] = sq;
}
