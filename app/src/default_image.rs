//! The image `trihex stipple default` stipples, embedded in the binary so the command works
//! without any file: `resources/images/chelsea.png`, a 451×300 RGB photograph of a cat by
//! Stefan van der Walt, CC0 (from scikit-image's data; licence table in
//! `resources/images/LICENSES.md`).

/// The encoded PNG bytes of the default image.
pub const DEFAULT_IMAGE: &[u8] = include_bytes!("../../resources/images/chelsea.png");

/// How the default image is named in messages and SVG metadata.
pub const DEFAULT_IMAGE_NAME: &str = "default (chelsea.png, CC0, Stefan van der Walt)";
