//! Grain size distributions against independent numerical quadrature and limits.

use breakage::gsd::{Distribution, Fractal, Grading, SieveTable};

/// ∫ D^k f(D) dD over [lo, hi] by composite Simpson in t = ln D (f(D) D dt), with `n`
/// intervals: an independent check of the closed-form moments.
fn quad(dist: &dyn Distribution, k: f64, lo: f64, hi: f64, n: usize) -> f64 {
    let (a, b) = (lo.ln(), hi.ln());
    let h = (b - a) / n as f64;
    // exp(ln D) may fall a hair outside [lo, hi]; keep the abscissae inside the segment.
    let (lo_in, hi_in) = (lo * (1.0 + 1e-14), hi * (1.0 - 1e-14));
    let g = |t: f64| {
        let d = t.exp().clamp(lo_in, hi_in);
        d.powf(k) * dist.density(d) * d
    };
    let mut s = g(a) + g(b);
    for i in 1..n {
        s += g(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

fn lab_table() -> SieveTable {
    // A lab grading: sizes in m, passing fractions.
    SieveTable::new(
        &[0.15e-3, 0.3e-3, 0.6e-3, 1.18e-3, 2.36e-3],
        &[0.0, 0.12, 0.45, 0.83, 1.0],
    )
    .unwrap()
}

#[test]
fn sieve_table_moments_match_quadrature() {
    let t = lab_table();
    let sizes = t.sizes().to_vec();
    for k in [-1.0, 0.0, 0.5, 1.0, 2.0, 3.0] {
        // Quadrature segment by segment (the density jumps at sieve sizes).
        let q: f64 = sizes.windows(2).map(|w| quad(&t, k, w[0], w[1], 400)).sum();
        let m = t.moment(k);
        assert!(
            (m / q - 1.0).abs() < 1e-10,
            "k = {k}: closed form {m}, quadrature {q}"
        );
    }
    assert!((t.moment(0.0) - 1.0).abs() < 1e-15);
    // Linear in log D between sieves: the passing fraction at the geometric mean.
    let mid = (0.3e-3f64 * 0.6e-3).sqrt();
    assert!((t.passing(mid) - 0.285).abs() < 1e-12);
    assert_eq!(t.passing(0.1e-3), 0.0);
    assert_eq!(t.passing(3e-3), 1.0);
}

#[test]
fn fractal_moments_match_quadrature_for_any_dimension() {
    for a in [2.5, 2.6, 2.8, 2.95, 2.999, 3.0] {
        let f = Fractal::new(1e-6, 1.18e-3, a).unwrap();
        for k in [-1.0, 0.0, 1.0, 2.0, 3.0] {
            let q = quad(&f, k, 1e-6, 1.18e-3, 4000);
            let m = f.moment(k);
            assert!((m / q - 1.0).abs() < 1e-9, "a = {a}, k = {k}: {m} vs {q}");
        }
        assert!((f.passing(1.18e-3) - 1.0).abs() < 1e-15 && f.passing(1e-6) == 0.0);
    }
}

#[test]
fn fractal_closed_forms_are_continuous_at_dimension_three() {
    let (dm, dmax): (f64, f64) = (1e-6, 1.18e-3);
    let l = (dmax / dm).ln();
    let f3 = Fractal::new(dm, dmax, 3.0).unwrap();
    // The logarithmic limit of the seed paper, explicitly.
    for d in [2e-6, 1e-5, 1e-4, 1e-3] {
        assert!((f3.passing(d) - (d / dm).ln() / l).abs() < 1e-15);
    }
    for k in [-1.0f64, 1.0, 2.0] {
        let explicit = (dmax.powf(k) - dm.powf(k)) / (k * l);
        assert!((f3.moment(k) / explicit - 1.0).abs() < 1e-12);
    }
    // Approaching a = 3 from below: every output converges linearly in 3 - a.
    for eps in [1e-4, 1e-7, 1e-10] {
        let f = Fractal::new(dm, dmax, 3.0 - eps).unwrap();
        for k in [-1.0, 2.0] {
            let rel = (f.moment(k) / f3.moment(k) - 1.0).abs();
            assert!(rel < 50.0 * eps, "eps {eps}, k {k}: {rel}");
        }
        for d in [1e-5, 3e-4] {
            assert!((f.passing(d) - f3.passing(d)).abs() < 10.0 * eps);
            assert!((f.density(d) / f3.density(d) - 1.0).abs() < 10.0 * eps);
        }
    }
}

#[test]
fn grading_index_of_a_sieve_table() {
    let g = Grading::new(lab_table(), Fractal::new(1e-6, 2.36e-3, 2.7).unwrap());
    let sizes = g.initial.sizes().to_vec();
    let j20: f64 = sizes
        .windows(2)
        .map(|w| quad(&g.initial, 2.0, w[0], w[1], 400))
        .sum();
    let j2u = quad(&g.ultimate, 2.0, 1e-6, 2.36e-3, 4000);
    let theta = 1.0 - j2u / j20;
    assert!(
        (g.grading_index() - theta).abs() < 1e-9,
        "{} vs {theta}",
        g.grading_index()
    );
    assert!(theta > 0.0 && theta < 1.0);
    // The roller-mill feed (0.6 to 1.18 mm, log-uniform; a = 3 down to 1 µm), by hand:
    // J20 = (D2² - D1²) / (2 ln(D2/D1)), J2u = (DM² - Dm²) / (2 ln(DM/Dm)).
    let feed = Grading::mill_feed();
    let j20 = (1.18e-3f64.powi(2) - 0.6e-3f64.powi(2)) / (2.0 * (1.18f64 / 0.6).ln());
    let j2u = (1.18e-3f64.powi(2) - 1e-6f64.powi(2)) / (2.0 * 1180f64.ln());
    assert!((feed.grading_index() - (1.0 - j2u / j20)).abs() < 1e-14);
}

#[test]
fn current_gsd_sizes_and_surfaces() {
    let g = Grading::mill_feed();
    let rho = 2650.0;
    for b in [0.0, 0.1, 0.5, 0.9] {
        for x in [10.0, 50.0, 80.0] {
            let d = g.characteristic_size(x, b).unwrap();
            assert!((g.passing(d, b) - x / 100.0).abs() < 1e-10, "B {b}, D{x}");
        }
        // Moments are linear in B, and the new surface is the change of specific surface.
        let s = g.specific_surface(b, rho);
        assert!((s - g.specific_surface(0.0, rho) - g.new_surface(b, rho)).abs() < 1e-12 * s);
    }
    // Breakage makes the sand finer: D50 falls and the surface grows with B.
    let d50: Vec<f64> = [0.0, 0.3, 0.6, 0.9]
        .iter()
        .map(|&b| g.characteristic_size(50.0, b).unwrap())
        .collect();
    assert!(d50.windows(2).all(|w| w[1] < w[0]), "{d50:?}");
    // Unbroken feed: specific surface of log-uniform spheres 0.6–1.18 mm, by hand.
    let jm1 = (1.0 / 0.6e-3 - 1.0 / 1.18e-3) / (1.18f64 / 0.6).ln();
    assert!((g.specific_surface(0.0, rho) - 6.0 * jm1 / rho).abs() < 1e-12);
    assert!(
        g.characteristic_size(0.0, 0.5).is_none() && g.characteristic_size(50.0, 1.5).is_none()
    );
}
