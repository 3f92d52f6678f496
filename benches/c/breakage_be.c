/*
 * A plain backward-Euler UMAT of the same breakage model, written the way a researcher
 * would write it in C: the peer the library's umat_ is timed against (`cargo bench --bench
 * material`, group umat_). One implicit step per increment: the elastic trial state, and
 * where it crushes one Newton solve of the four local equations in (x, z, B, dl) (elastic
 * volumetric and shear strain, breakage, multiplier; the residuals multiplied out as in
 * docs/model.md, the analytic 4 x 4 Jacobian, Gaussian elimination with partial pivoting, a
 * step limited to keep x > 0 and B < 1). The tangent is a forward difference: the step
 * again for each strain component perturbed. No error control, no sub-stepping, no
 * fallback: a step Newton does not converge in 60 iterations asks for PNEWDT = 0.5.
 *
 * PROPS: K, G, Ec, M, omega (degrees), theta. STATEV: B, EVP, ESP, DB, DV, DQ (as the
 * library's first six). ABAQUS conventions: tension positive, engineering shear strain,
 * NDI direct and NSHR shear components.
 */
#include <math.h>
#include <string.h>

typedef struct {
  double k, g, ec, m, s2, c2, th;
} par_t;

/* The local state: x, z, B, dl. */
typedef struct {
  double x, z, b, l;
} loc_t;

static void residual(const par_t *p, double x_tr, double z_tr, double b_n, const loc_t *v,
                     double r[4], double j[16]) {
  double x = v->x, z = v->z, b = v->b, l = v->l;
  double u = 1.0 - b, a = u * u, w = 1.0 - p->th * b;
  double e = p->th * (0.5 * p->k * x * x + 1.5 * p->g * z * z);
  double e_x = p->th * p->k * x, e_z = 3.0 * p->th * p->g * z;
  double kz = 3.0 * p->g / (p->m * p->k);
  double cv = 2.0 * p->s2 / p->k;
  double cs = 6.0 * p->ec * p->g / (p->m * p->m * p->k * p->k);
  double da_w = (-2.0 * u * w + p->th * a) / (w * w);
  r[0] = x * (x - x_tr) + l * cv * a * e / w;
  r[1] = x * x * (z - z_tr) + l * cs * z / w;
  r[2] = b - b_n - 2.0 * l * a * p->c2;
  r[3] = x * x * (a * e / p->ec - 1.0) + kz * kz * z * z;
  if (!j) return;
  j[0] = 2.0 * x - x_tr + l * cv * a * e_x / w;
  j[1] = l * cv * a * e_z / w;
  j[2] = l * cv * e * da_w;
  j[3] = cv * a * e / w;
  j[4] = 2.0 * x * (z - z_tr);
  j[5] = x * x + l * cs / w;
  j[6] = l * cs * z * p->th / (w * w);
  j[7] = cs * z / w;
  j[8] = 0.0;
  j[9] = 0.0;
  j[10] = 1.0 + 4.0 * l * u * p->c2;
  j[11] = -2.0 * a * p->c2;
  j[12] = 2.0 * x * (a * e / p->ec - 1.0) + x * x * a * e_x / p->ec;
  j[13] = x * x * a * e_z / p->ec + 2.0 * kz * kz * z;
  j[14] = -2.0 * x * x * u * e / p->ec;
  j[15] = 0.0;
}

/* Solves j dx = -r (row-major 4 x 4) by Gaussian elimination with partial pivoting. */
static int solve4(double j[16], const double r[4], double dx[4]) {
  double a[4][5];
  for (int i = 0; i < 4; i++) {
    for (int c = 0; c < 4; c++) a[i][c] = j[4 * i + c];
    a[i][4] = -r[i];
  }
  for (int c = 0; c < 4; c++) {
    int piv = c;
    for (int i = c + 1; i < 4; i++)
      if (fabs(a[i][c]) > fabs(a[piv][c])) piv = i;
    if (a[piv][c] == 0.0) return 0;
    if (piv != c)
      for (int k = 0; k < 5; k++) {
        double t = a[c][k];
        a[c][k] = a[piv][k];
        a[piv][k] = t;
      }
    for (int i = c + 1; i < 4; i++) {
      double f = a[i][c] / a[c][c];
      for (int k = c; k < 5; k++) a[i][k] -= f * a[c][k];
    }
  }
  for (int i = 3; i >= 0; i--) {
    double s = a[i][4];
    for (int k = i + 1; k < 4; k++) s -= a[i][k] * dx[k];
    dx[i] = s / a[i][i];
  }
  return 1;
}

/*
 * One backward-Euler step from the host stress `sig` and state `sv` by the host strain
 * increment `de` (NDI direct, NSHR engineering shear): the new host stress and state.
 * Returns 0 where Newton fails.
 */
static int step(const par_t *p, int ndi, int nshr, const double *sig, const double *sv,
                const double *de, double *sig_new, double *sv_new) {
  int n = ndi + nshr;
  double b_n = sv[0], w_n = 1.0 - p->th * b_n;
  /* Compression-positive elastic strains at the start plus the increment (tensor shear). */
  double mean = 0.0, dtr = 0.0;
  for (int i = 0; i < ndi; i++) mean += sig[i], dtr += de[i];
  mean /= 3.0; /* of 3 direct components: a missing one (plane stress) is not supported */
  double eps[6], x_tr = 0.0;
  for (int i = 0; i < n; i++) {
    double s = i < ndi ? sig[i] - mean : sig[i];
    double d = i < ndi ? de[i] : 0.5 * de[i];
    eps[i] = -s / (2.0 * w_n * p->g) - d;
  }
  x_tr = -mean / (w_n * p->k) - dtr;
  double em = 0.0;
  for (int i = 0; i < ndi; i++) em += eps[i];
  em /= 3.0;
  double e2 = 0.0;
  for (int i = 0; i < n; i++) {
    if (i < ndi) eps[i] -= em;
    e2 += (i < ndi ? 1.0 : 2.0) * eps[i] * eps[i];
  }
  double e_norm = sqrt(e2), z_tr = sqrt(2.0 / 3.0) * e_norm;
  memcpy(sv_new, sv, 6 * sizeof(double));
  if (!(x_tr > 0.0)) { /* tension: stress free */
    for (int i = 0; i < n; i++) sig_new[i] = 0.0;
    return 1;
  }
  double u_n = 1.0 - b_n;
  double e_tr = p->th * (0.5 * p->k * x_tr * x_tr + 1.5 * p->g * z_tr * z_tr);
  double kz = 3.0 * p->g / (p->m * p->k * x_tr);
  double y_tr = u_n * u_n * e_tr / p->ec + kz * kz * z_tr * z_tr - 1.0;
  loc_t v = {x_tr, z_tr, b_n, 0.0};
  if (y_tr > 1e-11) {
    double scale = fmax(fmax(x_tr, z_tr), sqrt(2.0 * p->k * p->ec / p->th) / p->k);
    int done = 0;
    for (int it = 0; it < 60 && !done; it++) {
      double r[4], j[16], dx[4];
      residual(p, x_tr, z_tr, b_n, &v, r, j);
      double res = fmax(fmax(fabs(r[0] / (v.x * scale)), fabs(r[1] / (v.x * v.x * scale))),
                        fmax(fabs(r[2]), fabs(r[3] / (v.x * v.x))));
      if (it > 0 && res <= 1e-11) {
        done = 1;
        break;
      }
      if (!solve4(j, r, dx)) return 0;
      double alpha = 1.0;
      if (dx[0] < 0.0) alpha = fmin(alpha, 0.9 * v.x / -dx[0]);
      if (dx[2] > 0.0) alpha = fmin(alpha, 0.9 * (1.0 - v.b) / dx[2]);
      v.x += alpha * dx[0];
      v.z += alpha * dx[1];
      v.b += alpha * dx[2];
      v.l += alpha * dx[3];
    }
    if (!done || v.l < 0.0 || v.b < b_n || !(v.b < 1.0)) return 0;
  }
  double w = 1.0 - p->th * v.b;
  /* Compression-positive stress: w (K x I + 2G sqrt(3/2) z n), n = e_tr / |e_tr|. */
  double f = e_norm > 0.0 ? 2.0 * p->g * sqrt(1.5) * v.z / e_norm : 0.0;
  for (int i = 0; i < n; i++) {
    double s = w * ((i < ndi ? p->k * v.x : 0.0) + f * eps[i]);
    sig_new[i] = -s;
  }
  double pp = w * p->k * v.x, q = 3.0 * w * p->g * v.z;
  double eb = p->th * (0.5 * p->k * v.x * v.x + 1.5 * p->g * v.z * v.z);
  sv_new[0] = v.b;
  sv_new[1] = sv[1] + (x_tr - v.x);
  sv_new[2] = sv[2] + (z_tr - v.z);
  sv_new[3] = sv[3] + eb * (v.b - b_n);
  sv_new[4] = sv[4] + pp * (x_tr - v.x);
  sv_new[5] = sv[5] + q * (z_tr - v.z);
  return 1;
}

void umat_(double *stress, double *statev, double *ddsdde, double *sse, double *spd,
           double *scd, double *rpl, double *ddsddt, double *drplde, double *drpldt,
           const double *stran, const double *dstran, const double *time, const double *dtime,
           const double *temp, const double *dtemp, const double *predef, const double *dpred,
           const char *cmname, const int *ndi, const int *nshr, const int *ntens,
           const int *nstatv, const double *props, const int *nprops, const double *coords,
           const double *drot, double *pnewdt, const double *celent, const double *dfgrd0,
           const double *dfgrd1, const int *noel, const int *npt, const int *layer,
           const int *kspt, const int *jstep, const int *kinc) {
  (void)sse; (void)spd; (void)scd; (void)rpl; (void)ddsddt; (void)drplde; (void)drpldt;
  (void)stran; (void)time; (void)dtime; (void)temp; (void)dtemp; (void)predef; (void)dpred;
  (void)cmname; (void)nstatv; (void)nprops; (void)coords; (void)drot; (void)celent;
  (void)dfgrd0; (void)dfgrd1; (void)noel; (void)npt; (void)layer; (void)kspt; (void)jstep;
  (void)kinc;
  const double deg = 3.14159265358979323846 / 180.0;
  double so = sin(props[4] * deg);
  par_t p = {props[0], props[1], props[2], props[3], so * so, 1.0 - so * so, props[5]};
  int n = *ntens;
  double s0[6], sv0[6], s1[6], sv1[6], sh[6], svh[6], dh[6];
  memcpy(s0, stress, n * sizeof(double));
  memcpy(sv0, statev, 6 * sizeof(double));
  if (!step(&p, *ndi, *nshr, s0, sv0, dstran, s1, sv1)) {
    *pnewdt = 0.5;
    return;
  }
  /* Forward-difference tangent, column by column. */
  for (int c = 0; c < n; c++) {
    double h = 1e-8 * fmax(1e-4, fabs(dstran[c]));
    memcpy(dh, dstran, n * sizeof(double));
    dh[c] += h;
    if (!step(&p, *ndi, *nshr, s0, sv0, dh, sh, svh)) {
      *pnewdt = 0.5;
      return;
    }
    for (int i = 0; i < n; i++) ddsdde[c * n + i] = (sh[i] - s1[i]) / h;
  }
  memcpy(stress, s1, n * sizeof(double));
  memcpy(statev, sv1, 6 * sizeof(double));
}
