//! Building and running the C host programs of `tests/c/` against this build's library.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The directory holding the `libbreakage.so` built with this test binary: `deps/` next
/// to it. (The copy cargo uplifts to target/<profile>/ is only refreshed by `cargo build`,
/// so it may be stale while tests run.)
pub fn lib_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().to_path_buf();
    assert!(
        dir.join("libbreakage.so").exists(),
        "no libbreakage.so in {}",
        dir.display()
    );
    dir
}

/// Compiles `tests/c/<name>.c` (strict warnings, as errors) against `include/breakage.h`
/// and this build's library; returns the executable.
pub fn compile(name: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let lib = lib_dir();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&cc)
        .args([
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O1",
        ])
        .arg("-I")
        .arg(root.join("include"))
        .arg(root.join(format!("tests/c/{name}.c")))
        .arg("-o")
        .arg(&out)
        .arg(format!("-L{}", lib.display()))
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .args(["-lbreakage", "-lm"])
        .status()
        .unwrap_or_else(|e| panic!("cannot run the C compiler {cc}: {e}"));
    assert!(status.success(), "tests/c/{name}.c did not compile");
    out
}

/// Runs a host on the library of this build. LD_LIBRARY_PATH is pinned: cargo's own value
/// lists target/<profile>/ first, whose uplifted copy may be stale or another variant, and
/// it would take precedence over the host's RUNPATH.
pub fn run(exe: &Path, mode: &str) -> Output {
    Command::new(exe)
        .arg(mode)
        .env("LD_LIBRARY_PATH", lib_dir())
        .output()
        .unwrap()
}

/// The material of the host programs' paths (illustrative quartz sand).
pub const PROPS: [f64; 6] = [3.0e8, 2.0e8, 3.0e5, 1.3, 70.0, 0.871];
/// Increments of the hosts' oedometric path.
pub const NSTEPS: usize = 80;
/// The hosts' UMAT strain increment: axial compression with all three engineering shears.
pub const INCREMENT: [f64; 6] = [-1.0e-3, 0.0, 0.0, 2.0e-4, -1.0e-4, 0.5e-4];

/// Rows `k v1 v2 ...` of a host's output (lines starting with a digit), without `k`.
pub fn rows(stdout: &[u8]) -> Vec<Vec<f64>> {
    String::from_utf8_lossy(stdout)
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .map(|l| {
            l.split_whitespace()
                .skip(1)
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect()
}

/// The hosts' oedometric path through the safe Rust API: per increment STRESS(6),
/// STATEV(9), DDSDDE(36), SSE, SPD.
pub fn rust_path() -> Vec<Vec<f64>> {
    use breakage::abaqus::standard::{standard_update, Fields, Where};
    use breakage::abaqus::Hypothesis;
    use breakage::model::Settings;
    let mut stress = [0.0; 6];
    let mut statev = [0.0; 9];
    let mut out = Vec::new();
    for _ in 0..NSTEPS {
        let r = standard_update(
            Hypothesis::Tridimensional,
            &PROPS,
            &stress,
            &statev,
            &INCREMENT,
            Fields::None,
            &Settings::default(),
            true,
            Where::default(),
        )
        .unwrap();
        stress = r.stress;
        r.write_statev(&mut statev);
        let mut row: Vec<f64> = stress.to_vec();
        row.extend_from_slice(&statev);
        row.extend_from_slice(&r.ddsdde);
        row.extend([r.sse, r.spd]);
        out.push(row);
    }
    out
}

/// Asserts two tables agree to round-off (relative 1e-15), reporting the worst difference.
pub fn assert_same(c: &[Vec<f64>], rust: &[Vec<f64>], what: &str) {
    assert_eq!(c.len(), rust.len(), "{what}: number of rows");
    let mut worst: f64 = 0.0;
    for (k, (a, b)) in c.iter().zip(rust).enumerate() {
        assert_eq!(a.len(), b.len(), "{what}: row {k} length");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            let err = if x == y {
                0.0
            } else {
                (x - y).abs() / y.abs().max(1e-300)
            };
            assert!(
                err < 1e-15,
                "{what}: row {k}, value {i}: host {x} vs Rust {y}"
            );
            worst = worst.max(err);
        }
    }
    eprintln!("{what}: worst relative difference host vs Rust {worst:e}");
}

/// A block of VUMAT points called through the exported `vumat_` (double precision) by the
/// host layer (`abaqus_host`), with nstatev = 9: old values in, new values out, one call
/// per [`VumatBlock::step`].
pub struct VumatBlock {
    /// Points.
    pub nblock: usize,
    /// ndir + nshr (6 in 3D, 4 in 2D).
    pub ncomp: usize,
    /// Stresses (nblock, ncomp), column-major.
    pub stress: Vec<f64>,
    /// State (nblock, 9), column-major.
    pub state: Vec<f64>,
    /// Internal energy per unit mass.
    pub ei: Vec<f64>,
    /// Dissipated energy per unit mass.
    pub ed: Vec<f64>,
    call: abaqus_host::VumatBlock,
}

impl VumatBlock {
    /// A stress-free, unbroken block.
    pub fn new(nblock: usize, ncomp: usize) -> Self {
        let shape = if ncomp == 6 {
            abaqus_host::BlockShape::three_d(nblock, 9)
        } else {
            abaqus_host::BlockShape::two_d(nblock, 9)
        };
        VumatBlock {
            nblock,
            ncomp,
            stress: vec![0.0; nblock * ncomp],
            state: vec![0.0; nblock * 9],
            ei: vec![0.0; nblock],
            ed: vec![0.0; nblock],
            call: abaqus_host::VumatBlock::new(shape, PROPS.to_vec(), "SAND"),
        }
    }

    /// One `vumat_` call at step time = total time = `t` (0 is the packaging call), with
    /// material name `name`; `strain_inc` may be written (plane stress).
    pub fn step(
        &mut self,
        props: &[f64],
        name: &str,
        t: f64,
        density: &[f64],
        strain_inc: &mut [f64],
    ) {
        let mut out = VumatBlock::new(self.nblock, self.ncomp);
        self.step_into(&mut out, props, name, t, density, strain_inc);
        out.call = std::mem::replace(&mut self.call, out.call.clone());
        *self = out;
    }

    /// As [`VumatBlock::step`], the new values written into `out` (same sizes): no
    /// allocation (for the allocation test) when `props` has the length of the last call's.
    pub fn step_into(
        &mut self,
        out: &mut VumatBlock,
        props: &[f64],
        name: &str,
        t: f64,
        density: &[f64],
        strain_inc: &mut [f64],
    ) {
        let n = self.nblock;
        assert!(out.nblock == n && out.ncomp == self.ncomp);
        assert_eq!(strain_inc.len(), n * self.ncomp);
        assert_eq!(density.len(), n);
        let c = &mut self.call;
        if c.props.len() == props.len() {
            c.props.copy_from_slice(props);
        } else {
            c.props = props.to_vec();
        }
        c.cmname = abaqus_host::cmname(name);
        (c.step_time, c.total_time, c.dt) = (t, t, 1e-6);
        c.density.copy_from_slice(density);
        c.strain_inc.copy_from_slice(strain_inc);
        c.stress_old.copy_from_slice(&self.stress);
        c.state_old.copy_from_slice(&self.state);
        c.ener_intern_old.copy_from_slice(&self.ei);
        c.ener_inelas_old.copy_from_slice(&self.ed);
        // SAFETY: vumat_ is a VUMAT; the block's arrays have the sizes of its shape.
        unsafe { c.call(breakage::ffi::vumat_) };
        strain_inc.copy_from_slice(&c.strain_inc);
        out.stress.copy_from_slice(&c.stress_new);
        out.state.copy_from_slice(&c.state_new);
        out.ei.copy_from_slice(&c.ener_intern_new);
        out.ed.copy_from_slice(&c.ener_inelas_new);
    }
}

/// One call of the exported `umat_` as ABAQUS makes it, through the host layer's
/// [`abaqus_host::UmatCall`]. `stress`, `dstran` have NDI + NSHR entries, `ddsdde` their
/// square; returns PNEWDT (1e36 unless the material asked for a smaller increment).
pub fn umat_call(
    props: &[f64],
    ndi: i32,
    nshr: i32,
    stress: &mut [f64],
    statev: &mut [f64],
    dstran: &[f64],
    ddsdde: &mut [f64],
) -> f64 {
    let n = (ndi + nshr) as usize;
    assert!(stress.len() == n && dstran.len() == n && ddsdde.len() == n * n);
    let mut c = abaqus_host::UmatCall::new(
        ndi as usize,
        nshr as usize,
        props.to_vec(),
        statev.len(),
        "BREAKAGE",
    );
    umat_call_with(&mut c, stress, statev, dstran, ddsdde)
}

/// As [`umat_call`], through a prepared call (its PROPS, NDI and NSHR): no allocation.
pub fn umat_call_with(
    c: &mut abaqus_host::UmatCall,
    stress: &mut [f64],
    statev: &mut [f64],
    dstran: &[f64],
    ddsdde: &mut [f64],
) -> f64 {
    let n = c.ntens();
    c.stress[..n].copy_from_slice(stress);
    c.statev.copy_from_slice(statev);
    c.dstran[..n].copy_from_slice(dstran);
    c.ddsdde[..n * n].copy_from_slice(ddsdde);
    c.pnewdt = 1e36;
    // SAFETY: umat_ is a UMAT; the call owns arrays of the sizes it declares.
    unsafe { c.call(breakage::ffi::umat_) };
    stress.copy_from_slice(&c.stress[..n]);
    statev.copy_from_slice(&c.statev);
    ddsdde.copy_from_slice(&c.ddsdde[..n * n]);
    c.pnewdt
}
