//! The energy account, as ABAQUS/Explicit keeps it (J per m of depth).

use crate::material::MAX_INTEGRATED;

/// The energy account (J per m of depth).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Energy {
    /// Work of the rigid rollers on the material, ∫ M ω dt (ALLWK of the rollers).
    pub roller_work: f64,
    /// Work of the pressure, gravity and prescribed velocities.
    pub external_work: f64,
    /// Internal energy ALLIE (the nodal work of the internal forces).
    pub internal: f64,
    /// Internal energy as the elements compute it, ∫ σ : Δε dV (a cross-check of
    /// `internal`).
    pub internal_elements: f64,
    /// Energy the material dissipated, from its own `enerInelasNew` (J/kg) times the
    /// physical mass (ALLPD and the like).
    pub inelastic: f64,
    /// Volume integrals of the increments of `Material::integrated_state`, in its order.
    pub state_integrals: [f64; MAX_INTEGRATED],
    /// Kinetic energy of the active nodes (ALLKE).
    pub kinetic: f64,
    /// Kinetic energy carried away by frozen material.
    pub kinetic_out: f64,
    /// Viscous (bulk viscosity) dissipation ALLVD.
    pub viscous: f64,
    /// Hourglass energy (stored and dissipated), ALLAE.
    pub artificial: f64,
    /// Contact friction dissipation ALLFD.
    pub friction: f64,
    /// Elastic energy in the contact penalty springs.
    pub penalty: f64,
    /// Work done on the material by the contact forces (internal to the account).
    pub contact_on_material: f64,
    /// Kinetic energy at time 0.
    pub initial_kinetic: f64,
    /// Kinetic energy brought in by material born at an inflow boundary
    /// (`Solver::rebirth`).
    pub kinetic_in: f64,
    /// Kinetic energy of the mass that variable mass scaling added
    /// ([`crate::Problem::variable_dt`]): it moves with its nodes.
    pub kinetic_scaled: f64,
    /// Kinetic energy the ALE remaps changed, net (`crate::Ale`): what the material
    /// flowing in and out through the open edges carried, and what the remap of the
    /// momentum smoothed away (ALLAE-like: an artificial term of the account).
    #[serde(default)]
    pub remap_kinetic: f64,
    /// Energy of the contact's penalty springs the ALE remaps changed, net: the tangential
    /// springs carried with the material along the surface, and the normal ones at the
    /// relocated nodes (an artificial term of the account, as `remap_kinetic`).
    #[serde(default)]
    pub remap_contact: f64,
    /// Energy in the contact's penalty springs at time 0: zero from rest, that of the
    /// mapped contact of a run started from another's state ([`crate::Solver::start_from`]).
    #[serde(default)]
    pub initial_penalty: f64,
}

impl Energy {
    /// Stored (recoverable) energy: internal minus what the material dissipated.
    pub fn stored(&self) -> f64 {
        self.internal - self.inelastic
    }
    /// ETOTAL: what the account misses (zero for an exact balance).
    pub fn balance(&self) -> f64 {
        self.internal
            + self.kinetic
            + self.kinetic_out
            + self.viscous
            + self.artificial
            + self.friction
            + self.penalty
            - self.roller_work
            - self.external_work
            - self.initial_kinetic
            - self.initial_penalty
            - self.kinetic_in
            - self.kinetic_scaled
            - self.remap_kinetic
            - self.remap_contact
    }
    /// The balance error relative to the largest energy in the account.
    pub fn balance_error(&self) -> f64 {
        let scale = [
            self.roller_work.abs(),
            self.external_work.abs(),
            self.internal.abs(),
            self.kinetic.abs(),
        ]
        .into_iter()
        .fold(0.0, f64::max);
        if scale > 0.0 {
            self.balance().abs() / scale
        } else {
            0.0
        }
    }
}
