//! The background caches: per camera pose, the static scene's radiance traced once, in
//! tiles as requests first need them; which cache each request uses, where it lies in
//! the data buffer, and which of its tiles a batch still has to trace.

use super::Renderer;
use super::layout::{FrameGpu, word_index};
use crate::{FrameRequest, RenderError};

/// Side of the background cache's tiles, pixels.
pub(super) const TILE: u32 = 8;

/// Background caches (camera poses) kept beyond the current batch's.
const MAX_CACHES: usize = 4;

/// Floats per sensor pixel in a background cache (`CACHE_STRIDE` in `shader.wgsl`).
pub(super) const CACHE_STRIDE: u64 = 10;

/// What the background pass reads of a frame: the camera (pose, intrinsics, distortion,
/// sensor size), as the exact f32 bits the shader gets (the gripper is re-traced per
/// frame, not cached).
fn cache_key(fr: &FrameGpu, height: u32) -> Vec<u32> {
    let mut key: Vec<u32> = [fr.r0, fr.r1, fr.r2, fr.cam_pos, fr.intr, fr.dist0]
        .iter()
        .flatten()
        .map(|v| v.to_bits())
        .collect();
    key.extend([fr.dist1[0].to_bits(), fr.seed[2], height]);
    key
}

/// One camera's background cache: per sensor pixel (radiance, cos^4) at `offset` in the
/// data buffer, valid where its tile has been traced.
#[derive(Debug)]
pub(super) struct BgCache {
    key: Vec<u32>,
    offset: u64,
    width: u32,
    height: u32,
    valid: Vec<bool>,
    last_used: u64,
}

impl BgCache {
    fn floats(&self) -> u64 {
        CACHE_STRIDE * u64::from(self.width) * u64::from(self.height)
    }

    fn tiles_x(&self) -> u32 {
        self.width.div_ceil(TILE)
    }

    /// Marks the tiles under `roi` valid and returns the pixel rectangle
    /// `[x0, y0, width, height]` that covers those of them not yet traced.
    fn claim(&mut self, roi: catchbench_camera::Roi) -> [u32; 4] {
        if roi.width == 0 || roi.height == 0 {
            return [0; 4];
        }
        let (tx0, tx1) = (roi.x0 / TILE, (roi.x0 + roi.width - 1) / TILE);
        let (ty0, ty1) = (roi.y0 / TILE, (roi.y0 + roi.height - 1) / TILE);
        let tiles_x = self.tiles_x();
        let mut missing = [u32::MAX, u32::MAX, 0, 0];
        for ty in ty0..=ty1 {
            for tx in tx0..=tx1 {
                if !self.valid[(ty * tiles_x + tx) as usize] {
                    missing = [
                        missing[0].min(tx),
                        missing[1].min(ty),
                        missing[2].max(tx),
                        missing[3].max(ty),
                    ];
                }
            }
        }
        if missing[0] == u32::MAX {
            return [0; 4];
        }
        for ty in missing[1]..=missing[3] {
            for tx in missing[0]..=missing[2] {
                self.valid[(ty * tiles_x + tx) as usize] = true;
            }
        }
        let x0 = missing[0] * TILE;
        let y0 = missing[1] * TILE;
        let x1 = ((missing[2] + 1) * TILE).min(self.width);
        let y1 = ((missing[3] + 1) * TILE).min(self.height);
        [x0, y0, x1 - x0, y1 - y0]
    }
}

impl Renderer {
    /// Claims each frame's background job from its cache ([`Renderer::assign_caches`]):
    /// the tiles of its ROI not yet traced, written into the frame's `job` and `cache`.
    pub(super) fn claim_background_jobs(
        &mut self,
        frames: &mut [FrameGpu],
        requests: &[FrameRequest],
    ) -> Result<(), RenderError> {
        let cache_indices = self.assign_caches(frames, requests)?;
        for ((fr, req), &i) in frames.iter_mut().zip(requests).zip(&cache_indices) {
            let cache = &mut self.caches[i];
            let job = cache.claim(req.roi);
            let px = job[2] * job[3];
            // The job's height is px / width; w carries the sensor height (the cache's
            // layout, see `cells_at` in the shader).
            fr.job = [job[0], job[1], job[2], cache.height];
            fr.cache[0] = word_index(cache.offset, requests.len())?;
            fr.cache[1] = px;
            self.traced_px += u64::from(px);
        }
        Ok(())
    }

    /// Finds or makes each request's background cache (growing the data buffer, which
    /// drops all caches, when they do not fit) and returns their indices.
    fn assign_caches(
        &mut self,
        frames: &[FrameGpu],
        requests: &[FrameRequest],
    ) -> Result<Vec<usize>, RenderError> {
        self.batch += 1;
        if self.caches.len() > MAX_CACHES {
            self.caches.sort_by_key(|c| std::cmp::Reverse(c.last_used));
            self.caches.truncate(MAX_CACHES);
        }
        let tex_floats = self.texel_count.next_multiple_of(64);
        let max_bytes = self.ctx.device.limits().max_storage_buffer_binding_size;
        for _ in 0..2 {
            let mut indices = Vec::with_capacity(frames.len());
            for (fr, req) in frames.iter().zip(requests) {
                indices.push(self.cache_for(fr, req, tex_floats));
            }
            let end = self.caches_end(tex_floats);
            // The buffer grows to hold every live cache (camera A's and camera B's
            // must not evict each other whenever a batch holds one camera only).
            if 4 * end <= max_bytes {
                self.ensure_capacity(0, 0, 0, 4 * end);
                return Ok(indices);
            }
            // More than the device binds: start again with only this batch's caches,
            // packed.
            self.caches.clear();
        }
        Err(RenderError::BatchTooLarge {
            frames: requests.len(),
            bytes: 4
                * CACHE_STRIDE
                * requests
                    .iter()
                    .map(|r| {
                        u64::from(r.camera.intrinsics.width_px)
                            * u64::from(r.camera.intrinsics.height_px)
                    })
                    .sum::<u64>(),
        })
    }

    /// The index of the cache of frame `fr`'s camera pose, marked used by this batch: its
    /// own where there is one, else a fresh one, in the place of the least recently used
    /// cache of the same size from an earlier batch when the caches are full, else after
    /// the last (the texture's `tex_floats` without caches).
    fn cache_for(&mut self, fr: &FrameGpu, req: &FrameRequest, tex_floats: u64) -> usize {
        let batch = self.batch;
        let (w, h) = (
            req.camera.intrinsics.width_px,
            req.camera.intrinsics.height_px,
        );
        let key = cache_key(fr, h);
        let i = if let Some(i) = self.caches.iter().position(|c| c.key == key) {
            i
        } else {
            let floats = CACHE_STRIDE * u64::from(w) * u64::from(h);
            let reuse = self
                .caches
                .iter()
                .enumerate()
                .filter(|(_, c)| c.last_used != batch && c.floats() == floats)
                // Only when full: camera A (bumped or not) and camera B (all
                // 752 x 480) would otherwise evict each other at every throw and
                // re-trace their static scenes.
                .filter(|_| self.caches.len() >= MAX_CACHES)
                .min_by_key(|(_, c)| c.last_used)
                .map(|(i, _)| i);
            let offset = match reuse {
                Some(i) => self.caches[i].offset,
                None => self.caches_end(tex_floats),
            };
            let fresh = BgCache {
                key,
                offset,
                width: w,
                height: h,
                valid: vec![false; (w.div_ceil(TILE) * h.div_ceil(TILE)) as usize],
                last_used: batch,
            };
            match reuse {
                Some(i) => {
                    self.caches[i] = fresh;
                    i
                }
                None => {
                    self.caches.push(fresh);
                    self.caches.len() - 1
                }
            }
        };
        self.caches[i].last_used = batch;
        i
    }

    /// Where the caches end in the data buffer, floats: after the texture's `tex_floats`
    /// when there is none.
    fn caches_end(&self, tex_floats: u64) -> u64 {
        self.caches
            .iter()
            .map(|c| c.offset + c.floats())
            .max()
            .unwrap_or(tex_floats)
    }
}
