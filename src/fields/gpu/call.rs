//! One evaluation on the device, phase by phase: upload the inputs, then per
//! sensor tile the line tables and the gains, then per (track, sensor) tile
//! P_R, C-target and observation bits, then the read-back of what is left
//! (observation bits, area counters, P_S^k).
//!
//! Each phase encodes, submits, waits and reads back; none allocates device
//! memory (that is `resources.rs`) or decides tile sizes (`tiling.rs`).

use super::device::{Gpu, TIMESTAMP_BYTES};
use super::inputs::Inputs;
use super::kernels::WORKGROUP_SIZE;
use super::layout::TileRaw;
use super::resources::{bytes, Resources, UploadReport, COUNTERS, SCALARS};
use super::GpuTimings;
use crate::fields::cancel::Cancel;
use crate::fields::{FieldError, FieldProblem};
use std::time::{Duration, Instant};

/// Writes the inputs of `problem` that changed and waits until the device has them.
pub(super) fn upload(
    gpu: &Gpu,
    res: &mut Resources,
    problem: &FieldProblem,
) -> Result<UploadReport, FieldError> {
    let report = res.upload(&gpu.queue, Inputs::pack(problem));
    let index = gpu.queue.submit([]);
    gpu.wait(index, "upload")?;
    Ok(report)
}

/// What the last read-back gives besides the per-tile fields.
pub(super) struct Totals {
    /// Observation bits, `[sensor][cell]`, one byte per cell.
    pub observation: Vec<u8>,
    /// P_S^k of the current placement.
    pub p_track_k: f64,
    /// Share of target-free cells inside some sensor's disc.
    pub area_coverage: f64,
}

/// The device work of one call after the upload, on buffers that exist.
pub(super) struct Call<'a> {
    pub gpu: &'a Gpu,
    pub res: &'a Resources,
    pub timings: &'a mut GpuTimings,
    pub cancel: &'a Cancel,
}

impl Call<'_> {
    /// Line depths and area counters, then per sensor tile the prefix tables
    /// and the gains. Returns `[sensor][cell]` gains and the tiles used.
    pub fn sensor_tiles(&mut self) -> Result<(Vec<f32>, u32), FieldError> {
        let (res, key) = (self.res, self.res.key);
        let (cells, n_sensors) = (key.cells as u64, key.n_sensors);
        let mut gain = Vec::with_capacity((n_sensors as u64 * cells) as usize);
        let (mut offset, mut tiles) = (0u32, 0u32);
        while offset < n_sensors {
            self.cancel.check()?;
            let len = key.sensor_tile.min(n_sensors - offset);
            let b = &res.buffers;
            let tile = TileRaw::new(offset, len);
            self.gpu
                .queue
                .write_buffer(&b.sensor_tile, 0, bytemuck::bytes_of(&tile));
            let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
            if offset == 0 {
                encoder.clear_buffer(&b.observation, 0, None);
                encoder.clear_buffer(&b.counters, 0, None);
            }
            {
                let mut pass = encoder.begin_compute_pass(&self.gpu.pass_descriptor());
                self.tables(&mut pass, tile);
                self.gains(&mut pass, len);
            }
            self.submit(encoder)?;
            let bytes = self.read(&[(&b.gain, bytes::<f32>(len as u64 * cells))])?;
            gain.extend(f32s(&bytes[0]));
            offset += len;
            tiles += 1;
        }
        Ok((gain, tiles))
    }

    /// Encodes the line depths and area counters (first tile only: they do
    /// not depend on the tile), the tile's prefix tables and its base sums.
    fn tables(&self, pass: &mut wgpu::ComputePass<'_>, tile: TileRaw) {
        let (k, g, key) = (&self.gpu.kernels, &self.res.groups, self.res.key);
        if tile.offset == 0 {
            dispatch(pass, &k.depth, &g.depth, key.n_theta * key.n_rho, 1);
            dispatch(pass, &k.area, &g.area, key.cells, 1);
        }
        dispatch(pass, &k.tables, &g.tables, tile.len * key.n_theta, 1);
        dispatch(pass, &k.finalize, &g.finalize, tile.len, 1);
    }

    /// Encodes the gains of the tile's `len` sensors, one z slice each.
    fn gains(&self, pass: &mut wgpu::ComputePass<'_>, len: u32) {
        let (k, g) = (&self.gpu.kernels, &self.res.groups);
        dispatch(pass, &k.gain, &g.gain, self.res.key.cells, len);
    }

    /// P_R and C-target bits per (track, sensor) tile, observation bits on
    /// the device. Returns `[track][sensor][cell]` P_R and C-target bytes and
    /// the tiles used.
    pub fn tracks(&mut self) -> Result<(Vec<f32>, Vec<u8>, u32), FieldError> {
        let (res, key) = (self.res, self.res.key);
        let (cells, words) = (key.cells as u64, key.words() as u64);
        let pairs = key.n_tracks * key.n_sensors;
        let mut p_r = Vec::with_capacity((pairs as u64 * cells) as usize);
        let mut ctarget = Vec::with_capacity((pairs as u64 * cells) as usize);
        let (mut offset, mut tiles) = (0u32, 0u32);
        while offset < pairs {
            self.cancel.check()?;
            let len = key.pair_tile.min(pairs - offset);
            let b = &res.buffers;
            let tile = TileRaw::new(offset, len);
            self.gpu
                .queue
                .write_buffer(&b.pair_tile, 0, bytemuck::bytes_of(&tile));
            let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
            encoder.clear_buffer(&b.ctarget, 0, None);
            {
                let mut pass = encoder.begin_compute_pass(&self.gpu.pass_descriptor());
                let (k, g) = (&self.gpu.kernels, &self.res.groups);
                dispatch(&mut pass, &k.track, &g.track, key.cells, len);
            }
            self.submit(encoder)?;
            let bytes = self.read(&[
                (&b.p_r, bytes::<f32>(len as u64 * cells)),
                (&b.ctarget, bytes::<u32>(len as u64 * words)),
            ])?;
            p_r.extend(f32s(&bytes[0]));
            ctarget.extend(unpack_bits(&bytes[1], len as usize, key.cells as usize));
            offset += len;
            tiles += 1;
        }
        Ok((p_r, ctarget, tiles))
    }

    /// Reads the observation bits, the area counters and P_S^k.
    pub fn totals(&mut self) -> Result<Totals, FieldError> {
        let res = self.res;
        let (key, b) = (res.key, &res.buffers);
        let n_sensors = key.n_sensors as usize;
        let bytes = self.read(&[
            (
                &b.observation,
                bytes::<u32>(n_sensors as u64 * key.words() as u64),
            ),
            (&b.counters, bytes::<u32>(COUNTERS)),
            (&b.scalars, bytes::<f32>(SCALARS)),
        ])?;
        let counts: &[u32] = bytemuck::cast_slice(&bytes[1]);
        let area_coverage = if counts[0] == 0 {
            0.0
        } else {
            counts[1] as f64 / counts[0] as f64
        };
        Ok(Totals {
            observation: unpack_bits(&bytes[0], n_sensors, key.cells as usize),
            p_track_k: f32s(&bytes[2])[0] as f64,
            area_coverage,
        })
    }

    /// Submits a compute encoder and waits; adds its device time when the
    /// adapter has timestamp queries.
    fn submit(&mut self, mut encoder: wgpu::CommandEncoder) -> Result<(), FieldError> {
        let gpu = self.gpu;
        if let Some(t) = &gpu.timestamps {
            encoder.resolve_query_set(&t.set, 0..2, &t.resolve, 0);
        }
        let started = Instant::now();
        let index = gpu.queue.submit([encoder.finish()]);
        gpu.wait(index, "field kernels")?;
        self.timings.compute += started.elapsed();
        if let Some(t) = &gpu.timestamps {
            let (readback, read_bytes) = (self.timings.readback, self.timings.readback_bytes);
            let bytes = self.read(&[(&t.resolve, TIMESTAMP_BYTES)])?;
            // Not part of the fields' read-back.
            (self.timings.readback, self.timings.readback_bytes) = (readback, read_bytes);
            let ticks: &[u64] = bytemuck::cast_slice(&bytes[0]);
            let nanos = ticks[1].saturating_sub(ticks[0]) as f64 * t.period as f64;
            let total = self.timings.device_compute.unwrap_or_default()
                + Duration::from_nanos(nanos as u64);
            self.timings.device_compute = Some(total);
        }
        Ok(())
    }

    /// Copies `parts` (buffer, bytes) one after another into the staging
    /// buffer, maps it and returns the bytes of each part.
    fn read(&mut self, parts: &[(&wgpu::Buffer, u64)]) -> Result<Vec<Vec<u8>>, FieldError> {
        let (gpu, res) = (self.gpu, self.res);
        let staging = &res.buffers.staging;
        let started = Instant::now();
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let mut offset = 0;
        for (buffer, bytes) in parts {
            encoder.copy_buffer_to_buffer(buffer, 0, staging, offset, *bytes);
            offset += bytes;
        }
        let index = gpu.queue.submit([encoder.finish()]);
        gpu.wait(index, "read-back copy")?;
        self.timings.readback_bytes += offset;
        let slice = staging.slice(0..offset.max(4));
        map(gpu, &slice)?;
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| FieldError::Device(format!("reading the mapped buffer: {e}")))?;
            let mut at = 0usize;
            (parts.iter())
                .map(|(_, bytes)| {
                    let part = view[at..at + *bytes as usize].to_vec();
                    at += *bytes as usize;
                    part
                })
                .collect()
        };
        staging.unmap();
        self.timings.readback += started.elapsed();
        Ok(out)
    }
}

/// Maps `slice` for reading and waits until it is mapped.
fn map(gpu: &Gpu, slice: &wgpu::BufferSlice<'_>) -> Result<(), FieldError> {
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    gpu.device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: Some(gpu.timeout),
        })
        .map_err(|_| gpu.timed_out("read-back map"))?;
    rx.recv_timeout(gpu.timeout)
        .map_err(|_| gpu.timed_out("read-back map"))?
        .map_err(|e| FieldError::Device(format!("mapping the read-back buffer: {e}")))
}

/// Dispatches enough workgroups for `invocations` in x (spread over y past
/// the 65 535 groups one dimension allows; `flat_index` in common.wgsl undoes
/// it) and `z` slices.
fn dispatch(
    pass: &mut wgpu::ComputePass<'_>,
    pipeline: &wgpu::ComputePipeline,
    group: &wgpu::BindGroup,
    invocations: u32,
    z: u32,
) {
    let groups = invocations.div_ceil(WORKGROUP_SIZE).max(1);
    let x = groups.min(65_535);
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, group, &[]);
    pass.dispatch_workgroups(x, groups.div_ceil(x), z.max(1));
}

/// Unpacks `rows` bit rows of `cells` bits, 32 to a u32 word, into bytes.
fn unpack_bits(words: &[u8], rows: usize, cells: usize) -> Vec<u8> {
    let words: &[u32] = bytemuck::cast_slice(words);
    let per_row = cells.div_ceil(32);
    let mut out = Vec::with_capacity(rows * cells);
    for r in 0..rows {
        let row = &words[r * per_row..(r + 1) * per_row];
        out.extend((0..cells).map(|c| ((row[c / 32] >> (c % 32)) & 1) as u8));
    }
    out
}

fn f32s(bytes: &[u8]) -> Vec<f32> {
    bytemuck::pod_collect_to_vec(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unpack_bits_reads_rows_of_whole_words() {
        // Two rows of 33 cells: two words each, the second one's bit 0 is cell 32.
        let words: [u32; 4] = [0b101, 1, 1 << 31, 0];
        let bytes = unpack_bits(bytemuck::cast_slice(&words), 2, 33);
        assert_eq!(bytes.len(), 66);
        let on: Vec<usize> = (0..66).filter(|&i| bytes[i] == 1).collect();
        assert_eq!(on, vec![0, 2, 32, 33 + 31]);
    }
}
