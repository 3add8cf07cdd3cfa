//! Binary PGM (P5) reading and writing for recorded frames.

use std::path::Path;

use crate::error::VisionError;

/// Largest width or height accepted, px (far above any camera of the bench; guards
/// against absurd headers allocating gigabytes).
pub const MAX_PGM_SIDE_PX: u32 = 1 << 15;

fn pgm_err(path: &Path, reason: impl Into<String>) -> VisionError {
    VisionError::Pgm {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Reads the next header token (skipping whitespace and `#` comments) from `data` at
/// `*pos`.
fn token<'a>(data: &'a [u8], pos: &mut usize) -> Option<&'a [u8]> {
    loop {
        let &c = data.get(*pos)?;
        if c.is_ascii_whitespace() {
            *pos += 1;
        } else if c == b'#' {
            while data.get(*pos).is_some_and(|&c| c != b'\n' && c != b'\r') {
                *pos += 1;
            }
        } else {
            break;
        }
    }
    let start = *pos;
    while data
        .get(*pos)
        .is_some_and(|c| !c.is_ascii_whitespace() && *c != b'#')
    {
        *pos += 1;
    }
    data.get(start..*pos)
}

fn number(data: &[u8], pos: &mut usize, what: &str, path: &Path) -> Result<u32, VisionError> {
    let t = token(data, pos).ok_or_else(|| pgm_err(path, format!("header ends before {what}")))?;
    std::str::from_utf8(t)
        .ok()
        .filter(|s| s.bytes().all(|b| b.is_ascii_digit()))
        .and_then(|s| s.parse::<u32>().ok())
        .ok_or_else(|| {
            pgm_err(
                path,
                format!("{what} is {:?}, not a number", String::from_utf8_lossy(t)),
            )
        })
}

/// Decodes a binary PGM held in memory. `path` only names it in errors. Grey values are
/// scaled to 0–255 if `maxval < 255`.
pub fn decode_pgm(data: &[u8], path: &Path) -> Result<(Vec<u8>, u32, u32), VisionError> {
    let mut pos = 0;
    match token(data, &mut pos) {
        Some(b"P5") => {}
        Some(m) => {
            return Err(pgm_err(
                path,
                format!("magic is {:?}, not \"P5\"", String::from_utf8_lossy(m)),
            ));
        }
        None => return Err(pgm_err(path, "file is empty")),
    }
    let width = number(data, &mut pos, "width", path)?;
    let height = number(data, &mut pos, "height", path)?;
    let maxval = number(data, &mut pos, "maxval", path)?;
    if width == 0 || height == 0 || width > MAX_PGM_SIDE_PX || height > MAX_PGM_SIDE_PX {
        return Err(pgm_err(
            path,
            format!("size {width}x{height} is outside 1..={MAX_PGM_SIDE_PX}"),
        ));
    }
    if !(1..=255).contains(&maxval) {
        return Err(pgm_err(
            path,
            format!("maxval {maxval} is not in 1..=255 (16-bit PGM is not supported)"),
        ));
    }
    // Exactly one whitespace byte separates the header from the raster.
    match data.get(pos) {
        Some(c) if c.is_ascii_whitespace() => pos += 1,
        _ => return Err(pgm_err(path, "no raster after the header")),
    }
    let n = width as usize * height as usize;
    let raster = data.get(pos..).unwrap_or(&[]);
    if raster.len() < n {
        return Err(pgm_err(
            path,
            format!(
                "truncated: {width}x{height} needs {n} raster bytes, {} present",
                raster.len()
            ),
        ));
    }
    let mut pixels = raster.get(..n).unwrap_or(&[]).to_vec();
    if maxval < 255 {
        for p in &mut pixels {
            if u32::from(*p) > maxval {
                return Err(pgm_err(
                    path,
                    format!("grey value {p} exceeds maxval {maxval}"),
                ));
            }
            *p = ((u32::from(*p) * 255 + maxval / 2) / maxval) as u8;
        }
    }
    Ok((pixels, width, height))
}

/// Reads a binary PGM (P5, maxval ≤ 255): `(pixels, width, height)`, row-major.
pub fn load_grey(path: impl AsRef<Path>) -> Result<(Vec<u8>, u32, u32), VisionError> {
    let path = path.as_ref();
    let data = std::fs::read(path).map_err(|source| VisionError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode_pgm(&data, path)
}

/// Encodes `width × height` row-major grey pixels as binary PGM (maxval 255).
pub fn encode_pgm(pixels: &[u8], width: u32, height: u32) -> Result<Vec<u8>, VisionError> {
    crate::error::check_len("pixels", pixels.len(), width as usize, height as usize)?;
    let n = width as usize * height as usize;
    let mut out = format!("P5\n{width} {height}\n255\n").into_bytes();
    out.extend_from_slice(pixels.get(..n).unwrap_or(&[]));
    Ok(out)
}

/// Writes `width × height` row-major grey pixels as binary PGM.
pub fn save_grey(
    path: impl AsRef<Path>,
    pixels: &[u8],
    width: u32,
    height: u32,
) -> Result<(), VisionError> {
    let path = path.as_ref();
    let data = encode_pgm(pixels, width, height)?;
    std::fs::write(path, data).map_err(|source| VisionError::Io {
        path: path.to_path_buf(),
        source,
    })
}
