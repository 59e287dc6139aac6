//! Errors raised while loading a scene.
//!
//! Every message starts with `FILE:LINE:` (1-based line) for file errors, or
//! with the generator spec for generator errors, and then says what was
//! expected and what was found.  A user who typed a bad scene must be able to
//! fix it from the message alone, without reading the parser.

use thiserror::Error;

/// An error found in a scene file, a physics sidecar or a generator spec.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The scene file (or its sidecar) could not be read from disk.
    #[error("{path}: cannot read the file: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },

    /// The file ended before all the values announced by its header.
    #[error(
        "{path}:{line}: the file ends too early: expected {expected}, but it ended \
         after {atoms_read} of {n_atoms} atoms ({values_read} numbers read in total)"
    )]
    Truncated {
        path: String,
        line: usize,
        expected: String,
        atoms_read: usize,
        n_atoms: usize,
        values_read: usize,
    },

    /// The file is empty (or holds only comments), so even N is missing.
    #[error("{path}:{line}: the file is empty: expected N, the number of atoms")]
    Empty { path: String, line: usize },

    /// A token that is not a number where a number was expected.
    #[error("{path}:{line}: expected a number for {expected}, found '{token}'")]
    NotANumber {
        path: String,
        line: usize,
        expected: String,
        token: String,
    },

    /// A NaN or an infinite value (including overflowing literals such as 1e999).
    #[error(
        "{path}:{line}: expected a finite number for {expected}, found '{token}': \
         NaN and infinite values are not allowed"
    )]
    NonFinite {
        path: String,
        line: usize,
        expected: String,
        token: String,
    },

    /// N is negative.
    #[error(
        "{path}:{line}: expected N, the number of atoms (a positive whole number), \
         found the negative value '{token}'"
    )]
    NegativeCount {
        path: String,
        line: usize,
        token: String,
    },

    /// N is a number but not written as a whole number.
    #[error(
        "{path}:{line}: expected N, the number of atoms (a whole number written \
         as digits), found the non-integer '{token}'"
    )]
    NonIntegerCount {
        path: String,
        line: usize,
        token: String,
    },

    /// N = 0.
    #[error("{path}:{line}: expected N >= 1, found N = 0: a scene needs at least one atom")]
    NoAtoms { path: String, line: usize },

    /// N is larger than the loader accepts; refused before allocating.
    #[error(
        "{path}:{line}: expected N <= {limit} (2^28 atoms, the loader's limit), \
         found N = {token}"
    )]
    TooManyAtoms {
        path: String,
        line: usize,
        token: String,
        limit: usize,
    },

    /// The flag S is neither 0 nor 1.
    #[error(
        "{path}:{line}: expected the speed flag S, 0 (random speeds) or 1 (speeds \
         given), found '{token}'"
    )]
    BadFlag {
        path: String,
        line: usize,
        token: String,
    },

    /// A `min max` pair with min >= max.
    #[error(
        "{path}:{line}: the {axis} range is empty: expected {axis} min < {axis} max, \
         found min = {min}, max = {max}"
    )]
    EmptyRange {
        path: String,
        line: usize,
        axis: char,
        min: f64,
        max: f64,
    },

    /// An atom centre outside the box widened by the atom radius.
    #[error(
        "{path}:{line}: atom {atom} (0-based) is outside the box on the {axis} axis: \
         expected {axis} in [{lo}, {hi}] (the box widened by the atom radius), found {value}"
    )]
    OutsideBox {
        path: String,
        line: usize,
        atom: usize,
        axis: char,
        value: f64,
        lo: f64,
        hi: f64,
    },

    /// Numbers left after the N atoms: the file holds more atoms than N says.
    #[error(
        "{path}:{line}: expected the end of the file after the {n_atoms} atoms \
         announced by N, found '{token}' and {extra} more number(s) after it \
         (more atoms than N?)"
    )]
    TrailingData {
        path: String,
        line: usize,
        n_atoms: usize,
        token: String,
        extra: usize,
    },

    /// A physics sidecar that is not valid TOML or does not match the schema.
    #[error("{path}:{line}: bad physics TOML: {message}")]
    Toml {
        path: String,
        line: usize,
        message: String,
    },

    /// A physics value that parses but makes no sense (for example dt <= 0).
    #[error("{path}:{line}: bad physics value for '{key}': expected {expected}, found {found}")]
    BadPhysics {
        path: String,
        line: usize,
        key: String,
        expected: String,
        found: String,
    },

    /// A spec that is neither a builtin, a file nor a generator.
    #[error(
        "unknown scene '{spec}': expected a builtin ({builtins}), a path to a .conf \
         file (containing '/' or ending in .conf), or a generator NAME:key=value,... \
         ({generators})"
    )]
    UnknownScene {
        spec: String,
        builtins: String,
        generators: String,
    },

    /// A generator name that does not exist.
    #[error("generator spec '{spec}': unknown generator '{name}', expected one of: {valid}")]
    UnknownGenerator {
        spec: String,
        name: String,
        valid: String,
    },

    /// A `key=value` whose key the generator does not know.
    #[error("generator spec '{spec}': unknown key '{key}', expected one of: {valid}")]
    UnknownKey {
        spec: String,
        key: String,
        valid: String,
    },

    /// A generator parameter with a value of the wrong type or range.
    #[error(
        "generator spec '{spec}': bad value for '{key}': expected {expected}, found '{value}'"
    )]
    BadValue {
        spec: String,
        key: String,
        value: String,
        expected: String,
    },

    /// A spec whose syntax is wrong (missing '=', repeated key, missing key).
    #[error("generator spec '{spec}': {problem}; usage: {usage}")]
    BadSpec {
        spec: String,
        problem: String,
        usage: String,
    },

    /// Parameters that are each valid but cannot be satisfied together.
    #[error("generator spec '{spec}': {problem}")]
    Impossible { spec: String, problem: String },

    /// `with_atom_count` on a scene whose size is fixed by its file.
    #[error(
        "scene '{spec}' has a fixed number of atoms (it is a file or a builtin); \
         an atom-count sweep needs a generator such as {generators}"
    )]
    FixedSize { spec: String, generators: String },
}
