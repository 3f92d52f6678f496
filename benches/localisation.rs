//! Where the local breakage model loses ellipticity: along plane-strain paths like those the
//! mill's sand takes through the nip, the determinant of the acoustic tensor
//! `A_ik(n) = n_j C_ijkl n_l` of the consistent tangent, minimised over the in-plane band
//! normal n (Rudnicki & Rice 1975: a band can form where `min det A <= 0`). Compaction bands
//! (normal along the compression) and shear bands both show as such a minimum; the angle
//! says which. `cargo bench --bench localisation` prints the table.

use breakage::model::tensor::{Sym, Tangent, SQRT2};
use breakage::model::{integrate, Params, Settings, State};

/// The 2 x 2 in-plane acoustic tensor of a Mandel tangent for the normal at angle `theta`
/// from axis 1.
fn acoustic(c: &Tangent, theta: f64) -> [[f64; 2]; 2] {
    // Mandel index of (i, j) and its weight (1 normal, sqrt 2 shear), in-plane only.
    let idx = |i: usize, j: usize| match (i, j) {
        (0, 0) => (0, 1.0),
        (1, 1) => (1, 1.0),
        _ => (5, SQRT2),
    };
    let n = [theta.cos(), theta.sin()];
    let mut a = [[0.0; 2]; 2];
    for (i, row) in a.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().enumerate() {
            for (j, nj) in n.iter().enumerate() {
                for (l, nl) in n.iter().enumerate() {
                    let (p, wp) = idx(i, j);
                    let (q, wq) = idx(k, l);
                    *v += nj * c[(p, q)] / (wp * wq) * nl;
                }
            }
        }
    }
    a
}

/// The smallest of `det A(n) / det A_el(n)` over the normals, and its angle (degrees from
/// axis 1, the direction of the largest compression below).
fn min_det(c: &Tangent, c_el: &Tangent) -> (f64, f64) {
    let det = |a: [[f64; 2]; 2]| a[0][0] * a[1][1] - a[0][1] * a[1][0];
    (0..=180)
        .map(|d| {
            let t = (d as f64).to_radians();
            (det(acoustic(c, t)) / det(acoustic(c_el, t)), d as f64)
        })
        .fold((f64::INFINITY, 0.0), |m, x| if x.0 < m.0 { x } else { m })
}

fn main() {
    let par = Params::quartz_sand();
    let settings = Settings::default();
    let c_el = breakage::model::elastic_tangent(&par, 0.0);
    // The check of the contraction: isotropic elasticity has det A = (K + 4G/3) G for every
    // normal.
    for d in 0..180 {
        let a = acoustic(&c_el, (d as f64).to_radians());
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let exact = (par.k + 4.0 * par.g / 3.0) * par.g;
        assert!(
            (det / exact - 1.0).abs() < 1e-12,
            "{d} deg: {det} vs {exact}"
        );
    }
    // Plane-strain paths, compression positive: axial strain increments along axis 1 with a
    // lateral strain -nu_l times it (0: oedometric) and a shear strain gamma times it.
    let paths = [
        ("oedometric", 0.0, 0.0),
        ("oedometric with shear (gamma = 0.5)", 0.0, 0.5),
        ("oedometric with shear (gamma = 1.0)", 0.0, 1.0),
        ("biaxial, lateral extension 0.3", 0.3, 0.0),
    ];
    let n = 600;
    let total = 0.6;
    for (name, lateral, gamma) in paths {
        println!("\n{name}: eps_11 to {total} in {n} steps");
        println!("| eps_v | p [MPa] | q [MPa] | B | min det A / det A_el | at [deg] |");
        println!("|---|---|---|---|---|---|");
        let mut st = State::default();
        let d = total / n as f64;
        let de = Sym::new(d, -lateral * d, 0.0, 0.0, 0.0, gamma * d * SQRT2);
        let mut eps_v = 0.0;
        let mut first_loss = None;
        for k in 1..=n {
            let u = match integrate(&par, &st, &de, &settings, true) {
                Ok(u) => u,
                Err(e) => {
                    println!("step {k}: {e}");
                    break;
                }
            };
            st = u.state;
            eps_v += d * (1.0 - lateral);
            let (m, at) = min_det(&u.tangent.expect("asked"), &c_el);
            if m <= 0.0 && first_loss.is_none() {
                first_loss = Some((eps_v, at));
            }
            if k % 50 == 0 || (m <= 0.0 && first_loss == Some((eps_v, at))) {
                let s = st.stress;
                let p = (s[0] + s[1] + s[2]) / 3.0;
                let q = breakage::model::tensor::deviator(&s).norm() * (1.5f64).sqrt();
                println!(
                    "| {eps_v:.3} | {:.2} | {:.2} | {:.3} | {m:.3e} | {at} |",
                    p / 1e6,
                    q / 1e6,
                    st.b
                );
            }
        }
        match first_loss {
            Some((e, at)) => {
                println!("loses ellipticity at eps_v = {e:.3}, band normal at {at} deg")
            }
            None => println!("stays elliptic"),
        }
    }
}
