//! One VUMAT call for a block of points, every array preallocated, in double or single
//! precision.

use crate::abi::{cmname, VumatFn, CMNAME_LEN};
use std::ffi::{c_char, c_int};

/// The sizes of a VUMAT block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BlockShape {
    /// Points per call at most (the capacity).
    pub capacity: usize,
    /// Direct components: 3 (also in 2D: 11, 22, 33).
    pub ndir: usize,
    /// Shear components: 1 in 2D (12), 3 in 3D (12, 23, 31).
    pub nshr: usize,
    /// State variables per point.
    pub nstatev: usize,
    /// Field variables per point.
    pub nfieldv: usize,
}

impl BlockShape {
    /// The 2D shape (plane strain, axisymmetric or plane stress): ndir = 3, nshr = 1.
    pub fn two_d(capacity: usize, nstatev: usize) -> Self {
        BlockShape {
            capacity,
            ndir: 3,
            nshr: 1,
            nstatev,
            nfieldv: 0,
        }
    }
    /// The 3D shape: ndir = 3, nshr = 3.
    pub fn three_d(capacity: usize, nstatev: usize) -> Self {
        BlockShape {
            nshr: 3,
            ..BlockShape::two_d(capacity, nstatev)
        }
    }
    /// ndir + nshr.
    pub fn ncomp(&self) -> usize {
        self.ndir + self.nshr
    }
}

/// Every argument of one ABAQUS/Explicit VUMAT call for up to `capacity` points. Arrays are
/// column-major `(nblock, n)`: component `c` of point `i` is at `i + c * nblock`, where
/// `nblock` is the current number of points ([`VumatBlock::set_len`]), so the arrays are
/// strided by the points in use, as ABAQUS passes them. Order 11, 22, 33, 12 (2D) or 11,
/// 22, 33, 12, 23, 31 (3D); tensor (not engineering) shear; `defgrad` 11, 22, 33, 12, (23,
/// 31,) 21, (32, 13).
///
/// The block is in double precision (`VumatBlock`, ABAQUS/Explicit's `vumat_`) or single
/// (`VumatBlock<f32>`, what an ABAQUS/Explicit single-precision build passes: the library's
/// `breakage_vumat_f32`); [`call_vumat!`](crate::call_vumat) calls either.
#[derive(Debug, Clone)]
pub struct VumatBlock<R: Real = f64> {
    shape: BlockShape,
    nblock: usize,
    /// PROPS.
    pub props: Vec<R>,
    /// cmname, 80 characters, blank padded.
    pub cmname: [c_char; CMNAME_LEN],
    /// lanneal (1 during annealing).
    pub lanneal: c_int,
    /// stepTime, totalTime and dt (s).
    pub step_time: R,
    /// See `step_time`.
    pub total_time: R,
    /// See `step_time`.
    pub dt: R,
    /// coordMp (nblock, 3) (m).
    pub coord_mp: Vec<R>,
    /// charLength (nblock) (m).
    pub char_length: Vec<R>,
    /// density (nblock) at mid-increment (kg/m³).
    pub density: Vec<R>,
    /// strainInc (nblock, ndir + nshr); a plane-stress material writes its 33 component.
    pub strain_inc: Vec<R>,
    /// relSpinInc (nblock, nshr).
    pub rel_spin_inc: Vec<R>,
    /// tempOld and tempNew (nblock) (K).
    pub temp_old: Vec<R>,
    /// See `temp_old`.
    pub temp_new: Vec<R>,
    /// stretchOld and stretchNew (nblock, ndir + nshr).
    pub stretch_old: Vec<R>,
    /// See `stretch_old`.
    pub stretch_new: Vec<R>,
    /// defgradOld and defgradNew (nblock, ndir + 2 nshr).
    pub defgrad_old: Vec<R>,
    /// See `defgrad_old`.
    pub defgrad_new: Vec<R>,
    /// fieldOld and fieldNew (nblock, nfieldv).
    pub field_old: Vec<R>,
    /// See `field_old`.
    pub field_new: Vec<R>,
    /// stressOld and stressNew (nblock, ndir + nshr) (Pa, corotational).
    pub stress_old: Vec<R>,
    /// See `stress_old`.
    pub stress_new: Vec<R>,
    /// stateOld and stateNew (nblock, nstatev).
    pub state_old: Vec<R>,
    /// See `state_old`.
    pub state_new: Vec<R>,
    /// enerInternOld and enerInternNew (nblock): internal energy per unit mass (J/kg).
    pub ener_intern_old: Vec<R>,
    /// See `ener_intern_old`.
    pub ener_intern_new: Vec<R>,
    /// enerInelasOld and enerInelasNew (nblock): dissipated energy per unit mass (J/kg).
    pub ener_inelas_old: Vec<R>,
    /// See `ener_inelas_old`.
    pub ener_inelas_new: Vec<R>,
}

/// The real type of a VUMAT's arrays: `f64` (double precision) or `f32` (single).
pub trait Real: Copy + PartialEq + std::fmt::Debug + Send + Sync + 'static {
    /// `x` in this precision (rounded to nearest).
    fn of(x: f64) -> Self;
}

impl Real for f64 {
    fn of(x: f64) -> Self {
        x
    }
}

impl Real for f32 {
    fn of(x: f64) -> Self {
        x as f32
    }
}

impl<R: Real> VumatBlock<R> {
    /// A block of `shape.capacity` points (all in use), material `name` with `props`, every
    /// array zero but the stretches and deformation gradients (identity), the temperature
    /// (293.15 K) and the density (1 kg/m³).
    pub fn new(shape: BlockShape, props: Vec<R>, name: &str) -> Self {
        let n = shape.capacity;
        let z = |k: usize| vec![R::of(0.0); n * k];
        let mut b = VumatBlock {
            shape,
            nblock: n,
            props,
            cmname: cmname(name),
            lanneal: 0,
            step_time: R::of(0.0),
            total_time: R::of(0.0),
            dt: R::of(0.0),
            coord_mp: z(3),
            char_length: z(1),
            density: vec![R::of(1.0); n],
            strain_inc: z(shape.ncomp()),
            rel_spin_inc: z(shape.nshr),
            temp_old: vec![R::of(293.15); n],
            temp_new: vec![R::of(293.15); n],
            stretch_old: z(shape.ncomp()),
            stretch_new: z(shape.ncomp()),
            defgrad_old: z(shape.ndir + 2 * shape.nshr),
            defgrad_new: z(shape.ndir + 2 * shape.nshr),
            field_old: z(shape.nfieldv),
            field_new: z(shape.nfieldv),
            stress_old: z(shape.ncomp()),
            stress_new: z(shape.ncomp()),
            state_old: z(shape.nstatev),
            state_new: z(shape.nstatev),
            ener_intern_old: z(1),
            ener_intern_new: z(1),
            ener_inelas_old: z(1),
            ener_inelas_new: z(1),
        };
        for i in 0..n {
            for c in 0..shape.ndir {
                b.stretch_old[i + c * n] = R::of(1.0);
                b.stretch_new[i + c * n] = R::of(1.0);
                b.defgrad_old[i + c * n] = R::of(1.0);
                b.defgrad_new[i + c * n] = R::of(1.0);
            }
        }
        b
    }

    /// The sizes.
    pub fn shape(&self) -> BlockShape {
        self.shape
    }

    /// Points in use (nblock of the next call).
    pub fn len(&self) -> usize {
        self.nblock
    }

    /// Whether no point is in use.
    pub fn is_empty(&self) -> bool {
        self.nblock == 0
    }

    /// Uses the first `n` points (at most the capacity): nblock of the next call, and the
    /// stride of every array. Values are not moved: fill the arrays after this. Never
    /// allocates.
    pub fn set_len(&mut self, n: usize) {
        assert!(n <= self.shape.capacity, "nblock {n} exceeds the capacity");
        self.nblock = n;
    }

    /// Index of component `c` of point `i` in an (nblock, ·) array.
    #[inline]
    pub fn at(&self, i: usize, c: usize) -> usize {
        i + c * self.nblock
    }

    /// Whether the next call is ABAQUS's packaging call (stepTime = totalTime = 0).
    pub fn is_packaging(&self) -> bool {
        self.step_time == R::of(0.0) && self.total_time == R::of(0.0)
    }

    /// Copies the new values to the old ones (stress, state, energies) for the points in
    /// use: the block as a material point history, for tests and single-point drivers.
    pub fn advance(&mut self) {
        let n = self.nblock;
        let nc = self.shape.ncomp();
        let ns = self.shape.nstatev;
        self.stress_old[..n * nc].copy_from_slice(&self.stress_new[..n * nc]);
        self.state_old[..n * ns].copy_from_slice(&self.state_new[..n * ns]);
        self.ener_intern_old[..n].copy_from_slice(&self.ener_intern_new[..n]);
        self.ener_inelas_old[..n].copy_from_slice(&self.ener_inelas_new[..n]);
    }
}

impl VumatBlock {
    /// Calls `f` once for the points in use, with cmname's length (80) as the hidden
    /// trailing argument.
    ///
    /// # Safety
    /// `f` must be a double-precision VUMAT: it may write only within the sizes the
    /// arguments declare.
    pub unsafe fn call(&mut self, f: VumatFn) {
        crate::call_vumat!(f, self, CMNAME_LEN);
    }
}

/// Calls a VUMAT-like entry `f` with the 33 arguments of the block `b` (a
/// [`VumatBlock`]), then any `extra` trailing arguments: `call_vumat!(f, b, 80)` for a
/// plain VUMAT with the hidden length, `call_vumat!(f, b, msg_ptr, msg_len)` for an entry
/// that returns a status. Evaluates to what `f` returns. Must be used inside `unsafe`.
#[macro_export]
macro_rules! call_vumat {
    ($f:expr, $b:expr $(, $extra:expr)*) => {{
        let b: &mut $crate::VumatBlock<_> = $b;
        let s = b.shape();
        let nblock = b.len() as ::std::ffi::c_int;
        let (ndir, nshr) = (s.ndir as ::std::ffi::c_int, s.nshr as ::std::ffi::c_int);
        let (nstatev, nfieldv) = (s.nstatev as ::std::ffi::c_int, s.nfieldv as ::std::ffi::c_int);
        let nprops = b.props.len() as ::std::ffi::c_int;
        $f(
            &nblock,
            &ndir,
            &nshr,
            &nstatev,
            &nfieldv,
            &nprops,
            &b.lanneal,
            &b.step_time,
            &b.total_time,
            &b.dt,
            b.cmname.as_ptr(),
            b.coord_mp.as_ptr(),
            b.char_length.as_ptr(),
            b.props.as_ptr(),
            b.density.as_ptr(),
            b.strain_inc.as_mut_ptr(),
            b.rel_spin_inc.as_ptr(),
            b.temp_old.as_ptr(),
            b.stretch_old.as_ptr(),
            b.defgrad_old.as_ptr(),
            b.field_old.as_ptr(),
            b.stress_old.as_ptr(),
            b.state_old.as_ptr(),
            b.ener_intern_old.as_ptr(),
            b.ener_inelas_old.as_ptr(),
            b.temp_new.as_ptr(),
            b.stretch_new.as_ptr(),
            b.defgrad_new.as_ptr(),
            b.field_new.as_ptr(),
            b.stress_new.as_mut_ptr(),
            b.state_new.as_mut_ptr(),
            b.ener_intern_new.as_mut_ptr(),
            b.ener_inelas_new.as_mut_ptr()
            $(, $extra)*
        )
    }};
}
