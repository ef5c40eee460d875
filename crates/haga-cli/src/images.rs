//! PNG encoding for outputs.

use anyhow::{Context as _, Result};
use image::{GrayImage, RgbImage};

/// A grey image as PNG bytes.
pub fn png_bytes_gray(img: &GrayImage) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .context("encoding PNG")?;
    Ok(bytes)
}

/// An RGB image as PNG bytes.
pub fn png_bytes_rgb(img: &RgbImage) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut bytes),
        image::ImageFormat::Png,
    )
    .context("encoding PNG")?;
    Ok(bytes)
}
