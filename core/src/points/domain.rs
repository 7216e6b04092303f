//! The rectangle points live in.

use crate::DVec2;

/// An axis-aligned domain [0, width) × [0, height) in domain units, with max(width, height) = 1
/// for image domains and width = height = 1 for the unit square.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Extent along x.
    pub width: f64,
    /// Extent along y.
    pub height: f64,
}

impl Domain {
    /// The unit square [0, 1)².
    pub const UNIT: Domain = Domain { width: 1.0, height: 1.0 };

    /// The domain of a W×H image: [0, W/M) × [0, H/M), M = max(W, H).
    pub fn for_image(width: usize, height: usize) -> Self {
        let m = width.max(height).max(1) as f64;
        Self { width: width as f64 / m, height: height as f64 / m }
    }

    /// Whether `p` lies in [0, width) × [0, height).
    pub fn contains(&self, p: DVec2) -> bool {
        p.x >= 0.0 && p.y >= 0.0 && p.x < self.width && p.y < self.height
    }

    /// The point of [0, width) × [0, height) nearest to `p` (`p` itself inside; a point on
    /// the far edges moves just inside, to the last representable coordinate below it).
    pub fn clamp(&self, p: DVec2) -> DVec2 {
        DVec2::new(p.x.clamp(0.0, self.width.next_down()), p.y.clamp(0.0, self.height.next_down()))
    }

    /// Area in domain units².
    pub fn area(&self) -> f64 {
        self.width * self.height
    }

    /// Centre of pixel (col, row) of a W×H image on this domain (row 0 at the top).
    pub fn pixel_center(&self, col: usize, row: usize, width: usize, height: usize) -> DVec2 {
        DVec2::new(
            (col as f64 + 0.5) / width as f64 * self.width,
            (height as f64 - row as f64 - 0.5) / height as f64 * self.height,
        )
    }
}
