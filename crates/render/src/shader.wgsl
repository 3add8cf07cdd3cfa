// catchbench-render: analytic ray caster of the bench's scene. Four entry points (the
// first three run over all frames' jobs end to end, see `frame_of`; in `main`, gid.y is
// the frame's index in the batch):
// - `background`: one invocation per pixel of the frame's background job (a rectangle of
//   the sensor not yet in the renderer's cache): the noise-free radiance of the static
//   scene (everything but the ball and the gripper) averaged over the pixel's 2x2
//   sub-rays, and the pixel ray's cos^4 (vignetting), stored in the cache `data` at the
//   frame's cache offset;
// - `gripper`: one invocation per pixel of the gripper's bounding box within the ROI:
//   the same sub-rays traced with the gripper where this frame has it, stored (as f32
//   bits) in out_words after the ball pass's words, in the cache's layout (the mean, then
//   each sub-ray's distance and radiance);
// - `ball_swept` and `ball_sampled`: one invocation per pixel of the ball's bounding box
//   within the ROI: the radiance with the ball over the exposure, stored (as f32 bits) in
//   out_words after the frames' pixels; each frame's `blur.x` says which of the two
//   computes it (the ball swept in closed form, or averaged over sampled poses);
// - `main`: one invocation per four pixels (one packed u32) of the frame's ROI: the cached,
//   the gripper pass's or the ball pass's radiance, then the sensor model.
// The passes are separate because llvmpipe/lavapipe execute both sides of every branch
// (masked SIMD): expensive code behind a rarely-true condition costs every pixel.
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
    shade: vec4<f32>,      // ambient radiance, background radiance, (unused), ball albedo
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
    seed: vec4<u32>,      // seed lo, seed hi, sensor width, noise base hash
    cache: vec4<u32>,     // cache offset (floats), background job pixels,
                          // ball radiance offset in out_words, ball job pixels
    job: vec4<u32>,       // background job rectangle x0, y0, width, height; w: sensor height
    ball_job: vec4<u32>,  // ball job rectangle (bounding box within the ROI)
    grip_job: vec4<u32>,  // gripper job rectangle (its bounding box within the ROI)
    grip: vec4<u32>,      // gripper pass's offset in out_words, its job's pixels
    starts: vec4<u32>,    // where this frame's jobs start among all frames' jobs laid end to
                          // end: background, gripper, ball pixels; w: frames in the batch
    blur: vec4<u32>,      // x: the ball's exposure, BLUR_SAMPLED or BLUR_SWEPT
}

const BLUR_SAMPLED: u32 = 0u;
const BLUR_SWEPT: u32 = 1u;

struct BallGpu {
    center: vec4<f32>,    // relative to the camera; w: the ball's radius
    m0: vec4<f32>,        // rows of R_body_from_world
    m1: vec4<f32>,
    m2: vec4<f32>,
    vel: vec4<f32>,       // swept: velocity, world axes; w: half the exposure, s
    omega: vec4<f32>,     // swept: angular velocity, world axes
}

@group(0) @binding(0) var<uniform> scene: SceneParams;
@group(0) @binding(1) var<storage, read> frames: array<FrameParams>;
@group(0) @binding(2) var<storage, read> balls: array<BallGpu>;
// The ball texture (texels 0..width*height), then the background caches: per sensor pixel
// (radiance, cos^4) at each cache's offset.
@group(0) @binding(3) var<storage, read_write> data: array<f32>;
@group(0) @binding(4) var<storage, read_write> out_words: array<u32>;

// Vulkan (lavapipe) and OpenGL (llvmpipe) lower the built-ins dot, normalize, mix and
// asin differently (measured on 65,536 random inputs: a third to a half of the results
// differ, by an ulp or more; sqrt, inverseSqrt, log, exp, sin, cos, atan2, smoothstep,
// cross and plain + and * agree bit for bit), which flipped the rounding of a few pixels
// per frame. These spell them out in the operations both evaluate alike, so the frames
// are byte-identical on both backends (tests/render_e2e.rs checks it).
fn dot2(a: vec2<f32>, b: vec2<f32>) -> f32 {
    return a.x * b.x + a.y * b.y;
}

fn dot3(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

fn unit3(v: vec3<f32>) -> vec3<f32> {
    return v * inverseSqrt(dot3(v, v));
}

fn mix_f32(a: f32, b: f32, t: f32) -> f32 {
    return a + (b - a) * t;
}

// asin(x) for x in [-1, 1], as atan2(x, sqrt(1 - x^2)).
fn asin_f32(x: f32) -> f32 {
    return atan2(x, sqrt(max(1.0 - x * x, 0.0)));
}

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
    return mix_f32(mix_f32(a, b, s.x), mix_f32(cc, d, s.x), s.y);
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
    return albedo * (scene.light.w * max(dot3(n, scene.light.xyz), 0.0) + scene.shade.x);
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

// Nearest surface along the unit ray d from the focal point: the static scene, and the
// gripper where the frame has it when `with_gripper`.
fn trace_background(fr: FrameParams, d: vec3<f32>, with_gripper: bool) -> Hit {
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
    if (with_gripper && fr.gripper.w != 0.0) {
        let c = fr.gripper.xyz - cam;
        let r = scene.disc.x;
        let ht = scene.disc.y;
        if (abs(d.x) > 1e-12) {
            for (var s = 0u; s < 2u; s = s + 1u) {
                let xc = c.x + select(-ht, ht, s == 1u);
                let t = xc / d.x;
                if (t > 0.0 && t < best_t) {
                    let q = d.yz * t - c.yz;
                    if (dot2(q, q) <= r * r) {
                        best_t = t;
                        best_n = vec3<f32>(-sign(d.x), 0.0, 0.0);
                        best_albedo = scene.disc.z;
                    }
                }
            }
        }
        let a = dot2(d.yz, d.yz);
        if (a > 1e-12) {
            let bq = dot2(d.yz, c.yz);
            let cq = dot2(c.yz, c.yz) - r * r;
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
        let denom = dot3(d, nrm);
        if (abs(denom) > 1e-9) {
            let o = scene.cb_origin.xyz - cam;
            let t = dot3(o, nrm) / denom;
            if (t > 0.0 && t < best_t) {
                let p = d * t - o;
                let sq = scene.cb_x.w;
                let a = dot3(p, xa) / sq;
                let b = dot3(p, ya) / sq;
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
    // i is in [-1, w] (see ball_albedo): wrap without the (slow, scalar) modulo.
    let ii = select(select(i, i - w, i >= w), i + w, i < 0);
    let jj = clamp(j, 0, h - 1);
    return data[u32(jj * w + ii)];
}

// Bilinear lookup of the equirectangular ball texture at a body-frame unit vector.
fn ball_albedo(body: vec3<f32>) -> f32 {
    let w = f32(scene.counts.y);
    let h = f32(scene.counts.z);
    let lon = atan2(body.y, body.x);
    let lat = asin_f32(clamp(body.z, -1.0, 1.0));
    let u = (lon / (2.0 * PI) + 0.5) * w - 0.5;
    let v = (0.5 - lat / PI) * h - 0.5;
    let u0 = floor(u);
    let v0 = floor(v);
    let fu = u - u0;
    let fv = v - v0;
    let i = i32(u0);
    let j = i32(v0);
    let top = mix_f32(tex_at(i, j), tex_at(i + 1, j), fu);
    let bottom = mix_f32(tex_at(i, j + 1), tex_at(i + 1, j + 1), fu);
    return mix_f32(top, bottom, fv) * scene.shade.w;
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
    return unit3(fr.r0.xyz * n.x + fr.r1.xyz * n.y + fr.r2.xyz);
}


fn gauss2(fr: FrameParams, pix: u32) -> vec2<f32> {
    let base = fr.seed.w; // pcg(pcg(seed lo) ^ seed hi), computed on the CPU
    let h1 = pcg(pcg(pix * 2u) ^ base);
    let h2 = pcg(pcg(pix * 2u + 1u) ^ base);
    let u1 = (f32(h1 >> 8u) + 0.5) * (1.0 / 16777216.0);
    let u2 = (f32(h2 >> 8u) + 0.5) * (1.0 / 16777216.0);
    let r = sqrt(-2.0 * log(u1));
    return vec2<f32>(r * cos(2.0 * PI * u2), r * sin(2.0 * PI * u2));
}

struct Lens {
    n0: vec2<f32>,       // undistorted normalised coordinates of the pixel centre
    jinv: vec4<f32>,     // inverse Jacobian of the distortion there
}

// Undistorts the pixel centre by Newton iterations; sub-pixel offsets map through the
// inverse Jacobian there (the linearisation error over half a pixel is ~1e-5 px).
fn undistort(fr: FrameParams, sx: u32, sy: u32) -> Lens {
    let f = fr.intr.x;
    let nd = vec2<f32>((f32(sx) - fr.intr.y) / f, (f32(sy) - fr.intr.z) / f);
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
    return Lens(n0, jinv);
}

fn coarse_offset(ci: u32, cj: u32) -> vec2<f32> {
    return (vec2<f32>(f32(ci), f32(cj)) + 0.5) / f32(COARSE) - 0.5;
}

// A background cache of a W x H sensor at offset o: (mean radiance over the coarse
// sub-rays, cos^4 of the pixel ray) per pixel at o + 2 p (read by every frame), then
// (distance, radiance) of each of the 4 coarse sub-rays at o + 2 W H + 8 p (read by the
// ball pass only), for sensor pixel p.
fn cache_at(fr: FrameParams, sx: u32, sy: u32) -> u32 {
    return fr.cache.x + 2u * (sy * fr.seed.z + sx);
}

fn cells_at(fr: FrameParams, sx: u32, sy: u32) -> u32 {
    return fr.cache.x + 2u * fr.seed.z * fr.job.w + 8u * (sy * fr.seed.z + sx);
}

// A pixel's coarse sub-rays: each one's distance and radiance, and their mean radiance.
struct Coarse {
    t: array<f32, 4>,
    radiance: array<f32, 4>,
    mean: f32,
}

fn coarse_rays(fr: FrameParams, lens: Lens, with_gripper: bool) -> Coarse {
    let f = fr.intr.x;
    var out: Coarse;
    var sum = 0.0;
    for (var cj = 0u; cj < COARSE; cj = cj + 1u) {
        for (var ci = 0u; ci < COARSE; ci = ci + 1u) {
            let off = coarse_offset(ci, cj);
            let bg = trace_background(
                fr,
                world_dir(fr, lens.n0 + mul2(lens.jinv, off / f)),
                with_gripper,
            );
            let cell = cj * COARSE + ci;
            out.t[cell] = bg.t;
            out.radiance[cell] = bg.radiance;
            sum = sum + bg.radiance;
        }
    }
    out.mean = sum / f32(COARSE * COARSE);
    return out;
}

// Words per pixel of the gripper pass: the mean radiance, then (distance, radiance) of
// each coarse sub-ray.
const GRIP_WORDS: u32 = 9u;

// Where pixel (sx, sy) is in the frame's gripper pass (its first word), if inside its job.
fn grip_at(fr: FrameParams, sx: u32, sy: u32) -> u32 {
    return fr.grip.x + GRIP_WORDS * ((sy - fr.grip_job.y) * fr.grip_job.z + (sx - fr.grip_job.x));
}

fn in_grip_job(fr: FrameParams, sx: u32, sy: u32) -> bool {
    return sx - fr.grip_job.x < fr.grip_job.z && sy - fr.grip_job.y < fr.grip_job.w;
}

// The background, gripper and ball passes run over all frames' jobs laid end to end, so
// that every workgroup has the same work wherever the pixels are (one frame's job, or a
// small job beside an empty one, would leave some of a CPU rasteriser's threads idle).
// `which` is the pass (0 background, 1 gripper, 2 ball); the frame whose job holds pixel
// q of those is the last to start at or before it (a frame with no job starts where the
// next does).
fn frame_of(q: u32, which: u32) -> u32 {
    var lo = 0u;
    var hi = frames[0].starts.w;
    while (hi - lo > 1u) {
        let mid = (lo + hi) / 2u;
        if (frames[mid].starts[which] <= q) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

// Pass `which`'s job of frame `fr`: its rectangle's corner and width on the sensor, and
// its pixels.
fn job_rect(fr: FrameParams, which: u32) -> vec3<u32> {
    switch which {
        case 0u: { return fr.job.xyz; }
        case 1u: { return fr.grip_job.xyz; }
        default: { return fr.ball_job.xyz; }
    }
}

fn job_px(fr: FrameParams, which: u32) -> u32 {
    switch which {
        case 0u: { return fr.cache.y; }
        case 1u: { return fr.grip.y; }
        default: { return fr.cache.w; }
    }
}

// All frames' job pixels of pass `which`.
fn pass_pixels(which: u32) -> u32 {
    let last = frames[frames[0].starts.w - 1u];
    return last.starts[which] + job_px(last, which);
}

// Pixel q of pass `which`'s jobs laid end to end: its frame, its index in that frame's
// job, and the sensor pixel (sx, sy).
struct JobPixel {
    frame: u32,
    p: u32,
    sx: u32,
    sy: u32,
}

fn job_pixel(q: u32, which: u32) -> JobPixel {
    let i = frame_of(q, which);
    let fr = frames[i];
    let p = q - fr.starts[which];
    let r = job_rect(fr, which);
    return JobPixel(i, p, r.x + p % r.z, r.y + p / r.z);
}

@compute @workgroup_size(64)
fn gripper(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let total = pass_pixels(1u);
    let stride = groups.x * 64u;
    for (var q = gid.x; q < total; q = q + stride) {
        let pix = job_pixel(q, 1u);
        let fr = frames[pix.frame];
        let sx = pix.sx;
        let sy = pix.sy;
        let c = coarse_rays(fr, undistort(fr, sx, sy), true);
        let at = grip_at(fr, sx, sy);
        out_words[at] = bitcast<u32>(c.mean);
        for (var cell = 0u; cell < COARSE * COARSE; cell = cell + 1u) {
            out_words[at + 1u + 2u * cell] = bitcast<u32>(c.t[cell]);
            out_words[at + 2u + 2u * cell] = bitcast<u32>(c.radiance[cell]);
        }
    }
}

@compute @workgroup_size(64)
fn background(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let total = pass_pixels(0u);
    let stride = groups.x * 64u;
    for (var q = gid.x; q < total; q = q + stride) {
        let pix = job_pixel(q, 0u);
        let fr = frames[pix.frame];
        let sx = pix.sx;
        let sy = pix.sy;
        let lens = undistort(fr, sx, sy);
        let cos2 = 1.0 / (1.0 + dot2(lens.n0, lens.n0));
        let at = cache_at(fr, sx, sy);
        let cells = cells_at(fr, sx, sy);
        let c = coarse_rays(fr, lens, false);
        for (var cell = 0u; cell < COARSE * COARSE; cell = cell + 1u) {
            data[cells + 2u * cell] = c.t[cell];
            data[cells + 2u * cell + 1u] = c.radiance[cell];
        }
        data[at] = c.mean;
        data[at + 1u] = cos2 * cos2;
    }
}

// Sub-rays per pixel for the ball's coverage.
const SUBS: u32 = 16u; // (COARSE * FINE)^2

// A pixel's rays where the ball may cover it: its SUBS sub-ray directions (each coarse
// cell of the background split FINE x FINE, `sub_dir`) and the static scene behind them
// (`behind`).
struct PixelRays {
    dirs: array<vec3<f32>, SUBS>,
    bh: Behind,
}

fn pixel_rays(fr: FrameParams, sx: u32, sy: u32) -> PixelRays {
    var px: PixelRays;
    px.bh = behind(fr, sx, sy);
    let lens = undistort(fr, sx, sy);
    for (var i = 0u; i < SUBS; i = i + 1u) {
        px.dirs[i] = sub_dir(fr, lens, i);
    }
    return px;
}

// Shade of the ball seen along unit ray `dm` with the ball's centre at `c` (radius
// `radius`) and body-from-world rotation `m0`, `m1`, `m2` (rows), its world normal
// `nrm` first rotated by `spin` (the ball's rotation since the pose, as a world
// rotation applied backwards: see `unspin`). A ray that misses is taken at its point
// nearest the ball's centre (on the silhouette's rim).
fn ball_shade(dm: vec3<f32>, c: vec3<f32>, radius: f32, ball: BallGpu, spin_t: f32) -> f32 {
    let nrm = surface_normal(dm, c, radius);
    let n_body_world = unspin(nrm, ball.omega.xyz, spin_t);
    let body = vec3<f32>(
        dot3(ball.m0.xyz, n_body_world),
        dot3(ball.m1.xyz, n_body_world),
        dot3(ball.m2.xyz, n_body_world),
    );
    return lambert(ball_albedo(body), nrm);
}

// `n` rotated by -omega t (Rodrigues): with R_world_from_body(t) = Rot(omega t) R(0),
// the body coordinates of a world vector n at time t are R(0)^T Rot(-omega t) n.
// The angle |omega t| is at most MAX_SWEPT_TURN_RAD, 0.8 (layout.rs refuses a swept ball that
// turns more in half its exposure), where these series are exact in f32: with
// a = -omega t, n cos|a| + a x n sin|a|/|a| + a (a.n)(1 - cos|a|)/|a|^2.
fn unspin(n: vec3<f32>, omega: vec3<f32>, t: f32) -> vec3<f32> {
    let a = -omega * t;
    let x = dot3(a, a);
    // sin(y)/y, cos(y) and (1 - cos(y))/y^2 for y^2 = x <= 0.64, to 1e-8.
    let sinc = 1.0 - x / 6.0 * (1.0 - x / 20.0 * (1.0 - x / 42.0 * (1.0 - x / 72.0)));
    let vers = 0.5 * (1.0 - x / 12.0 * (1.0 - x / 30.0 * (1.0 - x / 56.0 * (1.0 - x / 90.0))));
    let cosy = 1.0 - x * vers;
    return n * cosy + cross(a, n) * sinc + a * (dot3(a, n) * vers);
}

// Mean radiance over the pixel with the ball (its samples over the exposure) in front of
// the static scene. Coverage: every sub-ray is tested against every sample (hidden
// where the cell's static surface is nearer). Shading: once per sample, at the centroid
// of the sub-rays that hit it (MSAA-style centroid sampling), so the texture costs one
// lookup per sample. A pixel no sub-ray of which hits the ball keeps the static radiance.
fn sampled_radiance(fr: FrameParams, sx: u32, sy: u32) -> f32 {
    let px = pixel_rays(fr, sx, sy);
    let n = fr.misc.z;
    // Sum over samples of the hidden background (radiance of the covering cells) and
    // of the ball's radiance times its coverage, in sub-ray units.
    var hidden = 0.0;
    var ball_sum = 0.0;
    var hits_total = 0u;
    for (var k = 0u; k < n; k = k + 1u) {
        let ball = balls[fr.misc.y + k];
        let c = ball.center.xyz;
        let radius = ball.center.w;
        var hits = 0u;
        var dsum = vec3<f32>(0.0);
        for (var i = 0u; i < SUBS; i = i + 1u) {
            let df = px.dirs[i];
            let b = dot3(df, c);
            // Perpendicular offset first (robust in f32 for small balls far away).
            let q = c - b * df;
            let h2 = radius * radius - dot3(q, q);
            let t = b - sqrt(max(h2, 0.0));
            let cell = i / (FINE * FINE);
            let hit = b > 0.0 && h2 >= 0.0 && t > 0.0 && t < px.bh.cell_t[cell];
            hits = hits + select(0u, 1u, hit);
            hidden = hidden + select(0.0, px.bh.cell_l[cell], hit);
            dsum = dsum + select(vec3<f32>(0.0), df, hit);
        }
        // The centroid ray of the covering sub-rays lies inside the ball's cone.
        let dm = unit3(select(c, dsum, hits > 0u));
        let shade = ball_shade(dm, c, radius, ball, 0.0);
        ball_sum = ball_sum + select(0.0, f32(hits) * shade, hits > 0u);
        hits_total = hits_total + hits;
    }
    let per_cell = f32(FINE * FINE);
    let rays = f32(SUBS) * f32(n);
    let mixed = (px.bh.bg_sum * per_cell * f32(n) - hidden + ball_sum) / rays;
    return select(px.bh.still, mixed, hits_total > 0u);
}

// The time interval (x, y) within the exposure [-half, half] (s from mid-exposure) in
// which the unit ray `d` meets a ball of radius `r` moving as c + v t, in front of the
// camera and nearer than the static surface at `limit` along the ray; y <= x: never.
// The ray meets the ball while the squared distance from the centre to the ray,
// |cp + vp t|^2 (cp, vp: the parts of c and v across the ray), is at most r^2: a
// quadratic in t. The near surface's distance along the ray is taken as linear in t
// between the interval's ends for the occlusion (the ball moves ~5 mm in an exposure).
fn swept_interval(d: vec3<f32>, c: vec3<f32>, v: vec3<f32>, r: f32, half: f32, limit: f32) -> vec2<f32> {
    let none = vec2<f32>(0.0, -1.0);
    let bc = dot3(d, c);
    let bv = dot3(d, v);
    let cp = c - bc * d;
    let vp = v - bv * d;
    let qa = dot3(vp, vp);
    let qb = dot3(cp, vp);
    let qc = dot3(cp, cp) - r * r;
    var lo = -half;
    var hi = half;
    if (qa > 0.0) {
        let disc = qb * qb - qa * qc;
        if (disc < 0.0) {
            return none;
        }
        let s = sqrt(disc);
        lo = max(lo, (-qb - s) / qa);
        hi = min(hi, (-qb + s) / qa);
    } else if (qc > 0.0) {
        return none;
    }
    if (hi <= lo) {
        return none;
    }
    // The near surface's distance along the ray at the ends.
    let da = bc + bv * lo - sqrt(max(-(qc + lo * (2.0 * qb + qa * lo)), 0.0));
    let db = bc + bv * hi - sqrt(max(-(qc + hi * (2.0 * qb + qa * hi)), 0.0));
    if (da <= 0.0 || db <= 0.0 || (da >= limit && db >= limit)) {
        return none;
    }
    if (da >= limit) {
        lo = lo + (hi - lo) * (da - limit) / (da - db);
    } else if (db >= limit) {
        hi = lo + (hi - lo) * (limit - da) / (db - da);
    }
    return vec2<f32>(lo, hi);
}

// 2-point Gauss–Legendre node on [-1, 1] (weights 1): exact for cubics, so for the
// bilinear texture along a path inside one texel.
const GL2_NODE: f32 = 0.57735026918962576;
// Most Gauss–Legendre panels of a pixel's shading over the exposure, and how many of the
// texture's texels one panel may span along the pixel's path over the ball.
const MAX_PANELS: u32 = 4u;
const TEXELS_PER_PANEL: f32 = 2.0;

// Where the swept ball lies against a pixel (`pixel_class`): it never reaches the
// pixel, it covers the pixel for the whole exposure, or it covers part of it.
const MISSES: u32 = 0u;
const COVERS: u32 = 1u;
const EDGE: u32 = 2u;

// The static scene behind a pixel: each coarse cell's distance and radiance (the
// gripper pass's inside the gripper's job, else the cache's), their sum, and the pixel's
// radiance without the ball.
struct Behind {
    cell_t: array<f32, 4>,
    cell_l: array<f32, 4>,
    bg_sum: f32,
    still: f32,
}

fn behind(fr: FrameParams, sx: u32, sy: u32) -> Behind {
    let at = cache_at(fr, sx, sy);
    let cells = cells_at(fr, sx, sy);
    let in_grip = in_grip_job(fr, sx, sy);
    let g = select(0u, grip_at(fr, sx, sy), in_grip);
    var out: Behind;
    var sum = 0.0;
    for (var cell = 0u; cell < COARSE * COARSE; cell = cell + 1u) {
        out.cell_t[cell] = select(
            data[cells + 2u * cell],
            bitcast<f32>(out_words[g + 1u + 2u * cell]),
            in_grip,
        );
        out.cell_l[cell] = select(
            data[cells + 2u * cell + 1u],
            bitcast<f32>(out_words[g + 2u + 2u * cell]),
            in_grip,
        );
        sum = sum + out.cell_l[cell];
    }
    out.bg_sum = sum;
    out.still = select(data[at], bitcast<f32>(out_words[g]), in_grip);
    return out;
}

// Sub-ray i's direction: each coarse cell of the pixel split FINE x FINE.
fn sub_dir(fr: FrameParams, lens: Lens, i: u32) -> vec3<f32> {
    let cell = i / (FINE * FINE);
    let k = i % (FINE * FINE);
    let off = coarse_offset(cell % COARSE, cell / COARSE);
    let sub = ((vec2<f32>(f32(k % FINE), f32(k / FINE)) + 0.5) / f32(FINE) - 0.5) / f32(COARSE);
    return world_dir(fr, lens.n0 + mul2(lens.jinv, (off + sub) / fr.intr.x));
}

// Whether the swept ball misses the pixel, covers all of it for the whole exposure, or
// covers part of it, decided conservatively from the centre ray alone: its least and
// greatest distances to the moving centre over the exposure (the squared distance is a
// convex quadratic in time: its greatest is at an end), against the radius less or
// plus the pixel's footprint there, and every cell's static surface behind the ball.
fn pixel_class(fr: FrameParams, lens: Lens, bh: Behind, ball: BallGpu) -> u32 {
    let c = ball.center.xyz;
    let r = ball.center.w;
    let v = ball.vel.xyz;
    let half = ball.vel.w;
    let d = world_dir(fr, lens.n0);
    let cp = c - dot3(d, c) * d;
    let vp = v - dot3(d, v) * d;
    let qa = dot3(vp, vp);
    let tmin = clamp(select(0.0, -dot3(cp, vp) / qa, qa > 0.0), -half, half);
    let nearest = length(cp + vp * tmin);
    let farthest = max(length(cp - vp * half), length(cp + vp * half));
    let far = dot3(d, c) + r + length(v) * half;
    // The sub-rays lie within 0.53 px of the centre ray; 1 px, magnified by the lens.
    let j = lens.jinv;
    let foot = far * sqrt(j.x * j.x + j.y * j.y + j.z * j.z + j.w * j.w) / fr.intr.x;
    let clear = min(min(bh.cell_t[0], bh.cell_t[1]), min(bh.cell_t[2], bh.cell_t[3])) > far;
    let inside = farthest + foot < r && clear && dot3(d, c) - length(v) * half > r;
    return select(select(EDGE, COVERS, inside), MISSES, nearest > r + foot);
}

// Mean radiance over the pixel with the ball swept over the exposure in closed form.
// Coverage: each sub-ray's time under the ball, exactly (`swept_interval`); none where
// the ball misses the pixel, all of it where it covers the pixel throughout
// (`pixel_class`). Shading: integrated over the times any sub-ray sees the ball by
// 2-point Gauss–Legendre panels, as many as the path spans texels (TEXELS_PER_PANEL
// each, at most MAX_PANELS); at each node, along the centroid of the sub-rays that see
// the ball then and weighted by how many do (the sampled method's centroid shading, at
// the nodes' times). A pixel the ball misses keeps the static radiance. The work runs in
// loops whose lengths are 0 where it is not needed, as a CPU rasteriser skips those
// when no lane of a SIMD group needs them (it does not skip either side of a branch).
fn swept_radiance(fr: FrameParams, sx: u32, sy: u32) -> f32 {
    let bh = behind(fr, sx, sy);
    let lens = undistort(fr, sx, sy);
    let ball = balls[fr.misc.y];
    let c = ball.center.xyz;
    let radius = ball.center.w;
    let v = ball.vel.xyz;
    let half = ball.vel.w;
    let kind = pixel_class(fr, lens, bh, ball);
    let edge_subs = select(0u, SUBS, kind == EDGE);
    // Each sub-ray's interval under the ball; sums over sub-rays of the time each sees
    // the ball, of that time times the hidden static radiance and times its direction.
    var dirs: array<vec3<f32>, SUBS>;
    var iv: array<vec2<f32>, SUBS>;
    var cover = 0.0;
    var hidden = 0.0;
    var dsum = vec3<f32>(0.0);
    var t_lo = half;
    var t_hi = -half;
    for (var i = 0u; i < edge_subs; i = i + 1u) {
        let cell = i / (FINE * FINE);
        dirs[i] = sub_dir(fr, lens, i);
        iv[i] = swept_interval(dirs[i], c, v, radius, half, bh.cell_t[cell]);
        let tau = max(iv[i].y - iv[i].x, 0.0);
        cover = cover + tau;
        hidden = hidden + tau * bh.cell_l[cell];
        dsum = dsum + tau * dirs[i];
        t_lo = select(t_lo, min(t_lo, iv[i].x), tau > 0.0);
        t_hi = select(t_hi, max(t_hi, iv[i].y), tau > 0.0);
    }
    let per_cell = f32(FINE * FINE);
    let exposure = 2.0 * half;
    if (kind == COVERS) {
        cover = f32(SUBS) * exposure;
        hidden = bh.bg_sum * per_cell * exposure;
        dsum = world_dir(fr, lens.n0);
        t_lo = -half;
        t_hi = half;
    }
    let seen_any = cover > 0.0;
    let dm = unit3(select(world_dir(fr, lens.n0), dsum, seen_any));
    let panels = select(0u, shading_panels(dm, ball, t_lo, t_hi), seen_any);

    let width = (t_hi - t_lo) / f32(max(panels, 1u));
    var shade = 0.0;
    var weight = 0.0;
    for (var p = 0u; p < panels; p = p + 1u) {
        let mid = t_lo + width * (f32(p) + 0.5);
        for (var side = 0u; side < 2u; side = side + 1u) {
            let t = mid + select(-0.5, 0.5, side == 1u) * width * GL2_NODE;
            // Where the ball covers the pixel throughout, every sub-ray sees it, along dm.
            var seen = select(0.0, f32(SUBS), kind == COVERS);
            var dn = select(vec3<f32>(0.0), dm, kind == COVERS);
            for (var i = 0u; i < edge_subs; i = i + 1u) {
                let on = iv[i].x <= t && t <= iv[i].y;
                seen = seen + select(0.0, 1.0, on);
                dn = dn + select(vec3<f32>(0.0), dirs[i], on);
            }
            let l = ball_shade(unit3(select(dm, dn, seen > 0.0)), c + v * t, radius, ball, t);
            shade = shade + seen * l;
            weight = weight + seen;
        }
    }
    // A coverage too brief for any node: shaded at its middle along the centroid ray
    // (in a loop of length 0 or 1, which costs nothing where no lane needs it).
    shade = shade / max(weight, 1.0);
    let brief = select(0u, 1u, seen_any && weight == 0.0);
    for (var k = 0u; k < brief; k = k + 1u) {
        let t_mid = 0.5 * (t_lo + t_hi);
        shade = ball_shade(dm, c + v * t_mid, radius, ball, t_mid);
    }
    let mixed = (bh.bg_sum * per_cell * exposure - hidden + cover * shade) / (f32(SUBS) * exposure);
    return select(bh.still, mixed, seen_any);
}

// Panels for the shading along ray `dm` from t0 to t1: the texels of the path of the
// surface point seen over the ball's texture (its rows span pi, its texels are square in
// angle), over TEXELS_PER_PANEL, in [1, MAX_PANELS]. The path's angle is at most the
// turn of the world normal there between the ends plus the spin's turn (no trigonometry).
fn shading_panels(dm: vec3<f32>, ball: BallGpu, t0: f32, t1: f32) -> u32 {
    let a = surface_normal(dm, ball.center.xyz + ball.vel.xyz * t0, ball.center.w);
    let b = surface_normal(dm, ball.center.xyz + ball.vel.xyz * t1, ball.center.w);
    let angle = length(a - b) * 1.0472 + length(ball.omega.xyz) * (t1 - t0);
    let texels = angle * f32(scene.counts.z) / PI;
    return clamp(u32(ceil(texels / TEXELS_PER_PANEL)), 1u, MAX_PANELS);
}

// The world unit normal of the surface of the ball (centre c, radius r) seen along unit
// ray dm (on the rim where dm misses).
fn surface_normal(dm: vec3<f32>, c: vec3<f32>, r: f32) -> vec3<f32> {
    let b = dot3(dm, c);
    let q = c - b * dm;
    let t = b - sqrt(max(r * r - dot3(q, q), 0.0));
    return (dm * t - c) / r;
}

// The ball pass's two methods are two entry points, not one with a branch: llvmpipe
// would run both.
@compute @workgroup_size(64)
fn ball_sampled(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let total = pass_pixels(2u);
    let stride = groups.x * 64u;
    for (var q = gid.x; q < total; q = q + stride) {
        let pix = job_pixel(q, 2u);
        let fr = frames[pix.frame];
        if (fr.blur.x == BLUR_SAMPLED) {
            out_words[fr.cache.z + pix.p] = bitcast<u32>(sampled_radiance(fr, pix.sx, pix.sy));
        }
    }
}

@compute @workgroup_size(64)
fn ball_swept(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let total = pass_pixels(2u);
    let stride = groups.x * 64u;
    for (var q = gid.x; q < total; q = q + stride) {
        let pix = job_pixel(q, 2u);
        let fr = frames[pix.frame];
        if (fr.blur.x == BLUR_SWEPT) {
            out_words[fr.cache.z + pix.p] = bitcast<u32>(swept_radiance(fr, pix.sx, pix.sy));
        }
    }
}

fn pixel_value(fr: FrameParams, sx: u32, sy: u32) -> u32 {
    let at = cache_at(fr, sx, sy);
    let cos4 = data[at + 1u];
    // Inside the ball job: the ball pass's radiance (no branch: see the top).
    let bx = sx - fr.ball_job.x;
    let by = sy - fr.ball_job.y;
    let inside = bx < fr.ball_job.z && by < fr.ball_job.w;
    let bi = select(0u, fr.cache.z + by * fr.ball_job.z + bx, inside);
    // Else inside the gripper's job: the gripper pass's radiance.
    let in_grip = in_grip_job(fr, sx, sy);
    let gi = select(0u, grip_at(fr, sx, sy), in_grip);
    let still = select(data[at], bitcast<f32>(out_words[gi]), in_grip);
    let radiance = select(still, bitcast<f32>(out_words[bi]), inside);
    // cos^4 vignetting of the pixel centre's ray.
    let vig = 1.0 - fr.dist1.y * (1.0 - cos4);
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
    let fr = frames[gid.y];
    let word = gid.x;
    if (word >= fr.misc.w) {
        return;
    }
    let width = fr.roi.z;
    let n_pix = width * fr.roi.w;
    // One division per word: the ROI pixel of the word's first byte, then step along.
    let first = word * 4u;
    var ly = first / width;
    var lx = first - ly * width;
    var packed = 0u;
    for (var k = 0u; k < 4u; k = k + 1u) {
        if (first + k < n_pix) {
            packed = packed | (pixel_value(fr, fr.roi.x + lx, fr.roi.y + ly) << (8u * k));
        }
        lx = lx + 1u;
        if (lx == width) {
            lx = 0u;
            ly = ly + 1u;
        }
    }
    out_words[fr.misc.x + word] = packed;
}
