//! Material parameters of the breakage model and their validation.

use std::fmt;

/// Identifies one material parameter; the discriminant is its position in the canonical
/// parameter list (the order the hosts' property arrays use).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamId {
    /// Bulk modulus `K` (Pa).
    K = 0,
    /// Shear modulus `G` (Pa).
    G = 1,
    /// Critical breakage energy `E_c` (J/m³).
    Ec = 2,
    /// Critical state stress ratio `M` (-).
    M = 3,
    /// Coupling angle `ω` (degrees).
    Omega = 4,
    /// Grading index `ϑ` (-).
    Theta = 5,
}

impl ParamId {
    /// All parameters in canonical order.
    pub const ALL: [ParamId; 6] = [
        ParamId::K,
        ParamId::G,
        ParamId::Ec,
        ParamId::M,
        ParamId::Omega,
        ParamId::Theta,
    ];
    /// Short name, as in the documentation tables.
    pub fn name(self) -> &'static str {
        ["K", "G", "Ec", "M", "omega", "theta"][self as usize]
    }
    /// Unit (SI).
    pub fn unit(self) -> &'static str {
        ["Pa", "Pa", "J/m^3", "-", "degrees", "-"][self as usize]
    }
    /// What it means.
    pub fn meaning(self) -> &'static str {
        [
            "bulk modulus",
            "shear modulus",
            "critical breakage energy",
            "critical state stress ratio",
            "coupling angle",
            "grading index",
        ][self as usize]
    }
    /// Valid range, as text, with the reason for a bound no granular material reaches.
    pub fn valid_range(self) -> &'static str {
        [
            "0 < K <= 1e12 (no granular material is stiffer than diamond, K = 4.4e11 Pa)",
            "0 < G <= 1e12 (no granular material is stiffer than diamond, G = 5.4e11 Pa)",
            "> 0",
            "0 < M <= 3 (M = 6 sin(phi) / (3 - sin(phi)) is 3 at a friction angle of 90 degrees)",
            "0 <= omega < 90",
            "0 < theta < 1",
        ][self as usize]
    }
    fn admits(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                ParamId::K | ParamId::G => v > 0.0 && v <= MAX_MODULUS,
                ParamId::M => v > 0.0 && v <= MAX_M,
                ParamId::Omega => (0.0..90.0).contains(&v),
                ParamId::Theta => v > 0.0 && v < 1.0,
                ParamId::Ec => v > 0.0,
            }
    }
}

/// The largest bulk or shear modulus (Pa) a granular material can have: diamond's are
/// 4.4e11 and 5.4e11 Pa. Beyond it a value is a unit error (GPa taken for Pa, say), and
/// an explicit host's stable step would shrink to nothing.
pub const MAX_MODULUS: f64 = 1e12;

/// The largest critical state stress ratio: `M = 6 sin(phi) / (3 - sin(phi))` in triaxial
/// compression is 3 at a friction angle of 90 degrees.
pub const MAX_M: f64 = 3.0;

/// A parameter outside its valid range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamError {
    /// Which parameter.
    pub param: ParamId,
    /// The value given.
    pub value: f64,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({}) = {:e} {} is out of range: valid is {}",
            self.param.name(),
            self.param.meaning(),
            self.value,
            self.param.unit(),
            self.param.valid_range()
        )
    }
}

impl std::error::Error for ParamError {}

/// Validated parameters of the breakage model, with the derived constants the
/// integration needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Bulk modulus `K` (Pa).
    pub k: f64,
    /// Shear modulus `G` (Pa).
    pub g: f64,
    /// Critical breakage energy `E_c` (J/m³).
    pub ec: f64,
    /// Critical state stress ratio `M`.
    pub m: f64,
    /// Coupling angle `ω` (degrees).
    pub omega_deg: f64,
    /// Grading index `ϑ`.
    pub theta: f64,
    /// `cos²ω`.
    pub cos2: f64,
    /// `sin²ω`.
    pub sin2: f64,
    /// The non-local driving force of breakage of this point's increment, if the material
    /// is non-local ([`Drive`]); `None`: local, `E_B* = E_B`.
    pub drive: Option<Drive>,
}

/// The non-local driving force of breakage at one point over one increment:
/// `E_B* = max(0, (1 - m) E_B + m E_B_bar)`, with the neighbourhood's average `E_B_bar` held
/// fixed (the host computed it from the last increment's `E_B`). `E_B*` replaces `E_B` in
/// the yield function; the flow rules, the stress, the free energy, `E_B` itself and the
/// reported dissipations stay local (see the module [`crate::model`] for why not in the
/// volumetric flow rule too).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// The over-non-local factor `m`, in [[`Drive::M_MIN`], [`Drive::M_MAX`]].
    pub m: f64,
    /// The neighbourhood's average breakage energy `E_B_bar` (J/m³).
    pub average: f64,
}

impl Drive {
    /// Smallest over-non-local factor (plain averaging).
    pub const M_MIN: f64 = 1.0;
    /// Largest over-non-local factor.
    pub const M_MAX: f64 = 2.0;

    /// The drive with factor `m` and average `average`; `Err` with what is wrong where `m`
    /// is outside [1, 2] or the average is not a finite, non-negative energy.
    pub fn new(m: f64, average: f64) -> Result<Drive, String> {
        if !(Self::M_MIN..=Self::M_MAX).contains(&m) {
            return Err(format!(
                "m (over-non-local factor) = {m} is out of range: valid is 1 <= m <= 2"
            ));
        }
        if !(average.is_finite() && average >= 0.0) {
            return Err(format!(
                "the averaged breakage energy E_B_bar = {average} J/m^3 must be finite and \
                 non-negative"
            ));
        }
        Ok(Drive { m, average })
    }
}

impl Params {
    /// Validates the six parameters (canonical order `K, G, Ec, M, omega, theta`).
    pub fn new(
        k: f64,
        g: f64,
        ec: f64,
        m: f64,
        omega_deg: f64,
        theta: f64,
    ) -> Result<Self, ParamError> {
        Self::from_slice(&[k, g, ec, m, omega_deg, theta])
    }

    /// Validates parameters given in canonical order; extra entries are ignored.
    ///
    /// # Panics
    /// Never; a slice shorter than six is reported as a missing (NaN) parameter.
    pub fn from_slice(v: &[f64]) -> Result<Self, ParamError> {
        Self::check_slice(v)?;
        let get = |id: ParamId| v[id as usize];
        let omega = get(ParamId::Omega).to_radians();
        Ok(Params {
            k: get(ParamId::K),
            g: get(ParamId::G),
            ec: get(ParamId::Ec),
            m: get(ParamId::M),
            omega_deg: get(ParamId::Omega),
            theta: get(ParamId::Theta),
            cos2: omega.cos().powi(2),
            sin2: omega.sin().powi(2),
            drive: None,
        })
    }

    /// These parameters with the non-local driving force `drive` (`None`: local).
    pub fn with_drive(self, drive: Option<Drive>) -> Params {
        Params { drive, ..self }
    }

    /// The driving force of breakage `E_B*` at a point whose local breakage energy is `eb`,
    /// and its derivative `dE_B*/dE_B`: `(eb, 1)` for a local material; for a non-local one
    /// `max(0, (1 - m) eb + m E_B_bar)` and `1 - m` (0 where the bound holds).
    #[inline(always)]
    pub fn driving(&self, eb: f64) -> (f64, f64) {
        match self.drive {
            None => (eb, 1.0),
            Some(d) => {
                let v = (1.0 - d.m) * eb + d.m * d.average;
                if v > 0.0 {
                    (v, 1.0 - d.m)
                } else {
                    (0.0, 0.0)
                }
            }
        }
    }

    /// Checks parameters given in canonical order, as [`Params::from_slice`] does, without
    /// building them (no trigonometry: the elastic fast paths need no `ω`).
    #[inline(always)]
    pub fn check_slice(v: &[f64]) -> Result<(), ParamError> {
        for id in ParamId::ALL {
            let value = v.get(id as usize).copied().unwrap_or(f64::NAN);
            if !id.admits(value) {
                return Err(ParamError { param: id, value });
            }
        }
        Ok(())
    }

    /// Illustrative (not calibrated) quartz-sand values of the specification; `ϑ = 0.871`
    /// is the grading index of the roller-mill feed ([`crate::gsd::Grading::mill_feed`]).
    pub fn quartz_sand() -> Self {
        Self::new(3.0e8, 2.0e8, 3.0e5, 1.3, 70.0, 0.871).expect("valid built-in parameters")
    }

    /// The parameters in canonical order.
    pub fn to_array(&self) -> [f64; 6] {
        [self.k, self.g, self.ec, self.m, self.omega_deg, self.theta]
    }

    /// Comminution pressure `p_cr = sqrt(2 K E_c / ϑ)` (Pa): onset of crushing under
    /// isotropic compression of unbroken material.
    pub fn crushing_pressure(&self) -> f64 {
        (2.0 * self.k * self.ec / self.theta).sqrt()
    }

    /// Elastic volumetric strain at crushing onset, `p_cr / K`.
    pub fn crushing_strain(&self) -> f64 {
        self.crushing_pressure() / self.k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_bad_parameter_is_named() {
        let good = Params::quartz_sand().to_array();
        let bad = [-1.0, 0.0, f64::NAN, 0.0, 90.0, 1.0];
        for id in ParamId::ALL {
            let mut v = good;
            v[id as usize] = bad[id as usize];
            let err = Params::from_slice(&v).unwrap_err();
            assert_eq!(err.param, id);
            assert!(err.to_string().starts_with(id.name()));
        }
        assert_eq!(
            Params::from_slice(&good[..5]).unwrap_err().param,
            ParamId::Theta
        );
        assert!(Params::new(1.0, 1.0, 1.0, 1.0, 0.0, 0.5).is_ok());
    }

    /// Values valid in form but no granular material's: moduli above diamond's (GPa taken
    /// for Pa, say) and a stress ratio above a friction angle of 90 degrees, refused with
    /// the bound's reason; the bounds themselves admitted.
    #[test]
    fn absurd_sizes_are_refused_with_the_reason() {
        let good = Params::quartz_sand().to_array();
        for (id, v, why) in [
            (ParamId::K, 3e17, "diamond"),
            (ParamId::G, 2e17, "diamond"),
            (ParamId::M, 13.0, "friction angle of 90 degrees"),
        ] {
            let mut p = good;
            p[id as usize] = v;
            let err = Params::from_slice(&p).unwrap_err();
            assert_eq!(err.param, id);
            assert!(err.to_string().contains(why), "{err}");
        }
        let mut edge = good;
        (edge[0], edge[1], edge[3]) = (MAX_MODULUS, MAX_MODULUS, MAX_M);
        assert!(Params::from_slice(&edge).is_ok());
    }
}
