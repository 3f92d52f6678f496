//! The element pass: each block of elements' kinematics, its VUMAT call, the stresses, the
//! internal, bulk-viscous and hourglass forces and the stable step; fresh elements and
//! ABAQUS's packaging call. The elements' own state is [`crate::elem`]'s.

// Index loops over components and nodes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub(crate) use crate::elem::{Elem, Point, NCOMP};
use crate::element::{self, char_length, defgrad, gradients, polar};
use crate::error::{text, SolveError};
use crate::hourglass;
use crate::material::{CallStatus, Contract, Material, MAX_INTEGRATED};
use crate::params::{HourglassForm, SolverParams};
use crate::problem::{Hooks, Problem};
use crate::stable::{self, MODULUS_CAP};
use abaqus_host::VumatBlock;

/// A stress beyond this (Pa), or a non-finite one, is the material's failure: no material
/// carries it, and a single-precision VUMAT called with double-precision arrays returns
/// such values.
pub const IMPLAUSIBLE_STRESS: f64 = 1e20;

/// A point's kinematics of one increment that a fully integrated element's forces need
/// after the VUMAT call.
#[derive(Clone, Copy, Default)]
pub(crate) struct PointKin {
    /// Its corotational update.
    pub rot: Corotated,
    /// Gradients at the point at the end of the increment times det J there, det J there
    /// and at mid-increment (m²: the area the point stands for).
    pub b_new_det: [[f64; 4]; 2],
    /// See `b_new_det`.
    pub det_new: f64,
    /// See `b_new_det`.
    pub det_mid: f64,
}

/// The element kinematics of one increment that the force computation needs after the
/// VUMAT call.
#[derive(Clone, Copy, Default)]
pub(crate) struct Kin {
    pub(crate) area_mid: f64,
    pub(crate) area_new: f64,
    pub(crate) b_new: [[f64; 4]; 2],
    pub(crate) gamma: [f64; 4],
    pub(crate) q: [f64; 2],
    pub(crate) drot: (f64, f64),
    pub(crate) rot_new: (f64, f64),
    pub(crate) f_new: [f64; 4],
    pub(crate) deps: [f64; NCOMP],
    pub(crate) div: f64,
    pub(crate) len: f64,
    pub(crate) centroid: [f64; 2],
    pub(crate) x_new: [[f64; 2]; 4],
}

/// Per-block buffers (allocated once).
pub(crate) struct Scratch {
    pub(crate) idx: Vec<usize>,
    /// The points' kinematics (fully integrated elements: four per element).
    pub(crate) pkin: Vec<PointKin>,
    pub(crate) block: VumatBlock,
    pub(crate) kin: Vec<Kin>,
}

/// Read-only view of what an element pass needs.
pub(crate) struct Ctx<'s, 'a> {
    pub(crate) x: &'s [[f64; 2]],
    pub(crate) x_old: &'s [[f64; 2]],
    pub(crate) v: &'s [[f64; 2]],
    pub(crate) dt: f64,
    pub(crate) time: f64,
    pub(crate) material: &'s Material<'a>,
    pub(crate) params: &'s SolverParams,
    pub(crate) hooks: &'s dyn Hooks,
    /// The first bulk and shear moduli, and the dilatational modulus K + 4G/3 (Pa).
    pub(crate) moduli0: (f64, f64),
    /// See `moduli0`.
    pub(crate) modulus0: f64,
    /// The plane-strain (bending) modulus over the dilatational one, of the first moduli.
    pub(crate) bending: f64,
    /// Zero increment at time 0 with the stress kept: the forces of the initial state.
    pub(crate) initial: bool,
    /// The field variable that carries the non-local average (0-based), if any.
    pub(crate) field: Option<usize>,
    /// Whether the field variables are those of the increment before (no averaging since):
    /// only then does a stress change show the material's stiffness alone.
    pub(crate) field_held: bool,
    /// What the material reads and writes.
    pub(crate) contract: Contract,
}

/// Writes the non-local averages of the block's elements (`idx`, `points` each) into
/// fieldOld and fieldNew(:, field + 1).
pub(crate) fn write_fields(
    b: &mut VumatBlock,
    elems: &[Elem],
    idx: &[usize],
    points: usize,
    field: usize,
) {
    for (j, &k) in idx.iter().enumerate() {
        let e = &elems[k];
        for g in 0..points {
            let at = b.at(points * j + g, field);
            b.field_old[at] = e.field_old[g];
            b.field_new[at] = e.field[g];
        }
    }
}

#[derive(Clone, Copy)]
pub(crate) struct PassStats {
    pub(crate) dt: f64,
    pub(crate) dt_element: usize,
    pub(crate) internal: f64,
    pub(crate) inelastic: f64,
    pub(crate) state: [f64; MAX_INTEGRATED],
    pub(crate) error: Option<(usize, f64)>,
    pub(crate) nonfinite: Option<usize>,
    pub(crate) material_failures: u64,
    pub(crate) material_message: Option<[u8; 256]>,
    pub(crate) fatal: Option<[u8; 256]>,
    pub(crate) marked_mass: f64,
}

impl PassStats {
    pub fn empty() -> Self {
        PassStats {
            dt: f64::INFINITY,
            dt_element: 0,
            internal: 0.0,
            inelastic: 0.0,
            state: [0.0; MAX_INTEGRATED],
            error: None,
            nonfinite: None,
            material_failures: 0,
            material_message: None,
            fatal: None,
            marked_mass: 0.0,
        }
    }
    /// Element `el` inverted (area `area`): the block reports the first.
    pub fn inverted(&mut self, el: usize, area: f64) {
        if self.error.is_none_or(|(e0, _)| el < e0) {
            self.error = Some((el, area));
        }
    }
    pub fn merge(mut self, o: PassStats) -> Self {
        if o.dt < self.dt {
            self.dt = o.dt;
            self.dt_element = o.dt_element;
        }
        self.internal += o.internal;
        self.inelastic += o.inelastic;
        for k in 0..MAX_INTEGRATED {
            self.state[k] += o.state[k];
        }
        self.error = match (self.error, o.error) {
            (Some(a), Some(b)) => Some(if a.0 < b.0 { a } else { b }),
            (a, b) => a.or(b),
        };
        self.nonfinite = match (self.nonfinite, o.nonfinite) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        self.material_failures += o.material_failures;
        self.material_message = self.material_message.or(o.material_message);
        self.fatal = self.fatal.or(o.fatal);
        self.marked_mass += o.marked_mass;
        self
    }
}

/// One material point's kinematics over the increment, as the Green–Naghdi update needs
/// them: the velocity gradient at mid-increment, the deformation gradient and its rotation
/// at the start (the end of the last increment) and at the end.
pub(crate) struct PointMotion {
    /// Velocity gradient at mid-increment, [L11, L12, L21, L22] (1/s).
    pub l: [f64; 4],
    /// Deformation gradient at the start, [F11, F12, F21, F22], and its rotation (cos, sin).
    pub f_old: ([f64; 4], (f64, f64)),
    /// Deformation gradient at the end.
    pub f_new: [f64; 4],
}

/// What the force computation needs of a point's corotational update.
#[derive(Clone, Copy, Default)]
pub(crate) struct Corotated {
    /// Strain increment in the corotational frame (11, 22, 33, 12; tensor shear).
    pub deps: [f64; NCOMP],
    /// Rotation over the increment and at its end, (cos, sin).
    pub drot: (f64, f64),
    /// See `drot`.
    pub rot_new: (f64, f64),
    /// The deformation gradient at the end.
    pub f_new: [f64; 4],
}

/// The Green–Naghdi increment of one point (strainInc = R_midᵀ D R_mid Δt, the frame's
/// rotation, stretches and deformation gradients) written into slot `j` of the VUMAT block
/// with the point's stress and state; density (kg/m³), coordinates (m) and characteristic
/// length (m) as given.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn point_inputs(
    b: &mut VumatBlock,
    j: usize,
    (dt, kinematics): (f64, bool),
    m: &PointMotion,
    (density, coord, char_length): (f64, [f64; 2], f64),
    stress: &[f64; NCOMP],
    state: &[f64],
    ener: [f64; 2],
) -> Corotated {
    let l = m.l;
    let d = [l[0], l[3], 0.5 * (l[1] + l[2])];
    let spin = 0.5 * (l[2] - l[1]);
    let (fo, (co, so)) = m.f_old;
    let fnew = m.f_new;
    let fm: [f64; 4] = std::array::from_fn(|i| 0.5 * (fo[i] + fnew[i]));
    let (cn, sn) = polar(&fnew);
    // Green–Naghdi: strainInc = R_midᵀ D R_mid dt, with R_mid = (a, b) / |(a, b)| of the
    // mid-increment gradient (see `polar`): only its squares and product appear, so they
    // are taken over |(a, b)|² with one division and no square root.
    let (a, bm) = (fm[0] + fm[3], fm[2] - fm[1]);
    let over = dt / (a * a + bm * bm);
    let (cc, ss, cs) = (a * a * over, bm * bm * over, a * bm * over);
    let e11 = cc * d[0] + 2.0 * cs * d[2] + ss * d[1];
    let e22 = ss * d[0] - 2.0 * cs * d[2] + cc * d[1];
    let e12 = (cc - ss) * d[2] + cs * (d[1] - d[0]);
    // Rotation of the corotational frame over the increment.
    let (cd, sd) = (cn * co + sn * so, sn * co - cn * so);
    // VUMAT inputs, component-major with stride nblock.
    let nb = b.len();
    let at = |c: usize| j + c * nb;
    b.density[j] = density;
    for (comp, v) in [e11, e22, 0.0, e12].into_iter().enumerate() {
        b.strain_inc[at(comp)] = v;
    }
    for comp in 0..NCOMP {
        b.stress_old[at(comp)] = stress[comp];
    }
    for (v, &value) in state.iter().enumerate() {
        b.state_old[at(v)] = value;
    }
    b.ener_intern_old[j] = ener[0];
    b.ener_inelas_old[j] = ener[1];
    let rotated = Corotated {
        deps: [e11, e22, 0.0, e12],
        drot: (cd, sd),
        rot_new: (cn, sn),
        f_new: fnew,
    };
    if !kinematics {
        return rotated;
    }
    let dphi = element::small_angle(sd, cd);
    b.coord_mp[at(0)] = coord[0];
    b.coord_mp[at(1)] = coord[1];
    b.coord_mp[at(2)] = 0.0;
    b.char_length[j] = char_length;
    b.rel_spin_inc[j] = -(spin * dt - dphi);
    let stretch = |f: &[f64; 4], (cp, sp): (f64, f64)| {
        [
            cp * f[0] + sp * f[2],
            -sp * f[1] + cp * f[3],
            1.0,
            cp * f[1] + sp * f[3],
        ]
    };
    let (uo, un) = (stretch(&fo, (co, so)), stretch(&fnew, (cn, sn)));
    for comp in 0..NCOMP {
        b.stretch_old[at(comp)] = uo[comp];
        b.stretch_new[at(comp)] = un[comp];
    }
    let (go, gn) = (
        [fo[0], fo[3], 1.0, fo[1], fo[2]],
        [fnew[0], fnew[3], 1.0, fnew[1], fnew[2]],
    );
    for comp in 0..5 {
        b.defgrad_old[at(comp)] = go[comp];
        b.defgrad_new[at(comp)] = gn[comp];
    }
    rotated
}

/// The strain increment, spin and stretches of one element over the increment, and the
/// VUMAT inputs of point `j` of the block.
fn kinematics(e: &Elem, j: usize, b: &mut VumatBlock, c: &Ctx<'_, '_>) -> Result<Kin, f64> {
    let xo = e.n.map(|i| c.x_old[i]);
    let xn = e.n.map(|i| c.x[i]);
    let vh = e.n.map(|i| c.v[i]);
    let mut xm = [[0.0; 2]; 4];
    for i in 0..4 {
        xm[i] = [0.5 * (xo[i][0] + xn[i][0]), 0.5 * (xo[i][1] + xn[i][1])];
    }
    let (bm, am) = gradients(&xm);
    let (bn, an) = gradients(&xn);
    if an <= 0.0 || am <= 0.0 || !an.is_finite() {
        return Err(an);
    }
    // Velocity gradient at mid-increment, [L11, L12, L21, L22].
    let l = defgrad(&vh, &bm);
    // The start of the increment is the end of the last one (the same coordinates).
    let f_old = e.f_old.unwrap_or_else(|| {
        let fo = defgrad(&xo, &e.b0);
        (fo, polar(&fo))
    });
    let motion = PointMotion {
        l,
        f_old,
        f_new: defgrad(&xn, &e.b0),
    };
    let gamma = element::hourglass_gamma(&xm, &bm);
    let q = [
        (0..4).map(|i| gamma[i] * vh[i][0]).sum::<f64>(),
        (0..4).map(|i| gamma[i] * vh[i][1]).sum::<f64>(),
    ];
    let centroid = [
        0.25 * (xn[0][0] + xn[1][0] + xn[2][0] + xn[3][0]),
        0.25 * (xn[0][1] + xn[1][1] + xn[2][1] + xn[3][1]),
    ];
    let cx: f64 = xm.iter().map(|p| p[0]).sum::<f64>() * 0.25;
    let cy: f64 = xm.iter().map(|p| p[1]).sum::<f64>() * 0.25;
    let point = (e.mass_phys / am, [cx, cy], am.sqrt());
    let r = point_inputs(
        b,
        j,
        (c.dt, c.contract.kinematics),
        &motion,
        point,
        &e.stress,
        &e.state,
        e.ener,
    );
    Ok(Kin {
        area_mid: am,
        area_new: an,
        b_new: bn,
        gamma,
        q,
        drot: r.drot,
        rot_new: r.rot_new,
        f_new: r.f_new,
        deps: r.deps,
        div: l[0] + l[3],
        len: char_length(&xn, an),
        centroid,
        x_new: xn,
    })
}

/// What an element's update ends with, whatever its points: its area, the hooks' mark, the
/// bulk-viscous stress (Pa, tension positive) and the stable step (kept in `st` where it is
/// the smallest, as element `el`). Returns the (scaled) density, the wave speed and the
/// bulk-viscous stress.
pub(crate) fn element_rates(
    e: &mut Elem,
    kin: &Kin,
    c: &Ctx<'_, '_>,
    st: &mut PassStats,
    el: usize,
) -> (f64, f64, f64) {
    let p = c.params;
    e.area = kin.area_new;
    if e.marked.is_none() && c.hooks.marks(kin.centroid) {
        e.marked = Some((c.time, e.mass_phys / kin.area_new));
        st.marked_mass += e.mass_phys;
    }
    // Wave speed of the effective modulus, scaled density.
    let rho = e.mass / kin.area_new;
    let modulus = e.modulus.max(f64::MIN_POSITIVE);
    let cw = (modulus / rho).sqrt();
    let len = kin.len;
    // Bulk viscosity (tension positive).
    let div = kin.div;
    let mut sbv = p.bulk_linear * rho * cw * len * div;
    if div < 0.0 {
        sbv -= rho * (p.bulk_quadratic * len).powi(2) * div * div;
    }
    e.dt = stable::stable_dt(len, cw, div, p);
    if e.dt < st.dt {
        st.dt = e.dt;
        st.dt_element = el;
    }
    (rho, cw, sbv)
}

/// A point's stress change from `old` to `new` over the corotational strain increment
/// `deps`, and the work per unit volume the material did on it by the midpoint rule (the
/// tensor shear counted twice): what every element type books after a material call.
#[inline(always)]
pub(crate) fn stress_step(
    old: &[f64; NCOMP],
    new: &[f64; NCOMP],
    deps: &[f64; NCOMP],
) -> ([f64; NCOMP], f64) {
    let mut dsig = [0.0; NCOMP];
    let mut work = 0.0;
    for comp in 0..NCOMP {
        dsig[comp] = new[comp] - old[comp];
        let w = if comp == 3 { 2.0 } else { 1.0 };
        work += w * 0.5 * (old[comp] + new[comp]) * deps[comp];
    }
    (dsig, work)
}

/// Keeps in `modulus` the dilatational modulus (Pa) that one point's increment showed, if
/// it showed one and it is the stiffest yet (`measured`: whether `modulus` is one already):
/// its stiffness along the increment's direction relative to the first elastic one, times
/// the first modulus. The element keeps the stiffest (never softer than it has shown, so
/// that unloading after softening stays stable). An increment that ends stress free (an
/// opening, a fracture) shows no stiffness, nor does one over which the field variables
/// moved (see [`STIFFNESS_PROBE`](crate::nonlocal::STIFFNESS_PROBE)); one estimate counts up
/// to [`MODULUS_CAP`] times the first modulus.
#[inline]
pub(crate) fn shown_modulus(
    (modulus, measured): (&mut f64, &mut bool),
    sig: &[f64; NCOMP],
    dsig: &[f64; NCOMP],
    old: &[f64; NCOMP],
    deps: &[f64; NCOMP],
    c: &Ctx<'_, '_>,
) {
    let norm = |v: &[f64; NCOMP]| v[0].abs().max(v[1].abs()).max(v[2].abs()).max(v[3].abs());
    if c.initial || !c.field_held || norm(sig) <= 1e-9 * norm(old) {
        return;
    }
    let Some((work, elastic)) = stable::stiffness_terms(dsig, deps, c.moduli0) else {
        return;
    };
    // An estimate surely below the one kept (by far more than the rounding of the ratio)
    // changes nothing: its division is skipped.
    if *measured && work * c.modulus0 < (1.0 - 1e-9) * *modulus * elastic {
        return;
    }
    let r = work / elastic;
    if elastic > 0.0 && r.is_finite() {
        let m = r.min(MODULUS_CAP) * c.modulus0;
        *modulus = if *measured { modulus.max(m) } else { m };
        *measured = true;
    }
}

/// Calls the VUMAT for the block's points in use; `false` if the run must stop.
pub(crate) fn call_material(s: &mut Scratch, c: &Ctx<'_, '_>, st: &mut PassStats) -> bool {
    let b = &mut s.block;
    if c.initial {
        // The initial state's forces: the stress as it is, nothing called.
        let n = b.len() * NCOMP;
        let ns = b.len() * b.shape().nstatev;
        b.stress_new[..n].copy_from_slice(&b.stress_old[..n]);
        b.state_new[..ns].copy_from_slice(&b.state_old[..ns]);
        let m = b.len();
        b.ener_intern_new[..m].copy_from_slice(&b.ener_intern_old[..m]);
        b.ener_inelas_new[..m].copy_from_slice(&b.ener_inelas_old[..m]);
        return true;
    }
    (b.step_time, b.total_time, b.dt) = (c.time, c.time, c.dt);
    // What a VUMAT leaves unwritten keeps its old value (many leave unchanged state
    // variables, or enerInelasNew, alone), never another element's from the last call.
    if !c.contract.writes_all {
        let (n, ns) = (b.len(), b.len() * b.shape().nstatev);
        b.state_new[..ns].copy_from_slice(&b.state_old[..ns]);
        b.ener_intern_new[..n].copy_from_slice(&b.ener_intern_old[..n]);
        b.ener_inelas_new[..n].copy_from_slice(&b.ener_inelas_old[..n]);
    }
    let mut msg = [0u8; 256];
    match c.material.vumat.call(b, &mut msg) {
        CallStatus::Ok => true,
        CallStatus::Warned => {
            st.material_failures += 1;
            if st.material_message.is_none() {
                st.material_message = Some(msg);
            }
            true
        }
        CallStatus::Fatal => {
            st.fatal = Some(msg);
            false
        }
    }
}

/// The block's active elements' indices into `idx`; their number.
pub(crate) fn active(elems: &[Elem], idx: &mut Vec<usize>) -> usize {
    idx.clear();
    idx.extend(
        elems
            .iter()
            .enumerate()
            .filter(|(_, e)| !e.frozen)
            .map(|(k, _)| k),
    );
    idx.len()
}

/// Updates one block of elements: kinematics, the VUMAT call, forces, time step.
pub(crate) fn element_block(
    first: usize,
    elems: &mut [Elem],
    s: &mut Scratch,
    c: &Ctx<'_, '_>,
) -> PassStats {
    let mut st = PassStats::empty();
    let nb = active(elems, &mut s.idx);
    if nb == 0 {
        return st;
    }
    s.block.set_len(nb);
    for (j, &k) in s.idx.iter().enumerate() {
        match kinematics(&elems[k], j, &mut s.block, c) {
            Ok(kin) => s.kin[j] = kin,
            Err(area) => st.inverted(first + k, area),
        }
    }
    if let Some(f) = c.field {
        write_fields(&mut s.block, elems, &s.idx, 1, f);
    }
    if st.error.is_some() || !call_material(s, c, &mut st) {
        return st;
    }
    let p = c.params;
    let nsv = s.block.shape().nstatev;
    let b = &s.block;
    for (j, &k) in s.idx.iter().enumerate() {
        let kin = &s.kin[j];
        let e = &mut elems[k];
        let sig: [f64; NCOMP] = std::array::from_fn(|comp| b.stress_new[b.at(j, comp)]);
        let (dsig, work) = stress_step(&e.stress, &sig, &kin.deps);
        if sig
            .iter()
            .any(|v| v.is_nan() || v.abs() > IMPLAUSIBLE_STRESS)
        {
            st.nonfinite = Some(st.nonfinite.map_or(first + k, |o| o.min(first + k)));
            continue;
        }
        st.internal += work * kin.area_mid;
        for (slot, &v) in c.material.integrated_state.iter().enumerate() {
            st.state[slot] += (b.state_new[b.at(j, v)] - e.state[v]) * kin.area_mid;
        }
        st.inelastic += (b.ener_inelas_new[j] - e.ener[1]) * e.mass_phys;
        // The material's dilatational modulus: the stiffest response it has shown.
        shown_modulus(
            (&mut e.modulus, &mut e.measured),
            &sig,
            &dsig,
            &e.stress,
            &kin.deps,
            c,
        );
        e.stress = sig;
        e.f_old = Some((kin.f_new, kin.rot_new));
        for v in 0..nsv {
            e.state[v] = b.state_new[b.at(j, v)];
        }
        e.ener = [b.ener_intern_new[j], b.ener_inelas_new[j]];
        // Cauchy stress in the global frame.
        let (cr, sr) = kin.rot_new;
        let g11 = cr * cr * sig[0] - 2.0 * cr * sr * sig[3] + sr * sr * sig[1];
        let g22 = sr * sr * sig[0] + 2.0 * cr * sr * sig[3] + cr * cr * sig[1];
        let g12 = cr * sr * (sig[0] - sig[1]) + (cr * cr - sr * sr) * sig[3];
        e.global_stress = [g11, g22, sig[2], g12];
        let (rho, cw, sbv) = element_rates(e, kin, c, &mut st, first + k);
        let modulus = e.modulus.max(f64::MIN_POSITIVE);
        // Hourglass: stiffness part rotated with the element, plus viscosity.
        let inc = hourglass::Increment {
            gamma: &kin.gamma,
            q: kin.q,
            b: &kin.b_new,
            area: kin.area_new,
            drot: kin.drot,
            x: &kin.x_new,
            modulus,
            bending: c.bending,
            rho,
            wave_speed: cw,
            dt: c.dt,
        };
        let lambda = match p.hourglass {
            HourglassForm::FlanaganBelytschko => {
                hourglass::flanagan_belytschko(&mut e.hg, &inc, p, &mut e.force_hg);
                0.0
            }
            HourglassForm::Physical => hourglass::physical(&mut e.hg, &inc, p, &mut e.force_hg),
            HourglassForm::PhysicalTotal => {
                hourglass::physical_total(&e.hg, &inc, p, &mut e.force_hg)
            }
        };
        // The physical modes' own stiffness counts in the stable step: its frequency
        // sqrt(λ / m) over the element's mass, 2/ω combined with the element's step as
        // 1/dt² = 1/dt_e² + 1/dt_hg² (the largest eigenvalue of a sum is at most the sum).
        if lambda > 0.0 {
            let dt_hg = p.safety * 2.0 * (e.mass / lambda).sqrt();
            e.dt = 1.0 / (e.dt.powi(-2) + dt_hg.powi(-2)).sqrt();
            if e.dt < st.dt {
                st.dt = e.dt;
                st.dt_element = first + k;
            }
        }
        let an = kin.area_new;
        for i in 0..4 {
            let (bx, by) = (kin.b_new[0][i], kin.b_new[1][i]);
            e.force[2 * i] = -an * (g11 * bx + g12 * by);
            e.force[2 * i + 1] = -an * (g12 * bx + g22 * by);
            e.force_bv[2 * i] = -an * sbv * bx;
            e.force_bv[2 * i + 1] = -an * sbv * by;
        }
    }
    st
}

/// Whether an element at `xs` can be made fresh: its area and, fully integrated, every Gauss
/// point's Jacobian positive (`Err` with the offending one); its gradients and area if so.
pub(crate) fn fresh_shape(
    xs: &[[f64; 2]; 4],
    problem: &Problem<'_>,
) -> Result<([[f64; 4]; 2], f64), f64> {
    let (b0, a0) = gradients(xs);
    if a0 <= 0.0 || !a0.is_finite() {
        return Err(a0);
    }
    if problem.params.element.points() > 1 {
        for g in element::GAUSS {
            let det = element::point_gradients(xs, g[0], g[1]).1;
            if det <= 0.0 || !det.is_finite() {
                return Err(det);
            }
        }
    }
    Ok((b0, a0))
}

/// An element of fresh material on nodes `conn` at reference coordinates `xs`: the
/// problem's density (mass scaled), zero stress, the initial state. `Err(area)` if its area
/// is not positive (see [`fresh_shape`]).
pub(crate) fn fresh_element(
    conn: [usize; 4],
    xs: &[[f64; 2]; 4],
    problem: &Problem<'_>,
    modulus0: f64,
    measured: bool,
    (mut state, mut pts, mut pts_state): (Vec<f64>, Vec<Point>, Vec<f64>),
) -> Result<Elem, f64> {
    let m = &problem.material;
    let (b0, a0) = fresh_shape(xs, problem)?;
    pts.clear();
    pts_state.clear();
    if problem.params.element.points() > 1 {
        for g in element::GAUSS {
            let (b0, det) = element::point_gradients(xs, g[0], g[1]);
            pts.push(Point {
                b0,
                share: det / a0,
                stress: [0.0; NCOMP],
                ener: [0.0; 2],
                f_old: None,
            });
            pts_state.extend_from_slice(&m.state0);
        }
    }
    let len = char_length(xs, a0);
    let mut scale = problem.mass_scaling;
    if problem.target_dt > 0.0 {
        let dt = problem.params.safety * len / (modulus0 / (m.density * scale)).sqrt();
        if dt < problem.target_dt {
            scale *= (problem.target_dt / dt).powi(2);
        }
    }
    Ok(Elem {
        n: conn,
        b0,
        mass: m.density * scale * a0,
        mass_phys: m.density * a0,
        density0: m.density,
        stress: [0.0; NCOMP],
        state: {
            state.clear();
            state.extend_from_slice(&m.state0);
            state
        },
        ener: [0.0; 2],
        hg: match problem.params.hourglass {
            HourglassForm::PhysicalTotal => hourglass::keystone(xs).unwrap_or([0.0; 2]),
            HourglassForm::FlanaganBelytschko | HourglassForm::Physical => [0.0; 2],
        },
        pts,
        pts_state,
        modulus: modulus0,
        measured,
        frozen: false,
        marked: None,
        force: [0.0; 8],
        force_bv: [0.0; 8],
        force_hg: [0.0; 8],
        dt: f64::INFINITY,
        global_stress: [0.0; NCOMP],
        area: a0,
        f_old: None,
        field: [0.0; 4],
        field_old: [0.0; 4],
    })
}

/// ABAQUS's packaging call: time 0 and a small fictitious compressive increment, whose
/// elastic response gives the material's effective moduli; nothing is kept but them.
/// `None` when the response gives no positive modulus (a material stress free at zero
/// stress, say): then the moduli of the problem stand.
pub(crate) fn packaging_call(
    b: &mut VumatBlock,
    m: &Material<'_>,
) -> Result<Option<(f64, f64)>, SolveError> {
    b.set_len(1);
    let de = [-1.0e-7, -0.5e-7, -0.25e-7, 0.25e-7];
    for c in 0..NCOMP {
        b.strain_inc[c] = de[c];
        b.stress_old[c] = 0.0;
    }
    for (v, &s) in m.state0.iter().enumerate() {
        b.state_old[v] = s;
    }
    b.density[0] = m.density;
    b.char_length[0] = 1.0;
    (b.step_time, b.total_time, b.dt) = (0.0, 0.0, 0.0);
    let mut msg = [0u8; 256];
    if m.vumat.call(b, &mut msg) == CallStatus::Fatal {
        return Err(SolveError::Material {
            time: 0.0,
            message: text(&msg),
        });
    }
    let ds: [f64; NCOMP] = std::array::from_fn(|c| b.stress_new[c]);
    let (k, g) = stable::effective_moduli(&ds, &de, (f64::NAN, f64::NAN));
    Ok((k > 0.0 && g >= 0.0 && k.is_finite() && g.is_finite()).then_some((k, g)))
}
