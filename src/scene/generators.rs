//! Scene generators: scenes whose size follows N, written `NAME:key=value,...`.
//!
//! A sweep over atom counts must never need one file per size, so every
//! family of scenes that a benchmark scales is a generator here.  Each
//! generator is deterministic: the same spec and seed give the same bits.
//! Positions and speeds come from independent random streams of the seed
//! (see [`super::rng`]), and the random speeds follow the same rule as a
//! `.conf` file with S = 0, so `gas:n=N` and a file of N atoms with S = 0
//! get the same speeds for one seed.
//!
//! The key `seed=S` is accepted by every generator; it overrides the seed
//! given to [`super::load`] and is not part of the scene's name.

use super::error::SceneError;
use super::physics::{Boundary, Integrator, LjParams, Physics, Response};
use super::rng::{random_speeds, SplitMix64, STREAM_POSITIONS, STREAM_SPEEDS};
use super::{Scene, ATOM_RADIUS, MAX_ATOMS};

/// The lattice constant of the default scene, in length units: 108 atoms in
/// 3×3×3 FCC cells fill the box [0, 5.129928]³.
pub const DEFAULT_LATTICE: f64 = 1.709976;

/// The number density of the default scene, in atoms per unit volume:
/// 108 / 5.129928³ ≈ 0.8.  `gas` uses it so that every size of the gas has
/// the same mean free path as the assignment's default scene.
pub const DEFAULT_DENSITY: f64 = 108.0 / (5.129928 * 5.129928 * 5.129928);

/// The reduced density ρ* of LAMMPS's `in.lj` benchmark.
pub const LJ_DENSITY: f64 = 0.8442;

/// The reduced temperature T* of LAMMPS's `in.lj` benchmark.
pub const LJ_TEMPERATURE: f64 = 1.44;

/// The atom count of LAMMPS's `in.lj` benchmark (20³ FCC cells).
pub const LJ_DEFAULT_N: usize = 32_000;

/// The four atoms of an FCC cell, in units of the lattice constant.
const FCC_BASIS: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [0.5, 0.5, 0.0],
    [0.5, 0.0, 0.5],
    [0.0, 0.5, 0.5],
];

/// One generator: its name, its keys and a usage line.
struct Generator {
    name: &'static str,
    usage: &'static str,
    keys: &'static [&'static str],
    build: fn(&Params<'_>, u64) -> Result<Scene, SceneError>,
}

const GENERATORS: &[Generator] = &[
    Generator {
        name: "gas",
        usage: "gas:n=N[,density=D][,layout=grid|random][,gravity=G][,mesh=on|off][,seed=S] — \
                N atoms at number density D (default 0.8, the default scene's) on a jittered \
                grid with no overlap (layout=random: uniform positions, overlaps allowed, a \
                snapshot with collisions for detection benchmarks), random speeds; walls, freeze; \
                gravity G in speed units per step on vy (default 0; the assignment uses 0.005); \
                the sphere mesh moves (move-vertices) by default only up to 20000 atoms",
        keys: &["n", "density", "layout", "gravity", "mesh", "seed"],
        build: gas,
    },
    Generator {
        name: "fcc",
        usage: "fcc:n=N|cells=C[,a=A][,jitter=J][,mesh=on|off][,seed=S] — FCC crystal of C³ \
                cells (4C³ atoms, N rounded down), lattice constant A (default \
                1.709976), optional position jitter ±J, random speeds; walls, \
                elastic-rotation; the sphere mesh moves by default only up to 20000 atoms",
        keys: &["n", "cells", "a", "jitter", "mesh", "seed"],
        build: fcc,
    },
    Generator {
        name: "lj-liquid",
        usage: "lj-liquid[:n=N|cells=C][,density=0.8442][,temp=1.44][,dt=0.005][,shift=on|off][,seed=S] — \
                LAMMPS in.lj benchmark: FCC at reduced density, Gaussian \
                velocities at temperature T, periodic box, LJ cutoff 2.5, \
                velocity Verlet with time step dt; shift=on truncates and shifts the \
                potential at the cutoff (LAMMPS pair_modify shift yes) (default N = 32000)",
        keys: &["n", "cells", "density", "temp", "dt", "shift", "seed"],
        build: lj_liquid,
    },
];

/// Returns (name, usage) of every generator, for `atoms-bench list`.
pub fn generators() -> Vec<(&'static str, &'static str)> {
    GENERATORS.iter().map(|g| (g.name, g.usage)).collect()
}

/// The generator names joined for messages.
pub(crate) fn generator_names() -> String {
    GENERATORS
        .iter()
        .map(|g| g.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Returns true if `name` is a generator name.
pub(crate) fn is_generator(name: &str) -> bool {
    GENERATORS.iter().any(|g| g.name == name)
}

/// A parsed spec: the generator and its `key=value` pairs in given order.
struct Params<'a> {
    spec: &'a str,
    generator: &'static Generator,
    pairs: Vec<(&'a str, &'a str)>,
}

impl<'a> Params<'a> {
    /// Splits `NAME[:key=value,...]` and checks the name and the keys.
    fn parse(spec: &'a str) -> Result<Self, SceneError> {
        let (name, rest) = match spec.split_once(':') {
            Some((n, r)) => (n.trim(), Some(r)),
            None => (spec.trim(), None),
        };
        let generator = GENERATORS.iter().find(|g| g.name == name).ok_or_else(|| {
            SceneError::UnknownGenerator {
                spec: spec.to_string(),
                name: name.to_string(),
                valid: generator_names(),
            }
        })?;
        let mut pairs: Vec<(&str, &str)> = Vec::new();
        for part in rest.unwrap_or("").split(',') {
            let part = part.trim();
            if part.is_empty() {
                continue;
            }
            let Some((k, v)) = part.split_once('=') else {
                return Err(SceneError::BadSpec {
                    spec: spec.to_string(),
                    problem: format!("expected key=value, found '{part}'"),
                    usage: generator.usage.to_string(),
                });
            };
            let (k, v) = (k.trim(), v.trim());
            if !generator.keys.contains(&k) {
                return Err(SceneError::UnknownKey {
                    spec: spec.to_string(),
                    key: k.to_string(),
                    valid: generator.keys.join(", "),
                });
            }
            if pairs.iter().any(|(pk, _)| *pk == k) {
                return Err(SceneError::BadSpec {
                    spec: spec.to_string(),
                    problem: format!("key '{k}' is given twice"),
                    usage: generator.usage.to_string(),
                });
            }
            pairs.push((k, v));
        }
        Ok(Params {
            spec,
            generator,
            pairs,
        })
    }

    fn raw(&self, key: &str) -> Option<&'a str> {
        self.pairs.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
    }

    fn bad(&self, key: &str, value: &str, expected: &str) -> SceneError {
        SceneError::BadValue {
            spec: self.spec.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }

    /// Reads a whole number in [min, max].
    fn count(&self, key: &str, min: usize, max: usize) -> Result<Option<usize>, SceneError> {
        let Some(v) = self.raw(key) else {
            return Ok(None);
        };
        let expected = format!("a whole number from {min} to {max}");
        match v.parse::<usize>() {
            Ok(n) if (min..=max).contains(&n) => Ok(Some(n)),
            _ => Err(self.bad(key, v, &expected)),
        }
    }

    /// Reads a finite number > 0 (or >= 0 when `zero_ok`).
    fn positive(&self, key: &str, default: f64, zero_ok: bool) -> Result<f64, SceneError> {
        let Some(v) = self.raw(key) else {
            return Ok(default);
        };
        let expected = if zero_ok {
            "a finite number >= 0"
        } else {
            "a finite number > 0"
        };
        match v.parse::<f64>() {
            Ok(x) if x.is_finite() && (x > 0.0 || (zero_ok && x == 0.0)) => Ok(x),
            _ => Err(self.bad(key, v, expected)),
        }
    }

    /// Reads `mesh=on|off`: whether the scene moves its sphere mesh every step (move-vertices).
    /// By default it does up to [`crate::mesh::AUTO_SPHERES_MAX_ATOMS`] atoms, the largest
    /// scene whose frames draw spheres; above that frames draw points from the positions, and
    /// a mesh of 212 vertices per atom would only cost memory and time (at 4M atoms it needs
    /// 10 GiB, more than one storage binding may hold).
    fn mesh(&self, n: usize) -> Result<bool, SceneError> {
        match self.raw("mesh") {
            None => Ok(n <= crate::mesh::AUTO_SPHERES_MAX_ATOMS as usize),
            Some("on") => Ok(true),
            Some("off") => Ok(false),
            Some(v) => Err(self.bad("mesh", v, "on or off")),
        }
    }

    /// Reads the optional `seed` key, falling back to the caller's seed.
    fn seed(&self, default: u64) -> Result<u64, SceneError> {
        match self.raw("seed") {
            None => Ok(default),
            Some(v) => v
                .parse::<u64>()
                .map_err(|_| self.bad("seed", v, "a whole number from 0 to 2^64-1")),
        }
    }

    /// Reads the cell count from `cells=C` or from `n=N` (rounded down to
    /// the largest 4C³ <= N); one of them is required unless a default N is
    /// given.
    fn fcc_cells(&self, default_n: Option<usize>) -> Result<usize, SceneError> {
        let max_cells = largest_cells(MAX_ATOMS);
        let cells = self.count("cells", 1, max_cells)?;
        let n = self.count("n", 4, MAX_ATOMS)?;
        match (cells, n, default_n) {
            (Some(_), Some(_), _) => Err(SceneError::BadSpec {
                spec: self.spec.to_string(),
                problem: "give either n or cells, not both".to_string(),
                usage: self.generator.usage.to_string(),
            }),
            (Some(c), None, _) => Ok(c),
            (None, Some(n), _) | (None, None, Some(n)) => Ok(largest_cells(n)),
            (None, None, None) => Err(self.missing("n")),
        }
    }

    fn missing(&self, key: &str) -> SceneError {
        SceneError::BadSpec {
            spec: self.spec.to_string(),
            problem: format!("the key '{key}' is required"),
            usage: self.generator.usage.to_string(),
        }
    }

    /// The scene's name: the generator, the actual atom count, then the other
    /// keys as given (except `n`, `cells` and `seed`, which is recorded apart).
    fn name(&self, n: usize) -> String {
        let mut name = format!("{}:n={n}", self.generator.name);
        for (k, v) in &self.pairs {
            if !matches!(*k, "n" | "cells" | "seed") {
                name.push_str(&format!(",{k}={v}"));
            }
        }
        name
    }
}

/// The largest C with 4C³ <= n (0 if n < 4).
fn largest_cells(n: usize) -> usize {
    let mut c = ((n as f64 / 4.0).cbrt()) as usize + 1;
    while c > 0 && 4 * c * c * c > n {
        c -= 1;
    }
    c
}

/// The smallest m with m³ >= n.
fn cube_side(n: usize) -> usize {
    let mut m = (n as f64).cbrt() as usize;
    while m * m * m < n {
        m += 1;
    }
    while m > 1 && (m - 1) * (m - 1) * (m - 1) >= n {
        m -= 1;
    }
    m
}

/// Builds a generated scene by spec (`NAME` or `NAME:key=value,...`).
pub(crate) fn generate(spec: &str, seed: u64) -> Result<Scene, SceneError> {
    let params = Params::parse(spec)?;
    let seed = params.seed(seed)?;
    (params.generator.build)(&params, seed)
}

/// Rewrites a generator spec with `n=N` in place of any `n` or `cells`,
/// keeping the other keys in order.
pub(crate) fn respec(spec: &str, n: usize) -> Result<String, SceneError> {
    let params = Params::parse(spec)?;
    let mut out = format!("{}:n={n}", params.generator.name);
    for (k, v) in &params.pairs {
        if !matches!(*k, "n" | "cells") {
            out.push_str(&format!(",{k}={v}"));
        }
    }
    Ok(out)
}

/// Assembles a scene with a box [0, l]³.
fn cube_scene(
    params: &Params<'_>,
    seed: u64,
    l: f64,
    pos: Vec<[f64; 3]>,
    speed: Vec<[f64; 3]>,
    physics: Physics,
) -> Scene {
    let box_min = [0.0; 3];
    let box_max = [l; 3];
    let mut scene = Scene {
        name: params.name(pos.len()),
        origin: params.spec.to_string(),
        box_min,
        box_max,
        min_ext: box_min,
        max_ext: box_max,
        pos,
        speed,
        speeds_given: false,
        seed,
        physics,
    };
    scene.set_physics(physics);
    scene
}

/// `gas`: N atoms at number density D in the cube [0, L]³, L = (N/D)^(1/3).
///
/// The atoms sit on a simple-cubic grid of m³ >= N sites (spacing h = L/m),
/// N of them chosen at random when m³ > N, each moved by a uniform jitter of
/// at most 0.4·(h − 2r) per axis.  Two atoms then differ by at least
/// h − 0.8·(h − 2r) > 2r along some axis, so none overlap, and every atom is
/// more than one radius inside the box.  This needs h > 2r: denser gases
/// are refused (they would need a packing, not a grid).
fn gas(params: &Params<'_>, seed: u64) -> Result<Scene, SceneError> {
    let n = params
        .count("n", 1, MAX_ATOMS)?
        .ok_or_else(|| params.missing("n"))?;
    let density = params.positive("density", DEFAULT_DENSITY, false)?;
    let l = (n as f64 / density).cbrt();
    let physics = Physics {
        boundary: Boundary::Walls,
        response: Response::Freeze,
        gravity: params.positive("gravity", 0.0, true)?,
        move_vertices: params.mesh(n)?,
        ..Physics::default()
    };
    match params.raw("layout") {
        None | Some("grid") => {}
        Some("random") => {
            // Uniform centres at least one radius inside the box; pairs may overlap, as in a
            // gas caught mid-collision: detection kernels then have real pairs to find.
            let mut rng = SplitMix64::stream(seed, STREAM_POSITIONS);
            let span = (l - 2.0 * ATOM_RADIUS).max(0.0);
            let pos = (0..n)
                .map(|_| [0; 3].map(|_| ATOM_RADIUS + rng.uniform(0.0, span)))
                .collect();
            return Ok(cube_scene(
                params,
                seed,
                l,
                pos,
                random_speeds(n, seed),
                physics,
            ));
        }
        Some(other) => return Err(params.bad("layout", other, "grid or random")),
    }
    let m = cube_side(n);
    let h = l / m as f64;
    let diameter = 2.0 * ATOM_RADIUS;
    if h <= diameter {
        let max_density = n as f64 / (m as f64 * diameter).powi(3);
        return Err(SceneError::Impossible {
            spec: params.spec.to_string(),
            problem: format!(
                "density {density} is too high for {n} atoms on a grid without overlap: \
                 the grid spacing would be {h}, expected more than 2·radius = {diameter}; \
                 use density < {max_density}"
            ),
        });
    }
    let jitter = 0.4 * (h - diameter);
    let mut rng = SplitMix64::stream(seed, STREAM_POSITIONS);

    let sites = m * m * m;
    let chosen: Vec<usize> = if sites == n {
        (0..n).collect()
    } else {
        // A partial Fisher–Yates shuffle picks N distinct sites; sorting
        // them keeps neighbouring atoms at neighbouring indices.
        let mut all: Vec<usize> = (0..sites).collect();
        for i in 0..n {
            let j = i + rng.below((sites - i) as u64) as usize;
            all.swap(i, j);
        }
        all.truncate(n);
        all.sort_unstable();
        all
    };
    let pos = chosen
        .iter()
        .map(|&s| {
            let idx = [s % m, (s / m) % m, s / (m * m)];
            idx.map(|i| (i as f64 + 0.5) * h + rng.uniform(-jitter, jitter))
        })
        .collect();
    Ok(cube_scene(
        params,
        seed,
        l,
        pos,
        random_speeds(n, seed),
        physics,
    ))
}

/// The 4·C³ sites of a face-centred cubic lattice of C³ cells of side `a`, each moved by
/// `offset` cells on every axis, cell by cell in x-fastest order.
fn fcc_sites(cells: usize, a: f64, offset: f64) -> Vec<[f64; 3]> {
    let mut pos = Vec::with_capacity(4 * cells * cells * cells);
    for iz in 0..cells {
        for iy in 0..cells {
            for ix in 0..cells {
                let cell = [ix, iy, iz];
                for b in FCC_BASIS {
                    pos.push(std::array::from_fn(|c| {
                        (cell[c] as f64 + b[c] + offset) * a
                    }));
                }
            }
        }
    }
    pos
}

/// `fcc`: a face-centred cubic crystal of C³ cells of side A, 4C³ atoms in
/// the cube [0, C·A]³.  The lattice is shifted by A/4 on every axis so that
/// no atom sits on a wall; the default scene is `fcc:cells=3` with jitter.
/// The jitter moves each coordinate by a uniform amount in [−J, J]; it must
/// leave the nearest neighbours (A/√2 apart) more than 2r apart.
fn fcc(params: &Params<'_>, seed: u64) -> Result<Scene, SceneError> {
    let cells = params.fcc_cells(None)?;
    let a = params.positive("a", DEFAULT_LATTICE, false)?;
    let jitter = params.positive("jitter", 0.0, true)?;
    let nearest = a / std::f64::consts::SQRT_2 - 2.0 * 3f64.sqrt() * jitter;
    if nearest <= 2.0 * ATOM_RADIUS {
        return Err(SceneError::Impossible {
            spec: params.spec.to_string(),
            problem: format!(
                "with a = {a} and jitter = {jitter} neighbouring atoms can come {nearest} \
                 apart, expected more than 2·radius = {}: use a larger a or a smaller jitter",
                2.0 * ATOM_RADIUS
            ),
        });
    }
    let mut pos = fcc_sites(cells, a, 0.25);
    if jitter > 0.0 {
        let mut rng = SplitMix64::stream(seed, STREAM_POSITIONS);
        for c in pos.iter_mut().flatten() {
            *c += rng.uniform(-jitter, jitter);
        }
    }
    let n = pos.len();
    let physics = Physics {
        boundary: Boundary::Walls,
        response: Response::ElasticRotation,
        move_vertices: params.mesh(n)?,
        ..Physics::default()
    };
    Ok(cube_scene(
        params,
        seed,
        cells as f64 * a,
        pos,
        random_speeds(n, seed),
        physics,
    ))
}

/// Sums with Neumaier's compensation, so that removing the mean velocity of
/// a million atoms leaves a net momentum at the rounding level of one atom.
fn compensated_sum(values: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut comp) = (0.0f64, 0.0f64);
    for v in values {
        let t = sum + v;
        if sum.abs() >= v.abs() {
            comp += (sum - t) + v;
        } else {
            comp += (v - t) + sum;
        }
        sum = t;
    }
    sum + comp
}

/// `lj-liquid`: LAMMPS's `in.lj` benchmark in reduced units (σ = ε = m = 1).
///
/// The atoms sit on an FCC lattice of C³ cells at reduced density ρ*, so
/// the lattice constant is a = (4/ρ*)^(1/3), in the periodic box [0, C·a)³;
/// the lattice is not shifted (LAMMPS's basis), since a periodic box has
/// no walls.  For the same reason `min_ext`/`max_ext` equal the box: the
/// radius widening of wall scenes does not apply.  Velocities are Gaussian,
/// in σ/τ (not per step), with the mean removed (zero net momentum) and then
/// scaled so that T = m·Σv²/(3(N−1)) equals T* exactly (3(N−1) degrees of
/// freedom, as LAMMPS counts them once momentum is removed).
fn lj_liquid(params: &Params<'_>, seed: u64) -> Result<Scene, SceneError> {
    let cells = params.fcc_cells(Some(LJ_DEFAULT_N))?;
    let density = params.positive("density", LJ_DENSITY, false)?;
    let temp = params.positive("temp", LJ_TEMPERATURE, false)?;
    let dt = params.positive("dt", 0.005, false)?;
    let shift = match params.raw("shift") {
        None | Some("off") => false,
        Some("on") => true,
        Some(v) => return Err(params.bad("shift", v, "on or off")),
    };
    let a = (4.0 / density).cbrt();

    let pos = fcc_sites(cells, a, 0.0);
    let n = pos.len();

    let mut rng = SplitMix64::stream(seed, STREAM_SPEEDS);
    let mut speed: Vec<[f64; 3]> = (0..n)
        .map(|_| [rng.gaussian(), rng.gaussian(), rng.gaussian()])
        .collect();
    // Two passes: the second removes what rounding left of the first mean.
    for _ in 0..2 {
        for c in 0..3 {
            let mean = compensated_sum(speed.iter().map(|v| v[c])) / n as f64;
            for v in &mut speed {
                v[c] -= mean;
            }
        }
    }
    let mass = 1.0;
    let sum_sq = compensated_sum(speed.iter().flat_map(|v| v.iter().map(|x| x * x)));
    let t_now = mass * sum_sq / (3.0 * (n as f64 - 1.0));
    let scale = (temp / t_now).sqrt();
    for v in &mut speed {
        for x in v.iter_mut() {
            *x *= scale;
        }
    }

    let physics = Physics {
        boundary: Boundary::Periodic,
        gravity: 0.0,
        response: Response::None,
        lj: Some(LjParams {
            sigma: 1.0,
            epsilon: 1.0,
            cutoff: Some(2.5),
            attraction_only: false,
            shift,
            mass,
        }),
        integrator: Integrator::VelocityVerlet,
        dt,
        force_k: 1.0,
        move_vertices: false,
        eating: false,
    };
    Ok(cube_scene(
        params,
        seed,
        cells as f64 * a,
        pos,
        speed,
        physics,
    ))
}
