//! The same batch gives byte-identical frames, and an ROI is exactly the crop of the full
//! frame (pixels depend only on their sensor coordinates, the noise on the sensor pixel
//! index), with noise off and on.

use crate::common::ctx;
use crate::golden::paper_request;
use catchbench_camera::{Frame, Roi};
use catchbench_render::{Renderer, SceneGeometry};

fn crop(full: &Frame, roi: Roi) -> Vec<u8> {
    let w = full.roi.width as usize;
    (roi.y0..roi.y0 + roi.height)
        .flat_map(|y| {
            let start = y as usize * w + roi.x0 as usize;
            full.pixels[start..start + roi.width as usize]
                .iter()
                .copied()
        })
        .collect()
}

#[test]
fn same_batch_same_bytes_and_roi_is_crop() {
    let ctx = ctx();
    let mut renderer = Renderer::new(&ctx, &SceneGeometry::paper_like(3.0)).unwrap();
    let full_noisy = paper_request();
    let mut full_quiet = full_noisy.clone();
    full_quiet.sensor.noise = false;
    // Around the ball (projected near (375, 150)) and an odd-sized strip across the portal.
    let rois = [
        Roi {
            x0: 311,
            y0: 90,
            width: 128,
            height: 128,
        },
        Roi {
            x0: 3,
            y0: 237,
            width: 745,
            height: 5,
        },
    ];
    let mut batch = vec![full_noisy.clone(), full_quiet.clone()];
    for roi in rois {
        for base in [&full_noisy, &full_quiet] {
            let mut r = base.clone();
            r.roi = roi;
            batch.push(r);
        }
    }
    let first = renderer.render(&batch).unwrap();
    let second = renderer.render(&batch).unwrap();
    assert_eq!(first, second, "the same batch must give the same bytes");
    for (k, roi) in rois.iter().enumerate() {
        assert_eq!(
            first[2 + 2 * k].pixels,
            crop(&first[0], *roi),
            "noisy ROI {roi:?}"
        );
        assert_eq!(
            first[3 + 2 * k].pixels,
            crop(&first[1], *roi),
            "quiet ROI {roi:?}"
        );
    }
    // A fresh renderer on the same device gives the same bytes too.
    let mut other = Renderer::new(&ctx, &SceneGeometry::paper_like(3.0)).unwrap();
    assert_eq!(other.render(&batch[2..3]).unwrap()[0], first[2]);
}
