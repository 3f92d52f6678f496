//! Which material a UMAT or VUMAT library is: the built-in breakage material, a build of it
//! loaded from a file, or a foreign ABAQUS material. A library is taken to be ours only when
//! it says so (it exports `breakage_version` and the STATEV metadata); its state variables
//! are then found by name, never by position.

use abaqus_host::Library;
use std::ffi::{c_char, c_int, CStr};

/// What a breakage library says about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct BreakageInfo {
    /// Its version.
    pub version: String,
    /// The names of its state variables, in STATEV order.
    pub statev: Vec<String>,
}

/// The STATEV positions (0-based) of the quantities the drivers report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BreakageLayout {
    /// Breakage B.
    pub b: usize,
    /// Breakage, compaction and friction dissipations (J/m³).
    pub dissipations: [usize; 3],
    /// The energy released at openings (J/m³), if NSTATEV leaves room for it.
    pub opening: Option<usize>,
    /// Whether the point is open (1) or not (0), if NSTATEV leaves room for it.
    pub open: Option<usize>,
    /// The accumulated plastic shear strain, if the library names it.
    pub shear: Option<usize>,
}

impl BreakageLayout {
    /// Every dissipation's position: breakage, compaction, friction, then opening if kept.
    pub fn all_dissipations(&self) -> impl Iterator<Item = usize> + '_ {
        self.dissipations.iter().copied().chain(self.opening)
    }
}

type NameFn = unsafe extern "C" fn(c_int) -> *const c_char;
type CountFn = unsafe extern "C" fn() -> c_int;
type VersionFn = unsafe extern "C" fn() -> *const c_char;

/// A C string from the library, or "?".
///
/// # Safety
/// `p` is NULL or a NUL-terminated string.
unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        "?".into()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

/// A library's entry `symbol` opened from `path` as type `T`, with what it says it is and
/// the words that name where it came from (`foreign` for a library that is not the
/// breakage material, e.g. "foreign UMAT").
///
/// # Safety
/// `T` must be the function type of `symbol` in the library.
pub unsafe fn open_entry<T: Copy>(
    path: &std::path::Path,
    symbol: &str,
    foreign: &str,
) -> Result<(Library, T, Option<BreakageInfo>, String), String> {
    let lib = Library::open(path)?;
    // SAFETY: the caller's.
    let f = unsafe { lib.function::<T>(symbol)? };
    let breakage = BreakageInfo::of(&lib);
    let kind = match &breakage {
        Some(b) => format!("breakage {}", b.version),
        None => foreign.to_string(),
    };
    let origin = format!("{} ({symbol}, {kind})", path.display());
    Ok((lib, f, breakage, origin))
}

impl BreakageInfo {
    /// The built-in material's.
    pub fn builtin() -> Self {
        // SAFETY: the library's own metadata functions, called as documented.
        unsafe {
            Self::read(
                breakage::ffi::breakage_version,
                breakage::ffi::breakage_nstatev,
                breakage::ffi::breakage_statev_name,
            )
        }
    }

    /// Asks a loaded library: `None` unless it exports `breakage_version`,
    /// `breakage_nstatev` and `breakage_statev_name` (a foreign material).
    pub fn of(lib: &Library) -> Option<Self> {
        if !lib.has("breakage_version") {
            return None;
        }
        // SAFETY: a library exporting `breakage_version` is a build of this crate, whose
        // metadata functions have these types.
        unsafe {
            let v = lib.function::<VersionFn>("breakage_version").ok()?;
            let n = lib.function::<CountFn>("breakage_nstatev").ok()?;
            let name = lib.function::<NameFn>("breakage_statev_name").ok()?;
            Some(Self::read(v, n, name))
        }
    }

    unsafe fn read(version: VersionFn, count: CountFn, name: NameFn) -> Self {
        let n = count().clamp(0, 1000);
        BreakageInfo {
            version: text(version()),
            statev: (0..n).map(|i| text(name(i))).collect(),
        }
    }

    /// Position of the state variable `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.statev.iter().position(|s| s == name)
    }

    /// The positions the drivers need, within `nstatev` state variables; `None` if the
    /// library does not name B, DB, DV and DQ or there is not room for them (the opening
    /// dissipation and flag are optional).
    pub fn layout(&self, nstatev: usize) -> Option<BreakageLayout> {
        let at = |n: &str| self.index(n).filter(|&i| i < nstatev);
        Some(BreakageLayout {
            b: at("B")?,
            dissipations: [at("DB")?, at("DV")?, at("DQ")?],
            opening: at("DT"),
            open: at("OPEN"),
            shear: at("ESP"),
        })
    }
}
