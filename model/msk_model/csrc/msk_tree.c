/* msk_tree.c: the linear algebra of the implicit ground step (msk_damping.c): its matrix
 * assembled and factored without fill-in in the sparsity of the mass matrix (a dof couples
 * only with its ancestors and descendants), and dense pivoted elimination for the rest.
 */
#include "msk_internal.h"

/* Solve a x = b in place (x into b) for the n x n row-major a, destroyed: Gaussian
 * elimination with partial pivoting. Returns 0 if a pivot vanished. */
int msk_lu_solve(mjtNum* a, mjtNum* b, int n) {
  for (int k = 0; k < n; k++) {
    int piv = k;
    double best = fabs(a[k * n + k]);
    for (int i = k + 1; i < n; i++)
      if (fabs(a[i * n + k]) > best) { best = fabs(a[i * n + k]); piv = i; }
    if (!(best > 0.0)) return 0;
    if (piv != k) {
      for (int j = k; j < n; j++) {
        mjtNum t = a[k * n + j]; a[k * n + j] = a[piv * n + j]; a[piv * n + j] = t;
      }
      mjtNum t = b[k]; b[k] = b[piv]; b[piv] = t;
    }
    const mjtNum* rk = a + k * n;
    double inv = 1.0 / rk[k];
    for (int i = k + 1; i < n; i++) {
      mjtNum* ri = a + i * n;
      double l = ri[k] * inv;
      if (l == 0.0) continue;
      for (int j = k + 1; j < n; j++) ri[j] -= l * rk[j];
      b[i] -= l * b[k];
    }
  }
  for (int k = n - 1; k >= 0; k--) {
    double s = b[k];
    for (int j = k + 1; j < n; j++) s -= a[k * n + j] * b[j];
    b[k] = s / a[k * n + k];
  }
  return 1;
}

/* The matrices of the ground step have the sparsity of the mass matrix, a_ij = 0 unless
 * dof i is an ancestor of dof j or the reverse, and are kept in its layout (M_rowadr,
 * M_colind: row i lists i's ancestors, root first, then i): lo[adr_i + k] = a(i, anc_k),
 * up[adr_i + k] = a(anc_k, i), the diagonal in lo[adr_i + nnz_i - 1]. */

/* whether the mass matrix's rows list every dof's whole chain of ancestors */
int msk_tree_layout(const mjModel* m) {
  for (int k = 0; k < m->nv; k++) {
    int p = m->dof_parentid[k], n = m->M_rownnz[k];
    if (n != (p >= 0 ? m->M_rownnz[p] + 1 : 1)) return 0;
    if (p >= 0 && m->M_colind[m->M_rowadr[k] + n - 2] != p) return 0;
  }
  return 1;
}

/* LU factors of (lo, up) in place, eliminating from the leaves up (no fill-in): the
 * multiplier of row anc_k by pivot i goes to up[adr_i + k]. No pivoting: returns 0 if a
 * pivot falls below 1e-9 of its diagonal's first value. */
int msk_tree_factor(const mjModel* m, mjtNum* restrict lo, mjtNum* restrict up,
                    mjtNum* restrict diag) {
  const int *rowadr = m->M_rowadr, *rownnz = m->M_rownnz, *colind = m->M_colind;
  for (int k = 0; k < m->nv; k++) diag[k] = fabs(lo[rowadr[k] + rownnz[k] - 1]);
  for (int k = m->nv - 1; k >= 0; k--) {
    int ak = rowadr[k], nk = rownnz[k] - 1;
    double piv = lo[ak + nk];
    if (!(fabs(piv) > 1e-9 * diag[k])) return 0;
    double inv = 1.0 / piv;
    for (int a = nk - 1; a >= 0; a--) {
      int ai = rowadr[colind[ak + a]]; /* row anc_a: its ancestors are anc_0 .. anc_a-1 */
      double li = up[ak + a] * inv, mi = lo[ak + a] * inv;
      mjtNum* restrict loi = lo + ai;
      mjtNum* restrict upi = up + ai;
      const mjtNum* restrict lok = lo + ak;
      const mjtNum* restrict upk = up + ak;
      for (int c = 0; c < a; c++) {
        loi[c] -= li * lok[c];
        upi[c] -= mi * upk[c];
      }
      loi[a] -= li * lok[a];
      up[ak + a] = li;
    }
  }
  return 1;
}

/* x = a^-1 b in place, a factored by msk_tree_factor */
void msk_tree_solve(const mjModel* m, const mjtNum* lo, const mjtNum* up, mjtNum* b) {
  const int *rowadr = m->M_rowadr, *rownnz = m->M_rownnz, *colind = m->M_colind;
  for (int k = m->nv - 1; k >= 0; k--) {
    double bk = b[k];
    if (bk == 0.0) continue;
    int ak = rowadr[k], nk = rownnz[k] - 1;
    for (int a = 0; a < nk; a++) b[colind[ak + a]] -= up[ak + a] * bk;
  }
  for (int k = 0; k < m->nv; k++) {
    int ak = rowadr[k], nk = rownnz[k] - 1;
    double s = b[k];
    for (int a = 0; a < nk; a++) s -= lo[ak + a] * b[colind[ak + a]];
    b[k] = s / lo[ak + nk];
  }
}

/* the dense nv x nv row-major matrix of (lo, up) */
void msk_tree_dense(const mjModel* m, const mjtNum* lo, const mjtNum* up, mjtNum* A) {
  int nv = m->nv;
  mju_zero(A, nv * nv);
  for (int i = 0; i < nv; i++) {
    int ai = m->M_rowadr[i], ni = m->M_rownnz[i] - 1;
    for (int a = 0; a < ni; a++) {
      int j = m->M_colind[ai + a];
      A[i * nv + j] = lo[ai + a];
      A[j * nv + i] = up[ai + a];
    }
    A[i * nv + i] = lo[ai + ni];
  }
}

/* The accumulation of group g's springs for ground_matrix: the dampers (the diagonal of
 * K) into the lower triangle of S, and a sliding friction force's dependence on the
 * vertical velocity into C; returns whether C was written. */
static int group_terms(const ground_set* w, int g, double K[][3][3], mjtNum* S, mjtNum* C) {
  int n = w->gn[g], cross = 0;
  const mjtNum* Jg = w->J + w->goff[g];
  mju_zero(S, n * n);
  for (int k = 0; k < w->gns[g]; k++) {
    int s = w->gsp[g][k], ns = w->sn[s];
    const mjtNum* j0 = Jg + 3 * k * n;
    for (int q = 0; q < 3; q++) {
      double kq = K[s][q][q];
      if (kq == 0.0) continue;
      const mjtNum* restrict jq = j0 + q * n;
      for (int a = 0; a < ns; a++) {
        double wa = kq * jq[a];
        mjtNum* restrict sa = S + a * n;
        for (int b = 0; b <= a; b++) sa[b] += wa * jq[b];
      }
    }
    for (int q = 0; q < 3; q += 2) {
      double kq = K[s][q][1];
      if (kq == 0.0) continue;
      if (!cross) mju_zero(C, n * n);
      cross = 1;
      const mjtNum* restrict jq = j0 + q * n;
      const mjtNum* restrict jy = j0 + n;
      for (int a = 0; a < ns; a++) {
        double wa = kq * jq[a];
        mjtNum* restrict ca = C + a * n;
        for (int b = 0; b < ns; b++) ca[b] += wa * jy[b];
      }
    }
  }
  return cross;
}

/* (lo, up) = M + dt B - dt sum_s J_s' K_s J_s in the mass matrix's layout: a group's
 * dofs are a root path, so the ancestors of its a-th dof are its dofs 0 .. a-1, at the
 * same places in that dof's row. B is eq. 5's joint damping, which MuJoCo's Euler step
 * treats implicitly. */
static void ground_matrix(const mjModel* m, const mjData* d, const ground_set* w,
                          double K[][3][3], mjtNum* lo, mjtNum* up, mjtNum* S, mjtNum* C) {
  int nv = m->nv;
  double dt = m->opt.timestep;
  mju_copy(lo, d->M, m->nC);
  mju_copy(up, d->M, m->nC);
  for (int i = 0; i < nv; i++) lo[m->M_rowadr[i] + m->M_rownnz[i] - 1] += dt * m->dof_damping[i];
  for (int g = 0; g < w->ng; g++) {
    int n = w->gn[g];
    const int* zg = w->gz + g * nv;
    int cross = group_terms(w, g, K, S, C);
    for (int a = 0; a < n; a++) {
      int ai = m->M_rowadr[zg[a]];
      const mjtNum* sa = S + a * n;
      mjtNum* loa = lo + ai;
      mjtNum* upa = up + ai;
      for (int b = 0; b <= a; b++) {
        loa[b] -= dt * sa[b];
        upa[b] -= dt * sa[b];
      }
      if (cross) {
        const mjtNum* ca = C + a * n;
        for (int b = 0; b < a; b++) {
          loa[b] -= dt * ca[b];
          upa[b] -= dt * C[b * n + a];
        }
        loa[a] -= dt * ca[a];
      }
    }
  }
}

/* the matrix for the laws' derivatives K, factored if the tree elimination can (returns
 * 1), else as assembled, for pivoted elimination (returns 0) */
int msk_ground_factor(const mjModel* m, const mjData* d, const ground_set* w,
                      double K[][3][3], mjtNum* lo, mjtNum* up, mjtNum* S, mjtNum* C,
                      mjtNum* diag, int tree) {
  ground_matrix(m, d, w, K, lo, up, S, C);
  if (tree && msk_tree_factor(m, lo, up, diag)) return 1;
  if (tree) ground_matrix(m, d, w, K, lo, up, S, C); /* a small pivot: start over */
  return 0;
}
