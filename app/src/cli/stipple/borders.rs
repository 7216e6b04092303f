//! Tile borders for the SVG's `%` layer: the outlines of the level-K tiles of the tree the
//! dots were sampled from (same library, same seed), over the image's domain, so a print shows
//! which tile each dot came from. Shared by `trihex stipple --tile-borders` and the app's
//! export dialog.

use anyhow::{Context, Result, bail};
use trihex::DVec2;
use trihex::export::BorderLayer;
use trihex::points::Domain;
use trihex::tiling::outline::tile_outlines;
use trihex::tiling::traverse::tiles_per_unit_square;
use trihex::tiling::{Rect, RuleLibrary};

/// Largest estimated number of border tiles (about 150 bytes each in the SVG: 30 MB).
pub(crate) const MAX_BORDER_TILES: f64 = 200_000.0;

/// Stroke width of the borders (mm).
pub(crate) const BORDER_MM: f64 = 0.1;

/// Stroke colour of the borders.
pub(crate) const BORDER_COLOUR: &str = "#d03030";

/// The `%` layer of the level-`level` tile borders of `Root::from_seed(library, seed)`'s tree
/// over `domain` (domain units = the sampler's unit-square units). Refuses a level the
/// lattice cannot hold and one with more than [`MAX_BORDER_TILES`] tiles expected.
pub(crate) fn border_layer(
    library: &RuleLibrary,
    seed: u64,
    level: u32,
    domain: Domain,
) -> Result<BorderLayer> {
    let s = library.subdivision();
    s.check_level(level)?;
    let m = library.shapes().polyhexes().cell_count();
    let expected = tiles_per_unit_square(s.lambda(), m, level) * domain.area();
    if expected > MAX_BORDER_TILES {
        bail!(
            "about {expected:.3e} level-{level} tiles over the image, more than {MAX_BORDER_TILES:.0}; \
             choose a lower level"
        );
    }
    let region = Rect::new(DVec2::ZERO, DVec2::new(domain.width, domain.height))?;
    let loops = tile_outlines(library, seed, level, region)
        .with_context(|| format!("tile borders at level {level}"))?
        .into_iter()
        .map(|o| o.corners)
        .collect();
    Ok(BorderLayer {
        label: format!("tile borders (level {level})"),
        loops,
        colour: BORDER_COLOUR.to_string(),
        stroke_mm: BORDER_MM,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use trihex::tiling::{LibraryKey, library};

    #[test]
    fn the_layer_covers_the_domain_and_refuses_too_many_tiles() {
        let lib = library(LibraryKey::default()).unwrap();
        let domain = Domain { width: 1.0, height: 0.75 };
        let layer = border_layer(lib, 1, 2, domain).unwrap();
        // About 47 level-2 tiles per unit square, 35 over the domain, more with the edges.
        assert!((30..200).contains(&layer.loops.len()), "{} tiles", layer.loops.len());
        assert_eq!(layer.label, "tile borders (level 2)");
        let e = border_layer(lib, 1, 5, domain).unwrap_err().to_string();
        assert!(e.contains("more than 200000"), "{e}");
        assert!(border_layer(lib, 1, 40, domain).is_err());
    }
}
