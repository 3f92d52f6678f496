//! The material of a problem: a VUMAT entry point, its PROPS, state and name, and what the
//! solver needs to start the stable time step.

use abaqus_host::{VumatBlock, VumatFn};

/// What a VUMAT call reported back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CallStatus {
    /// Every point was updated (a plain VUMAT always says this: the ABI has no status).
    Ok,
    /// Some points could not be integrated and kept their old stress and state; the message
    /// buffer says why. The run goes on (ABAQUS/Explicit cannot cut back), and the solver
    /// counts it.
    Warned,
    /// The material refused its input (bad PROPS, a corrupt state): the run stops with the
    /// message.
    Fatal,
}

/// What a VUMAT reads of a block and writes back, so that a host can leave out what it does
/// not need. ABAQUS passes every argument and assumes nothing of what a VUMAT writes; that
/// is the default ([`Contract::ABAQUS`]), and every VUMAT loaded from a library gets it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Contract {
    /// Whether it reads the kinematic inputs beyond the strain increment: coordMp,
    /// charLength, relSpinInc, stretchOld/New and defgradOld/New. Without them the solver
    /// leaves those arrays as they were and skips what it computes only for them (the
    /// stretches, the frame's spin).
    pub kinematics: bool,
    /// Whether every call that does not fail writes stressNew, every state variable of
    /// stateNew and both energies of every point in use. Then the solver does not first copy
    /// the old values into the new arrays (for what a VUMAT leaves unwritten).
    pub writes_all: bool,
}

impl Contract {
    /// ABAQUS's: every input passed, nothing assumed of the outputs.
    pub const ABAQUS: Contract = Contract {
        kinematics: true,
        writes_all: false,
    };
}

/// A VUMAT entry point the solver calls once per block of elements, from several threads at
/// once. Implementations hold no mutable state.
pub trait VumatEntry: Send + Sync {
    /// Calls the material for the points in use of `block`. `message` takes a NUL-terminated
    /// reason when the status is not [`CallStatus::Ok`].
    fn call(&self, block: &mut VumatBlock, message: &mut [u8]) -> CallStatus;

    /// What it reads and writes ([`Contract::ABAQUS`] unless it says less).
    fn contract(&self) -> Contract {
        Contract::ABAQUS
    }
}

/// A plain ABAQUS/Explicit VUMAT (double precision): the 33 arguments and the hidden length.
#[derive(Clone, Copy)]
pub struct Vumat(VumatFn);

impl Vumat {
    /// Wraps `f`.
    ///
    /// # Safety
    /// `f` must be a double-precision VUMAT that writes only within the sizes its
    /// arguments declare and may be called from several threads at once.
    pub unsafe fn new(f: VumatFn) -> Self {
        Vumat(f)
    }
}

impl VumatEntry for Vumat {
    fn call(&self, block: &mut VumatBlock, _message: &mut [u8]) -> CallStatus {
        // SAFETY: `new`'s contract; the block owns arrays of the sizes of its shape.
        unsafe { block.call(self.0) };
        CallStatus::Ok
    }
}

/// The material of every element.
pub struct Material<'a> {
    /// The VUMAT.
    pub vumat: &'a dyn VumatEntry,
    /// The material name passed as cmname (upper-cased, blank padded to 80 characters).
    pub name: String,
    /// PROPS.
    pub props: Vec<f64>,
    /// The initial state variables; their number is NSTATEV.
    pub state0: Vec<f64>,
    /// Bulk density (kg/m³), physical (before mass scaling).
    pub density: f64,
    /// Bulk and shear moduli (Pa) the stable time step starts from, until the material's
    /// own response (the packaging call, then every increment) gives its effective moduli;
    /// the contact penalty is scaled with the first dilatational modulus.
    pub moduli: (f64, f64),
    /// Up to [`MAX_INTEGRATED`] state variables (0-based) whose increments are integrated
    /// over the elements' volume into [`crate::Energy::state_integrals`] (per unit depth):
    /// dissipations per unit volume, for instance. The solver reads nothing else of the
    /// state.
    pub integrated_state: Vec<usize>,
}

/// How many state variables may be integrated over the volume.
pub const MAX_INTEGRATED: usize = 4;
