//! Binary PGM (P5) reading and writing for recorded frames: 8-bit, and 16-bit as
//! machine-vision cameras write Mono12/Mono16 (maxval 256–65535, two bytes per sample,
//! most significant first), scaled to 8 bits for the tracker and the corner finder.

use std::path::Path;

use crate::error::VisionError;

/// A grey image as the tracker and the corner finder take it: 8 bits per pixel,
/// row-major, with the bit depth of the file it came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GreyImage {
    /// Pixels, row-major, `width * height`, 0–255.
    pub pixels: Vec<u8>,
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Bits per sample in the file (8 or 16); 16-bit samples were scaled to 8 bits as
    /// `round(v * 255 / maxval)`.
    pub source_bits: u8,
    /// Largest sample value of the file's scale (255 for 8 bits; a PGM's maxval, e.g.
    /// 4095 for Mono12; 65535 for a 16-bit PNG).
    pub maxval: u32,
}

/// `v` of a scale with largest value `maxval`, scaled to 0–255 (rounded).
pub fn scale_to_8_bits(v: u32, maxval: u32) -> u8 {
    let maxval = maxval.max(1);
    ((u64::from(v.min(maxval)) * 255 + u64::from(maxval / 2)) / u64::from(maxval)) as u8
}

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
/// scaled to 0–255 if `maxval < 255`, and 16-bit samples (`maxval > 255`) to 8 bits.
pub fn decode_pgm(data: &[u8], path: &Path) -> Result<(Vec<u8>, u32, u32), VisionError> {
    decode_pgm_image(data, path).map(|g| (g.pixels, g.width, g.height))
}

/// [`decode_pgm`], also telling the file's bit depth and maxval.
pub fn decode_pgm_image(data: &[u8], path: &Path) -> Result<GreyImage, VisionError> {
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
    if !(1..=65535).contains(&maxval) {
        return Err(pgm_err(
            path,
            format!("maxval {maxval} is not in 1..=65535"),
        ));
    }
    // Exactly one whitespace byte separates the header from the raster.
    match data.get(pos) {
        Some(c) if c.is_ascii_whitespace() => pos += 1,
        _ => return Err(pgm_err(path, "no raster after the header")),
    }
    let bytes_per_sample = if maxval > 255 { 2 } else { 1 };
    let n = width as usize * height as usize;
    let need = n * bytes_per_sample;
    let raster = data.get(pos..).unwrap_or(&[]);
    if raster.len() < need {
        return Err(pgm_err(
            path,
            format!(
                "truncated: {width}x{height} at {} bits needs {need} raster bytes, {} present",
                8 * bytes_per_sample,
                raster.len()
            ),
        ));
    }
    let raster = raster.get(..need).unwrap_or(&[]);
    let samples: Box<dyn Iterator<Item = u32>> = if bytes_per_sample == 2 {
        Box::new(
            raster
                .chunks_exact(2)
                .map(|b| u32::from(u16::from_be_bytes([b[0], b[1]]))),
        )
    } else {
        Box::new(raster.iter().map(|&b| u32::from(b)))
    };
    let mut pixels = Vec::with_capacity(n);
    for v in samples {
        if v > maxval {
            return Err(pgm_err(
                path,
                format!("grey value {v} exceeds maxval {maxval}"),
            ));
        }
        pixels.push(if maxval == 255 {
            v as u8
        } else {
            scale_to_8_bits(v, maxval)
        });
    }
    Ok(GreyImage {
        pixels,
        width,
        height,
        source_bits: 8 * bytes_per_sample as u8,
        maxval,
    })
}

/// Reads a binary PGM, 8- or 16-bit ([`decode_pgm_image`]).
pub fn load_grey_image(path: impl AsRef<Path>) -> Result<GreyImage, VisionError> {
    let path = path.as_ref();
    let data = std::fs::read(path).map_err(|source| VisionError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode_pgm_image(&data, path)
}

/// Reads a binary PGM (P5, 8- or 16-bit, scaled to 8 bits): `(pixels, width, height)`,
/// row-major.
pub fn load_grey(path: impl AsRef<Path>) -> Result<(Vec<u8>, u32, u32), VisionError> {
    load_grey_image(path).map(|g| (g.pixels, g.width, g.height))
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
