//! Bakes slab by slab: a volume whose scene does not fit the GPU memory given to the bake is
//! computed in slabs of Y slices, one scene whose window roams up the volume (as the preview's
//! does), and the results stream to the output file, so neither GPU nor host memory grows with
//! the volume's height.
//!
//! A mesh chunk is written once the window holds [`SceneConfig::mesh_reach`] slices on each
//! side of it (or reaches the volume's end there): then its triangles, normals and occlusion
//! are those of the whole volume's scene, and its seam vertices weld with the chunk below as
//! in one piece. When the memory does not hold slabs that deep, the margin is cut to what fits
//! (at least [`MIN_MARGIN`] slices, which keeps triangles and normals exact): occlusion rays
//! that would reach past the slab see air there, and the bake says so. A density
//! volume needs no margin: each slice is its own.

use super::{BakeError, Watch};
use crate::gpu::{GpuContext, MemoryBudget, SceneConfig, VolumeBox};
use std::ops::Range;

/// The least margin a slab keeps around the chunks it writes: the normals' gradient and the
/// occlusion lattice's end slices stay within the slab.
pub const MIN_MARGIN: u32 = 2;

/// How far a bake has come, after each slab.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Slabs done.
    pub slab: usize,
    /// Slabs in all.
    pub slabs: usize,
    /// Slices of the volume written.
    pub slices_done: u64,
    /// Slices of the volume.
    pub slices: u64,
}

/// One position of the window: the world slice it starts at, and what is written from it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlabStep {
    /// Lowest world slice the window holds.
    pub first: i32,
    /// Mesh chunks written from this position (empty for a density bake).
    pub chunks: Range<i64>,
    /// World slices written from this position (a density bake's; for a mesh, the slices its
    /// chunks' cells span).
    pub slices: Range<i32>,
}

/// How a bake walks the volume.
#[derive(Debug, Clone, PartialEq)]
pub struct SlabPlan {
    /// The scene's config: the bake's, with `rows` slices along Y.
    pub config: SceneConfig,
    /// Slices beyond a written chunk the window holds (the whole [`SceneConfig::mesh_reach`]
    /// when `exact`).
    pub margin: u32,
    /// Whether every chunk sees all the density its mesh depends on (always, in one slab).
    pub exact: bool,
    /// The window's positions, bottom first.
    pub steps: Vec<SlabStep>,
    /// The whole volume's lowest world slice and slices.
    pub first: i32,
    /// Slices of the whole volume.
    pub slices: u32,
}

impl SlabPlan {
    /// Slabs of `rows` slices through the volume of `whole`, for a mesh (`mesh`: chunks with
    /// margins) or a density volume. `rows` is clamped to the volume.
    pub fn new(whole: &SceneConfig, rows: u32, mesh: bool) -> Result<Self, BakeError> {
        let [x, y, z] = whole.dims;
        let rows = rows.clamp(2, y.max(2));
        let first = whole.first_slice();
        let reach = whole.mesh_reach();
        let c = whole.chunk_rows.max(1);
        let (margin, exact) = if rows >= y || !mesh {
            (reach, true)
        } else {
            let fits = rows.saturating_sub(c + 1) / 2;
            if fits < MIN_MARGIN {
                return Err(BakeError::Slab(format!(
                    "slabs of {rows} slices are too thin for mesh chunks of {c} cell rows: they need at least {} slices",
                    c + 1 + 2 * MIN_MARGIN
                )));
            }
            (fits.min(reach), fits >= reach)
        };
        let dims = [x, rows, z];
        let config = SceneConfig {
            dims,
            world: VolumeBox::of_dims(dims),
            window_first: Some(first),
            ..whole.clone()
        };
        let steps = if mesh {
            mesh_steps(first, y, rows, c, margin)
        } else {
            density_steps(first, y, rows)
        };
        Ok(SlabPlan {
            config,
            margin,
            exact,
            steps,
            first,
            slices: y,
        })
    }

    /// The plan for `whole` within `budget` on `ctx`'s device: one slab when the whole scene
    /// fits, else the deepest slabs that fit the adapter's limits and two thirds of the budget,
    /// the rest left for the mesh to grow into (`rows` forces their depth).
    pub fn within(
        ctx: &GpuContext,
        whole: &SceneConfig,
        budget: &MemoryBudget,
        rows: Option<u32>,
        mesh: bool,
    ) -> Result<Self, BakeError> {
        let limits = ctx.device.limits();
        let unlimited = MemoryBudget {
            bytes: u64::MAX,
            source: String::new(),
        };
        // The bytes of a slab of `rows` slices, if the adapter's limits take it at all.
        let bytes = |rows: u32| -> Result<u64, BakeError> {
            let cfg = SlabPlan::new(whole, rows, false)?.config;
            cfg.check_adapter(&limits, &unlimited)?;
            Ok(cfg.device_bytes(ctx)?)
        };
        let share = budget.bytes / 3 * 2;
        let fits = |rows: u32| bytes(rows).is_ok_and(|b| b <= share);
        let y = whole.dims[1];
        let rows = match rows {
            Some(r) => r,
            None if bytes(y).is_ok_and(|b| b <= budget.bytes) => y,
            None if !fits(2) => {
                let [x, _, z] = whole.dims;
                // The adapter's own refusal where it has one, else the memory's.
                let need = bytes(2)?;
                return Err(BakeError::Slab(format!(
                    "volume dims {x}x{y}x{z}: even a slab of 2 slices needs {} MiB of GPU memory with room for its mesh, more than the {} MiB allowed ({})",
                    (need / 2 * 3).div_ceil(1 << 20),
                    budget.bytes >> 20,
                    budget.source
                )));
            }
            None => {
                // The deepest slab that fits: bytes grow with the depth.
                let (mut lo, mut hi) = (2u32, y);
                while hi - lo > 1 {
                    let mid = lo + (hi - lo) / 2;
                    if fits(mid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                lo
            }
        };
        let mut plan = SlabPlan::new(whole, rows, mesh)?;
        plan.config.memory_budget = Some(budget.bytes);
        Ok(plan)
    }

    /// A note for the user when occlusion near the seams is not exact.
    pub fn note(&self) -> Option<String> {
        (!self.exact).then(|| {
            format!(
                "occlusion within {} slices of the {} slab seams is approximate: slabs of {} slices keep {} slices around what they write, and the rays reach {} (allow more GPU memory for an exact bake)",
                self.config.mesh_reach(),
                self.steps.len() - 1,
                self.config.dims[1],
                self.margin,
                self.config.mesh_reach()
            )
        })
    }

    /// Calls `watch` after step `i` (0-based) and stops the bake if it asks to.
    pub(super) fn after_step(&self, i: usize, watch: &mut dyn Watch) -> Result<(), BakeError> {
        let done = self.steps[i].slices.end - self.first;
        watch.progress(&Progress {
            slab: i + 1,
            slabs: self.steps.len(),
            slices_done: u64::try_from(done).unwrap_or(0),
            slices: u64::from(self.slices),
        });
        if watch.cancelled() {
            return Err(BakeError::Cancelled);
        }
        Ok(())
    }
}

/// The window's positions for a mesh of `slices` slices from world slice `first`, slabs of
/// `rows` slices, chunks of `c` cell rows, `margin` slices kept beyond every chunk written
/// (except at the volume's ends, where the whole volume has no more either).
fn mesh_steps(first: i32, slices: u32, rows: u32, c: u32, margin: u32) -> Vec<SlabStep> {
    let (c, m) = (i64::from(c), i64::from(margin));
    let lo = i64::from(first);
    let cells_end = lo + i64::from(slices) - 1;
    let rows = i64::from(rows.min(slices));
    let cell_rows = |j: i64| (j * c).max(lo)..((j + 1) * c).min(cells_end);
    let last_chunk = (cells_end - 1).div_euclid(c) + 1;
    let mut steps = Vec::new();
    let mut j = lo.div_euclid(c);
    while j < last_chunk {
        let start = (cell_rows(j).start - m).clamp(lo, lo + i64::from(slices) - rows);
        let top = start + rows - 1; // the window's last slice, its cells' end
        let fits = |k: i64| top == cells_end || cell_rows(k).end + m <= top;
        let mut k = j;
        while k < last_chunk && fits(k) {
            k += 1;
        }
        // `SlabPlan::new` keeps `rows >= c + 1 + 2m`, so at least chunk j fits.
        let k = k.max(j + 1);
        steps.push(SlabStep {
            first: start as i32,
            chunks: j..k,
            slices: cell_rows(j).start as i32..cell_rows(k - 1).end as i32 + 1,
        });
        j = k;
    }
    steps
}

/// The window's positions for a density volume: slabs end to end, the last one moved down to
/// end with the volume (its slices below the one before's end are not written again).
fn density_steps(first: i32, slices: u32, rows: u32) -> Vec<SlabStep> {
    let end = first + slices as i32;
    let rows = rows.min(slices) as i32;
    (0..slices.div_ceil(rows as u32) as i32)
        .map(|k| {
            let from = first + k * rows;
            SlabStep {
                first: from.min(end - rows),
                chunks: 0..0,
                slices: from..(from + rows).min(end),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every chunk is written once, in order, from a window that holds its margin (or the
    /// volume's end) on both sides and lies inside the volume.
    #[test]
    fn mesh_steps_cover_every_chunk_with_its_margin() {
        for (first, slices, rows, c, m) in [
            (-127, 256, 64, 16, 20),
            (-127, 256, 256, 16, 59),
            (0, 100, 40, 16, 2),
            (-47, 96, 37, 16, 10),
            (-5, 11, 11, 16, 2),
        ] {
            let steps = mesh_steps(first, slices, rows, c, m);
            let (lo, cells_end) = (first, first + slices as i32 - 1);
            let chunks: Vec<i64> = steps.iter().flat_map(|s| s.chunks.clone()).collect();
            let all: Vec<i64> =
                (i64::from(lo).div_euclid(16)..=i64::from(cells_end - 1).div_euclid(16)).collect();
            assert_eq!(chunks, all, "{first} {slices} {rows}");
            for s in &steps {
                let top = s.first + rows.min(slices) as i32 - 1;
                assert!(s.first >= lo && top <= cells_end, "{s:?}");
                for j in s.chunks.clone() {
                    let (a, b) = (
                        (j * 16).max(lo.into()) as i32,
                        ((j + 1) * 16).min(cells_end.into()) as i32,
                    );
                    assert!(s.first == lo || a - m as i32 >= s.first, "{s:?} chunk {j}");
                    assert!(top == cells_end || b + m as i32 <= top, "{s:?} chunk {j}");
                }
            }
            assert_eq!(steps.last().unwrap().slices.end, first + slices as i32);
        }
    }

    #[test]
    fn density_steps_write_every_slice_once() {
        for (first, slices, rows) in [(-127, 256, 64), (-127, 256, 100), (3, 7, 7), (0, 10, 3)] {
            let steps = density_steps(first, slices, rows);
            let mut next = first;
            for s in &steps {
                assert_eq!(s.slices.start, next);
                assert!(s.first <= s.slices.start && s.slices.end <= s.first + rows as i32);
                assert!(s.first + rows.min(slices) as i32 <= first + slices as i32);
                next = s.slices.end;
            }
            assert_eq!(next, first + slices as i32);
        }
    }

    #[test]
    fn thin_slabs_cut_the_margin_and_say_so() {
        let whole = SceneConfig::new([64, 256, 64]);
        let reach = whole.mesh_reach();
        let one = SlabPlan::new(&whole, 256, true).unwrap();
        assert!(one.exact && one.steps.len() == 1 && one.note().is_none());
        let deep = SlabPlan::new(&whole, 16 + 1 + 2 * reach, true).unwrap();
        assert!(deep.exact && deep.margin == reach && deep.steps.len() > 1);
        let thin = SlabPlan::new(&whole, 40, true).unwrap();
        assert_eq!(thin.margin, 11);
        assert!(!thin.exact && thin.note().unwrap().contains("approximate"));
        let e = SlabPlan::new(&whole, 20, true).unwrap_err().to_string();
        assert!(e.contains("at least 21 slices"), "{e}");
        assert!(
            SlabPlan::new(&whole, 20, false).is_ok(),
            "a density bake needs no margin"
        );
    }
}
