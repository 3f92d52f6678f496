/*
 * Reference materials for the speed benchmarks: isotropic linear elasticity written the plain
 * way, as a UMAT and as a VUMAT (PROPS: K, G; the rest ignored), with the exact ABAQUS
 * signatures. What `cargo bench --bench material` compares the breakage entry points with
 * when they take their elastic fast path.
 */
#include <stddef.h>

void umat_(double *stress, double *statev, double *ddsdde, double *sse, double *spd,
           double *scd, double *rpl, double *ddsddt, double *drplde, double *drpldt,
           const double *stran, const double *dstran, const double *time, const double *dtime,
           const double *temp, const double *dtemp, const double *predef, const double *dpred,
           const char *cmname, const int *ndi, const int *nshr, const int *ntens,
           const int *nstatv, const double *props, const int *nprops, const double *coords,
           const double *drot, double *pnewdt, const double *celent, const double *dfgrd0,
           const double *dfgrd1, const int *noel, const int *npt, const int *layer,
           const int *kspt, const int *jstep, const int *kinc, size_t cmname_len) {
  double k = props[0], g = props[1], lam = k - 2.0 * g / 3.0;
  int i, j, n = *ntens, nd = *ndi;
  (void)statev; (void)spd; (void)scd; (void)rpl; (void)ddsddt; (void)drplde; (void)drpldt;
  (void)stran; (void)time; (void)dtime; (void)temp; (void)dtemp; (void)predef; (void)dpred;
  (void)cmname; (void)nshr; (void)nstatv; (void)nprops; (void)coords; (void)drot;
  (void)pnewdt; (void)celent; (void)dfgrd0; (void)dfgrd1; (void)noel; (void)npt; (void)layer;
  (void)kspt; (void)jstep; (void)kinc; (void)cmname_len;
  for (j = 0; j < n; j++)
    for (i = 0; i < n; i++) ddsdde[j * n + i] = 0.0;
  for (i = 0; i < nd; i++) {
    for (j = 0; j < nd; j++) ddsdde[j * n + i] = lam;
    ddsdde[i * n + i] = lam + 2.0 * g;
  }
  for (i = nd; i < n; i++) ddsdde[i * n + i] = g;
  for (i = 0; i < n; i++) {
    double ds = 0.0;
    for (j = 0; j < n; j++) ds += ddsdde[j * n + i] * dstran[j];
    *sse += 0.5 * (2.0 * stress[i] + ds) * dstran[i];
    stress[i] += ds;
  }
}

void vumat_(const int *nblock, const int *ndir, const int *nshr, const int *nstatev,
            const int *nfieldv, const int *nprops, const int *lanneal, const double *steptime,
            const double *totaltime, const double *dt, const char *cmname,
            const double *coordmp, const double *charlength, const double *props,
            const double *density, const double *straininc, const double *relspininc,
            const double *tempold, const double *stretchold, const double *defgradold,
            const double *fieldold, const double *stressold, const double *stateold,
            const double *enerinternold, const double *enerinelasold, const double *tempnew,
            const double *stretchnew, const double *defgradnew, const double *fieldnew,
            double *stressnew, double *statenew, double *enerinternnew, double *enerinelasnew,
            size_t cmname_len) {
  int nb = *nblock, nd = *ndir, nc = *ndir + *nshr, i, k;
  double g2 = 2.0 * props[1], lam = props[0] - g2 / 3.0;
  (void)nstatev; (void)nfieldv; (void)nprops; (void)lanneal; (void)steptime; (void)totaltime;
  (void)dt; (void)cmname; (void)coordmp; (void)charlength; (void)relspininc; (void)tempold;
  (void)stretchold; (void)defgradold; (void)fieldold; (void)stateold; (void)tempnew;
  (void)stretchnew; (void)defgradnew; (void)fieldnew; (void)statenew; (void)cmname_len;
  for (i = 0; i < nb; i++) {
    double tr = 0.0, w = 0.0;
    for (k = 0; k < nd; k++) tr += straininc[i + k * nb];
    for (k = 0; k < nc; k++) {
      double d = straininc[i + k * nb];
      double s = stressold[i + k * nb] + g2 * d + (k < nd ? lam * tr : 0.0);
      stressnew[i + k * nb] = s;
      w += (k < nd ? 1.0 : 2.0) * 0.5 * (s + stressold[i + k * nb]) * d;
    }
    enerinternnew[i] = enerinternold[i] + w / density[i];
    enerinelasnew[i] = enerinelasold[i];
  }
}
