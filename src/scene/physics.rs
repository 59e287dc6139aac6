//! The physics a scene declares, read from a TOML sidecar next to its `.conf`.
//!
//! The assignment's `.conf` format only holds atoms, so the physics lives in
//! `NAME.toml` beside `NAME.conf`.  A separate file keeps the `.conf` files
//! readable by the original C program and by other tools.  Every key is
//! optional; a missing key takes the value of [`Physics::default`], which is
//! the assignment's starting point: walls, no forces, no collisions.
//!
//! ```toml
//! boundary = "walls"            # or "periodic"
//! gravity = 0.005               # speed change per step on vy
//! response = "elastic-rotation" # "none" | "freeze" | "elastic-rotation" | "elastic-projection"
//! integrator = "assignment"     # or "velocity-verlet"
//! dt = 1.0
//! force_k = 1.0
//! move_vertices = true
//! eating = false
//!
//! [lj]                          # present = Lennard-Jones force on
//! sigma = 0.5
//! epsilon = 1.0
//! cutoff = 2.5                  # optional, in units of length (not of sigma)
//! attraction_only = false
//! shift = false                 # true: E(d) - E(rc) inside the cutoff (LAMMPS pair_modify shift yes)
//! mass = 1.0
//! ```

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::error::SceneError;

/// What happens at the faces of the box.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Boundary {
    /// The assignment's section 3: an atom within one radius of a face and
    /// moving toward it has the orthogonal speed component flipped.
    #[default]
    Walls,
    /// The box repeats in every direction (minimum-image convention); atoms
    /// leaving through one face come back through the opposite one.
    Periodic,
}

/// What happens when two atoms overlap (centres closer than two radii).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Response {
    /// No collision detection: atoms pass through each other, so the
    /// collision kernels are not run at all.
    #[default]
    None,
    /// The assignment's section 4: both atoms of a colliding pair stop.
    Freeze,
    /// The assignment's section 6: an elastic shock computed with the
    /// rotation matrix M that maps the x axis onto the line of centres.
    ElasticRotation,
    /// The same elastic shock computed by projecting the speeds on the line
    /// of centres; physically equal to `ElasticRotation`, cheaper on a GPU.
    ElasticProjection,
}

/// How positions and speeds advance in time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// The assignment's scheme: `speed += F·k`, then `pos += speed`, with the
    /// speed being a displacement per step (so the time step is 1).
    #[default]
    Assignment,
    /// Velocity Verlet with time step `dt` and speeds in length per time,
    /// as in LAMMPS and every molecular-dynamics code.
    VelocityVerlet,
}

/// The parameters of the Lennard-Jones pair force (the assignment's section 7):
/// E(d) = 4ε((σ/d)¹² − (σ/d)⁶).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LjParams {
    /// The distance at which the pair energy is zero, in length units.  The
    /// assignment suggests a little more than twice the atom radius.
    pub sigma: f64,
    /// The depth of the energy well, in energy units.
    pub epsilon: f64,
    /// Pairs farther apart than this distance (in length units, not in units
    /// of σ) feel no force; `None` means every pair interacts, as in the
    /// assignment's all-pairs kernel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cutoff: Option<f64>,
    /// Drop the repulsive (σ/d)¹² term, as the assignment suggests trying
    /// once collisions keep atoms apart.
    #[serde(default)]
    pub attraction_only: bool,
    /// Truncate and shift: the pair energy is E(d) - E(rc) inside the cutoff, so that it has
    /// no jump at rc (LAMMPS `pair_modify shift yes`). Forces are unchanged. Needs a cutoff.
    #[serde(default)]
    pub shift: bool,
    /// The mass of every atom, in mass units; the force is divided by it.
    #[serde(default = "one")]
    pub mass: f64,
}

fn one() -> f64 {
    1.0
}

/// The physics of a scene: which kernels run and with which constants.
/// A scene runs no kernel it does not need: `response = "none"` runs no
/// collision kernel, `gravity = 0` no gravity kernel, no `[lj]` no LJ kernel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Physics {
    /// What happens at the faces of the box (default walls).
    pub boundary: Boundary,
    /// The speed subtracted from vy at every step, in length per step (the
    /// assignment uses 0.005); 0 turns gravity off (the default).
    pub gravity: f64,
    /// What happens when two atoms collide (default none).
    pub response: Response,
    /// The Lennard-Jones force, or `None` for no pair force (the default).
    pub lj: Option<LjParams>,
    /// The time-stepping scheme (default the assignment's).
    pub integrator: Integrator,
    /// The time step.  It is 1 (one step) for the assignment integrator,
    /// whose speeds are displacements per step.  For velocity Verlet it is in
    /// reduced time units τ, and the speeds are in σ/τ: the `lj-liquid`
    /// generator uses dt = 0.005 τ, as LAMMPS's `in.lj` benchmark does.
    pub dt: f64,
    /// The assignment's k in `speed += F·k`, converting a force into a speed
    /// change per step (default 1).  Unused by velocity Verlet, which
    /// divides by the mass and multiplies by dt instead.
    pub force_k: f64,
    /// Run the move-vertices kernel so the sphere mesh follows the atoms
    /// (default true); benchmarks of the physics alone can turn it off.
    pub move_vertices: bool,
    /// Run the assignment's eating demo on the sphere mesh (default false).
    pub eating: bool,
}

impl Default for Physics {
    fn default() -> Self {
        Physics {
            boundary: Boundary::Walls,
            gravity: 0.0,
            response: Response::None,
            lj: None,
            integrator: Integrator::Assignment,
            dt: 1.0,
            force_k: 1.0,
            move_vertices: true,
            eating: false,
        }
    }
}

/// A physics value that is out of range: the key, what was expected, and
/// what was found.  [`Physics::check`] returns it so that command-line
/// overrides can be checked with the same rules as the sidecar files.
#[derive(Clone, Debug, PartialEq)]
pub struct PhysicsProblem {
    /// The TOML key, for example `dt` or `lj.sigma`.
    pub key: &'static str,
    /// What the value should be, in words.
    pub expected: &'static str,
    /// The value found, formatted.
    pub found: String,
}

impl fmt::Display for PhysicsProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "bad physics value for '{}': expected {}, found {}",
            self.key, self.expected, self.found
        )
    }
}

impl std::error::Error for PhysicsProblem {}

impl Physics {
    /// Checks that every value is usable by the kernels.  Parsing a sidecar
    /// calls it; callers that change fields (command-line flags) should call
    /// it again.
    pub fn check(&self) -> Result<(), PhysicsProblem> {
        fn bad(key: &'static str, expected: &'static str, v: f64) -> PhysicsProblem {
            PhysicsProblem {
                key,
                expected,
                found: format!("{v:?}"),
            }
        }
        if !self.gravity.is_finite() {
            return Err(bad("gravity", "a finite number", self.gravity));
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(bad("dt", "a finite number > 0", self.dt));
        }
        if self.integrator == Integrator::Assignment && self.dt != 1.0 {
            return Err(bad(
                "dt",
                "1.0 with the assignment integrator (its speeds are per step; \
                 use integrator = \"velocity-verlet\" for another time step)",
                self.dt,
            ));
        }
        if !self.force_k.is_finite() {
            return Err(bad("force_k", "a finite number", self.force_k));
        }
        if let Some(lj) = &self.lj {
            if !(lj.sigma.is_finite() && lj.sigma > 0.0) {
                return Err(bad("lj.sigma", "a finite number > 0", lj.sigma));
            }
            if !(lj.epsilon.is_finite() && lj.epsilon >= 0.0) {
                return Err(bad("lj.epsilon", "a finite number >= 0", lj.epsilon));
            }
            if !(lj.mass.is_finite() && lj.mass > 0.0) {
                return Err(bad("lj.mass", "a finite number > 0", lj.mass));
            }
            if let Some(c) = lj.cutoff {
                if !(c.is_finite() && c > 0.0) {
                    return Err(bad("lj.cutoff", "a finite number > 0", c));
                }
            }
            if lj.shift && lj.cutoff.is_none() {
                return Err(PhysicsProblem {
                    key: "lj.shift",
                    expected: "false without a cutoff (there is no E(rc) to shift by)",
                    found: "true".into(),
                });
            }
        }
        Ok(())
    }

    /// Writes the physics as TOML in the sidecar format, every key present,
    /// numbers in shortest round-trip form so that re-reading gives the same
    /// bits.
    pub fn to_toml(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!("boundary = \"{}\"\n", self.boundary));
        s.push_str(&format!("gravity = {:?}\n", self.gravity));
        s.push_str(&format!("response = \"{}\"\n", self.response));
        s.push_str(&format!("integrator = \"{}\"\n", self.integrator));
        s.push_str(&format!("dt = {:?}\n", self.dt));
        s.push_str(&format!("force_k = {:?}\n", self.force_k));
        s.push_str(&format!("move_vertices = {}\n", self.move_vertices));
        s.push_str(&format!("eating = {}\n", self.eating));
        if let Some(lj) = &self.lj {
            s.push_str("\n[lj]\n");
            s.push_str(&format!("sigma = {:?}\n", lj.sigma));
            s.push_str(&format!("epsilon = {:?}\n", lj.epsilon));
            if let Some(c) = lj.cutoff {
                s.push_str(&format!("cutoff = {c:?}\n"));
            }
            s.push_str(&format!("attraction_only = {}\n", lj.attraction_only));
            s.push_str(&format!("shift = {}\n", lj.shift));
            s.push_str(&format!("mass = {:?}\n", lj.mass));
        }
        s
    }
}

/// Returns the 1-based line holding byte `offset` of `text`.
fn line_of_offset(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Returns the 1-based line where `key` (possibly `table.key`) is set, or 0
/// if it is not set (the value then came from the defaults).
fn line_of_key(text: &str, key: &str) -> usize {
    let (table, leaf) = match key.split_once('.') {
        Some((t, l)) => (Some(t), l),
        None => (None, key),
    };
    let mut current: Option<String> = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if let Some(rest) = line.strip_prefix('[') {
            current = rest.split(']').next().map(|t| t.trim().to_string());
            continue;
        }
        let Some((k, _)) = line.split_once('=') else {
            continue;
        };
        let k = k.trim();
        let in_table = current.as_deref() == table;
        let dotted = table.map(|t| format!("{t}.{leaf}"));
        if (in_table && k == leaf) || (current.is_none() && dotted.as_deref() == Some(k)) {
            return i + 1;
        }
    }
    0
}

/// Parses a physics sidecar.  Unknown keys are errors (a typo must not
/// silently leave a default in place), and values are checked with
/// [`Physics::check`].  `path` is used only in error messages.
pub fn parse_physics_toml(text: &str, path: &str) -> Result<Physics, SceneError> {
    let physics: Physics = toml::from_str(text).map_err(|e| SceneError::Toml {
        path: path.to_string(),
        line: e.span().map(|s| line_of_offset(text, s.start)).unwrap_or(0),
        message: e.message().trim().to_string(),
    })?;
    physics.check().map_err(|p| SceneError::BadPhysics {
        path: path.to_string(),
        line: line_of_key(text, p.key),
        key: p.key.to_string(),
        expected: p.expected.to_string(),
        found: p.found,
    })?;
    Ok(physics)
}

/// The error of parsing a physics name from a command-line flag: it names the
/// kind of setting, the value found and the valid names.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseNameError {
    /// What was being parsed, for example "boundary".
    pub what: &'static str,
    /// The string that matched no name.
    pub found: String,
    /// The valid names.
    pub valid: &'static [&'static str],
}

impl fmt::Display for ParseNameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown {} '{}', expected one of: {}",
            self.what,
            self.found,
            self.valid.join(", ")
        )
    }
}

impl std::error::Error for ParseNameError {}

/// Implements `Display`, `FromStr` and `NAMES` for a fieldless enum with the
/// same kebab-case names that serde uses, so that flags and files agree.
macro_rules! named_enum {
    ($ty:ident, $what:literal, $($variant:ident => $name:literal),+ $(,)?) => {
        impl $ty {
            /// Every valid name, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// The kebab-case name used in TOML files and on the command line.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }

        impl FromStr for $ty {
            type Err = ParseNameError;

            fn from_str(s: &str) -> Result<Self, Self::Err> {
                match s {
                    $($name => Ok($ty::$variant),)+
                    _ => Err(ParseNameError {
                        what: $what,
                        found: s.to_string(),
                        valid: Self::NAMES,
                    }),
                }
            }
        }
    };
}

named_enum!(Boundary, "boundary", Walls => "walls", Periodic => "periodic");
named_enum!(
    Response,
    "collision response",
    None => "none",
    Freeze => "freeze",
    ElasticRotation => "elastic-rotation",
    ElasticProjection => "elastic-projection",
);
named_enum!(
    Integrator,
    "integrator",
    Assignment => "assignment",
    VelocityVerlet => "velocity-verlet",
);
