//! The VUMAT a mill run calls: the built-in breakage material (through its status entry, so
//! that points it could not integrate are counted), its plain `vumat_`, or any ABAQUS VUMAT
//! library loaded at run time.

use crate::library::BreakageInfo;
use abaqus_host::{call_vumat, Library, VumatBlock, VumatFn};
use breakage::ffi::BreakageStatus;
use explicit_fe::{CallStatus, Contract, VumatEntry};
use std::ffi::c_int;
use std::path::Path;

/// The built-in material's `breakage_vumat_f64`: `vumat_`'s 33 arguments, then a message
/// buffer and its length; returns a status.
struct StatusEntry;

impl VumatEntry for StatusEntry {
    fn call(&self, block: &mut VumatBlock, message: &mut [u8]) -> CallStatus {
        let len = message.len().min(c_int::MAX as usize) as c_int;
        // SAFETY: breakage_vumat_f64 is a VUMAT with a status; the block owns arrays of the
        // sizes of its shape, and the message buffer holds `len` bytes.
        let status = unsafe {
            call_vumat!(
                breakage::ffi::breakage_vumat_f64,
                block,
                message.as_mut_ptr().cast(),
                len
            )
        };
        match status {
            BreakageStatus::BreakageOk => CallStatus::Ok,
            BreakageStatus::BreakageCutBack => CallStatus::Warned,
            _ => CallStatus::Fatal,
        }
    }

    /// The breakage material reads the strain increment, the stress, state and energies,
    /// the density and the field variables (no kinematics: its state is scalar), and writes
    /// every output of every point of a call that is not fatal (`explicit_update`).
    fn contract(&self) -> Contract {
        Contract {
            kinematics: false,
            writes_all: true,
        }
    }
}

enum Entry {
    Plain(explicit_fe::Vumat),
    Status(StatusEntry),
}

/// A VUMAT entry point and, for one loaded at run time, the library that holds it.
pub struct Vumat {
    entry: Entry,
    _lib: Option<Library>,
    /// Where it comes from, for reports.
    pub origin: String,
    /// What it says of itself when it is the breakage material; `None` for a foreign VUMAT.
    pub breakage: Option<BreakageInfo>,
}

impl Vumat {
    /// The built-in breakage material, through `breakage_vumat_f64`: `vumat_`'s arguments
    /// and conventions, plus a status, so that a point the material could not integrate is
    /// counted in the report rather than only printed.
    pub fn builtin() -> Self {
        Vumat {
            entry: Entry::Status(StatusEntry),
            _lib: None,
            origin: format!(
                "built-in breakage {} (breakage_vumat_f64)",
                breakage::VERSION
            ),
            breakage: Some(BreakageInfo::builtin()),
        }
    }

    /// The built-in breakage material through the plain ABAQUS entry `vumat_`.
    pub fn builtin_abaqus() -> Self {
        Vumat {
            // SAFETY: the library's vumat_ has the VUMAT type (checked at compile time in
            // tests/abi.rs) and is reentrant.
            entry: Entry::Plain(unsafe { explicit_fe::Vumat::new(breakage::ffi::vumat_) }),
            _lib: None,
            origin: format!("built-in breakage {} (vumat_)", breakage::VERSION),
            breakage: Some(BreakageInfo::builtin()),
        }
    }

    /// Loads `symbol` (usually `vumat_`) from the shared library at `path`. The library is
    /// foreign unless it says it is the breakage material.
    pub fn load(path: &Path, symbol: &str) -> Result<Self, String> {
        // SAFETY: the symbol is taken to have the ABAQUS VUMAT signature (double precision)
        // and to be reentrant, as ABAQUS/Explicit requires.
        let (lib, f, breakage, origin) =
            unsafe { crate::library::open_entry::<VumatFn>(path, symbol, "foreign VUMAT")? };
        Ok(Vumat {
            // SAFETY: as above.
            entry: Entry::Plain(unsafe { explicit_fe::Vumat::new(f) }),
            origin,
            _lib: Some(lib),
            breakage,
        })
    }

    /// The entry the solver calls.
    pub fn entry(&self) -> &dyn VumatEntry {
        match &self.entry {
            Entry::Plain(v) => v,
            Entry::Status(s) => s,
        }
    }
}
