//! The assignment's scenes, shipped in `scenarios/` and embedded in the binary.
//!
//! Embedding them with `include_str!` lets `atoms-bench run plan` work from
//! any directory and from an installed binary, while the files stay in
//! `scenarios/` where users can read, copy and edit them.  Each scene is a
//! `.conf` file (the assignment's format) plus a `.toml` physics sidecar.

/// One builtin scene: name, one-line description, `.conf` text, physics text.
pub(crate) struct Builtin {
    pub name: &'static str,
    pub description: &'static str,
    pub conf: &'static str,
    pub physics: &'static str,
}

/// Declares a builtin from the two files `scenarios/NAME.conf` and `.toml`.
macro_rules! builtin {
    ($name:literal, $description:literal) => {
        Builtin {
            name: $name,
            description: $description,
            conf: include_str!(concat!("../../scenarios/", $name, ".conf")),
            physics: include_str!(concat!("../../scenarios/", $name, ".toml")),
        }
    };
}

/// Every builtin scene, in the order `atoms-bench list` shows them.
pub(crate) const BUILTINS: &[Builtin] = &[
    builtin!(
        "default",
        "108 atoms, a slightly disordered FCC crystal (3x3x3 cells) with random speeds: the assignment's ideal gas"
    ),
    builtin!(
        "bounce",
        "2 atoms: one moving along x hits one at rest head-on (section 6, simple collision)"
    ),
    builtin!(
        "collide",
        "2 atoms moving toward each other along x, offset by 0.1 in y (section 6, oblique collision)"
    ),
    builtin!(
        "plan",
        "401 atoms: four resting layers hit by one falling atom (section 6, chain collision)"
    ),
    builtin!(
        "huge",
        "16384 atoms, a random gas at the default density (section 4.3, collision benchmarks)"
    ),
];

/// Returns the builtin called `name`, if any.
pub(crate) fn find(name: &str) -> Option<&'static Builtin> {
    BUILTINS.iter().find(|b| b.name == name)
}

/// Returns (name, description) of every builtin, for `atoms-bench list`.
pub fn builtin_scenes() -> Vec<(&'static str, &'static str)> {
    BUILTINS.iter().map(|b| (b.name, b.description)).collect()
}

/// The builtin names joined for messages.
pub(crate) fn builtin_names() -> String {
    BUILTINS
        .iter()
        .map(|b| b.name)
        .collect::<Vec<_>>()
        .join(", ")
}
