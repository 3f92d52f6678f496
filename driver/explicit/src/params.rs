//! Every numerical setting of the solver, with its unit and default.

/// The element technology of the quadrilaterals.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Formulation {
    /// One point at the centre (mean-gradient B matrix), hourglass control (`CPE4R`).
    #[default]
    Reduced,
    /// 2 x 2 Gauss points with the mean dilatation (B-bar / F-bar) over the element: four
    /// material points per element through the same VUMAT blocks, no hourglass modes and
    /// no hourglass control (ABAQUS's `CPE4`).
    Full,
    /// 2 x 2 Gauss points, each with its own dilatation (no mean dilatation): no
    /// zero-energy mode and no spurious pressure mode (one pressure per point, as the
    /// displacements give it), but it locks where the flow is nearly isochoric, an
    /// error that falls with the mesh.
    FullPlain,
}

impl Formulation {
    /// Material points per element.
    pub fn points(self) -> usize {
        match self {
            Formulation::Reduced => 1,
            Formulation::Full | Formulation::FullPlain => 4,
        }
    }
}

/// The hourglass control of the one-point element ([`crate::hourglass`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HourglassForm {
    /// Flanagan–Belytschko: a stiffness `hourglass_stiffness` times the element's effective
    /// dilatational modulus, the same for both modes and any shape.
    #[default]
    FlanaganBelytschko,
    /// Assumed strain: the stiffness with which a rectangle carries pure bending exactly,
    /// following the element's shape and the material's effective modulus;
    /// `hourglass_scale` scales it (1: exact). Incremental: the hourglass stress grows by the
    /// current stiffness times the mode's increment, so a change of shape that softens the
    /// mode gives back more energy than it took.
    Physical,
    /// The same stiffness as a stored energy of the element's shape (total form): the
    /// forces are the gradient of `(2/3) E' det J |c - c0|²`, with `c` the element's
    /// keystone in its own axes and `c0` that at its birth, so the control can store energy
    /// and give it back but never create it; `hourglass_scale` scales it.
    PhysicalTotal,
}

/// Declares [`SolverParams`] with its defaults and [`SolverKeys`] (the same keys, each
/// optional) from one list, so that a host can lay the keys a user gave over defaults of its
/// own and the two can never disagree on a key.
macro_rules! solver_params {
    ($($(#[doc = $doc:expr])* $field:ident: $ty:ty = $default:expr,)*) => {
        /// Every numerical setting of the solver, with its unit and default.
        #[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct SolverParams {
            $($(#[doc = $doc])* pub $field: $ty,)*
        }

        impl Default for SolverParams {
            fn default() -> Self {
                SolverParams { $($field: $default,)* }
            }
        }

        /// The settings a table gives, each `None` where it leaves the key out: laid over a
        /// host's own defaults with [`SolverKeys::over`]. Its keys are [`SolverParams`]'s, and
        /// a misspelt one is refused where the table names it.
        #[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct SolverKeys {
            $(#[doc = concat!("See [`SolverParams::", stringify!($field), "`].")] pub $field: Option<$ty>,)*
        }

        impl SolverKeys {
            /// `base` with the keys given here.
            pub fn over(self, base: SolverParams) -> SolverParams {
                SolverParams { $($field: self.$field.unwrap_or(base.$field),)* }
            }
        }
    };
}

solver_params! {
    /// Factor on the stable time step (-). Default 0.9; lower it (0.6–0.8) if a run with
    /// strong distortion goes unstable.
    safety: f64 = 0.9,
    /// Linear bulk viscosity b1 (-). Default 0.06, as ABAQUS/Explicit; damps ringing.
    bulk_linear: f64 = 0.06,
    /// Quadratic bulk viscosity b2 (-). Default 1.2, as ABAQUS/Explicit; smears shocks.
    bulk_quadratic: f64 = 1.2,
    /// Flanagan–Belytschko hourglass stiffness, as a fraction of the element's effective
    /// dilatational modulus (-). Default 0.05; raise it if the hourglass energy is small but
    /// the mesh shows zig-zag modes, lower it if it exceeds a few % of the internal energy.
    hourglass_stiffness: f64 = 0.05,
    /// Hourglass viscosity, as a fraction of critical damping of a node (-). Default 0.1.
    hourglass_viscosity: f64 = 0.1,
    /// Element technology: `"reduced"` (one point, hourglass control; default) or `"full"`
    /// (2 x 2 points with the mean dilatation, no hourglass control; four material points
    /// per element) or `"full-plain"` (2 x 2 points, each its own dilatation).
    element: Formulation = Formulation::Reduced,
    /// Hourglass control of the reduced element: `"flanagan-belytschko"` (default),
    /// `"physical"` (assumed strain, from the element's shape and effective modulus, in rate
    /// form) or `"physical-total"` (the same stiffness as a stored energy of the shape).
    hourglass: HourglassForm = HourglassForm::FlanaganBelytschko,
    /// Factor on the physical hourglass stiffness (-). Default 1: the stiffness that makes
    /// a rectangle carry pure bending exactly. Unused by the other forms.
    hourglass_scale: f64 = 1.0,
    /// Normal (and tangential) penalty stiffness of a contact node, as a fraction of the
    /// material's initial dilatational modulus K + 4G/3 (N/m per m of depth over Pa).
    /// Default 0.5: penetrations of a few % of the gap at mill pressures. The stable step
    /// accounts for the springs of the nodes in contact, so a stiffer penalty costs time
    /// steps, not stability.
    contact_stiffness: f64 = 0.5,
    /// Elements per VUMAT call (-). Default 64 (ABAQUS uses 136); any size gives the same
    /// result.
    block: usize = 64,
    /// Threads of the element pass (-), the calling thread included. Default 0: as many as
    /// rayon's global pool (`RAYON_NUM_THREADS`). Any number gives the same result.
    threads: usize = 0,
}

/// The largest block a VUMAT call takes ([`SolverParams::block`]).
pub const MAX_BLOCK: usize = 4096;
/// The most threads the element pass runs on ([`SolverParams::threads`]).
pub const MAX_THREADS: usize = 1024;

impl SolverParams {
    /// Settings a solver cannot run with, each named as `section` names the table it came
    /// from (`"solver."` in a mill scene, `"params."` in a problem): the one check of
    /// these settings, whichever host gives them.
    pub fn check(&self, section: &str) -> Result<(), String> {
        let fail = |key: &str, v: &dyn std::fmt::Display, must: &str| {
            Err(format!("{section}{key} = {v} must be {must}"))
        };
        // Above 1 the step exceeds the estimate and the run courts instability (which the
        // solver then reports); ABAQUS/Explicit takes such a factor too, at the user's risk.
        if !(self.safety.is_finite() && self.safety > 0.0) {
            return fail("safety", &self.safety, "positive");
        }
        if !(self.contact_stiffness.is_finite() && self.contact_stiffness > 0.0) {
            return fail("contact_stiffness", &self.contact_stiffness, "positive");
        }
        for (v, key) in [
            (self.bulk_linear, "bulk_linear"),
            (self.bulk_quadratic, "bulk_quadratic"),
            (self.hourglass_stiffness, "hourglass_stiffness"),
            (self.hourglass_viscosity, "hourglass_viscosity"),
            (self.hourglass_scale, "hourglass_scale"),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return fail(key, &v, ">= 0");
            }
        }
        if !(1..=MAX_BLOCK).contains(&self.block) {
            return fail("block", &self.block, &format!("in 1..={MAX_BLOCK}"));
        }
        if self.threads > MAX_THREADS {
            return fail(
                "threads",
                &self.threads,
                &format!("in 0..={MAX_THREADS} (0: as many as rayon's pool, RAYON_NUM_THREADS or the cores)"),
            );
        }
        Ok(())
    }
}
