//! Node-to-surface penalty contact with analytical rigid surfaces: a roller turning at a
//! prescribed speed (normal penalty, regularised Coulomb friction) and a frictionless wall.

/// An analytical rigid roller turning at a prescribed speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roller {
    /// Centre (m).
    pub center: [f64; 2],
    /// Radius (m).
    pub radius: f64,
    /// Peripheral speed after the ramp (m/s); positive turns counter-clockwise.
    pub speed: f64,
    /// Duration of the linear speed ramp (s).
    pub ramp: f64,
    /// Coulomb friction coefficient between the material and the roller (-).
    pub friction: f64,
}

impl Roller {
    /// Angular velocity at time `t` (rad/s).
    pub fn omega(&self, t: f64) -> f64 {
        let f = if self.ramp > 0.0 {
            (t / self.ramp).clamp(0.0, 1.0)
        } else {
            1.0
        };
        f * self.speed / self.radius
    }

    /// The offset of point `p` from the centre, its distance and its gap to the surface (m;
    /// negative inside the roller).
    pub(crate) fn gap(&self, p: [f64; 2]) -> ([f64; 2], f64, f64) {
        let d = [p[0] - self.center[0], p[1] - self.center[1]];
        let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
        (d, dist, dist - self.radius)
    }

    /// Angle turned by time `t` (rad, counter-clockwise positive): the integral of
    /// [`Roller::omega`] from 0, in closed form (quadratic over the ramp, then linear).
    pub fn angle(&self, t: f64) -> f64 {
        let w = self.speed / self.radius;
        if t <= 0.0 {
            0.0
        } else if self.ramp > 0.0 && t < self.ramp {
            0.5 * w * t * t / self.ramp
        } else {
            w * (t - 0.5 * self.ramp.max(0.0))
        }
    }
}

/// A frictionless wall `x <= x_wall` for `y >= y_min`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// Position (m).
    pub x: f64,
    /// Lower end (m).
    pub y_min: f64,
}

impl Wall {
    /// How far point `p` lies inside the wall (m), if it does.
    pub(crate) fn penetration(&self, p: [f64; 2]) -> Option<f64> {
        (p[1] >= self.y_min && p[0] > self.x).then(|| p[0] - self.x)
    }
}

/// A node checked for contact, with its tangential (stick) spring.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct ContactNode {
    pub node: usize,
    pub ft: f64,
    pub touching: bool,
    /// Touching, or close enough to touch within two steps at its speed: its penalty spring
    /// counts in the stable step.
    pub near: bool,
}

/// What one contact pass gives besides the nodal forces.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ContactResult {
    /// Drive moment on the roller, R Σ f_t (N·m per m).
    pub moment: f64,
    /// Σ of the normal forces' x component on the roller (N/m).
    pub separating: f64,
    /// Largest penetration (m).
    pub penetration: f64,
    /// Energy in the penalty springs (J/m).
    pub penalty: f64,
    /// Friction dissipated over the pass's slip (J/m).
    pub friction: f64,
}

/// The surfaces a pass checks.
pub(crate) struct Surfaces<'s> {
    pub roller: Option<&'s Roller>,
    pub wall: Option<&'s Wall>,
    /// Penalty stiffness per node, normal and tangential (N/m per m).
    pub k: f64,
}

/// Contact forces at positions `x` (written into `force`, zero elsewhere), with the slip of
/// the last half step `dt` at velocities `v` and mid-step time `t_mid`. A node is near when
/// it touches, or is within `margin` plus two steps of `reach_dt` at its speed.
#[allow(clippy::too_many_arguments)]
pub(crate) fn pass(
    nodes: &mut [ContactNode],
    s: &Surfaces<'_>,
    x: &[[f64; 2]],
    v: &[[f64; 2]],
    active: &[bool],
    t_mid: f64,
    dt: f64,
    reach_dt: f64,
    margin: f64,
    force: &mut [[f64; 2]],
) -> ContactResult {
    let k = s.k;
    let mut r = ContactResult::default();
    for cn in nodes.iter_mut() {
        let n = cn.node;
        if !active[n] {
            cn.ft = 0.0;
            cn.touching = false;
            cn.near = false;
            continue;
        }
        let p = x[n];
        let mut f = [0.0; 2];
        cn.touching = false;
        let reach = margin + 2.0 * reach_dt * (v[n][0] * v[n][0] + v[n][1] * v[n][1]).sqrt();
        let mut gap = f64::INFINITY;
        if let Some(ro) = s.roller {
            let (d, dist, g) = ro.gap(p);
            gap = gap.min(g);
            if g < 0.0 && dist > 0.0 {
                let nrm = [d[0] / dist, d[1] / dist];
                let t = [-nrm[1], nrm[0]];
                let fnorm = -k * g;
                let vs = ro.omega(t_mid) * ro.radius;
                let vn = v[n];
                let slip = (vs - (vn[0] * t[0] + vn[1] * t[1])) * dt;
                let old = cn.ft;
                let lim = ro.friction * fnorm;
                let ft = (old + k * slip).clamp(-lim, lim);
                r.friction += ft * (slip - (ft - old) / k);
                cn.ft = ft;
                f = [fnorm * nrm[0] + ft * t[0], fnorm * nrm[1] + ft * t[1]];
                r.moment += ro.radius * ft;
                r.separating -= fnorm * nrm[0];
                r.penetration = r.penetration.max(-g);
                r.penalty += 0.5 * k * g * g + 0.5 * ft * ft / k;
                cn.touching = true;
            } else {
                // Opening releases the tangential spring: dissipated.
                r.friction += 0.5 * cn.ft * cn.ft / k;
                cn.ft = 0.0;
            }
        }
        if let Some(w) = s.wall {
            if p[1] >= w.y_min {
                gap = gap.min(w.x - p[0]);
            }
            if let Some(g) = w.penetration(p) {
                f[0] -= k * g;
                r.penalty += 0.5 * k * g * g;
                r.penetration = r.penetration.max(g);
                cn.touching = true;
            }
        }
        cn.near = cn.touching || gap < reach;
        force[n] = f;
    }
    r
}

/// The energy in the penalty springs of `nodes` at positions `x`: the normal springs of the
/// nodes inside a surface and every tangential spring (a spring a node that has opened still
/// holds is released, as friction, at the next [`pass`]).
pub(crate) fn penalty_energy(
    nodes: &[ContactNode],
    s: &Surfaces<'_>,
    x: &[[f64; 2]],
    active: &[bool],
) -> f64 {
    let k = s.k;
    let mut e = 0.0;
    for cn in nodes.iter().filter(|c| active[c.node]) {
        let p = x[cn.node];
        if let Some(g) = s.roller.map(|ro| ro.gap(p).2).filter(|&g| g < 0.0) {
            e += 0.5 * k * g * g;
        }
        if let Some(g) = s.wall.and_then(|w| w.penetration(p)) {
            e += 0.5 * k * g * g;
        }
        e += 0.5 * cn.ft * cn.ft / k;
    }
    e
}

/// Carries the tangential springs of `nodes` with the material when the nodes move from `x`
/// to `target` (an ALE step): a node takes the spring the material at its new place had,
/// interpolated along the surface edge of the old configuration (to a neighbour in
/// `surface`) its new position projects onto; with none, its own.
pub(crate) fn carry_springs(
    nodes: &mut [ContactNode],
    surface: &[Vec<usize>],
    x: &[[f64; 2]],
    target: &[[f64; 2]],
    old: &mut Vec<f64>,
) {
    old.clear();
    old.extend(nodes.iter().map(|c| c.ft));
    for c in 0..nodes.len() {
        let (a, p) = (x[nodes[c].node], target[nodes[c].node]);
        let mut best: Option<(f64, f64)> = None;
        for &d in &surface[c] {
            let b = x[nodes[d].node];
            let ab = [b[0] - a[0], b[1] - a[1]];
            let len2 = ab[0] * ab[0] + ab[1] * ab[1];
            if len2 <= 0.0 {
                continue;
            }
            let ap = [p[0] - a[0], p[1] - a[1]];
            let t = (ap[0] * ab[0] + ap[1] * ab[1]) / len2;
            if !(0.0..=1.0).contains(&t) {
                continue;
            }
            let dist = (ap[0] * ab[1] - ap[1] * ab[0]).abs() / len2.sqrt();
            let nearer = match best {
                Some((d0, _)) => dist < d0,
                None => true,
            };
            if nearer {
                best = Some((dist, (1.0 - t) * old[c] + t * old[d]));
            }
        }
        if let Some((_, ft)) = best {
            nodes[c].ft = ft;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn springs_go_with_the_material_along_the_surface() {
        // Three nodes on a line (a surface), springs 0, 1, 2 N/m; a fourth alone.
        let x = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [5.0, 5.0]];
        let mut nodes: Vec<ContactNode> = (0..4)
            .map(|n| ContactNode {
                node: n,
                ft: n as f64,
                ..Default::default()
            })
            .collect();
        let surface = vec![vec![1], vec![0, 2], vec![1], vec![]];
        // The middle node goes a quarter of the way towards node 2, the first half way to
        // the middle, the last past its end: the springs of the material there.
        let target = [[0.5, 0.0], [1.25, 0.0], [2.5, 0.0], [6.0, 5.0]];
        let mut buf = Vec::new();
        carry_springs(&mut nodes, &surface, &x, &target, &mut buf);
        let ft: Vec<f64> = nodes.iter().map(|c| c.ft).collect();
        assert_eq!(ft, [0.5, 1.25, 2.0, 3.0]);
        // The energy of the springs: the tangential ones, and the normal one of a node
        // inside the wall.
        let wall = Wall { x: 5.5, y_min: 0.0 };
        let s = Surfaces {
            roller: None,
            wall: Some(&wall),
            k: 2.0,
        };
        let e = penalty_energy(&nodes, &s, &target, &[true; 4]);
        let want = (0.25 + 1.5625 + 4.0 + 9.0) / 4.0 + 0.5 * 2.0 * 0.25;
        assert!((e - want).abs() < 1e-12, "{e} against {want}");
    }

    #[test]
    fn the_angle_is_the_integral_of_omega() {
        for ramp in [0.0, 0.01] {
            let r = Roller {
                center: [0.0, 0.0],
                radius: 0.05,
                speed: 0.25,
                ramp,
                friction: 0.3,
            };
            // Midpoint rule on a fine grid, through the ramp's kink.
            let (t_end, n) = (0.03, 30_000);
            let h = t_end / n as f64;
            let mut sum = 0.0;
            for i in 0..n {
                sum += r.omega((i as f64 + 0.5) * h) * h;
                let t = (i + 1) as f64 * h;
                if (i + 1) % 3000 == 0 {
                    assert!((r.angle(t) - sum).abs() < 1e-9, "ramp {ramp}, t {t}");
                }
            }
        }
    }
}
