/*
 * A foreign UMAT for the driver tests: isotropic linear elasticity (PROPS: E, nu), in
 * ABAQUS conventions. It asks for a smaller increment (PNEWDT = 0.5) whenever a strain
 * increment component exceeds 1e-3 in magnitude, as a UMAT with a step-size limit would.
 */
#include <math.h>

void umat_(double *stress, double *statev, double *ddsdde, double *sse, double *spd,
           double *scd, double *rpl, double *ddsddt, double *drplde, double *drpldt,
           const double *stran, const double *dstran, const double *time, const double *dtime,
           const double *temp, const double *dtemp, const double *predef, const double *dpred,
           const char *cmname, const int *ndi, const int *nshr, const int *ntens,
           const int *nstatv, const double *props, const int *nprops, const double *coords,
           const double *drot, double *pnewdt, const double *celent, const double *dfgrd0,
           const double *dfgrd1, const int *noel, const int *npt, const int *layer,
           const int *kspt, const int *jstep, const int *kinc) {
  double e = props[0], nu = props[1];
  double lam = e * nu / ((1 + nu) * (1 - 2 * nu)), g = e / (2 * (1 + nu));
  int i, j, n = *ntens;
  (void)statev; (void)scd; (void)rpl; (void)ddsddt; (void)drplde; (void)drpldt; (void)stran;
  (void)time; (void)dtime; (void)temp; (void)dtemp; (void)predef; (void)dpred; (void)cmname;
  (void)nshr; (void)nstatv; (void)nprops; (void)coords; (void)drot; (void)celent;
  (void)dfgrd0; (void)dfgrd1; (void)noel; (void)npt; (void)layer; (void)kspt; (void)jstep;
  (void)kinc; (void)spd;
  for (i = 0; i < n; i++)
    if (fabs(dstran[i]) > 1e-3) {
      *pnewdt = 0.5;
      return;
    }
  for (j = 0; j < n; j++)
    for (i = 0; i < n; i++) ddsdde[j * n + i] = 0.0;
  for (i = 0; i < *ndi; i++) {
    for (j = 0; j < *ndi; j++) ddsdde[j * n + i] = lam;
    ddsdde[i * n + i] = lam + 2 * g;
  }
  for (i = *ndi; i < n; i++) ddsdde[i * n + i] = g;
  for (i = 0; i < n; i++) {
    double ds = 0;
    for (j = 0; j < n; j++) ds += ddsdde[j * n + i] * dstran[j];
    *sse += 0.5 * (2 * stress[i] + ds) * dstran[i];
    stress[i] += ds;
  }
}
