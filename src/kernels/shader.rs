//! WGSL sources and the one import mechanism: a kernel names the shared modules it needs,
//! and its source is those modules followed by the kernel's own file, in that order. No
//! text is substituted; per-pipeline values (the workgroup size) are WGSL `override`s.

/// Shared WGSL modules, by import name.
pub const MODULES: &[(&str, &str)] = &[
    ("common", include_str!("../../shaders/common.wgsl")),
    ("pair_test", include_str!("../../shaders/pair_test.wgsl")),
    ("tiles", include_str!("../../shaders/tiles.wgsl")),
    ("contacts", include_str!("../../shaders/contacts.wgsl")),
    (
        "elastic_common",
        include_str!("../../shaders/elastic_common.wgsl"),
    ),
    ("lj_common", include_str!("../../shaders/lj_common.wgsl")),
    (
        "lj_force_plain",
        include_str!("../../shaders/lj_force_plain.wgsl"),
    ),
    ("lj_store", include_str!("../../shaders/lj_store.wgsl")),
    (
        "lj_v2_common",
        include_str!("../../shaders/lj_v2_common.wgsl"),
    ),
    (
        "grid_common",
        include_str!("../../shaders/grid_common.wgsl"),
    ),
    (
        "verlet_common",
        include_str!("../../shaders/verlet_common.wgsl"),
    ),
];

/// One kernel's WGSL: the shared modules it imports, then its own file.
#[derive(Clone, Copy, Debug)]
pub struct ShaderSpec {
    /// The file stem under `shaders/`, e.g. `collision_v3`.
    pub file: &'static str,
    pub imports: &'static [&'static str],
    pub body: &'static str,
}

impl ShaderSpec {
    /// The full source handed to wgpu/naga.
    pub fn source(&self) -> String {
        let mut out = String::new();
        for import in self.imports {
            let (_, text) = MODULES
                .iter()
                .find(|(name, _)| name == import)
                .unwrap_or_else(|| panic!("shader {} imports unknown module {import}", self.file));
            out.push_str(&format!("// ---- module {import} ----\n"));
            out.push_str(text);
            out.push('\n');
        }
        out.push_str(&format!("// ---- kernel {} ----\n", self.file));
        out.push_str(self.body);
        out
    }
}

macro_rules! shader {
    ($file:literal, [$($import:literal),*]) => {
        ShaderSpec {
            file: $file,
            imports: &[$($import),*],
            body: include_str!(concat!("../../shaders/", $file, ".wgsl")),
        }
    };
}
pub(crate) use shader;

/// Whether a shader module keeps naga's runtime checks (bounds checks, loop bounding) or is
/// created trusted. Unchecked is only offered for kernels whose indexing the tests cover.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShaderChecks {
    Checked,
    Unchecked,
}

impl std::fmt::Display for ShaderChecks {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ShaderChecks::Checked => "checked",
            ShaderChecks::Unchecked => "unchecked",
        })
    }
}

impl std::str::FromStr for ShaderChecks {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "checked" => Ok(ShaderChecks::Checked),
            "unchecked" => Ok(ShaderChecks::Unchecked),
            _ => Err(format!(
                "unknown shader-checks mode {s:?}: expected checked or unchecked"
            )),
        }
    }
}
