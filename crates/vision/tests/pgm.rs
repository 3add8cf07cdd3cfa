//! The PGM loader: a written frame reads back byte for byte, and corrupt or truncated
//! files are errors that name the file.

#![allow(clippy::unwrap_used)] // test helpers outside #[test]: a failure should panic

use catchbench_vision::pgm::{decode_pgm, decode_pgm_image};
use catchbench_vision::{VisionError, encode_pgm, load_grey, save_grey};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("catchbench-vision-pgm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn round_trip() {
    let (w, h) = (37u32, 11u32);
    let pixels: Vec<u8> = (0..w * h).map(|i| (i * 7 % 256) as u8).collect();
    let path = tmp("round.pgm");
    save_grey(&path, &pixels, w, h).unwrap();
    let (back, bw, bh) = load_grey(&path).unwrap();
    assert_eq!((bw, bh), (w, h));
    assert_eq!(back, pixels);
}

#[test]
fn header_comments_and_small_maxval() {
    let mut data = b"P5\n# a comment\n2 2 # another\n15\n".to_vec();
    data.extend_from_slice(&[0, 15, 5, 10]);
    let (px, w, h) = decode_pgm(&data, Path::new("x.pgm")).unwrap();
    assert_eq!((w, h), (2, 2));
    assert_eq!(px, vec![0, 255, 85, 170]);
}

#[test]
fn sixteen_bit_samples_are_scaled_to_8_bits() {
    // Mono12 (maxval 4095) and Mono16 (65535), most significant byte first (Netpbm).
    let mut data = b"P5\n4 1\n4095\n".to_vec();
    for v in [0u16, 4095, 2048, 16] {
        data.extend_from_slice(&v.to_be_bytes());
    }
    let g = decode_pgm_image(&data, Path::new("x.pgm")).unwrap();
    assert_eq!(
        (g.width, g.height, g.source_bits, g.maxval),
        (4, 1, 16, 4095)
    );
    // round(v * 255 / 4095): 0, 255, 127.53 -> 128, 0.996 -> 1.
    assert_eq!(g.pixels, vec![0, 255, 128, 1]);
    let mut data = b"P5\n2 1\n65535\n".to_vec();
    for v in [65535u16, 257 * 100] {
        data.extend_from_slice(&v.to_be_bytes());
    }
    let g = decode_pgm_image(&data, Path::new("y.pgm")).unwrap();
    assert_eq!(g.pixels, vec![255, 100]);
    assert_eq!(g.source_bits, 16);
}

fn pgm_error(data: &[u8]) -> String {
    let path = tmp("bad.pgm");
    std::fs::write(&path, data).unwrap();
    match load_grey(&path) {
        Err(e @ VisionError::Pgm { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("bad.pgm"), "{msg}");
            msg
        }
        other => panic!("expected a PGM error, got {other:?}"),
    }
}

#[test]
fn truncated_and_corrupt_files_are_errors() {
    let good = encode_pgm(&[1, 2, 3, 4, 5, 6], 3, 2).unwrap();
    assert!(pgm_error(&good[..good.len() - 1]).contains("truncated"));
    assert!(pgm_error(b"").contains("empty"));
    assert!(pgm_error(b"P2\n3 2\n255\n1 2 3 4 5 6").contains("magic"));
    assert!(pgm_error(b"P5\n3").contains("height"));
    assert!(pgm_error(b"P5\n3 x\n255\n").contains("not a number"));
    assert!(pgm_error(b"P5\n3 2\n65536\n").contains("maxval"));
    assert!(pgm_error(b"P5\n1 1\n0\n\x00").contains("maxval"));
    // 16 bits: two bytes per sample.
    assert!(pgm_error(b"P5\n2 1\n4095\n\x00\x01\x02").contains("truncated"));
    assert!(pgm_error(b"P5\n1 1\n4095\n\x10\x00").contains("exceeds"));
    assert!(pgm_error(b"P5\n0 2\n255\n").contains("size"));
    assert!(pgm_error(b"P5\n3 2\n255").contains("no raster"));
    assert!(pgm_error(b"P5\n1 1\n15\n\x20").contains("exceeds"));
}

#[test]
fn missing_file_is_an_io_error_naming_it() {
    let e = load_grey("/nonexistent/frame.pgm").unwrap_err();
    assert!(matches!(e, VisionError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/frame.pgm"));
}

#[test]
fn encode_checks_the_buffer() {
    assert!(matches!(
        encode_pgm(&[1, 2, 3], 2, 2),
        Err(VisionError::BufferSize { .. })
    ));
}
