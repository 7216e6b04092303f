//! Image densities for the sampler: a mapped f32 pixel grid with its max/sum pyramid.

use std::io::{BufRead, Cursor, Seek};
use std::path::Path;

use rayon::prelude::*;

use super::field::{Density, Rect};
use super::mapping::{DensityMapping, Luminance};
use super::mip::{MipPyramid, PixelRect};
use super::{DensityError, ImageLimits};
use crate::DVec2;
use crate::points::Domain;

/// A density given per pixel (piecewise constant), on the image domain of
/// [`Domain::for_image`] (y up, row 0 at the top), with a [`MipPyramid`] for O(1) bounds.
///
/// Invariants: at least one pixel; every value finite, ≥ 0. `max_over` is exact-conservative
/// (the maximum over every pixel a rectangle touches, rounded up to a block of pyramid texels).
#[derive(Clone, Debug, PartialEq)]
pub struct ImageDensity {
    domain: Domain,
    /// Pixels per domain unit, M = max(W, H).
    scale: f64,
    mip: MipPyramid,
    /// The pixels again in 8×8 blocks, rows counted **up** from the bottom (block-major, then
    /// row-major inside a block; the grid padded with zeros to whole blocks): the point
    /// lookups of a sampler touch 2D neighbourhoods, which then share cache lines.
    blocks: Vec<f32>,
    /// Blocks per block row.
    blocks_wide: usize,
    /// The last column and row (W − 1, H − 1): where a point on the domain's far edge after
    /// rounding is read. Stored, not derived per read: `width() - 1` in usize per read cost
    /// 381.8 M instructions against 371.9 M (camera, 2·10⁵ points with `blue`, callgrind).
    last: [u32; 2],
}

/// Side of the lookup blocks of [`ImageDensity`], pixels.
const BLOCK: usize = 8;

/// Decodes an image file into luminance Y ∈ [0, 1] per pixel (row 0 at the top), alpha
/// composited over white. Any format and depth the `image` crate reads; decoder limits
/// from `limits` (the error names the limit).
pub fn load_luminance(
    path: &Path,
    luminance: Luminance,
    limits: ImageLimits,
) -> Result<(usize, usize, Vec<f32>), DensityError> {
    let source = path.display().to_string();
    let reader = image::ImageReader::open(path)
        .map_err(|e| image_error(&source, format!("cannot open image: {e}")))?;
    decode_luminance(reader, &source, luminance, limits)
}

/// [`load_luminance`] of an encoded image held in memory (e.g. one embedded in a binary);
/// the format is guessed from the bytes, errors name the source "in-memory image".
pub fn load_luminance_bytes(
    bytes: &[u8],
    luminance: Luminance,
    limits: ImageLimits,
) -> Result<(usize, usize, Vec<f32>), DensityError> {
    decode_luminance(image::ImageReader::new(Cursor::new(bytes)), IN_MEMORY, luminance, limits)
}

/// How errors name an image decoded from bytes.
const IN_MEMORY: &str = "in-memory image";

fn image_error(source: &str, message: String) -> DensityError {
    DensityError::Image { path: source.to_string(), message }
}

/// The decoding shared by [`load_luminance`] and [`load_luminance_bytes`]; `source` names the
/// image in errors.
fn decode_luminance<R: BufRead + Seek>(
    reader: image::ImageReader<R>,
    source: &str,
    luminance: Luminance,
    limits: ImageLimits,
) -> Result<(usize, usize, Vec<f32>), DensityError> {
    let err = |message: String| image_error(source, message);
    let mut reader = reader.with_guessed_format().map_err(|e| err(format!("cannot read image: {e}")))?;
    let mut lim = image::Limits::default();
    lim.max_image_width = Some(limits.max_side);
    lim.max_image_height = Some(limits.max_side);
    lim.max_alloc = Some(limits.max_alloc);
    reader.limits(lim);
    let img = reader.decode().map_err(|e| {
        err(format!(
            "cannot decode image: {e} (limits: {} pixels a side, {} MiB of decoder memory)",
            limits.max_side,
            limits.max_alloc >> 20
        ))
    })?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w == 0 || h == 0 {
        return Err(err(format!("image has no pixels ({w}×{h})")));
    }
    Ok((w, h, luminance_of(img, luminance)))
}

/// The luminance of one pixel of 16-bit RGBA, alpha composited over white.
#[inline]
fn pixel_luminance(px: [u16; 4], luminance: Luminance) -> f32 {
    let [r, g, b, a] = px.map(|c| f64::from(c) / 65535.0);
    let y = a * luminance.of_rgb(r, g, b) + (1.0 - a);
    y.clamp(0.0, 1.0) as f32
}

/// Every pixel's [`pixel_luminance`], row-major. The 8-bit layouts are read as they are
/// (each channel c as the 16-bit c·257 that [`DynamicImage::into_rgba16`] makes of it, so
/// the same values; grey through a table of its 256 levels), in parallel rows; any other
/// through `into_rgba16`.
fn luminance_of(img: image::DynamicImage, luminance: Luminance) -> Vec<f32> {
    use image::DynamicImage;
    use rayon::prelude::*;
    let wide = |c: u8| u16::from(c) * 257;
    let map = |raw: &[u8], channels: usize, pixel: &(dyn Fn(&[u8]) -> f32 + Sync)| -> Vec<f32> {
        let mut out = vec![0.0f32; raw.len() / channels];
        out.par_chunks_mut(4096).zip(raw.par_chunks(4096 * channels)).for_each(|(out, raw)| {
            out.iter_mut().zip(raw.chunks_exact(channels)).for_each(|(o, p)| *o = pixel(p))
        });
        out
    };
    match &img {
        DynamicImage::ImageLuma8(grey) => {
            let table: Vec<f32> =
                (0..=255u8).map(|c| pixel_luminance([wide(c), wide(c), wide(c), 65535], luminance)).collect();
            map(grey.as_raw(), 1, &|p| table[usize::from(p[0])])
        }
        DynamicImage::ImageLumaA8(grey) => map(grey.as_raw(), 2, &|p| {
            pixel_luminance([wide(p[0]), wide(p[0]), wide(p[0]), wide(p[1])], luminance)
        }),
        DynamicImage::ImageRgb8(rgb) => {
            map(rgb.as_raw(), 3, &|p| pixel_luminance([wide(p[0]), wide(p[1]), wide(p[2]), 65535], luminance))
        }
        DynamicImage::ImageRgba8(rgba) => map(rgba.as_raw(), 4, &|p| {
            pixel_luminance([wide(p[0]), wide(p[1]), wide(p[2]), wide(p[3])], luminance)
        }),
        _ => img.into_rgba16().pixels().map(|px| pixel_luminance(px.0, luminance)).collect(),
    }
}

/// Validates `mapping`, the error naming the image `source` and the parameter.
fn validated(mapping: &DensityMapping, source: &str) -> Result<(), DensityError> {
    mapping.validate().map_err(|e| image_error(source, e.to_string()))
}

impl ImageDensity {
    /// Loads an image and maps it ([`DensityMapping`], validated first): blur (if any) on the
    /// luminance, then the per-pixel mapping.
    pub fn load(
        path: &Path,
        mapping: &DensityMapping,
        limits: ImageLimits,
    ) -> Result<ImageDensity, DensityError> {
        validated(mapping, &path.display().to_string())?;
        let (w, h, y) = load_luminance(path, mapping.luminance, limits)?;
        ImageDensity::from_luminance(w, h, y, mapping)
    }

    /// [`ImageDensity::load`] of an encoded image held in memory ([`load_luminance_bytes`]).
    pub fn from_bytes(
        bytes: &[u8],
        mapping: &DensityMapping,
        limits: ImageLimits,
    ) -> Result<ImageDensity, DensityError> {
        validated(mapping, IN_MEMORY)?;
        let (w, h, y) = load_luminance_bytes(bytes, mapping.luminance, limits)?;
        ImageDensity::from_luminance(w, h, y, mapping)
    }

    /// Maps a luminance grid (Y ∈ [0, 1], row 0 at the top) through `mapping`.
    pub fn from_luminance(
        width: usize,
        height: usize,
        mut luminance: Vec<f32>,
        mapping: &DensityMapping,
    ) -> Result<ImageDensity, DensityError> {
        if width == 0 || height == 0 {
            return Err(DensityError::Empty { width, height });
        }
        if luminance.len() != width * height {
            return Err(DensityError::SizeMismatch { width, height, got: luminance.len() });
        }
        if mapping.blur_px > 0.0 {
            let buf = image::ImageBuffer::<image::Luma<f32>, Vec<f32>>::from_raw(
                width as u32,
                height as u32,
                luminance,
            )
            .ok_or(DensityError::Empty { width, height })?;
            luminance = image::imageops::blur(&buf, mapping.blur_px as f32).into_raw();
        }
        // Per pixel, so the result is the same on any number of threads.
        let values = luminance.par_iter().map(|&y| mapping.map(f64::from(y)) as f32).collect();
        ImageDensity::from_values(width, height, values)
    }

    /// A density from per-pixel values (row 0 at the top), checked finite and ≥ 0.
    pub fn from_values(width: usize, height: usize, values: Vec<f32>) -> Result<ImageDensity, DensityError> {
        super::grid::check_grid(width, height, &values)?;
        let blocks_wide = width.div_ceil(BLOCK);
        let mut blocks = vec![0f32; blocks_wide * height.div_ceil(BLOCK) * BLOCK * BLOCK];
        for (row, line) in values.chunks_exact(width).enumerate() {
            let up = height - 1 - row;
            for (col, &v) in line.iter().enumerate() {
                blocks[block_index(blocks_wide, col, up)] = v;
            }
        }
        Ok(ImageDensity {
            domain: Domain::for_image(width, height),
            scale: width.max(height) as f64,
            mip: MipPyramid::new(width, height, values),
            blocks,
            blocks_wide,
            last: [width as u32 - 1, height as u32 - 1],
        })
    }

    /// A W×H raster of `f` at the pixel centres of [`Domain::for_image`]; a NaN, infinite or
    /// negative value is an error naming the pixel.
    pub fn from_fn(
        width: usize,
        height: usize,
        f: impl Fn(DVec2) -> f64,
    ) -> Result<ImageDensity, DensityError> {
        let domain = Domain::for_image(width, height);
        let mut values = Vec::with_capacity(width * height);
        for row in 0..height {
            for col in 0..width {
                let v = f(domain.pixel_center(col, row, width, height));
                if !(v.is_finite() && v >= 0.0) {
                    return Err(DensityError::BadValue { col, row, value: v });
                }
                values.push(v as f32);
            }
        }
        ImageDensity::from_values(width, height, values)
    }

    /// Width in pixels.
    #[inline]
    pub fn width(&self) -> usize {
        self.mip.width()
    }

    /// Height in pixels.
    #[inline]
    pub fn height(&self) -> usize {
        self.mip.height()
    }

    /// The pyramid.
    pub fn mip(&self) -> &MipPyramid {
        &self.mip
    }

    /// Largest pixel value.
    pub fn max_value(&self) -> f64 {
        f64::from(self.mip.global_max())
    }

    fn pixel_rect(&self, r: &Rect) -> PixelRect {
        let h = self.height() as f64;
        PixelRect {
            x0: r.min.x * self.scale,
            x1: r.max.x * self.scale,
            y0: h - r.max.y * self.scale,
            y1: h - r.min.y * self.scale,
        }
    }
}

impl Density for ImageDensity {
    fn domain(&self) -> Domain {
        self.domain
    }

    /// The sampler's hottest call (once per child of every emitting tile): no calls inside,
    /// and the pixel found through u32 (inside the domain p·M ∈ [0, W] × [0, H], W and H
    /// below 2³², see `from_values`), whose saturating conversion is cheaper than usize's.
    #[inline(always)]
    fn value(&self, p: DVec2) -> f64 {
        if !self.domain.contains(p) {
            return 0.0;
        }
        let col = ((p.x * self.scale) as u32).min(self.last[0]) as usize;
        let up = ((p.y * self.scale) as u32).min(self.last[1]) as usize;
        f64::from(self.blocks[block_index(self.blocks_wide, col, up)])
    }

    fn max_over(&self, r: &Rect) -> f64 {
        f64::from(self.mip.max_over(&self.pixel_rect(r)))
    }

    fn mean_over(&self, r: &Rect) -> f64 {
        self.mip.mean_over(&self.pixel_rect(r))
    }

    fn min_over(&self, r: &Rect) -> f64 {
        if !r.lies_in(self.domain) {
            return 0.0;
        }
        f64::from(self.mip.min_over(&self.pixel_rect(r)))
    }

    fn integral(&self) -> f64 {
        self.mip.global_sum() / (self.scale * self.scale)
    }

    /// Every pixel the same (a blank page, a flat image): the pyramid's extremes agree.
    fn uniform_value(&self) -> Option<f64> {
        let (lo, hi) = (self.mip.global_min(), self.mip.global_max());
        (lo == hi).then_some(f64::from(hi))
    }
}

/// Index of pixel (col, up) in the blocked layout.
#[inline]
fn block_index(blocks_wide: usize, col: usize, up: usize) -> usize {
    ((up / BLOCK) * blocks_wide + col / BLOCK) * (BLOCK * BLOCK) + (up % BLOCK) * BLOCK + col % BLOCK
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 8-bit layouts read directly give the luminance of the generic 16-bit path, bit for
    /// bit, for both luminance models (random pixels, alpha included); control: a pixel
    /// changed changes the values.
    #[test]
    fn direct_8_bit_luminance_is_the_16_bit_path_s() {
        use image::{DynamicImage, ImageBuffer};
        let mut state = 3u64;
        let mut bytes = |n: usize| -> Vec<u8> {
            (0..n)
                .map(|_| {
                    state = crate::seed::splitmix64(state);
                    (state >> 56) as u8
                })
                .collect()
        };
        let (w, h) = (67u32, 41u32);
        let n = (w * h) as usize;
        let images = [
            DynamicImage::ImageLuma8(ImageBuffer::from_raw(w, h, bytes(n)).unwrap()),
            DynamicImage::ImageLumaA8(ImageBuffer::from_raw(w, h, bytes(2 * n)).unwrap()),
            DynamicImage::ImageRgb8(ImageBuffer::from_raw(w, h, bytes(3 * n)).unwrap()),
            DynamicImage::ImageRgba8(ImageBuffer::from_raw(w, h, bytes(4 * n)).unwrap()),
        ];
        for luminance in [Luminance::Srgb, Luminance::Linear] {
            for img in &images {
                let generic: Vec<f32> =
                    img.to_rgba16().pixels().map(|px| pixel_luminance(px.0, luminance)).collect();
                let direct = luminance_of(img.clone(), luminance);
                assert!(
                    direct.iter().zip(&generic).all(|(a, b)| a.to_bits() == b.to_bits()) && direct.len() == n,
                    "{:?} {luminance:?}",
                    img.color()
                );
            }
        }
        let mut other = images[2].to_rgb8();
        other.get_pixel_mut(5, 7).0[1] ^= 0x40;
        let changed = luminance_of(DynamicImage::ImageRgb8(other), Luminance::Srgb);
        assert_ne!(changed, luminance_of(images[2].clone(), Luminance::Srgb));
    }

    /// A side of 2³² pixels is refused before anything is allocated (pixels are found
    /// through u32); a grid whose sides fit is built (control), and reads its far corner at
    /// the last pixel.
    #[test]
    fn sides_beyond_u32_are_refused() {
        let e = ImageDensity::from_values(1 << 32, 1, Vec::new()).expect_err("too large");
        assert!(matches!(e, DensityError::TooLarge { width: 4_294_967_296, height: 1 }), "{e}");
        assert!(e.to_string().contains("4294967296×1"), "{e}");
        let d = ImageDensity::from_values(3, 2, vec![0.0, 0.0, 7.0, 0.0, 0.0, 0.0]).expect("control");
        let corner = DVec2::new(d.domain().width.next_down(), d.domain().height.next_down());
        assert_eq!(d.value(corner), 7.0);
    }

    #[test]
    fn values_bounds_and_integral_follow_the_domain_convention() {
        // 4×2 image: top row dark (1), bottom row white (0) except one grey pixel.
        let d = ImageDensity::from_values(4, 2, vec![1.0, 1.0, 1.0, 1.0, 0.0, 0.5, 0.0, 0.0]).unwrap();
        assert_eq!(d.domain(), Domain { width: 1.0, height: 0.5 });
        // y up: the top row is y ∈ [0.25, 0.5).
        assert_eq!(d.value(DVec2::new(0.1, 0.4)), 1.0);
        assert_eq!(d.value(DVec2::new(0.3, 0.1)), 0.5);
        assert_eq!(d.value(DVec2::new(0.9, 0.1)), 0.0);
        assert_eq!(d.value(DVec2::new(1.5, 0.1)), 0.0);
        let bottom = Rect::new(DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.2));
        assert_eq!(d.max_over(&bottom), 0.5);
        assert!((d.mean_over(&bottom) - 0.125).abs() < 1e-9);
        assert!((d.integral() - 4.5 / 16.0).abs() < 1e-9);
        let outside = Rect::new(DVec2::new(2.0, 2.0), DVec2::new(3.0, 3.0));
        assert_eq!(d.max_over(&outside), 0.0);
    }

    /// A flat image is uniform (its value everywhere); one pixel off makes it not.
    #[test]
    fn a_flat_image_reports_its_uniform_value() {
        let flat = ImageDensity::from_values(5, 3, vec![0.25; 15]).unwrap();
        assert_eq!(flat.uniform_value(), Some(0.25));
        assert_eq!(flat.value(DVec2::new(0.7, 0.3)), 0.25);
        let mut values = vec![0.25; 15];
        values[7] = 0.5;
        assert_eq!(ImageDensity::from_values(5, 3, values).unwrap().uniform_value(), None);
    }

    #[test]
    fn bad_values_are_refused_with_their_pixel() {
        assert!(matches!(
            ImageDensity::from_values(2, 1, vec![0.0, f32::NAN]),
            Err(DensityError::BadValue { col: 1, row: 0, .. })
        ));
        assert!(matches!(ImageDensity::from_values(0, 3, vec![]), Err(DensityError::Empty { .. })));
        let nan = ImageDensity::from_fn(3, 3, |p| if p.x > 0.5 { f64::INFINITY } else { 1.0 });
        assert!(matches!(nan, Err(DensityError::BadValue { col: 2, .. })));
    }

    #[test]
    fn images_load_with_mapping_and_blur() {
        let dir = tempfile_dir();
        let path = dir.join("half.png");
        let img = image::GrayImage::from_fn(8, 8, |x, _| image::Luma([if x < 4 { 0 } else { 255 }]));
        img.save(&path).unwrap();
        let d = ImageDensity::load(&path, &DensityMapping::default(), ImageLimits::default()).unwrap();
        assert_eq!(d.value(DVec2::new(0.1, 0.5)), 1.0);
        assert_eq!(d.value(DVec2::new(0.9, 0.5)), 0.0);
        let inv = ImageDensity::load(
            &path,
            &DensityMapping { invert: true, ..Default::default() },
            ImageLimits::default(),
        )
        .unwrap();
        assert_eq!(inv.value(DVec2::new(0.9, 0.5)), 1.0);
        let blurred = ImageDensity::load(
            &path,
            &DensityMapping { blur_px: 1.5, ..Default::default() },
            ImageLimits::default(),
        )
        .unwrap();
        let edge = blurred.value(DVec2::new(0.55, 0.5));
        assert!(edge > 0.05 && edge < 0.95, "blur softens the edge: {edge}");
        let bad = ImageDensity::load(
            &path,
            &DensityMapping { gamma: -1.0, ..Default::default() },
            ImageLimits::default(),
        );
        assert!(bad.unwrap_err().to_string().contains("gamma"));
        let tiny = ImageLimits { max_side: 4, ..ImageLimits::default() };
        let e = ImageDensity::load(&path, &DensityMapping::default(), tiny).unwrap_err().to_string();
        assert!(e.contains("4 pixels a side"), "{e}");
        std::fs::write(dir.join("empty.png"), b"").unwrap();
        assert!(
            ImageDensity::load(&dir.join("empty.png"), &DensityMapping::default(), ImageLimits::default())
                .is_err()
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bytes_load_like_files() {
        let dir = tempfile_dir().join("bytes");
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("ramp.png");
        let img = image::GrayImage::from_fn(16, 8, |x, _| image::Luma([(x * 16) as u8]));
        img.save(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let mapping = DensityMapping { gamma: 2.0, ..Default::default() };
        let from_file = ImageDensity::load(&path, &mapping, ImageLimits::default()).unwrap();
        let from_bytes = ImageDensity::from_bytes(&bytes, &mapping, ImageLimits::default()).unwrap();
        assert_eq!(from_file, from_bytes);
        let e = ImageDensity::from_bytes(&bytes[..40], &mapping, ImageLimits::default()).unwrap_err();
        assert!(e.to_string().starts_with("in-memory image: cannot decode"), "{e}");
        let e = ImageDensity::from_bytes(b"", &mapping, ImageLimits::default()).unwrap_err();
        assert!(e.to_string().contains("in-memory image"), "{e}");
        let bad = DensityMapping { gamma: 0.0, ..Default::default() };
        let e = ImageDensity::from_bytes(&bytes, &bad, ImageLimits::default()).unwrap_err();
        assert!(e.to_string().contains("gamma"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// 8- and 16-bit, grey, RGB and RGBA files decode to the same luminance; transparent
    /// pixels are white (no density); linear luminance darkens mid-grey.
    #[test]
    fn depths_channels_and_alpha_decode_alike() {
        let dir = tempfile_dir().join("formats");
        std::fs::create_dir_all(&dir).unwrap();
        let grey8 = image::GrayImage::from_fn(2, 1, |x, _| image::Luma([if x == 0 { 0 } else { 128 }]));
        let grey16 = image::ImageBuffer::<image::Luma<u16>, _>::from_fn(2, 1, |x, _| {
            image::Luma([if x == 0 { 0 } else { 32896 }])
        });
        let rgb16 = image::ImageBuffer::<image::Rgb<u16>, _>::from_fn(2, 1, |x, _| {
            image::Rgb(if x == 0 { [0; 3] } else { [32896; 3] })
        });
        let rgba8 = image::RgbaImage::from_fn(3, 1, |x, _| match x {
            0 => image::Rgba([0, 0, 0, 255]),
            1 => image::Rgba([128, 128, 128, 255]),
            _ => image::Rgba([0, 0, 0, 0]),
        });
        grey8.save(dir.join("g8.png")).unwrap();
        grey16.save(dir.join("g16.png")).unwrap();
        rgb16.save(dir.join("rgb16.png")).unwrap();
        rgba8.save(dir.join("rgba8.png")).unwrap();
        for name in ["g8.png", "g16.png", "rgb16.png", "rgba8.png"] {
            let (w, _, y) = load_luminance(&dir.join(name), Luminance::Srgb, ImageLimits::default()).unwrap();
            assert!(y[0].abs() < 1e-6, "{name}: black is {}", y[0]);
            assert!((y[1] - 128.0 / 255.0).abs() < 1e-4, "{name}: grey is {}", y[1]);
            if w == 3 {
                assert_eq!(y[2], 1.0, "{name}: a transparent pixel is white");
            }
            let (_, _, lin) =
                load_luminance(&dir.join(name), Luminance::Linear, ImageLimits::default()).unwrap();
            assert!((lin[1] - 0.2158).abs() < 2e-3, "{name}: linear grey is {}", lin[1]);
        }
    }

    fn tempfile_dir() -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("trihex-density-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }
}
