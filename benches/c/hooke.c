/*
 * Reference material for the speed benchmarks: isotropic linear elasticity written the plain
 * way as a VUMAT (PROPS: K, G; the rest ignored), with the exact ABAQUS signature. What
 * `cargo bench --bench material` compares the breakage VUMAT with on elastic blocks (the
 * UMAT reference is the driver tests' linear_umat.c).
 */
#include <stddef.h>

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
