// Rock-block stage (after the density stage): one flag per block of 4 x 4 x 4 texels of the
// density volume (shared/rock_blocks), set when any density the block's trilinear samples can
// reach is positive: the block's texels plus the next texel on each axis (clamped on X and Z,
// rows wrapping on Y like the density sampler's). Dispatched over every block after density
// was computed for world slices [first, first + count); a block whose rows hold none of them
// keeps its flag. 125 loads per block, far less than one ray per texel: in five planes of 25
// taken at once (a bitwise or, so that no load waits on the one before), the block done at
// the first plane that sees rock. That took the density line (which includes the flags) on
// an H200 from 0.098 to 0.092 ms at 96 x 256 x 96 and from 3.84 to 3.83 ms at 512^3; all 125
// at once (on an H100) gained less at the small volume and lost 0.15 ms at the large one, where
// it reads all of every block with rock. Each row of the 5 x 5 wrapped once rather than at
// each load (an integer remainder a lane, which llvmpipe takes a lane at a time): the density
// line there from 95 / 101 to 91 / 92 ms at 96 x 256 x 96 (least / median of three runs each).

//#import shared/volume
//#import shared/rock_blocks_out

@group(0) @binding(0) var<uniform> cfg: VolumeConfig;
@group(0) @binding(1) var density_tex: texture_3d<f32>;
// @binding(2): rock_blocks_out, in shared/rock_blocks_out.

// Whether block row `b` reads a row of the slices just computed.
fn sees_new_rows(b: u32) -> bool {
    if cfg.count >= cfg.dims.y {
        return true;
    }
    let start = wrap_row(cfg.first, cfg.dims.y);
    var sees = false;
    for (var k = 0u; k <= BLOCK; k++) {
        let row = (b * BLOCK + k) % cfg.dims.y;
        sees = sees || (row + cfg.dims.y - start) % cfg.dims.y < cfg.count;
    }
    return sees;
}

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = block_dims(cfg.dims);
    if any(id >= n) || !sees_new_rows(id.y) {
        return;
    }
    var rock = false;
    let first = id * BLOCK;
    let row0 = first.y % cfg.dims.y;
    // Plane z of the block's 5 x 5 x 5 texels, the next plane only while none saw rock; the
    // rows wrapped once a row rather than at every load.
    for (var z = 0u; z < 5u && !rock; z++) {
        let tz = min(first.z + z, cfg.dims.z - 1u);
        var row = row0;
        for (var y = 0u; y < 5u; y++) {
            for (var x = 0u; x < 5u; x++) {
                let tx = min(first.x + x, cfg.dims.x - 1u);
                rock = rock | (textureLoad(density_tex, vec3<u32>(tx, row, tz), 0).x > 0.0);
            }
            row = select(row + 1u, 0u, row + 1u == cfg.dims.y);
        }
    }
    store_rock_block(id, n, select(0u, 1u, rock));
}
