//! The one typeface of every picture: DejaVu Sans, embedded in the binary
//! (`assets/fonts/`, Bitstream Vera licence with DejaVu's changes in the
//! public domain), so text renders the same on a bare machine. System fonts
//! are never read: a PNG made here looks like one made on CI.

use resvg::usvg::fontdb;
use std::sync::Arc;

/// DejaVu Sans (Book), the TTF file's bytes.
pub const DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The family name inside [`DEJAVU_SANS`], which SVG text may also name.
pub const FAMILY: &str = "DejaVu Sans";

/// A font database holding only the embedded font, which also answers the
/// generic families (`sans-serif`, `serif`, …) the SVG writers use.
pub(super) fn database() -> Arc<fontdb::Database> {
    // Parsed once: a game's pictures may be drawn every step.
    static DATABASE: std::sync::OnceLock<Arc<fontdb::Database>> = std::sync::OnceLock::new();
    DATABASE
        .get_or_init(|| {
            let mut db = fontdb::Database::new();
            db.load_font_data(DEJAVU_SANS.to_vec());
            db.set_sans_serif_family(FAMILY);
            db.set_serif_family(FAMILY);
            db.set_monospace_family(FAMILY);
            db.set_cursive_family(FAMILY);
            db.set_fantasy_family(FAMILY);
            Arc::new(db)
        })
        .clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_is_the_named_family() {
        let db = database();
        let faces: Vec<_> = db.faces().collect();
        assert_eq!(faces.len(), 1);
        assert!(faces[0].families.iter().any(|(name, _)| name == FAMILY));
    }
}
