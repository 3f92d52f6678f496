//! Why a run stopped early.

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum SolveError {
    /// An element's area became non-positive.
    Inverted {
        /// Element (0-based).
        element: usize,
        /// Time (s).
        time: f64,
        /// Its area (m²).
        area: f64,
    },
    /// An element's stable time step collapsed (it is being crushed flat).
    Collapsed {
        /// Element (0-based).
        element: usize,
        /// Time (s).
        time: f64,
        /// Its stable step and the first one (s).
        dt: f64,
        /// See `dt`.
        dt0: f64,
    },
    /// The material rejected its input (fatal: bad PROPS, a corrupt state).
    Material {
        /// Time (s).
        time: f64,
        /// The material's message.
        message: String,
    },
    /// The material returned a non-finite or implausible stress: its fault, not the time
    /// step's.
    MaterialNonFinite {
        /// Element (0-based).
        element: usize,
        /// Time (s).
        time: f64,
    },
    /// The problem itself is invalid (a setting out of range, an empty mesh).
    Invalid(String),
    /// A velocity became non-finite.
    Unstable {
        /// Time (s).
        time: f64,
        /// What.
        what: String,
    },
}

impl std::fmt::Display for SolveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolveError::Inverted {
                element,
                time,
                area,
            } => write!(
                f,
                "element {} inverted at t = {:.6e} s (area {:.3e} m^2): the mesh is too \
                 distorted; refine it, lower the speed or raise the hourglass stiffness",
                element + 1,
                time,
                area
            ),
            SolveError::Collapsed {
                element,
                time,
                dt,
                dt0,
            } => write!(
                f,
                "element {} is collapsing at t = {:.6e} s: its stable time step fell to {:.3e} s \
                 (from {:.3e} s); the mesh is too distorted: refine it, lower the speed or \
                 raise the hourglass stiffness",
                element + 1,
                time,
                dt,
                dt0
            ),
            SolveError::Invalid(m) => write!(f, "invalid problem: {m}"),
            SolveError::Material { time, message } => {
                write!(
                    f,
                    "the material stopped the run at t = {time:.6e} s: {message}"
                )
            }
            SolveError::MaterialNonFinite { element, time } => write!(
                f,
                "the material (VUMAT) returned a non-finite or implausible (> 1e20 Pa) stress in \
                 element {} at t = {time:.6e} s: its update failed (check its PROPS and state \
                 variables), or the library is single precision (it is called with \
                 double-precision arrays)",
                element + 1
            ),
            SolveError::Unstable { time, what } => write!(
                f,
                "the run went unstable at t = {time:.6e} s: {what}; lower solver.safety"
            ),
        }
    }
}

/// A material's message buffer (NUL-terminated or full) as text.
pub(crate) fn text(m: &[u8; 256]) -> String {
    let n = m.iter().position(|&b| b == 0).unwrap_or(m.len());
    String::from_utf8_lossy(&m[..n]).trim_end().to_string()
}
