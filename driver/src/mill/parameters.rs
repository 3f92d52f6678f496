//! The parameters a sensitivity study varies, by their short names (K, G, Ec, M, omega,
//! theta, friction, feed density) and the scene keys they stand for, and the file a study
//! records its plan and entries in: what a study's runs and a budget that reads the study
//! share.

use super::scene::MillScene;

/// The parameters a study varies unless told otherwise: the material's K, G, Ec, M, omega
/// and theta, the roller friction and the feed density.
pub const DEFAULT_PARAMETERS: [&str; 8] = [
    "K",
    "G",
    "Ec",
    "M",
    "omega",
    "theta",
    "friction",
    "feed_density",
];

/// The dotted scene key of a parameter's short name (`Ec`, `friction`, `feed_density`);
/// a dotted key is itself. `theta` is varied through the ultimate GSD's fractal dimension,
/// which sets it (`material.theta` must agree with the GSDs).
pub fn key_of(name: &str) -> &str {
    match name {
        "K" => "material.K",
        "G" => "material.G",
        "Ec" => "material.Ec",
        "M" => "material.M",
        "omega" => "material.omega",
        "theta" => "gsd.fractal_dimension",
        "friction" => "mill.friction",
        "feed_density" => "feed.density",
        "gap" => "mill.gap",
        "speed" => "mill.speed",
        k => k,
    }
}

/// The value of parameter `name` in `scene`: its key's, but theta's as the scene's GSDs
/// give it (PROPS(6)).
pub fn value_of(scene: &MillScene, name: &str) -> Result<f64, String> {
    if name == "theta" {
        let props = scene.props()?;
        return props
            .get(5)
            .copied()
            .ok_or_else(|| "theta: the scene's material has no PROPS(6)".to_string());
    }
    scene.get(key_of(name))
}

/// The study's file: its plan, then its entries.
pub const PLAN_FILE: &str = "sensitivity.json";
