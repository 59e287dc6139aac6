//! Reader and writer of the assignment's `.conf` scene format.
//!
//! The file is read as a stream of whitespace-separated numbers, exactly as
//! the original C program reads it with `fscanf`; line breaks carry no
//! meaning except for error messages:
//!
//! ```text
//! N                      number of atoms, a whole number >= 1
//! xmin xmax              the box, one `min max` pair per axis
//! ymin ymax
//! zmin zmax
//! S                      1: speeds are given, 0: random speeds
//! x y z [vx vy vz]       N times; the speeds only when S = 1
//! ```
//!
//! One extension: `#` starts a comment that runs to the end of the line, so
//! that hand-written test scenes can explain themselves.  Nothing else (no
//! commas, no keywords) is accepted.  The shipped scenes use no comments, so
//! the original C program can still read them.
//!
//! On load, each range is widened by [`ATOM_RADIUS`] on both sides, giving
//! `min_ext`/`max_ext`; this is the box the atom centres must lie in, and the
//! box the wall kernel bounces against.  Speeds are displacements per step.

use std::path::Path;

use super::error::SceneError;
use super::physics::Physics;
use super::rng::random_speeds;
use super::{Scene, ATOM_RADIUS, MAX_ATOMS};

/// The axis names, for messages.
const AXES: [char; 3] = ['x', 'y', 'z'];

/// One token of the stream and the 1-based line it came from.
struct Token<'a> {
    text: &'a str,
    line: usize,
}

/// Splits the text into tokens lazily, dropping `#` comments, and remembers
/// the last line so that a truncation can be reported where the file ends.
struct Tokens<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    current: std::str::SplitWhitespace<'a>,
    current_line: usize,
    /// Number of lines in the file (at least 1), for end-of-file messages.
    last_line: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        Tokens {
            lines: text.lines().enumerate(),
            current: "".split_whitespace(),
            current_line: 0,
            last_line: text.lines().count().max(1),
        }
    }
}

impl<'a> Iterator for Tokens<'a> {
    type Item = Token<'a>;

    fn next(&mut self) -> Option<Token<'a>> {
        loop {
            if let Some(t) = self.current.next() {
                return Some(Token {
                    text: t,
                    line: self.current_line,
                });
            }
            let (i, line) = self.lines.next()?;
            let code = line.split('#').next().unwrap_or("");
            self.current = code.split_whitespace();
            self.current_line = i + 1;
        }
    }
}

/// The parser's state: where it is in the stream, for error messages.
struct Reader<'a> {
    path: &'a str,
    tokens: Tokens<'a>,
    values_read: usize,
    atoms_read: usize,
    n_atoms: usize,
}

impl<'a> Reader<'a> {
    /// Takes the next token, or reports a truncation that says which field
    /// was expected.
    fn token(&mut self, expected: &dyn Fn() -> String) -> Result<Token<'a>, SceneError> {
        match self.tokens.next() {
            Some(t) => {
                self.values_read += 1;
                Ok(t)
            }
            None => Err(SceneError::Truncated {
                path: self.path.to_string(),
                line: self.tokens.last_line,
                expected: expected(),
                atoms_read: self.atoms_read,
                n_atoms: self.n_atoms,
                values_read: self.values_read,
            }),
        }
    }

    /// Reads a finite number; `expected` names the field for messages.
    fn number(&mut self, expected: &dyn Fn() -> String) -> Result<(f64, usize), SceneError> {
        let t = self.token(expected)?;
        let v = parse_number(t.text).ok_or_else(|| SceneError::NotANumber {
            path: self.path.to_string(),
            line: t.line,
            expected: expected(),
            token: t.text.to_string(),
        })?;
        if !v.is_finite() {
            return Err(SceneError::NonFinite {
                path: self.path.to_string(),
                line: t.line,
                expected: expected(),
                token: t.text.to_string(),
            });
        }
        Ok((v, t.line))
    }
}

/// Parses one number with Rust's f64 parser: optional sign, digits,
/// optional fraction and exponent, and the words `inf`/`nan` (which the
/// caller then rejects).  Unlike C's `strtod` it accepts no trailing
/// characters, so `1,5` is an error instead of silently reading 1.
fn parse_number(text: &str) -> Option<f64> {
    text.parse::<f64>().ok()
}

/// Reads N: a whole number written as digits, between 1 and [`MAX_ATOMS`].
fn read_count(r: &mut Reader<'_>) -> Result<usize, SceneError> {
    let path = r.path.to_string();
    let Some(t) = r.tokens.next() else {
        return Err(SceneError::Empty {
            path,
            line: r.tokens.last_line,
        });
    };
    r.values_read += 1;
    let line = t.line;
    let token = t.text.to_string();
    let digits = t.text.strip_prefix('+').unwrap_or(t.text);
    if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
        let significant = digits.trim_start_matches('0');
        // Anything longer than 10 digits is certainly above the limit; this
        // also avoids overflowing the integer parse.
        let n = if significant.len() > 10 {
            usize::MAX
        } else {
            significant.parse::<usize>().unwrap_or(0)
        };
        if n == 0 {
            return Err(SceneError::NoAtoms { path, line });
        }
        if n > MAX_ATOMS {
            return Err(SceneError::TooManyAtoms {
                path,
                line,
                token,
                limit: MAX_ATOMS,
            });
        }
        return Ok(n);
    }
    let expected = "N, the number of atoms".to_string();
    match parse_number(t.text) {
        None => Err(SceneError::NotANumber {
            path,
            line,
            expected,
            token,
        }),
        Some(v) if !v.is_finite() => Err(SceneError::NonFinite {
            path,
            line,
            expected,
            token,
        }),
        Some(v) if v < 0.0 || t.text.starts_with('-') => {
            Err(SceneError::NegativeCount { path, line, token })
        }
        Some(_) => Err(SceneError::NonIntegerCount { path, line, token }),
    }
}

/// Reads the flag S, which must be written `0` or `1`.
fn read_flag(r: &mut Reader<'_>) -> Result<bool, SceneError> {
    let t = r.token(&|| "the speed flag S (0 or 1)".to_string())?;
    match t.text {
        "0" => Ok(false),
        "1" => Ok(true),
        other => {
            if parse_number(other).is_none() {
                Err(SceneError::NotANumber {
                    path: r.path.to_string(),
                    line: t.line,
                    expected: "the speed flag S (0 or 1)".to_string(),
                    token: other.to_string(),
                })
            } else {
                Err(SceneError::BadFlag {
                    path: r.path.to_string(),
                    line: t.line,
                    token: other.to_string(),
                })
            }
        }
    }
}

/// Returns the file stem of `path`, used as the scene's name.
fn stem(path: &str) -> String {
    Path::new(path)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| path.to_string())
}

/// Parses `.conf` text into a scene with [`Physics::default`]; `path` is
/// used in error messages, as the scene's `origin`, and (its stem) as the
/// scene's `name`.  `seed` drives the random speeds when S = 0 and is
/// recorded in the scene either way.
pub fn parse_conf(text: &str, path: &str, seed: u64) -> Result<Scene, SceneError> {
    let mut r = Reader {
        path,
        tokens: Tokens::new(text),
        values_read: 0,
        atoms_read: 0,
        n_atoms: 0,
    };
    let n = read_count(&mut r)?;
    r.n_atoms = n;

    let mut box_min = [0.0; 3];
    let mut box_max = [0.0; 3];
    for (c, axis) in AXES.iter().enumerate() {
        let (lo, _) = r.number(&|| format!("{axis} min of the box"))?;
        let (hi, line) = r.number(&|| format!("{axis} max of the box"))?;
        if lo >= hi {
            return Err(SceneError::EmptyRange {
                path: path.to_string(),
                line,
                axis: *axis,
                min: lo,
                max: hi,
            });
        }
        box_min[c] = lo;
        box_max[c] = hi;
    }
    let min_ext = box_min.map(|v| v - ATOM_RADIUS);
    let max_ext = box_max.map(|v| v + ATOM_RADIUS);

    let speeds_given = read_flag(&mut r)?;

    // Never trust N for the allocation: a short file claiming 2^28 atoms
    // would otherwise reserve gigabytes before failing.
    let capacity = n.min(text.len() / 2 + 1);
    let mut pos = Vec::with_capacity(capacity);
    let mut speed = Vec::with_capacity(if speeds_given { capacity } else { 0 });
    for i in 0..n {
        let mut p = [0.0; 3];
        for (c, axis) in AXES.iter().enumerate() {
            let (v, line) = r.number(&|| format!("{axis} of atom {i} (0-based)"))?;
            if !(min_ext[c]..=max_ext[c]).contains(&v) {
                return Err(SceneError::OutsideBox {
                    path: path.to_string(),
                    line,
                    atom: i,
                    axis: *axis,
                    value: v,
                    lo: min_ext[c],
                    hi: max_ext[c],
                });
            }
            p[c] = v;
        }
        pos.push(p);
        if speeds_given {
            let mut s = [0.0; 3];
            for (c, axis) in AXES.iter().enumerate() {
                s[c] = r.number(&|| format!("v{axis} of atom {i} (0-based)"))?.0;
            }
            speed.push(s);
        }
        r.atoms_read += 1;
    }

    if let Some(t) = r.tokens.next() {
        let extra = r.tokens.by_ref().count();
        return Err(SceneError::TrailingData {
            path: path.to_string(),
            line: t.line,
            n_atoms: n,
            token: t.text.to_string(),
            extra,
        });
    }

    if !speeds_given {
        speed = random_speeds(n, seed);
    }

    Ok(Scene {
        name: stem(path),
        origin: path.to_string(),
        box_min,
        box_max,
        min_ext,
        max_ext,
        pos,
        speed,
        speeds_given,
        seed,
        physics: Physics::default(),
    })
}

/// Writes a scene in the `.conf` format with S = 1 and no comments, one atom
/// per line as `x y z vx vy vz`.  Numbers use Rust's shortest round-trip
/// form, so [`parse_conf`] gives back the same bits; the box is written
/// unwidened (`box_min`/`box_max`), as the format expects.
pub fn to_conf_string(scene: &Scene) -> String {
    use std::fmt::Write;
    let mut s = String::with_capacity(64 + scene.pos.len() * 64);
    let _ = writeln!(s, "{}", scene.pos.len());
    for c in 0..3 {
        let _ = writeln!(s, "{:?} {:?}", scene.box_min[c], scene.box_max[c]);
    }
    s.push_str("1\n");
    for (i, p) in scene.pos.iter().enumerate() {
        let v = scene.speed.get(i).copied().unwrap_or([0.0; 3]);
        let _ = writeln!(
            s,
            "{:?} {:?} {:?} {:?} {:?} {:?}",
            p[0], p[1], p[2], v[0], v[1], v[2]
        );
    }
    s
}
