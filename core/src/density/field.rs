//! The density abstraction the samplers query: a non-negative function on a rectangular
//! domain, evaluated at points and bounded over rectangles.

use crate::DVec2;
use crate::points::Domain;

/// An axis-aligned rectangle [min.x, max.x] × [min.y, max.y] in domain units.
///
/// Invariant: none enforced; an inverted or NaN rectangle is empty ([`Rect::is_empty`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Lower-left corner (smallest x and y).
    pub min: DVec2,
    /// Upper-right corner.
    pub max: DVec2,
}

impl Rect {
    /// The rectangle from its corners.
    pub const fn new(min: DVec2, max: DVec2) -> Rect {
        Rect { min, max }
    }

    /// The square of half-width `radius` around `centre`.
    pub fn around(centre: DVec2, radius: f64) -> Rect {
        Rect { min: centre - DVec2::splat(radius), max: centre + DVec2::splat(radius) }
    }

    /// The whole of a domain.
    pub fn of_domain(d: Domain) -> Rect {
        Rect { min: DVec2::ZERO, max: DVec2::new(d.width, d.height) }
    }

    /// Whether it contains no point (inverted or NaN bounds).
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y)
    }

    /// Width × height (0 when empty).
    pub fn area(&self) -> f64 {
        if self.is_empty() { 0.0 } else { (self.max.x - self.min.x) * (self.max.y - self.min.y) }
    }

    /// The intersection (possibly empty).
    pub fn intersect(&self, other: &Rect) -> Rect {
        Rect { min: self.min.max(other.min), max: self.max.min(other.max) }
    }

    /// The point of the rectangle nearest `p` (`p` itself if inside).
    pub fn clamp(&self, p: DVec2) -> DVec2 {
        p.clamp(self.min, self.max)
    }

    /// Whether `p` lies inside (boundary included).
    pub fn contains(&self, p: DVec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }

    /// Whether every point of it (boundary included) lies in the half-open domain `d`.
    pub fn lies_in(&self, d: Domain) -> bool {
        d.contains(self.min) && d.contains(self.max)
    }
}

/// A density ρ ≥ 0 on a domain, in arbitrary units (samplers scale it to a requested count).
///
/// Invariants every implementation keeps: values are finite and ≥ 0; `max_over(r)` ≥ every
/// `value(p)` with p in r ∩ domain (a conservative bound, so culling never drops a sample;
/// implementations state any resolution caveat); 0 ≤ `min_over(r)` ≤ every `value(p)` with p
/// in r; `max_over` of a rectangle missing the
/// domain is 0; `mean_over(r)` is the mean over r ∩ domain (0 if empty) to the accuracy the
/// implementation states. Outside the domain the density is 0.
pub trait Density: Send + Sync {
    /// The domain [0, width) × [0, height).
    fn domain(&self) -> Domain;
    /// ρ(p) (0 outside the domain).
    fn value(&self, p: DVec2) -> f64;
    /// An upper bound of ρ over `r` ∩ domain.
    fn max_over(&self, r: &Rect) -> f64;
    /// The mean of ρ over `r` ∩ domain.
    fn mean_over(&self, r: &Rect) -> f64;
    /// A lower bound of ρ at every point of `r`, 0 if `r` is not inside the domain (points
    /// outside it have ρ = 0). It lets the sampler skip re-reading ρ where it moved a sample
    /// (a positive bound proves ρ > 0 there). The default, 0, is always valid.
    fn min_over(&self, _r: &Rect) -> f64 {
        0.0
    }
    /// ∫ρ over the domain (domain units²).
    fn integral(&self) -> f64;
    /// `Some(v)` if ρ(p) is exactly `v` at every point p of the domain (as [`Density::value`]
    /// returns it): then the sampler reads no value per child. The default, `None`, is always
    /// valid.
    fn uniform_value(&self) -> Option<f64> {
        None
    }
}
