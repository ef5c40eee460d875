//! PNG encoding for outputs.

use anyhow::{Context as _, Result};
use image::{EncodableLayout, ImageBuffer, PixelWithColorType};

/// An image (grey or RGB) as PNG bytes.
pub fn png_bytes<P>(img: &ImageBuffer<P, Vec<P::Subpixel>>) -> Result<Vec<u8>>
where
    P: PixelWithColorType,
    [P::Subpixel]: EncodableLayout,
{
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .context("encoding PNG")?;
    Ok(bytes)
}
