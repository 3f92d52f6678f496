//! The fully integrated quadrilateral: 2 x 2 Gauss points, each a material point of its own
//! through the same VUMAT blocks, with the mean dilatation over the element (B-bar for the
//! strain rate, F-bar for the deformation gradient: de Souza Neto et al. 1996), so that
//! plastic flow at constant volume does not lock. It has no zero-energy modes and needs no
//! hourglass control: the reference the one-point element is measured against (ABAQUS's
//! `CPE4`).
//!
//! At point g with gradients ∇N(g) and the element's mean gradients b̄ (the one-point
//! element's), the velocity gradient is `L̄ = L(g) + ½ (div̄ - div(g)) I` (plane strain: the
//! in-plane dilatation replaced by the element's mean), the deformation gradient
//! `F̄ = F(g) (J̄ / det F(g))^½` with `J̄ = A / A₀`, and the nodal forces
//! `f_I = -Σ_g det J(g) [σ(g) ∇N_I(g) + ½ (σ11 + σ22)(g) (b̄_I - ∇N_I(g))]`, the power of σ
//! on L̄ exactly. Without the mean dilatation (`Formulation::FullPlain`) each point keeps its
//! own `L(g)`, `F(g)` and forces `-Σ_g det J(g) σ(g) ∇N_I(g)`.

// Index loops over components and nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use crate::element::{
    char_length, defgrad, gradients, point_gradients, point_gradients_det, polar, shape, GAUSS,
};
use crate::material::MAX_INTEGRATED;
use crate::pass::{
    active, call_material, element_rates, point_inputs, shown_modulus, stress_step, write_fields,
    Ctx, Elem, Kin, PassStats, PointKin, PointMotion, Scratch, IMPLAUSIBLE_STRESS, NCOMP,
};
use abaqus_host::VumatBlock;

/// Points per element.
const NP: usize = 4;

/// State variables whose element means are summed in registers (more are summed in place).
const MAX_MEAN_STATE: usize = 16;

/// F-bar: `f` scaled to the determinant `jbar`, and its rotation.
fn f_bar(f: [f64; 4], jbar: f64) -> ([f64; 4], (f64, f64)) {
    let det = f[0] * f[3] - f[1] * f[2];
    let a = (jbar / det).sqrt();
    let fb = f.map(|v| a * v);
    (fb, polar(&fb))
}

/// The kinematics of element `e` into `kin` and its four points' VUMAT inputs at slots
/// `4 j .. 4 j + 3`, with the mean dilatation or not (`bar`); `Err(area)` for an element (or
/// a point) inverted. Written in place: the records are too large to move by value per
/// element.
fn kinematics(
    e: &Elem,
    j: usize,
    b: &mut VumatBlock,
    pk: &mut [PointKin],
    kin: &mut Kin,
    c: &Ctx<'_, '_>,
    bar: bool,
) -> Result<(), f64> {
    let xo = e.n.map(|i| c.x_old[i]);
    let xn = e.n.map(|i| c.x[i]);
    let vh = e.n.map(|i| c.v[i]);
    let xm: [[f64; 2]; 4] =
        std::array::from_fn(|i| [0.5 * (xo[i][0] + xn[i][0]), 0.5 * (xo[i][1] + xn[i][1])]);
    let (bm, am) = gradients(&xm);
    let (bn, an) = gradients(&xn);
    if an <= 0.0 || am <= 0.0 || !an.is_finite() {
        return Err(an);
    }
    let lm = defgrad(&vh, &bm);
    let div_bar = lm[0] + lm[3];
    let a0 = e.mass_phys / e.density0;
    let nsv = c.material.state0.len();
    let char_len = am.sqrt();
    for g in 0..NP {
        let [xi, eta] = GAUSS[g];
        let (bgm, det_mid) = point_gradients(&xm, xi, eta);
        let (bgn, det_new) = point_gradients_det(&xn, xi, eta);
        if det_new <= 0.0 || det_mid <= 0.0 || !det_new.is_finite() {
            return Err(det_new);
        }
        let pt = &e.pts[g];
        let mut l = defgrad(&vh, &bgm);
        let f_old;
        let f_new;
        if bar {
            let dv = 0.5 * (div_bar - (l[0] + l[3]));
            l[0] += dv;
            l[3] += dv;
            f_old = pt.f_old.unwrap_or_else(|| {
                let ao = gradients(&xo).1;
                f_bar(defgrad(&xo, &pt.b0), ao / a0)
            });
            f_new = f_bar(defgrad(&xn, &pt.b0), an / a0).0;
        } else {
            f_old = pt.f_old.unwrap_or_else(|| {
                let f = defgrad(&xo, &pt.b0);
                (f, polar(&f))
            });
            f_new = defgrad(&xn, &pt.b0);
        }
        let motion = PointMotion { l, f_old, f_new };
        // The point's coordinates only for a material that reads them.
        let coord = if c.contract.kinematics {
            let n = shape(xi, eta);
            [
                (0..4).map(|i| n[i] * xm[i][0]).sum::<f64>(),
                (0..4).map(|i| n[i] * xm[i][1]).sum::<f64>(),
            ]
        } else {
            [0.0; 2]
        };
        // The point's own density by the area it stands for, so that a state variable per
        // unit volume times that area is the same integral as a specific energy times the
        // point's mass.
        let point = (e.mass_phys * pt.share / det_mid, coord, char_len);
        let state = &e.pts_state[g * nsv..(g + 1) * nsv];
        let rot = point_inputs(
            b,
            NP * j + g,
            (c.dt, c.contract.kinematics),
            &motion,
            point,
            &pt.stress,
            state,
            pt.ener,
        );
        let p = &mut pk[g];
        p.rot = rot;
        p.b_new_det = bgn;
        p.det_new = det_new;
        p.det_mid = det_mid;
    }
    // The fields the force pass reads; the one-point element's own (hourglass, corotation)
    // keep their defaults, as the scratch is made for one formulation.
    kin.area_mid = am;
    kin.area_new = an;
    kin.b_new = bn;
    kin.div = div_bar;
    kin.len = char_length(&xn, an);
    kin.centroid = [
        0.25 * (xn[0][0] + xn[1][0] + xn[2][0] + xn[3][0]),
        0.25 * (xn[0][1] + xn[1][1] + xn[2][1] + xn[3][1]),
    ];
    kin.x_new = xn;
    Ok(())
}

/// Updates one block of fully integrated elements: kinematics, the VUMAT call (four points
/// an element), forces, time step; with the mean dilatation (`bar`) or each point's own.
pub(crate) fn element_block(
    first: usize,
    elems: &mut [Elem],
    s: &mut Scratch,
    c: &Ctx<'_, '_>,
    bar: bool,
) -> PassStats {
    let mut st = PassStats::empty();
    let nb = active(elems, &mut s.idx);
    if nb == 0 {
        return st;
    }
    s.block.set_len(NP * nb);
    for (j, &k) in s.idx.iter().enumerate() {
        let pk = &mut s.pkin[NP * j..NP * (j + 1)];
        if let Err(area) = kinematics(&elems[k], j, &mut s.block, pk, &mut s.kin[j], c, bar) {
            st.inverted(first + k, area);
        }
    }
    if let Some(f) = c.field {
        write_fields(&mut s.block, elems, &s.idx, NP, f);
    }
    if st.error.is_some() || !call_material(s, c, &mut st) {
        return st;
    }
    let nsv = s.block.shape().nstatev;
    let b = &s.block;
    let nb = b.len();
    // The outputs, column by column (component c of point i at [c][i]).
    let sig_cols: [&[f64]; NCOMP] = std::array::from_fn(|c| &b.stress_new[c * nb..(c + 1) * nb]);
    let state_new = &b.state_new[..nsv * nb];
    let (ener_i, ener_d) = (&b.ener_intern_new[..nb], &b.ener_inelas_new[..nb]);
    let integrated = &c.material.integrated_state;
    // The block's sums, in registers rather than through `st`.
    let (mut internal, mut inelastic) = (0.0, 0.0);
    let mut integrals = [0.0; MAX_INTEGRATED];
    'elements: for (j, &k) in s.idx.iter().enumerate() {
        let kin = &s.kin[j];
        let e = &mut elems[k];
        // Every point's stress first: an element with one failed point keeps all four.
        for g in 0..NP {
            let slot = NP * j + g;
            if sig_cols.iter().any(|col| {
                let v = col[slot];
                v.is_nan() || v.abs() > IMPLAUSIBLE_STRESS
            }) {
                st.nonfinite = Some(st.nonfinite.map_or(first + k, |o| o.min(first + k)));
                continue 'elements;
            }
        }
        let an = kin.area_new;
        let inv_an = 1.0 / an;
        let mut force = [0.0; 8];
        let mut mean_global = [0.0; NCOMP];
        let mut mean_stress = [0.0; NCOMP];
        let mut mean_ener = [0.0; 2];
        let mut mean_state = [0.0; MAX_MEAN_STATE];
        let nmean = nsv.min(MAX_MEAN_STATE);
        for g in 0..NP {
            let slot = NP * j + g;
            let pk = &s.pkin[slot];
            let pt = &mut e.pts[g];
            let sig: [f64; NCOMP] = std::array::from_fn(|comp| sig_cols[comp][slot]);
            let (dsig, work) = stress_step(&pt.stress, &sig, &pk.rot.deps);
            internal += work * pk.det_mid;
            let state = &mut e.pts_state[g * nsv..(g + 1) * nsv];
            for (acc, &v) in integrals.iter_mut().zip(integrated) {
                *acc += (state_new[v * nb + slot] - state[v]) * pk.det_mid;
            }
            let (ei, ed) = (ener_i[slot], ener_d[slot]);
            inelastic += (ed - pt.ener[1]) * e.mass_phys * pt.share;
            shown_modulus(
                (&mut e.modulus, &mut e.measured),
                &sig,
                &dsig,
                &pt.stress,
                &pk.rot.deps,
                c,
            );
            pt.stress = sig;
            pt.f_old = Some((pk.rot.f_new, pk.rot.rot_new));
            pt.ener = [ei, ed];
            // The mean from the values as they are read (reading them back from `state`
            // stalls: vector loads over scalar stores are not forwarded).
            for (v, x) in state.iter_mut().enumerate() {
                let value = state_new[v * nb + slot];
                *x = value;
                if v < nmean {
                    mean_state[v] += pt.share * value;
                }
            }
            for comp in 0..NCOMP {
                mean_stress[comp] += pt.share * sig[comp];
            }
            mean_ener[0] += pt.share * ei;
            mean_ener[1] += pt.share * ed;
            // Cauchy stress in the global frame, and the point's forces with the mean
            // dilatation.
            let (cr, sr) = pk.rot.rot_new;
            let g11 = cr * cr * sig[0] - 2.0 * cr * sr * sig[3] + sr * sr * sig[1];
            let g22 = sr * sr * sig[0] + 2.0 * cr * sr * sig[3] + cr * cr * sig[1];
            let g12 = cr * sr * (sig[0] - sig[1]) + (cr * cr - sr * sr) * sig[3];
            let w = pk.det_new;
            // f_I -= det J [σ ∇N_I + ½ tr σ (b̄_I - ∇N_I)], with det J ∇N_I formed without a
            // division.
            for i in 0..4 {
                let (bx, by) = (pk.b_new_det[0][i], pk.b_new_det[1][i]);
                force[2 * i] -= g11 * bx + g12 * by;
                force[2 * i + 1] -= g12 * bx + g22 * by;
            }
            if bar {
                let half_tr = 0.5 * (g11 + g22);
                for i in 0..4 {
                    let (bx, by) = (pk.b_new_det[0][i], pk.b_new_det[1][i]);
                    force[2 * i] -= half_tr * (w * kin.b_new[0][i] - bx);
                    force[2 * i + 1] -= half_tr * (w * kin.b_new[1][i] - by);
                }
            }
            let share = w * inv_an;
            for (m, v) in mean_global.iter_mut().zip([g11, g22, sig[2], g12]) {
                *m += share * v;
            }
        }
        if nsv <= MAX_MEAN_STATE {
            e.state.copy_from_slice(&mean_state[..nsv]);
        } else {
            // More state variables than the array holds: the mean of each, in place.
            e.state.iter_mut().for_each(|v| *v = 0.0);
            for (g, pt) in e.pts.iter().enumerate() {
                for (m, x) in e.state.iter_mut().zip(&e.pts_state[g * nsv..(g + 1) * nsv]) {
                    *m += pt.share * x;
                }
            }
        }
        e.stress = mean_stress;
        e.ener = mean_ener;
        e.global_stress = mean_global;
        e.force = force;
        let (_, _, sbv) = element_rates(e, kin, c, &mut st, first + k);
        for i in 0..4 {
            e.force_bv[2 * i] = -an * sbv * kin.b_new[0][i];
            e.force_bv[2 * i + 1] = -an * sbv * kin.b_new[1][i];
        }
    }
    st.internal += internal;
    st.inelastic += inelastic;
    for (acc, v) in st.state.iter_mut().zip(integrals) {
        *acc += v;
    }
    st
}
