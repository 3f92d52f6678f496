//! Reference materials with the exact VUMAT signature (`abaqus_host::VumatFn`), written
//! here so that the solver is verified without any particular material library.

#![allow(dead_code, clippy::too_many_arguments)]

use explicit_fe::{Material, Mesh, Problem, Vumat};
use std::ffi::{c_char, c_int};

/// Bulk modulus (Pa), shear modulus (Pa) and density (kg/m³) of the tests.
pub const K: f64 = 3.0e8;
/// See [`K`].
pub const G: f64 = 2.0e8;
/// See [`K`].
pub const RHO: f64 = 1590.0;

/// Linear isotropic elasticity: PROPS(1) = K, PROPS(2) = G (Pa).
pub fn linear_elastic() -> Vumat {
    // SAFETY: `elastic_vumat` is a VUMAT that writes only within its arguments' sizes.
    unsafe { Vumat::new(elastic_vumat) }
}

/// Perfectly plastic von Mises (radial return): PROPS = K, G, yield stress (Pa);
/// STATEV(1) = equivalent plastic strain, STATEV(2) = plastic work per unit volume (J/m³);
/// enerInelas = plastic work per unit mass.
pub fn perfectly_plastic() -> Vumat {
    // SAFETY: as above.
    unsafe { Vumat::new(plastic_vumat) }
}

/// A material whose stress is PROPS(1) in every component, whatever the strain: with 0 a
/// material with no stress at all (as a cohesionless one is at zero stress: the packaging
/// call shows no stiffness), with 1e30 the garbage a single-precision library returns.
pub fn constant_stress() -> Vumat {
    // SAFETY: as above.
    unsafe { Vumat::new(constant_vumat) }
}

/// The trial stress of linear elasticity, `stressOld + C : strainInc` (tensor shear), per
/// point `i` of a block of `n`, with `nc` components of which `nd` direct.
unsafe fn trial(
    i: usize,
    n: usize,
    nd: usize,
    nc: usize,
    k: f64,
    g: f64,
    de: *const f64,
    so: *const f64,
) -> [f64; 6] {
    let tr: f64 = (0..nd).map(|c| *de.add(i + c * n)).sum();
    let mut s = [0.0; 6];
    for c in 0..nc {
        let d = *de.add(i + c * n);
        s[c] = *so.add(i + c * n)
            + if c < nd {
                (k - 2.0 * g / 3.0) * tr + 2.0 * g * d
            } else {
                2.0 * g * d
            };
    }
    s
}

/// Work of the increment per unit volume, ½ (σ_old + σ_new) : Δε, tensor shear.
unsafe fn work(
    i: usize,
    n: usize,
    nd: usize,
    nc: usize,
    de: *const f64,
    so: *const f64,
    sn: &[f64; 6],
) -> f64 {
    (0..nc)
        .map(|c| {
            let w = if c < nd { 1.0 } else { 2.0 };
            w * 0.5 * (*so.add(i + c * n) + sn[c]) * *de.add(i + c * n)
        })
        .sum()
}

macro_rules! vumat_fn {
    ($name:ident, |$i:ident, $n:ident, $nd:ident, $nc:ident, $props:ident, $de:ident, $so:ident, $st_old:ident, $st_new:ident, $nsv:ident| -> ($sn:ident, $diss:ident) $body:block) => {
        vumat_fn!($name, |$i, $n, $nd, $nc, $props, $de, $so, $st_old, $st_new, $nsv| [_coord_mp, _nfieldv, _field_old, _field_new] -> ($sn, $diss) $body);
    };
    // With coordMp, nfieldv, fieldOld and fieldNew named too.
    ($name:ident, |$i:ident, $n:ident, $nd:ident, $nc:ident, $props:ident, $de:ident, $so:ident, $st_old:ident, $st_new:ident, $nsv:ident| [$coord:ident, $nf:ident, $fo:ident, $fnew:ident] -> ($sn:ident, $diss:ident) $body:block) => {
        pub unsafe extern "C" fn $name(
            nblock: *const c_int,
            ndir: *const c_int,
            nshr: *const c_int,
            nstatev: *const c_int,
            $nf: *const c_int,
            _nprops: *const c_int,
            _lanneal: *const c_int,
            _step_time: *const f64,
            _total_time: *const f64,
            _dt: *const f64,
            _cmname: *const c_char,
            $coord: *const f64,
            _char_length: *const f64,
            $props: *const f64,
            density: *const f64,
            strain_inc: *mut f64,
            _rel_spin_inc: *const f64,
            _temp_old: *const f64,
            _stretch_old: *const f64,
            _defgrad_old: *const f64,
            $fo: *const f64,
            stress_old: *const f64,
            $st_old: *const f64,
            ener_intern_old: *const f64,
            ener_inelas_old: *const f64,
            _temp_new: *const f64,
            _stretch_new: *const f64,
            _defgrad_new: *const f64,
            $fnew: *const f64,
            stress_new: *mut f64,
            $st_new: *mut f64,
            ener_intern_new: *mut f64,
            ener_inelas_new: *mut f64,
            _cmname_len: usize,
        ) {
            let ($n, $nd) = (*nblock as usize, *ndir as usize);
            let $nc = $nd + *nshr as usize;
            let $nsv = *nstatev as usize;
            let ($de, $so) = (strain_inc as *const f64, stress_old);
            for $i in 0..$n {
                let ($sn, $diss): ([f64; 6], f64) = $body;
                for c in 0..$nc {
                    *stress_new.add($i + c * $n) = $sn[c];
                }
                let w = work($i, $n, $nd, $nc, $de, $so, &$sn);
                let rho = *density.add($i);
                *ener_intern_new.add($i) = *ener_intern_old.add($i) + w / rho;
                *ener_inelas_new.add($i) = *ener_inelas_old.add($i) + $diss / rho;
            }
        }
    };
}

vumat_fn!(elastic_vumat, |i,
                          n,
                          nd,
                          nc,
                          props,
                          de,
                          so,
                          st_old,
                          st_new,
                          nsv|
 -> (sn, diss) {
    let sn = trial(i, n, nd, nc, *props, *props.add(1), de, so);
    for v in 0..nsv {
        *st_new.add(i + v * n) = *st_old.add(i + v * n);
    }
    (sn, 0.0)
});

vumat_fn!(plastic_vumat, |i,
                          n,
                          nd,
                          nc,
                          props,
                          de,
                          so,
                          st_old,
                          st_new,
                          nsv|
 -> (sn, diss) {
    let (g, sy) = (*props.add(1), *props.add(2));
    let mut s = trial(i, n, nd, nc, *props, g, de, so);
    let p = (s[0] + s[1] + s[2]) / 3.0;
    let dev: [f64; 6] = std::array::from_fn(|c| if c < 3 { s[c] - p } else { s[c] });
    let j2: f64 = (0..nc)
        .map(|c| {
            if c < nd {
                dev[c] * dev[c]
            } else {
                2.0 * dev[c] * dev[c]
            }
        })
        .sum();
    let q = (1.5 * j2).sqrt();
    let mut dp = 0.0;
    let mut diss = 0.0;
    if q > sy {
        dp = (q - sy) / (3.0 * g);
        let f = sy / q;
        for c in 0..nc {
            s[c] = if c < 3 { p + f * dev[c] } else { f * dev[c] };
        }
        // Radial return: the plastic work of the step is sy dp.
        diss = sy * dp;
    }
    if nsv >= 2 {
        *st_new.add(i) = *st_old.add(i) + dp;
        *st_new.add(i + n) = *st_old.add(i + n) + diss;
    }
    (s, diss)
});

vumat_fn!(constant_vumat, |i,
                           n,
                           nd,
                           nc,
                           props,
                           de,
                           so,
                           st_old,
                           st_new,
                           nsv|
 -> (sn, diss) {
    let _ = (nd, nc, de, so, st_old, st_new, nsv, i, n);
    ([*props; 6], 0.0)
});

/// The probe of the non-local tests: elastic (PROPS 1-4 are not K and G: the module's K and
/// G are used), STATEV(1) a function of the point's position coordMp (see [`probe_value`]),
/// and the fieldOld / fieldNew(:, 1) it is given kept in STATEV(2) and STATEV(3).
pub fn probe() -> Vumat {
    // SAFETY: as above.
    unsafe { Vumat::new(probe_vumat) }
}

/// STATEV(1) of the probe at (x, y): PROPS(1) + PROPS(2) x + PROPS(3) y + PROPS(4)
/// sin(x/h) cos(y/h), h = 0.1 mm.
pub fn probe_value(props: &[f64], x: f64, y: f64) -> f64 {
    let h = 1e-4;
    props[0] + props[1] * x + props[2] * y + props[3] * (x / h).sin() * (y / h).cos()
}

vumat_fn!(probe_vumat, |i, n, nd, nc, props, de, so, st_old, st_new, nsv| [coord, nf, fo, fnew] -> (sn, diss) {
    let _ = st_old;
    let sn = trial(i, n, nd, nc, K, G, de, so);
    let pr = std::slice::from_raw_parts(props, 4);
    *st_new.add(i) = probe_value(pr, *coord.add(i), *coord.add(i + n));
    if nsv >= 3 {
        let (a, b) = if *nf > 0 {
            (*fo.add(i), *fnew.add(i))
        } else {
            (f64::NAN, f64::NAN)
        };
        *st_new.add(i + n) = a;
        *st_new.add(i + 2 * n) = b;
    }
    (sn, 0.0)
});

/// A material whose stress follows its field as well as its strain: elastic with the
/// module's K and G, plus PROPS(1) times the change of fieldNew(:, 1) since the increment
/// before (kept in STATEV(2)) on each direct stress; STATEV(1) counts the increments (so
/// its average moves at every averaging). Its stiffness is the elastic one; a stress change
/// over an increment at a moved field is not.
#[allow(dead_code)]
pub fn field_driven() -> Vumat {
    // SAFETY: as above.
    unsafe { Vumat::new(field_driven_vumat) }
}

vumat_fn!(field_driven_vumat, |i, n, nd, nc, props, de, so, st_old, st_new, nsv| [coord, nf, fo, fnew] -> (sn, diss) {
    let _ = (coord, fo);
    let mut sn = trial(i, n, nd, nc, K, G, de, so);
    let f = if *nf > 0 { *fnew.add(i) } else { 0.0 };
    if nsv >= 2 {
        let drift = *props * (f - *st_old.add(i + n));
        for c in 0..nd {
            sn[c] += drift;
        }
        *st_new.add(i) = *st_old.add(i) + 1.0;
        *st_new.add(i + n) = f;
    }
    (sn, 0.0)
});

/// The linear elastic material of [`linear_elastic`] with the module's K, G and density.
#[allow(dead_code)]
pub fn elastic(v: &Vumat) -> Material<'_> {
    Material {
        vumat: v,
        name: "ELASTIC".into(),
        props: vec![K, G],
        state0: vec![0.0],
        density: RHO,
        moduli: (K, G),
        integrated_state: Vec::new(),
    }
}

/// The perfectly plastic material of [`perfectly_plastic`] with the module's K, G and density
/// and a yield stress of `sy` (Pa), its plastic strain (STATEV(2)) integrated.
#[allow(dead_code)]
pub fn plastic(v: &Vumat, sy: f64) -> Material<'_> {
    Material {
        vumat: v,
        name: "J2".into(),
        props: vec![K, G, sy],
        state0: vec![0.0; 2],
        density: RHO,
        moduli: (K, G),
        integrated_state: vec![1],
    }
}

/// The test column's sink: elements whose centroid is below y = 0 are marked, below
/// `-depth` frozen; frozen nodes move on at `speed`.
pub struct Sink {
    pub depth: f64,
    pub speed: f64,
}

impl explicit_fe::Hooks for Sink {
    fn marks(&self, c: [f64; 2]) -> bool {
        c[1] < 0.0
    }
    fn freezes(&self, c: [f64; 2], _touching: bool) -> bool {
        c[1] < -self.depth
    }
    fn carry_velocity(&self, _t: f64) -> [f64; 2] {
        [0.0, -self.speed]
    }
}

/// An elastic column (3 x 10 elements, 1 x 2 mm, mass scaled 100 times) falling at 2 m/s
/// through `sink` under gravity and a 10 kPa pressure on its top, held in x on its left.
#[allow(dead_code)]
pub fn falling_column<'a>(v: &'a Vumat, sink: &'a Sink) -> (Mesh, Problem<'a>) {
    let mesh = Mesh::rectangle(0.0, 1e-3, 0.0, 2e-3, 3, 10);
    let mut p = Problem::new(mesh.clone(), elastic(v));
    p.hooks = sink;
    p.mass_scaling = 100.0;
    p.gravity = [0.0, -9.81];
    p.pressure = 1e4;
    p.pressure_edges = mesh.top_edges();
    p.initial_velocity = Some(vec![[0.0, -2.0]; mesh.nodes.len()]);
    for j in 0..=mesh.ny {
        p.prescribed.push((mesh.node(0, j), 0, 0.0));
    }
    (mesh, p)
}
