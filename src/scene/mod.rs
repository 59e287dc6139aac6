//! Scenes: the atoms a run starts from, and the physics they declare.
//!
//! A scene comes from one of three places, chosen by [`load`]'s spec:
//!
//! * a builtin (`default`, `bounce`, `collide`, `plan`, `huge`): the
//!   assignment's scenes, shipped in `scenarios/` and embedded in the binary;
//! * a `.conf` file in the assignment's format (see [`conf`]), with an
//!   optional physics sidecar `NAME.toml` next to it (see [`physics`]);
//! * a generator `NAME:key=value,...` (see [`generators`]) for scenes whose
//!   size follows N, so that a sweep over atom counts needs no files.
//!
//! Lengths are in the assignment's units (the atom radius is 0.2), speeds
//! are displacements per step, except for velocity-Verlet scenes such as
//! `lj-liquid`, whose speeds are in σ/τ (see [`Physics::dt`]).  All numbers
//! are f64 here; the GPU code converts them to f32 itself.

pub mod builtin;
pub mod conf;
pub mod error;
pub mod generators;
pub mod physics;
pub mod rng;

use std::path::Path;

use serde::{Deserialize, Serialize};

pub use builtin::builtin_scenes;
pub use conf::parse_conf;
pub use error::SceneError;
pub use generators::generators;
pub use physics::{
    parse_physics_toml, Boundary, Integrator, LjParams, ParseNameError, Physics, PhysicsProblem,
    Response,
};
pub use rng::SplitMix64;

/// The radius of every atom, in length units (the assignment's value).
pub const ATOM_RADIUS: f64 = 0.2;

/// The most atoms a scene may hold (2²⁸).  Larger counts are refused before
/// anything is allocated: 2²⁸ atoms already need 12 GiB of f64 state here,
/// and no GPU buffer binding of the targeted hardware holds more.
pub const MAX_ATOMS: usize = 1 << 28;

/// A scene: a box, the atoms' positions and speeds, and the physics to run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// A short label for reports: the builtin name, the file stem, or the
    /// generator with its actual atom count (for example `gas:n=1024`).
    pub name: String,
    /// Where the scene came from: the file path, `builtin:NAME`, or the
    /// generator spec as given; [`load`] accepts it back.
    pub origin: String,
    /// The lower corner of the box exactly as the file gives it (before the
    /// radius widening), in length units.
    pub box_min: [f64; 3],
    /// The upper corner of the box exactly as the file gives it.
    pub box_max: [f64; 3],
    /// The lower corner of the box the atom centres live in: `box_min` minus
    /// [`ATOM_RADIUS`] with walls, `box_min` itself when periodic.
    pub min_ext: [f64; 3],
    /// The upper corner: `box_max` plus [`ATOM_RADIUS`] with walls,
    /// `box_max` itself when periodic.
    pub max_ext: [f64; 3],
    /// The atom centres, in length units.
    pub pos: Vec<[f64; 3]>,
    /// The atom speeds: length per step (assignment integrator) or σ/τ
    /// (velocity Verlet).
    pub speed: Vec<[f64; 3]>,
    /// The file's S flag: true when the speeds were given, false when they
    /// were drawn from `seed`.
    pub speeds_given: bool,
    /// The seed of the random speeds and of the generator's randomness; it
    /// is recorded even when unused so that a run's metadata is complete.
    pub seed: u64,
    /// The physics the scene declares.
    pub physics: Physics,
}

impl Scene {
    /// The number of atoms.
    pub fn n_atoms(&self) -> usize {
        self.pos.len()
    }

    /// Writes the scene in the assignment's `.conf` format with S = 1, so a
    /// run can be continued from a dump; numbers are in shortest round-trip
    /// form, so re-reading gives bit-identical f64.  The box is written as
    /// `box_min`/`box_max` (unwidened), as the format expects.
    pub fn to_conf_string(&self) -> String {
        conf::to_conf_string(self)
    }

    /// Writes the physics sidecar as TOML (the `scenarios/*.toml` format),
    /// so that a dump written as `X.conf` can get its physics as `X.toml`.
    pub fn physics_toml(&self) -> String {
        // A TOML comment may hold no control character but tab: a name taken from a file
        // name or a generator spec could carry one, and the sidecar would not read back.
        let printable = |s: &str| -> String {
            s.chars()
                .map(|c| if c.is_control() && c != '\t' { ' ' } else { c })
                .collect()
        };
        format!(
            "# Physics of scene '{}' (from {}), written by atoms-bench.\n{}",
            printable(&self.name),
            printable(&self.origin),
            self.physics.to_toml()
        )
    }

    /// Replaces the physics and recomputes `min_ext`/`max_ext` for its
    /// boundary: a wall box is widened by the atom radius, a periodic box is
    /// not (it has no walls, and its period must be exactly the box).
    /// Command-line overrides of the boundary should go through this.
    pub fn set_physics(&mut self, physics: Physics) {
        self.physics = physics;
        match physics.boundary {
            Boundary::Walls => {
                self.min_ext = self.box_min.map(|v| v - ATOM_RADIUS);
                self.max_ext = self.box_max.map(|v| v + ATOM_RADIUS);
            }
            Boundary::Periodic => {
                self.min_ext = self.box_min;
                self.max_ext = self.box_max;
            }
        }
    }
}

/// Returns true if the spec names a file rather than a builtin or generator.
fn is_path(spec: &str) -> bool {
    spec.contains('/') || spec.contains('\\') || spec.ends_with(".conf")
}

/// Loads a scene by spec:
///
/// * a builtin name (`default`, `bounce`, `collide`, `plan`, `huge`, also
///   accepted as `builtin:NAME`), whose origin is `builtin:NAME`;
/// * a path to a `.conf` file (anything containing `/` or ending in
///   `.conf`); its physics is the same path with extension `.toml` if that
///   file exists, else [`Physics::default`];
/// * a generator `NAME:key=value,...`, or a bare generator name when all its
///   keys have defaults (`lj-liquid`).
///
/// `seed` drives random speeds (`S = 0`) and generator randomness.
pub fn load(spec: &str, seed: u64) -> Result<Scene, SceneError> {
    if let Some(name) = spec.strip_prefix("builtin:") {
        return load_builtin(spec, name, seed);
    }
    if is_path(spec) {
        return load_file(spec, seed);
    }
    if spec.contains(':') || generators::is_generator(spec) {
        return generators::generate(spec, seed);
    }
    load_builtin(spec, spec, seed)
}

/// Loads a builtin from its embedded files.
fn load_builtin(spec: &str, name: &str, seed: u64) -> Result<Scene, SceneError> {
    let b = builtin::find(name).ok_or_else(|| SceneError::UnknownScene {
        spec: spec.to_string(),
        builtins: builtin::builtin_names(),
        generators: generators::generator_names(),
    })?;
    let conf_path = format!("scenarios/{}.conf", b.name);
    let toml_path = format!("scenarios/{}.toml", b.name);
    let mut scene = parse_conf(b.conf, &conf_path, seed)?;
    scene.set_physics(parse_physics_toml(b.physics, &toml_path)?);
    scene.name = b.name.to_string();
    scene.origin = format!("builtin:{}", b.name);
    Ok(scene)
}

/// Says on stderr, once per file and process, that a `.conf` without its `.toml` runs with the
/// default physics, and which: copied alone, `bounce.conf` would otherwise lose its collisions
/// without a word.
fn announce_default_physics(path: &str, sidecar: &Path, physics: &Physics) {
    use std::sync::Mutex;
    static SAID: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let mut said = SAID.lock().unwrap_or_else(|e| e.into_inner());
    if said.iter().any(|p| p == path) {
        return;
    }
    said.push(path.to_string());
    let toml: Vec<String> = physics
        .to_toml()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| format!("  {l}"))
        .collect();
    eprintln!(
        "note: {path} has no physics sidecar ({} not found), so it runs with the default physics \
         below; write that file to set them (`run --dump F.conf` writes both):\n{}",
        sidecar.display(),
        toml.join("\n")
    );
}

/// Loads a `.conf` file and its optional `.toml` sidecar.
fn load_file(path: &str, seed: u64) -> Result<Scene, SceneError> {
    let read = |p: &str| {
        std::fs::read_to_string(p).map_err(|source| SceneError::Io {
            path: p.to_string(),
            source,
        })
    };
    let mut scene = parse_conf(&read(path)?, path, seed)?;
    let sidecar = Path::new(path).with_extension("toml");
    if sidecar.is_file() {
        let sidecar = sidecar.to_string_lossy().into_owned();
        scene.set_physics(parse_physics_toml(&read(&sidecar)?, &sidecar)?);
    } else {
        announce_default_physics(path, &sidecar, &scene.physics);
    }
    Ok(scene)
}

/// Sets the atom count of a generator spec, keeping its other keys:
/// `("gas", 4096)` gives `gas:n=4096`, `("fcc:cells=3,a=2", 500)` gives
/// `fcc:n=500,a=2`.  The sweep's `--atoms` axis uses it.  Files and builtins
/// have a fixed size, so they are an error.
/// The size key (`n` or `cells`) a generator spec sets, if any: `gas:n=12` gives `Some("n=12")`.
pub fn size_key(spec: &str) -> Option<String> {
    let (_, params) = spec.split_once(':')?;
    params
        .split(',')
        .map(str::trim)
        .find(|kv| {
            matches!(
                kv.split_once('=').map(|(k, _)| k.trim()),
                Some("n" | "cells")
            )
        })
        .map(str::to_string)
}

pub fn with_atom_count(spec: &str, n: usize) -> Result<String, SceneError> {
    let fixed = spec.starts_with("builtin:") || is_path(spec) || builtin::find(spec).is_some();
    if fixed {
        return Err(SceneError::FixedSize {
            spec: spec.to_string(),
            generators: generators::generator_names(),
        });
    }
    if !spec.contains(':') && !generators::is_generator(spec) {
        return Err(SceneError::UnknownScene {
            spec: spec.to_string(),
            builtins: builtin::builtin_names(),
            generators: generators::generator_names(),
        });
    }
    generators::respec(spec, n)
}
