//! What one evaluation gives ([`FieldSet`]), and the one table of its
//! fields ([`FIELDS`]): each field's name (the proto's), layout, dtype, the
//! kernel that computes it and how the two backends must agree on it. The
//! service's replies, the remote planner's reading of them and the parity
//! tests go through the table, so a new field is its array here, its entry
//! in the table, its kernels, and its name on the wire.

/// How a field's values are laid out: row-major, cells last.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// `[sensor][iy][ix]`.
    PerSensor,
    /// `[track][sensor][iy][ix]`.
    PerTrackSensor,
}

/// How a field's values are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// f32 values (NaN where the field has none).
    F32,
    /// A mask: one byte per cell, 0 or 1.
    Mask,
}

impl Dtype {
    /// Its name on the wire and in NumPy (`"float32"`, `"bool"`).
    pub fn name(self) -> &'static str {
        match self {
            Dtype::F32 => "float32",
            Dtype::Mask => "bool",
        }
    }
}

/// How the GPU backend's values must agree with the CPU's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Parity {
    /// Bit for bit.
    Exact,
    /// Within this absolute difference (NaN where the other is NaN).
    Within(f32),
}

/// A field's values, borrowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Values<'a> {
    /// An f32 field's.
    F32(&'a [f32]),
    /// A mask's.
    Mask(&'a [u8]),
}

enum Slot<'a> {
    F32(&'a mut Vec<f32>),
    Mask(&'a mut Vec<u8>),
}

/// One field of a [`FieldSet`].
pub struct FieldSpec {
    /// Its name, as the proto's request flag and reply field name it.
    pub name: &'static str,
    /// Its layout.
    pub layout: Layout,
    /// Its dtype.
    pub dtype: Dtype,
    /// The kernel that computes it: the WGSL file, and the CPU backend's
    /// module.
    pub kernel: &'static str,
    /// How the backends must agree on it.
    pub parity: Parity,
    get: fn(&FieldSet) -> Values<'_>,
    slot: fn(&mut FieldSet) -> Slot<'_>,
}

impl std::fmt::Debug for FieldSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FieldSpec")
            .field("name", &self.name)
            .field("layout", &self.layout)
            .field("dtype", &self.dtype)
            .finish_non_exhaustive()
    }
}

/// Every field of a [`FieldSet`], in the proto's order.
pub const FIELDS: &[FieldSpec] = &[
    FieldSpec {
        name: "gain",
        layout: Layout::PerSensor,
        dtype: Dtype::F32,
        kernel: "gain.wgsl; cpu/coverage.rs, cpu/window.rs",
        parity: Parity::Within(1e-4),
        get: |f| Values::F32(&f.gain),
        slot: |f| Slot::F32(&mut f.gain),
    },
    FieldSpec {
        name: "p_r",
        layout: Layout::PerTrackSensor,
        dtype: Dtype::F32,
        kernel: "track.wgsl; cpu/track.rs",
        parity: Parity::Within(1e-4),
        get: |f| Values::F32(&f.p_r),
        slot: |f| Slot::F32(&mut f.p_r),
    },
    FieldSpec {
        name: "observation",
        layout: Layout::PerSensor,
        dtype: Dtype::Mask,
        kernel: "track.wgsl (expanded on the host); cpu/track.rs",
        parity: Parity::Exact,
        get: |f| Values::Mask(&f.observation),
        slot: |f| Slot::Mask(&mut f.observation),
    },
    FieldSpec {
        name: "ctarget",
        layout: Layout::PerTrackSensor,
        dtype: Dtype::Mask,
        kernel: "track.wgsl; cpu/track.rs",
        parity: Parity::Exact,
        get: |f| Values::Mask(&f.ctarget),
        slot: |f| Slot::Mask(&mut f.ctarget),
    },
];

impl FieldSpec {
    /// The field of that name.
    pub fn named(name: &str) -> Option<&'static FieldSpec> {
        FIELDS.iter().find(|f| f.name == name)
    }

    /// Its shape in `fields`, outermost first.
    pub fn shape(&self, fields: &FieldSet) -> Vec<usize> {
        let (n, ny, nx) = (fields.n_sensors, fields.ny, fields.nx);
        match self.layout {
            Layout::PerSensor => vec![n, ny, nx],
            Layout::PerTrackSensor => vec![fields.n_tracks, n, ny, nx],
        }
    }

    /// Its values in `fields`.
    pub fn values<'a>(&self, fields: &'a FieldSet) -> Values<'a> {
        (self.get)(fields)
    }

    /// Takes its values out of `fields` as f32 (a mask's as 0 and 1), as the
    /// wire carries them, leaving it empty.
    pub fn take_f32(&self, fields: &mut FieldSet) -> Vec<f32> {
        match (self.slot)(fields) {
            Slot::F32(v) => std::mem::take(v),
            Slot::Mask(v) => std::mem::take(v).into_iter().map(f32::from).collect(),
        }
    }

    /// Puts values read off the wire into `fields` (a mask's nonzero ones
    /// set).
    pub fn put_f32(&self, fields: &mut FieldSet, values: Vec<f32>) {
        match (self.slot)(fields) {
            Slot::F32(v) => *v = values,
            Slot::Mask(v) => *v = values.into_iter().map(|x| u8::from(x != 0.0)).collect(),
        }
    }
}

/// The outputs of one evaluation. Arrays are row-major, cells last.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSet {
    /// Grid columns.
    pub nx: usize,
    /// Grid rows.
    pub ny: usize,
    /// Number of sensors.
    pub n_sensors: usize,
    /// Number of tracks.
    pub n_tracks: usize,
    /// P_S^k of the current placement.
    pub p_track_k: f64,
    /// Share of target-free cells within some sensor's disc.
    pub area_coverage: f64,
    /// G_j(x), `[sensor][cell]`; NaN where the cell is not free for j's kind.
    pub gain: Vec<f32>,
    /// P_R, `[track][sensor][cell]`; NaN where not free for the sensor's kind.
    pub p_r: Vec<f32>,
    /// C-target membership (cell centre in S and in the cone), `[track][sensor][cell]`.
    pub ctarget: Vec<u8>,
    /// Observation cells, `[sensor][cell]`: free with P_R > ε for some partially
    /// observed track. The other free cells are void cells.
    pub observation: Vec<u8>,
}

impl FieldSet {
    /// Cells per field.
    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }

    /// Sensor j's gain field.
    pub fn gain_of(&self, sensor: usize) -> &[f32] {
        let n = self.cells();
        &self.gain[sensor * n..(sensor + 1) * n]
    }

    /// P_R of track t for sensor j.
    pub fn p_r_of(&self, track: usize, sensor: usize) -> &[f32] {
        let n = self.cells();
        let at = (track * self.n_sensors + sensor) * n;
        &self.p_r[at..at + n]
    }

    /// Per cell, the largest gain over sensors (NaN where no sensor's kind
    /// may stand there): what the heat maps of gain show.
    pub fn best_gain(&self) -> Vec<f32> {
        (0..self.cells())
            .map(|c| best((0..self.n_sensors).map(|j| self.gain_of(j)[c])))
            .collect()
    }

    /// Per cell, the largest P_R over tracks and sensors (NaN where none has
    /// a value, every cell when no track is partially observed).
    pub fn best_p_r(&self) -> Vec<f32> {
        let n = self.cells();
        // `[track][sensor][cell]`: the (track, sensor) planes are n apart.
        (0..n)
            .map(|c| best((0..self.n_tracks * self.n_sensors).map(|tj| self.p_r[tj * n + c])))
            .collect()
    }

    /// C-target mask of track t for sensor j.
    pub fn ctarget_of(&self, track: usize, sensor: usize) -> &[u8] {
        let n = self.cells();
        let at = (track * self.n_sensors + sensor) * n;
        &self.ctarget[at..at + n]
    }

    /// Whether two field sets are identical bit for bit (NaN equal to NaN,
    /// unlike `==`): the check for determinism.
    pub fn same_bits(&self, other: &FieldSet) -> bool {
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        (self.nx, self.ny, self.n_sensors, self.n_tracks)
            == (other.nx, other.ny, other.n_sensors, other.n_tracks)
            && self.p_track_k.to_bits() == other.p_track_k.to_bits()
            && self.area_coverage.to_bits() == other.area_coverage.to_bits()
            && bits(&self.gain) == bits(&other.gain)
            && bits(&self.p_r) == bits(&other.p_r)
            && self.ctarget == other.ctarget
            && self.observation == other.observation
    }

    /// Observation mask of sensor j.
    pub fn observation_of(&self, sensor: usize) -> &[u8] {
        let n = self.cells();
        &self.observation[sensor * n..(sensor + 1) * n]
    }
}

/// The largest non-NaN value (NaN if none).
fn best(values: impl Iterator<Item = f32>) -> f32 {
    values.filter(|v| !v.is_nan()).fold(f32::NAN, f32::max)
}
