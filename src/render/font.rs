//! The font text is drawn with, on contact sheets and on the session plots: DejaVu Sans from
//! the system (Debian's `fonts-dejavu-core`, on the stock image) or the file in
//! `GLOVETWIN_FONT`, registered once with plotters as `sans-serif`. Without one, images are
//! drawn without text.

use std::sync::OnceLock;

use plotters::style::FontStyle;

/// The family the font is registered as, for plotters' text styles.
pub const FAMILY: &str = "sans-serif";

const FONT_PATHS: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// Registers a font once; whether text can be drawn.
pub fn register_font() -> bool {
    static FONT: OnceLock<bool> = OnceLock::new();
    *FONT.get_or_init(|| {
        let candidates = std::env::var("GLOVETWIN_FONT")
            .ok()
            .into_iter()
            .chain(FONT_PATHS.iter().map(|s| s.to_string()));
        for path in candidates {
            if let Ok(bytes) = std::fs::read(&path) {
                // plotters keeps fonts for the life of the process.
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font(FAMILY, FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        tracing::warn!(
            "no font found (install fonts-dejavu-core or set GLOVETWIN_FONT): plots without text"
        );
        false
    })
}
