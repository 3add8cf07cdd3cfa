// catchbench-render: analytic ray caster of the bench's scene, one invocation per four
// pixels (one packed u32) of one frame; gid.y is the frame's index in the batch.
//
// All geometry is relative to the camera's focal point (rays start at the origin), so
// f32 keeps sub-pixel accuracy: the ball's centre arrives already relative (computed in
// f64 on the CPU), static objects are offset by the f32 camera position here (their
// error, ~1e-6 m, is far below a pixel).

const PI: f32 = 3.14159265358979;
const MAX_BOXES: u32 = 32u;
// Hits farther than this (grazing rays on the planes) are ignored, metres.
const MAX_T: f32 = 1000.0;
// Coarse (background) sub-pixel grid per axis, and the finer split of each coarse cell
// used for the ball only (so the ball's edge sees COARSE*FINE squared samples).
const COARSE: u32 = 2u;
const FINE: u32 = 2u;
// Newton iterations and residual (normalised units, ~3e-4 px at f = 1333 px) of undistortion.
const UNDISTORT_ITERS: u32 = 8u;
const UNDISTORT_TOL: f32 = 2e-7;
// Checkerboard albedos (CHECKER_BLACK_ALBEDO / CHECKER_WHITE_ALBEDO in scene.rs).
const CB_BLACK: f32 = 0.04;
const CB_WHITE: f32 = 0.9;

struct BoxGpu {
    center_albedo: vec4<f32>,
    half_extents: vec4<f32>,
}

struct SceneParams {
    light: vec4<f32>,      // xyz: unit direction towards the key light; w: key radiance
    shade: vec4<f32>,      // ambient radiance, background radiance, ball radius, ball albedo
    planes: vec4<f32>,     // floor z, wall x, has floor, has wall
    floor_mat: vec4<f32>,  // albedo, contrast, tile size
    wall_mat: vec4<f32>,
    disc: vec4<f32>,       // radius, half thickness, albedo
    cb_origin: vec4<f32>,  // xyz; w: has checkerboard
    cb_x: vec4<f32>,       // xyz; w: square size
    cb_y: vec4<f32>,       // xyz
    counts: vec4<u32>,     // boxes, texture width, texture height
    cb_n: vec4<u32>,       // cols, rows
    boxes: array<BoxGpu, MAX_BOXES>,
}

struct FrameParams {
    r0: vec4<f32>,        // columns of R_world_from_camera
    r1: vec4<f32>,
    r2: vec4<f32>,
    cam_pos: vec4<f32>,   // world
    intr: vec4<f32>,      // focal px, cx, cy, has distortion
    dist0: vec4<f32>,     // k1, k2, k3, p1
    dist1: vec4<f32>,     // p2, vignetting, electrons per unit radiance, full well
    sensor: vec4<f32>,    // read noise e, gain DN/e, black DN, noise on
    gripper: vec4<f32>,   // world centre; w: present
    roi: vec4<u32>,       // x0, y0, width, height
    bbox: vec4<i32>,      // ball's pixel bounding box u0, v0, u1, v1 (inclusive)
    misc: vec4<u32>,      // output word offset, ball offset, ball count, words
    seed: vec4<u32>,      // seed lo, seed hi, sensor width
}

struct BallGpu {
    center: vec4<f32>,    // relative to the camera
    m0: vec4<f32>,        // rows of R_body_from_world
    m1: vec4<f32>,
    m2: vec4<f32>,
}

@group(0) @binding(0) var<uniform> scene: SceneParams;
@group(0) @binding(1) var<storage, read> frames: array<FrameParams>;
@group(0) @binding(2) var<storage, read> balls: array<BallGpu>;
@group(0) @binding(3) var<storage, read> tex: array<f32>;
@group(0) @binding(4) var<storage, read_write> out_words: array<u32>;

fn pcg(v: u32) -> u32 {
    let s = v * 747796405u + 2891336453u;
    let w = ((s >> ((s >> 28u) + 4u)) ^ s) * 277803737u;
    return (w >> 22u) ^ w;
}

fn hash2(i: i32, j: i32, salt: u32) -> f32 {
    let h = pcg(bitcast<u32>(i) ^ pcg(bitcast<u32>(j) ^ pcg(salt)));
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

fn value_noise(p: vec2<f32>, salt: u32) -> f32 {
    let c = floor(p);
    let f = p - c;
    let s = f * f * (3.0 - 2.0 * f);
    let i = i32(c.x);
    let j = i32(c.y);
    let a = hash2(i, j, salt);
    let b = hash2(i + 1, j, salt);
    let cc = hash2(i, j + 1, salt);
    let d = hash2(i + 1, j + 1, salt);
    return mix(mix(a, b, s.x), mix(cc, d, s.x), s.y);
}

// Tiles with 1 cm grout, tile-to-tile variation and 5 cm value noise.
fn plane_albedo(p: vec2<f32>, mat: vec4<f32>, salt: u32) -> f32 {
    let contrast = mat.y;
    if (contrast == 0.0) {
        return mat.x;
    }
    let q = p / mat.z;
    let cell = floor(q);
    let f = q - cell;
    let tile_var = hash2(i32(cell.x), i32(cell.y), salt) - 0.5;
    let gw = 0.01 / mat.z;
    let g = min(min(f.x, 1.0 - f.x), min(f.y, 1.0 - f.y));
    let grout = 1.0 - smoothstep(0.5 * gw, gw, g);
    let n = value_noise(p * 20.0, salt + 17u) - 0.5;
    let a = mat.x * (1.0 + contrast * (0.6 * tile_var + 0.6 * n - 1.2 * grout));
    return clamp(a, 0.0, 1.0);
}

fn lambert(albedo: f32, n: vec3<f32>) -> f32 {
    return albedo * (scene.light.w * max(dot(n, scene.light.xyz), 0.0) + scene.shade.x);
}

fn safe_inv(x: f32) -> f32 {
    if (abs(x) < 1e-12) {
        return select(-1e12, 1e12, x >= 0.0);
    }
    return 1.0 / x;
}

struct Hit {
    t: f32,
    radiance: f32,
}

// Nearest static surface along the unit ray d from the focal point.
fn trace_background(fr: FrameParams, d: vec3<f32>) -> Hit {
    let cam = fr.cam_pos.xyz;
    var best_t = MAX_T;
    var best_n = vec3<f32>(0.0, 0.0, 1.0);
    var best_albedo = -1.0;
    // Floor.
    if (scene.planes.z != 0.0 && abs(d.z) > 1e-12) {
        let t = (scene.planes.x - cam.z) / d.z;
        if (t > 0.0 && t < best_t) {
            best_t = t;
            best_n = vec3<f32>(0.0, 0.0, -sign(d.z));
            let p = cam + d * t;
            best_albedo = plane_albedo(p.xy, scene.floor_mat, 1u);
        }
    }
    // Back wall.
    if (scene.planes.w != 0.0 && abs(d.x) > 1e-12) {
        let t = (scene.planes.y - cam.x) / d.x;
        if (t > 0.0 && t < best_t) {
            best_t = t;
            best_n = vec3<f32>(-sign(d.x), 0.0, 0.0);
            let p = cam + d * t;
            best_albedo = plane_albedo(p.yz, scene.wall_mat, 2u);
        }
    }
    // Boxes (slab test).
    let inv = vec3<f32>(safe_inv(d.x), safe_inv(d.y), safe_inv(d.z));
    for (var i = 0u; i < scene.counts.x; i = i + 1u) {
        let b = scene.boxes[i];
        let c = b.center_albedo.xyz - cam;
        let h = b.half_extents.xyz;
        let t0 = (c - h) * inv;
        let t1 = (c + h) * inv;
        let tmin = min(t0, t1);
        let tmax = max(t0, t1);
        let tn = max(max(tmin.x, tmin.y), tmin.z);
        let tf = min(min(tmax.x, tmax.y), tmax.z);
        if (tn <= tf && tn > 0.0 && tn < best_t) {
            best_t = tn;
            var n = vec3<f32>(0.0, 0.0, -sign(d.z));
            if (tn == tmin.x) {
                n = vec3<f32>(-sign(d.x), 0.0, 0.0);
            } else if (tn == tmin.y) {
                n = vec3<f32>(0.0, -sign(d.y), 0.0);
            }
            best_n = n;
            best_albedo = b.center_albedo.w;
        }
    }
    // Gripper disc: a short cylinder along X.
    if (fr.gripper.w != 0.0) {
        let c = fr.gripper.xyz - cam;
        let r = scene.disc.x;
        let ht = scene.disc.y;
        if (abs(d.x) > 1e-12) {
            for (var s = 0u; s < 2u; s = s + 1u) {
                let xc = c.x + select(-ht, ht, s == 1u);
                let t = xc / d.x;
                if (t > 0.0 && t < best_t) {
                    let q = d.yz * t - c.yz;
                    if (dot(q, q) <= r * r) {
                        best_t = t;
                        best_n = vec3<f32>(-sign(d.x), 0.0, 0.0);
                        best_albedo = scene.disc.z;
                    }
                }
            }
        }
        let a = dot(d.yz, d.yz);
        if (a > 1e-12) {
            let bq = dot(d.yz, c.yz);
            let cq = dot(c.yz, c.yz) - r * r;
            let disc = bq * bq - a * cq;
            if (disc >= 0.0) {
                let t = (bq - sqrt(disc)) / a;
                if (t > 0.0 && t < best_t && abs(d.x * t - c.x) <= ht) {
                    best_t = t;
                    let q = d.yz * t - c.yz;
                    best_n = vec3<f32>(0.0, q.x, q.y) / r;
                    best_albedo = scene.disc.z;
                }
            }
        }
    }
    // Checkerboard target (two-sided).
    if (scene.cb_origin.w != 0.0) {
        let xa = scene.cb_x.xyz;
        let ya = scene.cb_y.xyz;
        let nrm = cross(xa, ya);
        let denom = dot(d, nrm);
        if (abs(denom) > 1e-9) {
            let o = scene.cb_origin.xyz - cam;
            let t = dot(o, nrm) / denom;
            if (t > 0.0 && t < best_t) {
                let p = d * t - o;
                let sq = scene.cb_x.w;
                let a = dot(p, xa) / sq;
                let b = dot(p, ya) / sq;
                let cols = f32(scene.cb_n.x);
                let rows = f32(scene.cb_n.y);
                if (a >= -1.0 && a <= cols + 1.0 && b >= -1.0 && b <= rows + 1.0) {
                    var albedo = CB_WHITE;
                    if (a >= 0.0 && a < cols && b >= 0.0 && b < rows) {
                        let parity = (u32(floor(a)) + u32(floor(b))) % 2u;
                        albedo = select(CB_WHITE, CB_BLACK, parity == 0u);
                    }
                    best_t = t;
                    best_n = -sign(denom) * nrm;
                    best_albedo = albedo;
                }
            }
        }
    }
    if (best_albedo < 0.0) {
        return Hit(MAX_T, scene.shade.y);
    }
    return Hit(best_t, lambert(best_albedo, best_n));
}

fn tex_at(i: i32, j: i32) -> f32 {
    let w = i32(scene.counts.y);
    let h = i32(scene.counts.z);
    let ii = ((i % w) + w) % w;
    let jj = clamp(j, 0, h - 1);
    return tex[u32(jj * w + ii)];
}

// Bilinear lookup of the equirectangular ball texture at a body-frame unit vector.
fn ball_albedo(body: vec3<f32>) -> f32 {
    let w = f32(scene.counts.y);
    let h = f32(scene.counts.z);
    let lon = atan2(body.y, body.x);
    let lat = asin(clamp(body.z, -1.0, 1.0));
    let u = (lon / (2.0 * PI) + 0.5) * w - 0.5;
    let v = (0.5 - lat / PI) * h - 0.5;
    let u0 = floor(u);
    let v0 = floor(v);
    let fu = u - u0;
    let fv = v - v0;
    let i = i32(u0);
    let j = i32(v0);
    let top = mix(tex_at(i, j), tex_at(i + 1, j), fu);
    let bottom = mix(tex_at(i, j + 1), tex_at(i + 1, j + 1), fu);
    return mix(top, bottom, fv) * scene.shade.w;
}

fn distort(p: vec2<f32>, k: vec4<f32>, p2: f32) -> vec2<f32> {
    let x = p.x;
    let y = p.y;
    let r2 = x * x + y * y;
    let radial = 1.0 + r2 * (k.x + r2 * (k.y + r2 * k.z));
    let p1 = k.w;
    return vec2<f32>(
        x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
        y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
    );
}

// Rows (dxd, dyd), as in the camera crate; returned as (a, b, c, d) = [[a, b], [c, d]].
fn distort_jacobian(p: vec2<f32>, k: vec4<f32>, p2: f32) -> vec4<f32> {
    let x = p.x;
    let y = p.y;
    let p1 = k.w;
    let r2 = x * x + y * y;
    let radial = 1.0 + r2 * (k.x + r2 * (k.y + r2 * k.z));
    let dr = k.x + r2 * (2.0 * k.y + 3.0 * k.z * r2);
    let a = radial + x * dr * 2.0 * x + 2.0 * p1 * y + p2 * 6.0 * x;
    let b = x * dr * 2.0 * y + 2.0 * p1 * x + p2 * 2.0 * y;
    let c = y * dr * 2.0 * x + p1 * 2.0 * x + 2.0 * p2 * y;
    let dd = radial + y * dr * 2.0 * y + p1 * 6.0 * y + 2.0 * p2 * x;
    return vec4<f32>(a, b, c, dd);
}

fn inverse2(m: vec4<f32>) -> vec4<f32> {
    let det = m.x * m.w - m.y * m.z;
    if (abs(det) < 1e-12) {
        return vec4<f32>(1.0, 0.0, 0.0, 1.0);
    }
    return vec4<f32>(m.w, -m.y, -m.z, m.x) / det;
}

fn mul2(m: vec4<f32>, v: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(m.x * v.x + m.y * v.y, m.z * v.x + m.w * v.y);
}

fn world_dir(fr: FrameParams, n: vec2<f32>) -> vec3<f32> {
    return normalize(fr.r0.xyz * n.x + fr.r1.xyz * n.y + fr.r2.xyz);
}


fn gauss2(fr: FrameParams, pix: u32) -> vec2<f32> {
    let base = pcg(pcg(fr.seed.x) ^ fr.seed.y);
    let h1 = pcg(pcg(pix * 2u) ^ base);
    let h2 = pcg(pcg(pix * 2u + 1u) ^ base);
    let u1 = (f32(h1 >> 8u) + 0.5) * (1.0 / 16777216.0);
    let u2 = (f32(h2 >> 8u) + 0.5) * (1.0 / 16777216.0);
    let r = sqrt(-2.0 * log(u1));
    return vec2<f32>(r * cos(2.0 * PI * u2), r * sin(2.0 * PI * u2));
}

fn pixel_value(fi: u32, sx: u32, sy: u32) -> u32 {
    let fr = frames[fi];
    let f = fr.intr.x;
    let nd = vec2<f32>((f32(sx) - fr.intr.y) / f, (f32(sy) - fr.intr.z) / f);
    // Undistort the pixel centre by Newton iterations; sub-pixel offsets map through the
    // inverse Jacobian there (the linearisation error over half a pixel is ~1e-5 px).
    var n0 = nd;
    var jinv = vec4<f32>(1.0, 0.0, 0.0, 1.0);
    if (fr.intr.w != 0.0) {
        for (var it = 0u; it < UNDISTORT_ITERS; it = it + 1u) {
            let e = distort(n0, fr.dist0, fr.dist1.x) - nd;
            if (abs(e.x) < UNDISTORT_TOL && abs(e.y) < UNDISTORT_TOL) {
                break;
            }
            n0 = n0 - mul2(inverse2(distort_jacobian(n0, fr.dist0, fr.dist1.x)), e);
        }
        jinv = inverse2(distort_jacobian(n0, fr.dist0, fr.dist1.x));
    }
    let ball_count = fr.misc.z;
    let in_bbox = ball_count > 0u && i32(sx) >= fr.bbox.x && i32(sx) <= fr.bbox.z
        && i32(sy) >= fr.bbox.y && i32(sy) <= fr.bbox.w;
    let radius = scene.shade.z;
    var sum = 0.0;
    for (var cj = 0u; cj < COARSE; cj = cj + 1u) {
        for (var ci = 0u; ci < COARSE; ci = ci + 1u) {
            let off = (vec2<f32>(f32(ci), f32(cj)) + 0.5) / f32(COARSE) - 0.5;
            let d = world_dir(fr, n0 + mul2(jinv, off / f));
            let bg = trace_background(fr, d);
            var cell = bg.radiance;
            if (in_bbox) {
                var hit_sum = 0.0;
                var misses = 0u;
                for (var fj = 0u; fj < FINE; fj = fj + 1u) {
                    for (var fi2 = 0u; fi2 < FINE; fi2 = fi2 + 1u) {
                        let sub = ((vec2<f32>(f32(fi2), f32(fj)) + 0.5) / f32(FINE) - 0.5)
                            / f32(COARSE);
                        let df = world_dir(fr, n0 + mul2(jinv, (off + sub) / f));
                        for (var k = 0u; k < ball_count; k = k + 1u) {
                            let ball = balls[fr.misc.y + k];
                            let c = ball.center.xyz;
                            let b = dot(df, c);
                            // Perpendicular offset first (robust in f32 for small balls far away).
                            let q = c - b * df;
                            let h2 = radius * radius - dot(q, q);
                            var hit = false;
                            if (b > 0.0 && h2 >= 0.0) {
                                let t = b - sqrt(h2);
                                if (t > 0.0 && t < bg.t) {
                                    let n = (df * t - c) / radius;
                                    let body = vec3<f32>(
                                        dot(ball.m0.xyz, n),
                                        dot(ball.m1.xyz, n),
                                        dot(ball.m2.xyz, n),
                                    );
                                    hit_sum = hit_sum + lambert(ball_albedo(body), n);
                                    hit = true;
                                }
                            }
                            if (!hit) {
                                misses = misses + 1u;
                            }
                        }
                    }
                }
                let total = FINE * FINE * ball_count;
                if (misses != total) {
                    cell = (bg.radiance * f32(misses) + hit_sum) / f32(total);
                }
            }
            sum = sum + cell;
        }
    }
    let radiance = sum / f32(COARSE * COARSE);
    // cos^4 vignetting of the pixel centre's ray.
    let cos2 = 1.0 / (1.0 + dot(n0, n0));
    let vig = 1.0 - fr.dist1.y * (1.0 - cos2 * cos2);
    var e = min(radiance * vig * fr.dist1.z, fr.dist1.w);
    if (fr.sensor.w != 0.0) {
        let g = gauss2(fr, sy * fr.seed.z + sx);
        e = e + sqrt(max(e, 0.0)) * g.x + fr.sensor.x * g.y;
    }
    let dn = clamp(floor(fr.sensor.z + fr.sensor.y * e + 0.5), 0.0, 255.0);
    return u32(dn);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let fi = gid.y;
    let words = frames[fi].misc.w;
    let word = gid.x;
    if (word >= words) {
        return;
    }
    let roi = frames[fi].roi;
    let n_pix = roi.z * roi.w;
    var packed = 0u;
    for (var k = 0u; k < 4u; k = k + 1u) {
        let idx = word * 4u + k;
        if (idx < n_pix) {
            let lx = idx % roi.z;
            let ly = idx / roi.z;
            packed = packed | (pixel_value(fi, roi.x + lx, roi.y + ly) << (8u * k));
        }
    }
    out_words[frames[fi].misc.x + word] = packed;
}
