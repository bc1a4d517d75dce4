//! Model textures decoded to 8-bit RGBA, for whoever cannot hand the bytes
//! to a decoder of its own: the viewer for KTX2 (browsers do not read it),
//! the exporter for formats glTF does not take without an extension, and
//! the tests that compare a compressed texture with its original.
//!
//! PNG (the `png` crate), WebP (`image-webp`) and KTX2 / Basis Universal
//! (`basisu`, ETC1S and UASTC transcoded to RGBA). JPEG is left to the
//! browser and to glTF viewers, which all read it.

use crate::{Error, Image};

/// Largest texture side accepted: beyond every GPU's common limit, and it
/// bounds what a hostile header can make us allocate (256 MiB of RGBA).
pub const MAX_SIDE: u32 = 8192;

/// Pixels, row by row from the top, four bytes (R, G, B, A) each.
#[derive(Clone, Debug, PartialEq)]
pub struct Rgba8 {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

/// Decodes image `index` of a model (the index only names it in errors).
pub fn decode(index: usize, image: &Image) -> Result<Rgba8, Error> {
    let err = |reason: String| Error::Image { index, reason };
    let mime = crate::import::gltf::sniff_image(&image.bytes).unwrap_or(&image.mime_type);
    match mime {
        "image/png" => png_rgba(&image.bytes),
        "image/webp" => webp_rgba(&image.bytes),
        "image/ktx2" => ktx2_rgba(&image.bytes),
        other => Err(format!("{other} images are not decoded here")),
    }
    .map_err(err)
}

/// The image as PNG or JPEG, which every glTF reader takes: other formats
/// are decoded and written again as PNG.
pub fn portable(index: usize, image: &Image) -> Result<std::borrow::Cow<'_, Image>, Error> {
    use std::borrow::Cow;
    let mime = crate::import::gltf::sniff_image(&image.bytes).unwrap_or(&image.mime_type);
    if matches!(mime, "image/png" | "image/jpeg") {
        return Ok(Cow::Borrowed(image));
    }
    let rgba = decode(index, image)?;
    Ok(Cow::Owned(Image {
        name: image.name.clone(),
        mime_type: "image/png".into(),
        bytes: encode_png(&rgba).map_err(|reason| Error::Image { index, reason })?,
    }))
}

fn encode_png(image: &Rgba8) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, image.width, image.height);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(|e| format!("PNG: {e}"))?;
    writer
        .write_image_data(&image.pixels)
        .map_err(|e| format!("PNG: {e}"))?;
    writer.finish().map_err(|e| format!("PNG: {e}"))?;
    Ok(out)
}

fn check_size(width: u32, height: u32) -> Result<(), String> {
    if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
        return Err(format!(
            "{width} × {height} pixels is outside 1..={MAX_SIDE} per side"
        ));
    }
    Ok(())
}

fn png_rgba(bytes: &[u8]) -> Result<Rgba8, String> {
    use png::{ColorType, Transformations};
    let bad = |e: png::DecodingError| format!("PNG: {e}");
    let limits = png::Limits { bytes: 1 << 29 };
    let mut dec = png::Decoder::new_with_limits(std::io::Cursor::new(bytes), limits);
    dec.set_transformations(Transformations::EXPAND | Transformations::STRIP_16);
    let (w, h) = {
        let info = dec.read_header_info().map_err(bad)?;
        (info.width, info.height)
    };
    check_size(w, h)?;
    let mut reader = dec.read_info().map_err(bad)?;
    let size = reader.output_buffer_size().ok_or("PNG: image too large")?;
    let mut buf = vec![0u8; size];
    let frame = reader.next_frame(&mut buf).map_err(bad)?;
    let expand: fn(&[u8]) -> [u8; 4] = match frame.color_type {
        ColorType::Grayscale => |p| [p[0], p[0], p[0], 255],
        ColorType::GrayscaleAlpha => |p| [p[0], p[0], p[0], p[1]],
        ColorType::Rgb => |p| [p[0], p[1], p[2], 255],
        ColorType::Rgba => |p| [p[0], p[1], p[2], p[3]],
        ColorType::Indexed => return Err("PNG: palette image was not expanded".into()),
    };
    let channels = frame.color_type.samples();
    let mut pixels = Vec::with_capacity(w as usize * h as usize * 4);
    for row in buf.chunks(frame.line_size).take(h as usize) {
        for p in row.chunks_exact(channels).take(w as usize) {
            pixels.extend_from_slice(&expand(p));
        }
    }
    Ok(Rgba8 {
        width: w,
        height: h,
        pixels,
    })
}

fn webp_rgba(bytes: &[u8]) -> Result<Rgba8, String> {
    let bad = |e: image_webp::DecodingError| format!("WebP: {e}");
    let mut dec = image_webp::WebPDecoder::new(std::io::Cursor::new(bytes)).map_err(bad)?;
    let (w, h) = dec.dimensions();
    check_size(w, h)?;
    let size = dec.output_buffer_size().ok_or("WebP: image too large")?;
    let mut buf = vec![0u8; size];
    dec.read_image(&mut buf).map_err(bad)?;
    let pixels = if dec.has_alpha() {
        buf
    } else {
        buf.chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect()
    };
    Ok(Rgba8 {
        width: w,
        height: h,
        pixels,
    })
}

fn ktx2_rgba(bytes: &[u8]) -> Result<Rgba8, String> {
    use basisu::{DecodeFlags, TargetFormat, Transcoder};
    let bad = |e: basisu::Error| format!("KTX2: {e:?}");
    let tex = Transcoder::new(bytes).map_err(bad)?;
    let (w, h) = tex.base_dimensions();
    check_size(w, h)?;
    let pixels = tex
        .transcode(0, TargetFormat::Rgba32, DecodeFlags::NONE)
        .map_err(bad)?;
    if pixels.len() != w as usize * h as usize * 4 {
        return Err(format!(
            "KTX2: level 0 transcoded to {} bytes, not {w} × {h} RGBA",
            pixels.len()
        ));
    }
    Ok(Rgba8 {
        width: w,
        height: h,
        pixels,
    })
}
