//! The CPU twin's state: atom centres, speeds and (optionally) sphere vertices in f64.

#[derive(Clone, Debug, PartialEq)]
pub struct CpuState {
    pub pos: Vec<[f64; 3]>,
    pub speed: Vec<[f64; 3]>,
    /// Interleaved vertex positions, `vertices_per_atom` per atom; empty when no mesh is kept.
    pub vbo: Vec<[f64; 3]>,
    pub step: u32,
    /// Per atom, its sorted contacts found by detection in the current step; consumed by the response.
    pub contacts: Vec<Vec<u32>>,
    /// Forces from the last force kernel (LJ), empty before.
    pub force: Vec<[f64; 3]>,
}

impl CpuState {
    pub fn n_atoms(&self) -> usize {
        self.pos.len()
    }

    /// Builds the state with the sphere mesh around each centre, like `GpuState::new`.
    pub fn with_mesh(pos: Vec<[f64; 3]>, speed: Vec<[f64; 3]>, radius: f64) -> Self {
        let sphere = crate::mesh::unit_sphere();
        let mut vbo = Vec::with_capacity(pos.len() * sphere.len());
        for c in &pos {
            for s in &sphere {
                vbo.push([
                    c[0] + s[0] * radius,
                    c[1] + s[1] * radius,
                    c[2] + s[2] * radius,
                ]);
            }
        }
        Self {
            pos,
            speed,
            vbo,
            step: 0,
            contacts: Vec::new(),
            force: Vec::new(),
        }
    }

    pub fn without_mesh(pos: Vec<[f64; 3]>, speed: Vec<[f64; 3]>) -> Self {
        Self {
            pos,
            speed,
            vbo: Vec::new(),
            step: 0,
            contacts: Vec::new(),
            force: Vec::new(),
        }
    }
}
