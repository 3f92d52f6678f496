//! `breakage._native`: the breakage material for Python, through the same code the UMAT runs
//! (`breakage::abaqus::standard`), so that a Python host gets what ABAQUS gets, bit for bit.
//!
//! Conventions are the UMAT's: tension positive, components 11, 22, 33, 12, 13, 23 (six for
//! 3D, four for plane strain, three for plane stress), engineering shear strains, SI units.
//! The package `breakage` (python/breakage/__init__.py) re-exports what is here.

use breakage::abaqus::convert::Hypothesis;
use breakage::abaqus::layout;
use breakage::abaqus::standard::{self, check_sizes, BadInput, Failure, Fields, Where};
use breakage::gsd::{Fractal, Grading as RustGrading, SieveTable};
use breakage::model::Settings;
use breakage_driver::mill::{self, scene::MillScene};
use breakage_driver::point::scene::Scene as PointScene;
use numpy::ndarray::{Array1, Array2, Array3, ArrayView1, ArrayView2, Axis};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// The UMAT's hypothesis for `ntens` components.
fn hypothesis(ntens: usize) -> PyResult<Hypothesis> {
    match ntens {
        6 => Ok(Hypothesis::Tridimensional),
        4 => Ok(Hypothesis::PlaneStrain),
        3 => Ok(Hypothesis::PlaneStress),
        _ => Err(PyValueError::new_err(format!(
            "the strain increments have {ntens} components per point: give 6 (3D: 11, 22, 33, \
             12, 13, 23), 4 (plane strain: 11, 22, 33, 12) or 3 (plane stress: 11, 22, 12)"
        ))),
    }
}

/// The (NDI, NSHR) of a hypothesis.
fn ndi_nshr(h: Hypothesis) -> (i32, i32) {
    match h {
        Hypothesis::Tridimensional => (3, 3),
        Hypothesis::PlaneStrain => (3, 1),
        Hypothesis::PlaneStress => (2, 1),
    }
}

/// The breakage material: its PROPS, checked as the UMAT checks them.
///
/// `Material(K, G, Ec, M, omega, theta, accuracy=None, radius=0.0, m=1.0, field=1)`:
/// bulk and shear moduli (Pa), critical breakage energy (J/m³), critical state stress ratio,
/// coupling angle (degrees), grading index; PROPS(7) the integration accuracy (None or 0:
/// the default scheme, (0, 0.1]: the error-controlled scheme's accuracy, < 0: plain backward
/// Euler); PROPS(8) to PROPS(10) the non-local interaction radius R (m; 0: local), the
/// over-non-local factor m and the field variable of the average.
#[pyclass(frozen, module = "breakage._native")]
struct Material {
    props: Vec<f64>,
    /// The model's parameters of `props`, checked once.
    params: breakage::model::Params,
}

/// The Python names of PROPS(1) to PROPS(10), as `Material(...)` takes them.
const PROPS_NAMES: [&str; 10] = [
    "K", "G", "Ec", "M", "omega", "theta", "accuracy", "radius", "m", "field",
];

/// A PROPS entry in Python's words: its keyword (`G`) where the material was made from
/// keywords, else its place and name (`props[1] (G)`).
fn prop_name(i: usize, named: bool) -> String {
    let name = PROPS_NAMES.get(i).copied().unwrap_or("?");
    if named {
        name.to_string()
    } else {
        format!("props[{i}] ({name})")
    }
}

/// A number as a Python user reads it: plain between 1e-3 and 1e6, else in e-notation.
fn py_num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-3..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A library message in Python's words: without the UMAT's name and the element and point
/// a host would fill in, and each `PROPS(n)` by its Python name.
fn in_python_words(m: &str, named: bool) -> String {
    let mut t = m
        .trim_start_matches("breakage UMAT: ")
        .replace(" (element ?, integration point ?)", "");
    for i in (0..PROPS_NAMES.len()).rev() {
        t = t.replace(&format!("PROPS({})", i + 1), &prop_name(i, named));
    }
    t
}

/// What every call checks of PROPS, in Python's words (`Ec = -1 J/m^3 must be > 0`); the
/// model's parameters. The checks are the UMAT's own: only the words are the binding's.
fn check_props(props: &[f64], named: bool) -> Result<breakage::model::Params, String> {
    let at = Where::default();
    if props.len() < layout::NPROPS_REQUIRED {
        return Err(format!(
            "props has {} values; the material needs at least {}: {}, then optionally {}",
            props.len(),
            layout::NPROPS_REQUIRED,
            PROPS_NAMES[..layout::NPROPS_REQUIRED].join(", "),
            PROPS_NAMES[layout::NPROPS_REQUIRED..].join(", ")
        ));
    }
    let params = breakage::model::Params::from_slice(props).map_err(|e| {
        let unit = match e.param.unit() {
            "" | "-" => String::new(),
            u => format!(" {u}"),
        };
        // `> 0` reads after "must be"; a range with its bounds after "must satisfy".
        let range = e.param.valid_range();
        let verb = if range.starts_with('>') {
            "be"
        } else {
            "satisfy"
        };
        format!(
            "{} = {}{unit} must {verb} {range}",
            prop_name(layout::props_index(e.param), named),
            py_num(e.value),
        )
    })?;
    standard::settings_from_props(props, &Settings::default(), at)
        .map_err(|f| in_python_words(f.message(), named))?;
    layout::nonlocal_from_props(props).map_err(|m| in_python_words(&m, named))?;
    Ok(params)
}

/// Why point `k`'s inputs were refused, in Python's words: the array, the point and the
/// component (`statev[1, 0] (B) = 1 must lie in [0, 1)`) of the value the UMAT's own check
/// ([`standard::bad_input`]) refused; otherwise the UMAT's reason, reworded.
fn point_refusal(k: usize, stress: &[f64], statev: &[f64], dstrain: &[f64], m: &str) -> String {
    match standard::bad_input(stress, statev, dstrain) {
        Some(BadInput::Stress(i, v)) => format!("stress[{k}, {i}] = {} is not finite", py_num(v)),
        Some(BadInput::Statev(i, v)) => format!("statev[{k}, {i}] = {} is not finite", py_num(v)),
        Some(BadInput::B(b)) => format!(
            "statev[{k}, 0] (B) = {} must lie in [0, 1): initialise it (0 for unbroken sand)",
            py_num(b)
        ),
        Some(BadInput::Dstran(i, v)) => {
            let what = if v.is_nan() {
                "is NaN".to_string()
            } else {
                format!("= {} is not finite", py_num(v))
            };
            format!(
                "dstrain[{k}, {i}] {what}: the point keeps its stress and state (an FE host \
                 would take a smaller increment)"
            )
        }
        None => format!("point {k}: {}", in_python_words(m, false)),
    }
}

#[pymethods]
impl Material {
    #[new]
    #[pyo3(signature = (K, G, Ec, M, omega, theta, accuracy=None, radius=0.0, m=1.0, field=1))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        K: f64,
        G: f64,
        Ec: f64,
        M: f64,
        omega: f64,
        theta: f64,
        accuracy: Option<f64>,
        radius: f64,
        m: f64,
        field: usize,
    ) -> PyResult<Self> {
        let mut props = vec![K, G, Ec, M, omega, theta];
        if accuracy.is_some() || radius != 0.0 {
            props.push(accuracy.unwrap_or(0.0));
        }
        if radius != 0.0 {
            props.extend([radius, m, field as f64]);
        }
        let params = check_props(&props, true).map_err(PyValueError::new_err)?;
        Ok(Material { props, params })
    }

    /// The material of a PROPS vector (6 to 10 values, as `*USER MATERIAL, CONSTANTS=`).
    #[staticmethod]
    fn from_props(props: Vec<f64>) -> PyResult<Self> {
        let params = check_props(&props, false).map_err(PyValueError::new_err)?;
        Ok(Material { props, params })
    }

    /// The PROPS vector.
    #[getter]
    fn props<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.props.clone().into_pyarray(py)
    }

    /// Whether the material is non-local (PROPS(8) = R > 0).
    #[getter]
    fn nonlocal_(&self) -> bool {
        layout::asks_nonlocal(&self.props)
    }

    /// The state variables a point needs (NSTATV): 9, or 10 for a non-local material.
    #[getter]
    fn nstatv(&self) -> usize {
        if layout::asks_nonlocal(&self.props) {
            layout::NSTATV_NONLOCAL
        } else {
            layout::STATEV.len()
        }
    }

    /// The isotropic comminution (crushing) pressure p_cr of the unbroken material (Pa).
    #[getter]
    fn crushing_pressure(&self) -> f64 {
        self.params.crushing_pressure()
    }

    fn __repr__(&self) -> String {
        format!("Material.from_props({:?})", self.props)
    }

    /// Integrates `n` points over one strain increment each, as the UMAT does, with the GIL
    /// released.
    ///
    /// `dstrain` (n, ntens); `stress` (n, ntens) and `statev` (n, nstatv) at the start (zeros
    /// where omitted: unbroken, stress free); `average` (n,), the averaged breakage energy of
    /// a non-local material. Returns a dict: `stress`, `statev` (the end values; a failed
    /// point keeps its start values), `tangent` (n, ntens, ntens: `tangent[k, i, j] =
    /// dstress_i / dstrain_j`, zero for a failed point; None with `tangent=False`),
    /// `free_energy` and `dissipation` (n,: J/m³ at the end), `dissipations` (n, 4: its
    /// breakage, compaction, friction and opening parts, STATEV 4-7), `ok` (n,: False where the
    /// local solve failed or the increment is not finite, which asks the host for a smaller
    /// increment as the UMAT's PNEWDT does) and `messages` (the reason per failed point,
    /// None elsewhere). Bad input the UMAT stops on (PROPS, sizes, non-finite stress or
    /// state, B outside [0, 1)) raises `ValueError` with its message, naming the point.
    #[pyo3(signature = (dstrain, stress=None, statev=None, average=None, tangent=true))]
    fn integrate<'py>(
        &self,
        py: Python<'py>,
        dstrain: PyReadonlyArray2<'py, f64>,
        stress: Option<PyReadonlyArray2<'py, f64>>,
        statev: Option<PyReadonlyArray2<'py, f64>>,
        average: Option<PyReadonlyArray1<'py, f64>>,
        tangent: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let d = dstrain.as_array();
        let (n, ntens) = d.dim();
        let h = hypothesis(ntens)?;
        let nstatv = statev
            .as_ref()
            .map_or(self.nstatv(), |s| s.as_array().dim().1);
        let shape = |name: &str, got: (usize, usize), want: (usize, usize)| {
            if got == want {
                Ok(())
            } else {
                Err(PyValueError::new_err(format!(
                    "{name} has shape {got:?}; the strain increments ask for {want:?}"
                )))
            }
        };
        let s0 = match &stress {
            Some(s) => {
                shape("stress", s.as_array().dim(), (n, ntens))?;
                s.as_array().to_owned()
            }
            None => Array2::zeros((n, ntens)),
        };
        let v0 = match &statev {
            Some(s) => {
                shape("statev", s.as_array().dim(), (n, nstatv))?;
                s.as_array().to_owned()
            }
            None => Array2::zeros((n, nstatv)),
        };
        let avg: Option<Array1<f64>> = match &average {
            Some(a) => {
                let a = a.as_array();
                if a.len() != n {
                    return Err(PyValueError::new_err(format!(
                        "average has {} values for {n} points",
                        a.len()
                    )));
                }
                Some(a.to_owned())
            }
            None => None,
        };
        if avg.is_none() && layout::asks_nonlocal(&self.props) {
            return Err(PyValueError::new_err(format!(
                "radius = {} m makes the material non-local: pass average=, the averaged \
                 breakage energy of each point's neighbourhood (J/m^3)",
                py_num(self.props[7])
            )));
        }
        let (ndi, nshr) = ndi_nshr(h);
        check_sizes(
            ndi,
            nshr,
            ntens as i32,
            nstatv as i32,
            self.props.len() as i32,
            Where::default(),
        )
        .map_err(|f| PyValueError::new_err(in_python_words(f.message(), false)))?;
        let props = &self.props;
        // The increments are read in place; the stress and state are copied once, into the
        // arrays returned.
        let out = py.detach(|| run_points(h, props, &d, s0, v0, avg.as_ref(), tangent))?;
        let dict = PyDict::new(py);
        dict.set_item("stress", out.stress.into_pyarray(py))?;
        match out.tangent {
            Some(t) => dict.set_item("tangent", t.into_pyarray(py))?,
            None => dict.set_item("tangent", py.None())?,
        }
        // The split of the dissipation (STATEV 4-7: breakage, compaction, friction, opening).
        let split = out
            .statev
            .slice(numpy::ndarray::s![.., 3..7.min(nstatv)])
            .to_owned();
        dict.set_item("dissipations", split.into_pyarray(py))?;
        dict.set_item("statev", out.statev.into_pyarray(py))?;
        dict.set_item("free_energy", out.free_energy.into_pyarray(py))?;
        dict.set_item("dissipation", out.dissipation.into_pyarray(py))?;
        dict.set_item("ok", out.ok.into_pyarray(py))?;
        dict.set_item("messages", out.messages)?;
        Ok(dict)
    }
}

/// What [`Material::integrate`] returns.
struct Points {
    stress: Array2<f64>,
    statev: Array2<f64>,
    tangent: Option<Array3<f64>>,
    free_energy: Array1<f64>,
    dissipation: Array1<f64>,
    ok: Array1<bool>,
    messages: Vec<Option<String>>,
}

/// The points one after the other through `standard_update`, as `breakage_integrate` and
/// the UMAT call it. A fatal failure (bad input) stops with its message and the point.
fn run_points(
    h: Hypothesis,
    props: &[f64],
    d: &ArrayView2<'_, f64>,
    mut stress: Array2<f64>,
    mut statev: Array2<f64>,
    avg: Option<&Array1<f64>>,
    want_tangent: bool,
) -> PyResult<Points> {
    let (n, ntens) = d.dim();
    let mut out = Points {
        stress: Array2::zeros((0, ntens)),
        statev: Array2::zeros((0, statev.dim().1)),
        tangent: want_tangent.then(|| Array3::zeros((n, ntens, ntens))),
        free_energy: Array1::zeros(n),
        dissipation: Array1::zeros(n),
        ok: Array1::from_elem(n, true),
        messages: vec![None; n],
    };
    let settings = Settings::default();
    for k in 0..n {
        let row = |a: ArrayView1<'_, f64>| a.to_vec();
        let (s_in, v_in, d_in) = (row(stress.row(k)), row(statev.row(k)), row(d.row(k)));
        let fields = match avg {
            Some(a) => Fields::Average(a[k]),
            None => Fields::None,
        };
        let r = standard::standard_update(
            h,
            props,
            &s_in,
            &v_in,
            &d_in,
            fields,
            &settings,
            want_tangent,
            Where::default(),
        );
        match r {
            Ok(r) => {
                stress
                    .row_mut(k)
                    .assign(&ArrayView1::from(&r.stress[..ntens]));
                let mut v = v_in.clone();
                r.write_statev(&mut v);
                statev.row_mut(k).assign(&ArrayView1::from(&v[..]));
                if let Some(t) = out.tangent.as_mut() {
                    let mut tk = t.index_axis_mut(Axis(0), k);
                    for j in 0..ntens {
                        for i in 0..ntens {
                            tk[[i, j]] = r.ddsdde[j * ntens + i];
                        }
                    }
                }
                out.free_energy[k] = r.sse;
                out.dissipation[k] = r.spd;
            }
            Err(Failure::CutBack(m)) => {
                out.ok[k] = false;
                out.messages[k] = Some(point_refusal(k, &s_in, &v_in, &d_in, &m));
            }
            Err(Failure::Fatal(m)) => {
                return Err(PyValueError::new_err(point_refusal(
                    k, &s_in, &v_in, &d_in, &m,
                )));
            }
        }
    }
    out.stress = stress;
    out.statev = statev;
    Ok(out)
}

/// The grading of a sand: its initial GSD (a sieve table: sizes in m, passing fractions
/// 0..1, both increasing) and its ultimate GSD (fractal from `d_min` to `d_max`, default the
/// largest sieve size, with `fractal_dimension`, default 3), as the scenes' `[gsd]` table
/// gives them. Between them lie the GSDs of breakage B.
#[pyclass(frozen, module = "breakage._native")]
struct Grading {
    inner: RustGrading,
}

#[pymethods]
impl Grading {
    #[new]
    #[pyo3(signature = (sieve_sizes, passing, d_min, d_max=None, fractal_dimension=3.0))]
    fn new(
        sieve_sizes: Vec<f64>,
        passing: Vec<f64>,
        d_min: f64,
        d_max: Option<f64>,
        fractal_dimension: f64,
    ) -> PyResult<Self> {
        let err = |e: breakage::gsd::GsdError| PyValueError::new_err(e.0);
        let table = SieveTable::new(&sieve_sizes, &passing).map_err(err)?;
        let d_max = d_max.unwrap_or_else(|| table.sizes().last().copied().unwrap_or(0.0));
        let ultimate = Fractal::new(d_min, d_max, fractal_dimension).map_err(err)?;
        Ok(Grading {
            inner: RustGrading::new(table, ultimate),
        })
    }

    /// The mill's feed (0.6 to 1.18 mm, fractal ultimate GSD from 1 µm, dimension 3).
    #[staticmethod]
    fn mill_feed() -> Self {
        Grading {
            inner: RustGrading::mill_feed(),
        }
    }

    /// The grading index theta (PROPS(6)) of these GSDs.
    #[getter]
    fn theta(&self) -> f64 {
        self.inner.grading_index()
    }

    /// The passing fraction at size `d` (m) at breakage `b`.
    #[pyo3(signature = (d, b=0.0))]
    fn passing(&self, d: f64, b: f64) -> f64 {
        self.inner.passing(d, b)
    }

    /// The size (m) that `percent` % passes at breakage `b` (D10: 10, D50: 50, D80: 80).
    #[pyo3(signature = (percent, b=0.0))]
    fn size(&self, percent: f64, b: f64) -> PyResult<f64> {
        self.inner
            .characteristic_size(percent, b)
            .ok_or_else(|| PyValueError::new_err(format!("no D{percent} at B = {b}")))
    }

    /// (D10, D50, D80) in m at breakage `b`.
    #[pyo3(signature = (b=0.0))]
    fn d10_d50_d80(&self, b: f64) -> PyResult<(f64, f64, f64)> {
        Ok((
            self.size(10.0, b)?,
            self.size(50.0, b)?,
            self.size(80.0, b)?,
        ))
    }

    /// The specific surface (m²/kg) at breakage `b` for solid density `rho_s` (kg/m³,
    /// default quartz 2650).
    #[pyo3(signature = (b, rho_s=2650.0))]
    fn specific_surface(&self, b: f64, rho_s: f64) -> f64 {
        self.inner.specific_surface(b, rho_s)
    }

    /// The new surface (m²/kg) created from B = 0 to breakage `b`.
    #[pyo3(signature = (b, rho_s=2650.0))]
    fn new_surface(&self, b: f64, rho_s: f64) -> f64 {
        self.inner.new_surface(b, rho_s)
    }
}

/// A scene's text: the built-in default where `None`.
fn mill_scene(toml: Option<&str>, set: &[(String, String)]) -> Result<MillScene, String> {
    let mut scene = MillScene::from_toml(toml.unwrap_or(mill::scene::DEFAULT_SCENE))?;
    let pairs: Vec<(&str, &str)> = set.iter().map(|(k, v)| (k.trim(), v.trim())).collect();
    scene.set_all(&pairs)?;
    Ok(scene)
}

/// Runs a roller-mill scene (TOML text; `None`: the built-in default) with `set` overrides
/// (`(key, value)`, as `--set key=value`) and writes its outputs into `out`, as `breakage
/// mill` does, with the GIL released. Returns the text report. Raises `ValueError` for a bad
/// scene and `RuntimeError` where the run stopped (what it had is written).
#[pyfunction]
#[pyo3(signature = (out, scene=None, set=Vec::new(), plots=false))]
fn run_mill(
    py: Python<'_>,
    out: PathBuf,
    scene: Option<String>,
    set: Vec<(String, String)>,
    plots: bool,
) -> PyResult<String> {
    let mut s = mill_scene(scene.as_deref(), &set).map_err(PyValueError::new_err)?;
    if !plots {
        s.run.snapshots.clear();
    }
    py.detach(move || {
        let vumat = mill::material::Vumat::builtin();
        let r = mill::run::run(&s, &vumat, &mut |_| {}).map_err(PyRuntimeError::new_err)?;
        let w = mill::outputs::write_outputs(&out, &r, plots).map_err(PyRuntimeError::new_err)?;
        match &r.failure {
            Some(e) => Err(PyRuntimeError::new_err(format!(
                "{e}\n(what the run had until then is in {})",
                out.display()
            ))),
            None => Ok(w.report),
        }
    })
}

/// Runs a material-point scene (TOML text; `None`: the built-in default) through the
/// built-in material and writes `point.csv`, `report.txt` and `summary.json` (and the
/// pictures with `plots`) into `out`, as `breakage point` does, with the GIL released.
/// Returns the text report.
#[pyfunction]
#[pyo3(signature = (out, scene=None, plots=false))]
fn run_point(py: Python<'_>, out: PathBuf, scene: Option<String>, plots: bool) -> PyResult<String> {
    let s = match scene {
        Some(t) => PointScene::from_toml(&t).map_err(PyValueError::new_err)?,
        None => PointScene::builtin_default(),
    };
    py.detach(move || {
        let umat = breakage_driver::point::material::Umat::builtin();
        let opts = breakage_driver::point::run::RunOptions {
            check_tangent: false,
            tangent_tolerance: breakage_driver::point::run::TANGENT_TOLERANCE,
        };
        breakage_driver::point::run_point(&s, &umat, &opts, &out, plots)
            .map(|r| r.report)
            .map_err(PyRuntimeError::new_err)
    })
}

/// Calibrates the built-in material on the tests of a fit configuration (TOML text; its data
/// files relative to `base`) and writes `fit.txt`, `props.inp`, `fitted.toml`,
/// `summary.json` and the pictures into `out`, as `breakage fit` does, with the GIL
/// released. Returns the text of `fit.txt`.
#[pyfunction]
fn run_fit(py: Python<'_>, config: String, base: PathBuf, out: PathBuf) -> PyResult<String> {
    let f = breakage_driver::fit::Fit::from_toml(&config, &base).map_err(PyValueError::new_err)?;
    py.detach(move || {
        let umat = breakage_driver::point::material::Umat::builtin();
        let r = breakage_driver::fit::fit(&f, &umat, &|_| {}).map_err(PyRuntimeError::new_err)?;
        breakage_driver::fit::write(&out, &f, &r)
            .map(|(text, _)| text)
            .map_err(PyRuntimeError::new_err)
    })
}

/// The built-in default scenes' text: `"mill"` or `"point"`.
#[pyfunction]
fn default_scene(which: &str) -> PyResult<&'static str> {
    match which {
        "mill" => Ok(mill::scene::DEFAULT_SCENE),
        "point" => Ok(breakage_driver::point::scene::DEFAULT_SCENE),
        _ => Err(PyValueError::new_err(format!(
            "no built-in scene {which:?}: \"mill\" or \"point\""
        ))),
    }
}

/// The library's version.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

/// Names and units of a layout table's entries, in order.
fn names(table: &[layout::Entry]) -> Vec<(&'static str, &'static str)> {
    table.iter().map(|e| (e.name_str(), e.unit_str())).collect()
}

/// Names and units of the state variables (STATEV), in order.
#[pyfunction]
fn statev_names() -> Vec<(&'static str, &'static str)> {
    names(&layout::STATEV)
}

/// Names and units of the properties (PROPS), in order.
#[pyfunction]
fn props_names() -> Vec<(&'static str, &'static str)> {
    names(&layout::PROPS)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Material>()?;
    m.add_class::<Grading>()?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(statev_names, m)?)?;
    m.add_function(wrap_pyfunction!(props_names, m)?)?;
    m.add_function(wrap_pyfunction!(run_mill, m)?)?;
    m.add_function(wrap_pyfunction!(run_point, m)?)?;
    m.add_function(wrap_pyfunction!(run_fit, m)?)?;
    m.add_function(wrap_pyfunction!(default_scene, m)?)?;
    Ok(())
}
