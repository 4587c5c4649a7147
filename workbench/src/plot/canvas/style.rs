//! Text sizes, the palette and the styles of series (lines, dashes, markers).

use plotters::prelude::*;

/// Font family of every text element.
pub(super) const FONT: &str = "sans-serif";
/// plotters writes `font-size = size / 1.24`: sizes here are in its units.
pub(super) const TITLE_SIZE: f64 = 31.0;
pub(super) const PANEL_TITLE_SIZE: f64 = 27.0;
pub(super) const AXIS_DESC_SIZE: f64 = 26.0;
pub(super) const TICK_SIZE: f64 = 24.0;
pub(super) const LEGEND_SIZE: f64 = 24.0;
pub(super) const CAPTION_SIZE: f64 = 21.0;
/// Notes beside points and reference lines.
pub(super) const NOTE_SIZE: f64 = 20.0;

/// Colour-blind-safe colours (Okabe and Ito), black first; yellow is left out (too pale on
/// white).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 0, 0),
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

/// The colour of series number `i`.
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A marker drawn at each point of a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// A filled circle.
    Circle,
    /// A filled square.
    Square,
    /// A filled triangle.
    Triangle,
    /// A diagonal cross.
    Cross,
    /// An open circle.
    Ring,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// Its colour.
    pub colour: RGBColor,
    /// Dashed line.
    pub dashed: bool,
    /// Dash and gap lengths (px) of a dashed line: long dashes, dashes and dots tell apart
    /// lines of one colour.
    pub dash: (u32, u32),
    /// Line width in px (0: no line).
    pub width: u32,
    /// Marker at each point.
    pub marker: Option<Marker>,
}

impl Style {
    /// A solid line.
    pub fn line(colour: RGBColor) -> Style {
        Style {
            colour,
            dashed: false,
            dash: (10, 6),
            width: 3,
            marker: None,
        }
    }

    /// A dashed line.
    pub fn dashed(colour: RGBColor) -> Style {
        Style {
            dashed: true,
            width: 2,
            ..Style::line(colour)
        }
    }

    /// A dotted line (short dashes).
    pub fn dotted(colour: RGBColor) -> Style {
        Style {
            dash: (3, 5),
            ..Style::dashed(colour)
        }
    }

    /// A line of long dashes.
    pub fn long_dashed(colour: RGBColor) -> Style {
        Style {
            dash: (20, 7),
            ..Style::dashed(colour)
        }
    }

    /// This style with line width `width` px.
    pub fn thick(mut self, width: u32) -> Style {
        self.width = width;
        self
    }

    /// Markers only.
    pub fn points(colour: RGBColor, marker: Marker) -> Style {
        Style {
            colour,
            dashed: false,
            dash: (10, 6),
            width: 0,
            marker: Some(marker),
        }
    }

    /// This style with a marker at each point.
    pub fn with_marker(mut self, marker: Marker) -> Style {
        self.marker = Some(marker);
        self
    }
}
