// Rotation helpers for node bodies: Euler rotations in degrees, the matrix of a unit quaternion
// (how a `Rotation` param reaches a body) and the fixed pseudo-random rotations the fBm octaves
// use (so octaves never line up, as the seed recommends).

//#import shared/hash

fn rotation_euler(degrees: vec3<f32>) -> mat3x3<f32> {
    let r = radians(degrees);
    let c = cos(r);
    let s = sin(r);
    let rx = mat3x3<f32>(1.0, 0.0, 0.0, 0.0, c.x, s.x, 0.0, -s.x, c.x);
    let ry = mat3x3<f32>(c.y, 0.0, -s.y, 0.0, 1.0, 0.0, s.y, 0.0, c.y);
    let rz = mat3x3<f32>(c.z, s.z, 0.0, -s.z, c.z, 0.0, 0.0, 0.0, 1.0);
    return rz * ry * rx;
}

// The rotation of unit quaternion q = (x, y, z, w).
fn rotation_matrix(q: vec4<f32>) -> mat3x3<f32> {
    let x = q.x;
    let y = q.y;
    let z = q.z;
    let w = q.w;
    return mat3x3<f32>(
        1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y),
        2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x),
        2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y),
    );
}

// A rotation drawn from a unit quaternion hashed from `key`.
fn random_rotation(key: u32) -> mat3x3<f32> {
    let h = pcg3d(vec3<u32>(key, key ^ 0x9e3779b9u, 0x85ebca6bu));
    let h2 = pcg3d(h);
    return rotation_matrix(normalize(vec4<f32>(unorm24(h.x), unorm24(h.y), unorm24(h.z), unorm24(h2.x)) * 2.0 - 1.0 + vec4<f32>(1e-4)));
}
