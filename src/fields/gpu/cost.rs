//! A cost model of the GPU kernels: for a problem's sizes, per kernel, the
//! threads it runs, the bytes it reads and writes and the lookups or
//! operations that define its work. **It is a model, not a measurement**: the
//! counts come from reading `shaders/*.wgsl`, not from the device. `bench
//! fields` divides them by the kernel times the device's timestamps measure,
//! so one run on any device shows which kernel is far from the memory
//! bandwidth.
//!
//! Assumptions, all on the side of more work than a real call does:
//! - **no cache reuse**: every load a thread executes is counted as a read
//!   from device memory, even those every thread of a workgroup shares (the
//!   line table, the sensor, the base sums). Real DRAM traffic is far lower
//!   (see the floor below), so an achieved rate above the DRAM bandwidth
//!   means the caches work, not that the model is wrong;
//! - every cell is free for every sensor (the gain and track kernels return
//!   early for the others), target-free and inside every cone's reach (the
//!   track kernel skips the rays of cells outside it), and every line of a
//!   row meets S (the tables kernel reads a weight only for those);
//! - atomics (area counters, hit counts, C-target bits) count as 4-byte
//!   writes; uniforms (`Params`, `Tile`) are not counted;
//! - tiling does not change the totals (each sensor and plane is in exactly
//!   one tile; the line depths and area run once).
//!
//! The work units: `depth`, line–disc window tests per (line, sensor);
//! `area`, disc tests per (cell, sensor); `tables`, prefix steps, N_ρ per
//! (sensor, θ); `finalize`, additions; `gain`, prefix-pair lookups, one per
//! (sensor, cell, θ) (two f32 reads); `track`, hypothesis rays, N_s·N_δ per
//! (track, distinct radius, cell).
//!
//! # The floor at 512² × 64 sensors × 360 θ (N_ρ = 1024) on an H100-class card
//!
//! An estimate, not a measurement. The gain kernel dominates: 512²·64·360 ≈
//! 6.04 G prefix-pair lookups. If every lookup's 8 bytes came from DRAM that
//! is 48 GB, 16 ms at 3 TB/s (the model's full no-reuse count, with the
//! 16-byte line read per θ, is 145 GB, 48 ms). But a sensor's prefix table
//! is N_θ·(N_ρ+1)·4 B ≈ 1.48 MB (94 MB for all 64) and the dispatch runs a
//! sensor's cells together (z is the sensor), so the tables being read sit in
//! L2 (50 MB) and the DRAM traffic is about the tables written and read once
//! plus the gains written, ≈ 0.09 + 0.09 + 0.07 ≈ 0.25 GB, under 0.1 ms at
//! 3 TB/s. DRAM is not the limit. Within a workgroup (256 consecutive cells
//! of one row) all threads at one θ read the same 4 KB prefix row, so loads
//! mostly hit L1: 12.1 G four-byte loads are 0.38 G warp loads; at one to
//! four 128-byte wavefronts each, on 132 SMs at ~1.8 GHz, that is ~1.6–6 ms
//! of L1 throughput. The instruction issue is the likelier floor: each lookup
//! is ~40 instructions (the cell's index position, the window's floors,
//! compares and clamps, the row address, two loads, the sum), ≈ 240 G lane
//! instructions at 132 SMs × 4 schedulers × 32 lanes × ~1.8 GHz ≈ 30 T/s,
//! **≈ 8 ms**. So the estimate of the floor is about 5–10 ms for the gain
//! kernel (the rest are < 1 ms: tables 64·360·1024 ≈ 24 M steps), with the
//! assumptions: prefix rows L1/L2-resident as argued, no FMA or dual issue
//! beyond one warp instruction per scheduler per clock, all cells free.

use super::inputs::Radii;
use crate::fields::FieldProblem;

/// The kernels, in dispatch order; `index()` is the position in
/// [`Kernel::ALL`] (timestamp queries and per-kernel times use it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// Line depth counts (`depth.wgsl`).
    Depth,
    /// Area coverage counters (`area.wgsl`).
    Area,
    /// Per-(sensor, θ) prefix sums and partial bases (`tables.wgsl`).
    Tables,
    /// Base sums and P_S^k (`finalize.wgsl`).
    Finalize,
    /// Every (sensor, cell) gain (`gain.wgsl`).
    Gain,
    /// P_R hit counts and C-target bits per (track, radius, cell) (`track.wgsl`).
    Track,
}

impl Kernel {
    /// Every kernel, in dispatch order.
    pub const ALL: [Kernel; 6] = [
        Kernel::Depth,
        Kernel::Area,
        Kernel::Tables,
        Kernel::Finalize,
        Kernel::Gain,
        Kernel::Track,
    ];

    /// The kernel's name, as its shader file (`shaders/<name>.wgsl`).
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Depth => "depth",
            Kernel::Area => "area",
            Kernel::Tables => "tables",
            Kernel::Finalize => "finalize",
            Kernel::Gain => "gain",
            Kernel::Track => "track",
        }
    }

    /// The position in [`Kernel::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// What [`KernelCost::work`] counts for this kernel.
    pub fn work_unit(self) -> &'static str {
        match self {
            Kernel::Depth => "window tests",
            Kernel::Area => "disc tests",
            Kernel::Tables => "prefix steps",
            Kernel::Finalize => "additions",
            Kernel::Gain => "prefix lookups",
            Kernel::Track => "rays",
        }
    }
}

/// The sizes of a problem the kernels' work depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Sizes {
    /// Grid cells.
    pub cells: u64,
    /// Sensors (discs) in the problem.
    pub sensors: u64,
    /// Line-space angles N_θ.
    pub n_theta: u64,
    /// Line-space offsets N_ρ.
    pub n_rho: u64,
    /// Tracks with a cone (each gives P_R and C-target planes).
    pub tracks: u64,
    /// Distinct sensor radii.
    pub radii: u64,
    /// Hypothesis offsets N_s across a cone's apex.
    pub n_offsets: u64,
    /// Hypothesis angles N_δ.
    pub n_angles: u64,
    /// Whether the line space has weights (the tables kernel reads them).
    pub weights: bool,
}

impl Sizes {
    /// The sizes of `problem`.
    pub fn of(problem: &FieldProblem) -> Sizes {
        Sizes {
            cells: problem.shape.len() as u64,
            sensors: problem.sensors.len() as u64,
            n_theta: problem.lines.n_theta as u64,
            n_rho: problem.lines.n_rho as u64,
            tracks: problem.tracks.len() as u64,
            radii: Radii::of(problem).values.len() as u64,
            n_offsets: problem.cone.n_offsets as u64,
            n_angles: problem.cone.n_angles as u64,
            weights: problem.lines.weights.is_some(),
        }
    }
}

/// The modelled work of one kernel over a whole call (all tiles).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KernelCost {
    /// Which kernel.
    pub kernel: Kernel,
    /// Invocations that do work (dispatches round up to whole workgroups).
    pub threads: u64,
    /// Bytes loaded, each load counted as a device-memory read (no reuse).
    pub bytes_read: u64,
    /// Bytes stored (atomics as 4-byte writes).
    pub bytes_written: u64,
    /// Lookups or operations, in [`Kernel::work_unit`].
    pub work: u64,
}

impl KernelCost {
    /// Bytes read and written.
    pub fn bytes(&self) -> u64 {
        self.bytes_read + self.bytes_written
    }
}

/// Bytes of the WGSL structs and words the kernels load (layout.rs mirrors).
const LINE: u64 = std::mem::size_of::<super::layout::LineRaw>() as u64;
const SENSOR: u64 = std::mem::size_of::<super::layout::SensorRaw>() as u64;
const RADIUS: u64 = std::mem::size_of::<super::layout::RadiusRaw>() as u64;
const TRACK: u64 = std::mem::size_of::<super::layout::TrackRaw>() as u64;
const WORD: u64 = 4;
const DIRECTION: u64 = 8;

/// The modelled cost of every kernel for `s`, in [`Kernel::ALL`] order.
pub fn cost(s: &Sizes) -> [KernelCost; 6] {
    let (c, j, t, r) = (s.cells, s.sensors, s.n_theta, s.n_rho);
    let planes = s.tracks * s.radii;
    let rays = s.n_offsets * s.n_angles;
    let weight = if s.weights { WORD } else { 0 };
    let each = |kernel, threads, read: u64, written: u64, work| KernelCost {
        kernel,
        threads,
        bytes_read: threads * read,
        bytes_written: threads * written,
        work,
    };
    let mut tables = each(
        Kernel::Tables,
        j * t,
        // its line and sensor, then per ρ the depth (and the weight)
        LINE + SENSOR + r * (WORD + weight),
        // the prefix row of N_ρ + 1 and the partial base
        (r + 1) * WORD + WORD,
        j * t * r,
    );
    // the first sensor also writes the covered weight per θ
    tables.bytes_written += if j > 0 { t * WORD } else { 0 };
    let mut finalize = each(Kernel::Finalize, j, t * WORD, WORD, j * t + t);
    // one invocation reads the covered weights and writes two scalars
    finalize.bytes_read += t * WORD;
    finalize.bytes_written += 2 * WORD;
    [
        // per line: the line, every sensor; the depth count
        each(Kernel::Depth, t * r, LINE + j * SENSOR, WORD, t * r * j),
        // per cell: the mask, every sensor; two counters
        each(Kernel::Area, c, WORD + j * SENSOR, 2 * WORD, c * j),
        tables,
        finalize,
        // per (sensor, cell): sensor, mask, per θ the line and two prefix
        // values, the base and the covered weight; the gain
        each(
            Kernel::Gain,
            j * c,
            SENSOR + WORD + t * (LINE + 2 * WORD) + 2 * WORD,
            WORD,
            j * c * t,
        ),
        // per (plane, cell): radius, track, mask, per angle the direction and
        // per ray the offset; the C-target bit and the hit count
        each(
            Kernel::Track,
            planes * c,
            RADIUS + TRACK + WORD + s.n_angles * DIRECTION + rays * WORD,
            2 * WORD,
            planes * c * rays,
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 4 cells, 2 sensors (2 radii), N_θ 3, N_ρ 5, 1 track, N_s 2 × N_δ 3.
    fn tiny(weights: bool) -> Sizes {
        Sizes {
            cells: 4,
            sensors: 2,
            n_theta: 3,
            n_rho: 5,
            tracks: 1,
            radii: 2,
            n_offsets: 2,
            n_angles: 3,
            weights,
        }
    }

    #[test]
    fn tiny_problem_by_hand() {
        let got = cost(&tiny(true));
        let row = |k: Kernel| {
            let c = got[k.index()];
            assert_eq!(c.kernel, k);
            (c.threads, c.bytes_read, c.bytes_written, c.work)
        };
        // 15 lines × (16 + 2·16) read, × 4 written; 15 × 2 tests
        assert_eq!(row(Kernel::Depth), (15, 720, 60, 30));
        // 4 cells × (4 + 2·16), × 8; 4 × 2 tests
        assert_eq!(row(Kernel::Area), (4, 144, 32, 8));
        // 6 rows × (32 + 5·(4 + 4)); 6 × (6·4 + 4) + 3·4; 6 × 5 steps
        assert_eq!(row(Kernel::Tables), (6, 432, 180, 30));
        // 2 × 3·4 + 3·4; 2·4 + 2·4; 2·3 + 3 additions
        assert_eq!(row(Kernel::Finalize), (2, 36, 16, 9));
        // 8 pairs × (16 + 4 + 3·(16 + 8) + 8), × 4; 8 × 3 lookups
        assert_eq!(row(Kernel::Gain), (8, 800, 32, 24));
        // 2 planes · 4 cells × (8 + 32 + 4 + 3·8 + 6·4), × 8; 8 × 6 rays
        assert_eq!(row(Kernel::Track), (8, 736, 64, 48));
        // without weights the tables read only the depths per ρ
        assert_eq!(cost(&tiny(false))[Kernel::Tables.index()].bytes_read, 312);
        assert_eq!(got[Kernel::Gain.index()].bytes(), 832);
    }

    #[test]
    fn the_floor_case_is_six_giga_lookups() {
        let s = Sizes {
            cells: 512 * 512,
            sensors: 64,
            n_theta: 360,
            n_rho: 1024,
            ..tiny(false)
        };
        let gain = cost(&s)[Kernel::Gain.index()];
        assert_eq!(gain.work, 6_039_797_760);
        // 8 prefix bytes of each lookup: 48.3 GB
        assert_eq!(gain.work * 8, 48_318_382_080);
    }

    #[test]
    fn kernel_order_is_the_index() {
        for (i, k) in Kernel::ALL.iter().enumerate() {
            assert_eq!(k.index(), i);
        }
    }
}
