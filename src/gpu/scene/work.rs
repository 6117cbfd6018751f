//! The roaming window's arithmetic, with no GPU: which world slices the volume holds and in
//! which texel rows, which chunks of the mesh are visible and in which vertex slots, what a
//! scroll regenerates ([`Work`]), and the occlusion lattice's and wetness volume's rows.

use std::ops::Range;

/// Texels between coarse occlusion lattice texels (`on_coarse` in shaders/shared/volume.wgsl).
pub(super) const COARSE_STRIDE: i32 = 4;

/// Which parts of the volume a submission regenerates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Work {
    /// World slices whose density is generated.
    pub density: Option<Range<i32>>,
    /// World slices re-lit (at most two ranges: one at each end of the window).
    pub lighting: Vec<Range<i32>>,
    /// Chunks re-meshed.
    pub chunks: Vec<i64>,
    /// World slices that entered the window on a scroll: their wetness rows held the slices
    /// that left, and are cleared (dry rock).
    pub dry: Option<Range<i32>>,
}

/// The slices a texel's lighting reads beyond it along Y, for occlusion rays of
/// `ray_length_texels`: the rays, one more for their trilinear samples, and the occlusion
/// lattice's coarse interpolation.
pub(super) fn lighting_reach(ray_length_texels: f32) -> i32 {
    (ray_length_texels.ceil() as i32) + 1 + COARSE_STRIDE
}

/// The lowest world slice of a window of `slices` rows centred on world slice 0.
pub(super) fn centred_first(slices: u32) -> i32 {
    -((i64::from(slices) - 1) / 2).clamp(0, i64::from(i32::MAX)) as i32
}

/// The world slices a volume of `slices` texel rows holds, and how its mesh is chunked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Window {
    /// Lowest world slice held; world slice `s` lives in texel row `s mod slices`.
    pub first: i32,
    /// Texel rows of the volume (`dims.y`).
    pub slices: u32,
    /// Cell rows per mesh chunk; chunk `j` covers world cell rows `[j * chunk_rows, (j + 1) *
    /// chunk_rows)`.
    pub chunk_rows: u32,
    /// Vertex slots; chunk `j` lives in slot `j mod slots`.
    pub slots: u32,
}

impl Window {
    /// The window centred on world slice 0, with enough slots for every chunk it can touch.
    pub fn centred(slices: u32, chunk_rows: u32) -> Self {
        Window {
            first: centred_first(slices),
            slices,
            chunk_rows,
            // One more than the cell rows need: a window that does not start on a chunk
            // boundary touches a partial chunk at each end.
            slots: (slices - 1).div_ceil(chunk_rows) + 1,
        }
    }

    /// The world slices held.
    pub fn range(&self) -> Range<i32> {
        self.first..self.first + self.slices as i32
    }

    /// One past the last cell row (cells lie between slices).
    fn cells_end(&self) -> i64 {
        i64::from(self.first) + i64::from(self.slices) - 1
    }

    /// The texel row that holds world slice `slice`.
    pub fn texel_row(&self, slice: i32) -> u32 {
        slice.rem_euclid(self.slices as i32) as u32
    }

    /// The chunks that hold at least one cell row of the window.
    pub fn visible_chunks(&self) -> Range<i64> {
        let c = i64::from(self.chunk_rows);
        i64::from(self.first).div_euclid(c)..(self.cells_end() - 1).div_euclid(c) + 1
    }

    /// The cell rows of `chunk` inside the window (empty when none are).
    pub fn chunk_rows(&self, chunk: i64) -> Range<i32> {
        let c = i64::from(self.chunk_rows);
        let a = (chunk * c).max(i64::from(self.first));
        let b = ((chunk + 1) * c).min(self.cells_end());
        a as i32..b.max(a) as i32
    }

    /// Cell rows one mesher thread classifies: a power of two up to `most` (the tuning's,
    /// `MAX_ROWS_PER_THREAD` in shaders/mesher.wgsl), dividing the chunk rows so no thread's
    /// rows straddle two chunks.
    pub fn rows_per_thread(&self, most: u32) -> u32 {
        [16, 8, 4, 2, 1]
            .into_iter()
            .find(|k| *k <= most && self.chunk_rows % k == 0)
            .unwrap_or(1)
    }

    /// The cell rows of `chunks`, consecutive chunks merged into one range; empty ones dropped.
    pub fn chunk_runs(&self, chunks: &[i64]) -> Vec<Range<i32>> {
        let mut runs: Vec<Range<i32>> = Vec::new();
        for rows in chunks.iter().map(|c| self.chunk_rows(*c)) {
            match runs.last_mut() {
                _ if rows.is_empty() => {}
                Some(last) if last.end == rows.start => last.end = rows.end,
                _ => runs.push(rows),
            }
        }
        runs
    }

    /// The vertex slot of `chunk`.
    pub fn slot_of(&self, chunk: i64) -> u32 {
        chunk.rem_euclid(i64::from(self.slots)) as u32
    }

    /// Everything: density, lighting and every visible chunk.
    pub fn full_work(&self) -> Work {
        Work {
            density: Some(self.range()),
            lighting: vec![self.range()],
            chunks: self.visible_chunks().collect(),
            dry: None,
        }
    }

    /// Moves the window to start at world slice `first` and returns the work that needs, for
    /// occlusion rays of `ray_length_texels`.
    pub fn scroll(&mut self, first: i32, ray_length_texels: f32) -> Work {
        let old = self.range();
        self.first = first;
        let new = self.range();
        if new == old {
            return Work::default();
        }
        if (new.start - old.start).unsigned_abs() >= self.slices {
            return Work {
                dry: Some(new),
                ..self.full_work()
            };
        }
        let up = new.start > old.start;
        let fresh = if up {
            old.end..new.end
        } else {
            new.start..old.start
        };
        // Occlusion rays reach `margin` rows: rows next to the fresh slices see new rock, and
        // rows next to the end that was dropped now see air where rock was. The rows around
        // them interpolate the lattice (fine: 1 row; coarse, away from the surface: 4).
        let margin = lighting_reach(ray_length_texels);
        let entering = if up {
            (fresh.start - margin).max(new.start)..fresh.end
        } else {
            fresh.start..(fresh.end + margin).min(new.end)
        };
        let leaving = if up {
            new.start..(new.start + margin).min(entering.start)
        } else {
            (new.end - margin).max(entering.end)..new.end
        };
        let lighting: Vec<Range<i32>> = [entering, leaving]
            .into_iter()
            .filter(|r| !r.is_empty())
            .collect();
        // Cells read the gradient one slice beyond their corners; the chunks at the dropped end
        // are re-meshed too, so none keeps triangles outside the window.
        let c = i64::from(self.chunk_rows);
        let visible = self.visible_chunks();
        let mut chunks: Vec<i64> = lighting
            .iter()
            .flat_map(|r| {
                (i64::from(r.start) - 2).div_euclid(c)..=(i64::from(r.end) + 1).div_euclid(c)
            })
            .filter(|j| visible.contains(j))
            .collect();
        chunks.sort_unstable();
        chunks.dedup();
        Work {
            density: Some(fresh.clone()),
            lighting,
            chunks,
            dry: Some(fresh),
        }
    }
}

/// Workgroup rows of a mesher dispatch over cell rows `rows`: blocks of `rows_per_thread` rows
/// aligned to world multiples of it (see shaders/mesher.wgsl).
pub(super) fn mesher_blocks(rows: &Range<i32>, rows_per_thread: u32) -> u32 {
    let k = rows_per_thread as i32;
    ((rows.end - 1).div_euclid(k) - rows.start.div_euclid(k) + 1) as u32
}

/// Dims of the occlusion lattice's texture: X and Z compacted to the even texels plus the last,
/// Y in rows like the volume (see shaders/shared/volume.wgsl).
pub(super) fn lattice_dims([x, y, z]: [u32; 3]) -> [u32; 3] {
    [x / 2 + 1, y, z / 2 + 1]
}

/// How many lattice coordinates cover `lo..=hi` (`lattice_count` in shaders/shared/volume.wgsl).
pub(super) fn lattice_count(lo: i32, hi: i32) -> u32 {
    let g = lo - lo.rem_euclid(2);
    ((hi - g + 1) / 2 + 1) as u32
}

/// Blocks per axis of the rock-block flags (`block_dims` in shaders/shared/volume.wgsl:
/// 4 x 4 x 4 texels a block).
pub(super) fn block_dims(dims: [u32; 3]) -> [u32; 3] {
    dims.map(|d| d.div_ceil(4))
}

/// Texels of the half-resolution wetness volume for density `dims` (cell corners: one wetness
/// texel on every other density texel).
pub fn wetness_dims(dims: [u32; 3]) -> [u32; 3] {
    dims.map(|d| (d - 1) / 2 + 1)
}

/// The wetness rows (of `rows` in all) that hold world slices `slices`, as (first row, row
/// count) runs split where they wrap. A wetness row spans two slices; the row past the last
/// one is included, as wetness is interpolated across it.
pub(super) fn wetness_runs(slices: &Range<i32>, rows: u32) -> [(u64, u64); 2] {
    let wy = u64::from(rows);
    let first = slices.start.div_euclid(2);
    let count = ((slices.end - 1).div_euclid(2) - first + 2).clamp(0, rows as i32) as u64;
    let row = first.rem_euclid(rows as i32) as u64;
    [
        (row, count.min(wy - row)),
        (0, count.saturating_sub(wy - row)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default volume: 256 slices centred on 0, chunks of 16 rows.
    fn seed_window() -> Window {
        Window::centred(256, 16)
    }

    #[test]
    fn centred_window_reaches_below_zero() {
        let w = seed_window();
        assert_eq!(w.first, -127);
        assert_eq!(w.range(), -127..129);
        assert_eq!(w.slots, 17);
    }

    #[test]
    fn visible_chunks_round_negative_rows_down() {
        let w = seed_window();
        // Cell rows -127..128: chunk -8 holds -128..-112, chunk 7 holds 112..128.
        assert_eq!(w.visible_chunks(), -8..8);
        assert_eq!(w.chunk_rows(-8), -127..-112);
        assert_eq!(w.chunk_rows(-1), -16..0);
        assert_eq!(w.chunk_rows(7), 112..128);
        // Past the last cell row: empty, never reversed.
        assert_eq!(w.chunk_rows(8), 128..128);
        assert_eq!(w.chunk_rows(-9), -127..-127);
    }

    #[test]
    fn last_chunk_is_partial() {
        let w = Window {
            first: 0,
            ..Window::centred(40, 16)
        };
        // 39 cell rows: two whole chunks and 7 rows.
        assert_eq!(w.visible_chunks(), 0..3);
        assert_eq!(w.chunk_rows(2), 32..39);
        assert_eq!(w.chunk_runs(&[0, 1, 2]), vec![0..39]);
    }

    #[test]
    fn slots_and_texel_rows_wrap() {
        let w = seed_window();
        assert_eq!(w.slot_of(-8), 9);
        assert_eq!(w.slot_of(-1), 16);
        assert_eq!(w.slot_of(16), 16);
        assert_eq!(w.slot_of(17), 0);
        assert_eq!(w.texel_row(-127), 129);
        assert_eq!(w.texel_row(-1), 255);
        assert_eq!(w.texel_row(256), 0);
        // Every visible chunk has a slot of its own.
        let mut slots: Vec<u32> = w.visible_chunks().map(|c| w.slot_of(c)).collect();
        slots.sort_unstable();
        slots.dedup();
        assert_eq!(slots.len(), w.visible_chunks().count());
    }

    #[test]
    fn chunk_runs_merge_neighbours_and_drop_empty_chunks() {
        let w = seed_window();
        assert_eq!(w.chunk_runs(&[-8, -7, 3, 8]), vec![-127..-96, 48..64]);
        assert_eq!(w.chunk_runs(&[]), Vec::<Range<i32>>::new());
    }

    #[test]
    fn rows_per_thread_divides_the_chunk() {
        let rows = |chunk_rows, most| Window::centred(256, chunk_rows).rows_per_thread(most);
        assert_eq!(rows(16, 4), 4);
        assert_eq!(rows(16, 16), 16);
        assert_eq!(rows(32, 16), 16);
        assert_eq!(rows(24, 16), 8);
        assert_eq!(rows(6, 16), 2);
        assert_eq!(rows(12, 3), 2);
        assert_eq!(rows(7, 16), 1);
        assert_eq!(rows(1, 4), 1);
    }

    #[test]
    fn mesher_blocks_align_to_world_multiples() {
        // -8..-4, -4..0, 0..4.
        assert_eq!(mesher_blocks(&(-5..3), 4), 3);
        assert_eq!(mesher_blocks(&(0..16), 4), 4);
        assert_eq!(mesher_blocks(&(32..39), 4), 2);
        assert_eq!(mesher_blocks(&(-127..-112), 1), 15);
    }

    #[test]
    fn full_work_covers_the_window() {
        let w = seed_window();
        let work = w.full_work();
        assert_eq!(work.density, Some(-127..129));
        assert_eq!(work.lighting, vec![-127..129]);
        assert_eq!(work.chunks, (-8..8).collect::<Vec<_>>());
        assert_eq!(work.dry, None);
    }

    #[test]
    fn scroll_up_one_slice() {
        let mut w = seed_window();
        // The seed's rays: 0.2 of 95 cells = 19 texels; margin 24 (the coarse lattice's 4).
        let work = w.scroll(-126, 19.0);
        assert_eq!(w.range(), -126..130);
        assert_eq!(work.density, Some(129..130));
        assert_eq!(work.dry, Some(129..130));
        assert_eq!(work.lighting, vec![105..130, -126..-102]);
        assert_eq!(work.chunks, vec![-8, -7, 6, 7, 8]);
    }

    #[test]
    fn scroll_down_one_slice() {
        let mut w = seed_window();
        let work = w.scroll(-128, 19.0);
        assert_eq!(work.density, Some(-128..-127));
        assert_eq!(work.lighting, vec![-128..-103, 104..128]);
        // Chunk -9 would hold the gradient's row below the window: not visible, not meshed.
        assert_eq!(work.chunks, vec![-8, -7, 6, 7]);
    }

    #[test]
    fn scroll_nowhere_is_no_work_and_far_is_everything() {
        let mut w = seed_window();
        assert_eq!(w.scroll(-127, 19.0), Work::default());
        let work = w.scroll(1000, 19.0);
        assert_eq!(work.density, Some(1000..1256));
        assert_eq!(work.dry, Some(1000..1256));
        assert_eq!(work.chunks, (62..79).collect::<Vec<_>>());
        // Exactly one window's height is a jump too.
        let work = w.scroll(744, 19.0);
        assert_eq!(work.lighting, vec![744..1000]);
    }

    #[test]
    fn lattice() {
        assert_eq!(lattice_dims([96, 256, 96]), [49, 256, 49]);
        assert_eq!(lattice_dims([2, 2, 3]), [2, 2, 2]);
        // -4, -2, 0, 2, 4 cover -3..=4.
        assert_eq!(lattice_count(-3, 4), 5);
        assert_eq!(lattice_count(0, 0), 1);
        assert_eq!(lattice_count(1, 1), 2);
        assert_eq!(lattice_count(-1, 0), 2);
    }

    #[test]
    fn wetness_rows_wrap_and_clamp() {
        assert_eq!(wetness_dims([96, 256, 96]), [48, 128, 48]);
        assert_eq!(wetness_dims([2, 3, 4]), [1, 2, 2]);
        // Slices 6..10: rows 3, 4 and the one past them, 0 after the wrap.
        assert_eq!(wetness_runs(&(6..10), 5), [(3, 2), (0, 1)]);
        // Negative slices -3..-1: rows -2 and -1 (3, 4) and the one past, row 0.
        assert_eq!(wetness_runs(&(-3..-1), 5), [(3, 2), (0, 1)]);
        // No wrap.
        assert_eq!(wetness_runs(&(0..2), 5), [(0, 2), (0, 0)]);
        // More rows than the volume has: each row once.
        assert_eq!(wetness_runs(&(0..100), 5), [(0, 5), (0, 0)]);
    }
}
