//! The one font of the pictures: shipped bytes for PNG text, a family name
//! for SVG text. The bottom layer of `render`: it knows no other module.

use plotters::style::FontStyle;
use std::sync::Once;

/// The font shipped for text in PNG pictures (DejaVu Sans; licence in
/// `data/fonts/DejaVuSans-LICENSE.txt`). SVG text names the family instead.
pub(crate) static FONT: &[u8] = include_bytes!("../../data/fonts/DejaVuSans.ttf");
/// The font family written into SVG text.
pub const SVG_FONT: &str = "DejaVu Sans, Verdana, Arial, sans-serif";

/// Registers the shipped font with plotters (once per process).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, FONT);
    });
}
