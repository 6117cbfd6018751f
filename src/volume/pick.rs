//! Ray picking in a read-back density volume: how a click on the rock becomes a point.

use super::Volume;
use glam::Vec3;

/// Trilinear density of a read-back volume at world point `p` (air, -1, outside it).
pub fn sample_density(vol: &Volume, p: Vec3) -> f32 {
    if vol.contains(p) {
        vol.trilinear(p)
    } else {
        -1.0
    }
}

/// The first point where the ray from `origin` along `dir` enters rock (density > 0) in a
/// read-back density volume, or `None` if it misses: marched in half-cell steps through the
/// volume's box, then refined by bisection. This is how an editor places a waterfall on a click.
pub fn pick(vol: &Volume, origin: Vec3, dir: Vec3) -> Option<Vec3> {
    let dir = dir.try_normalize()?;
    if !origin.is_finite() {
        return None;
    }
    let lo = Vec3::from(vol.origin);
    let hi = lo + Vec3::from(vol.dims.map(|d| (d - 1) as f32)) * vol.voxel_size;
    // Slab test: the part of the ray inside the box.
    let inv = dir.recip();
    let (t0, t1) = ((lo - origin) * inv, (hi - origin) * inv);
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element();
    if near.is_nan() || far.is_nan() || near > far {
        return None;
    }
    let step = 0.5 * vol.voxel_size;
    let mut t = near;
    let mut prev = near;
    while t <= far {
        if sample_density(vol, origin + dir * t) > 0.0 {
            let (mut a, mut b) = (prev, t);
            for _ in 0..12 {
                let m = 0.5 * (a + b);
                if sample_density(vol, origin + dir * m) > 0.0 {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Some(origin + dir * b);
        }
        prev = t;
        t += step;
    }
    None
}

/// Where a waterfall's source goes for a click: the first rock hit of the ray, moved a few cells
/// back towards the viewer and up so the source sits in air; `None` if the ray misses the rock.
pub fn waterfall_source(vol: &Volume, origin: Vec3, dir: Vec3) -> Option<Vec3> {
    let hit = pick(vol, origin, dir)?;
    Some(hit - dir.normalize() * 2.0 * vol.voxel_size + Vec3::Y * 2.0 * vol.voxel_size)
}

/// Whether a point (a waterfall's source, say) sits inside rock in a read-back density volume
/// (such an emitter makes no water; the GPU counts it in `gpu::WaterStats::blocked_emitters`).
pub fn inside_rock(vol: &Volume, p: Vec3) -> bool {
    sample_density(vol, p) > 0.0
}
