//! A small display list of shapes in pixel coordinates, written out as SVG
//! text or rasterised to PNG (through plotters' bitmap backend and the `png`
//! encoder), so that both formats of a picture come from one drawing.
//! Above `raster` and `font`; below the drawings (`still`).

use super::error::{RenderError, Result};
use super::font::{SVG_FONT, register_font};
use super::raster::Raster;
use super::style::Rgb;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::fmt::Write;

/// Horizontal anchor of a text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

/// One shape; coordinates and sizes in pixels, y down.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Rect {
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        fill: Option<Rgb>,
        stroke: Option<(Rgb, f64)>,
    },
    Circle {
        cx: f64,
        cy: f64,
        r: f64,
        fill: Option<Rgb>,
        stroke: Option<(Rgb, f64)>,
    },
    /// An open polyline.
    Line {
        pts: Vec<(f64, f64)>,
        color: Rgb,
        width: f64,
    },
    /// A filled polygon.
    Polygon { pts: Vec<(f64, f64)>, fill: Rgb },
    /// Text with its vertical centre at `y`.
    Text {
        x: f64,
        y: f64,
        text: String,
        size: f64,
        color: Rgb,
        anchor: Anchor,
    },
}

/// A picture: a size, a background and shapes drawn in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    pub width: u32,
    pub height: u32,
    pub background: Rgb,
    pub shapes: Vec<Shape>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn paint(fill: Option<Rgb>, stroke: Option<(Rgb, f64)>) -> String {
    let mut s = match fill {
        Some(c) => format!(" fill=\"{}\"", c.hex()),
        None => " fill=\"none\"".to_string(),
    };
    if let Some((c, w)) = stroke {
        let _ = write!(s, " stroke=\"{}\" stroke-width=\"{w:.2}\"", c.hex());
    }
    s
}

fn points(pts: &[(f64, f64)]) -> String {
    pts.iter()
        .map(|(x, y)| format!("{x:.1},{y:.1}"))
        .collect::<Vec<_>>()
        .join(" ")
}

impl Picture {
    /// The picture as a standalone SVG document.
    pub fn to_svg(&self) -> String {
        let (w, h) = (self.width, self.height);
        let mut out = String::with_capacity(64 * self.shapes.len() + 256);
        let _ = writeln!(
            out,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"{SVG_FONT}\">"
        );
        let _ = writeln!(
            out,
            "<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"{}\"/>",
            self.background.hex()
        );
        for s in &self.shapes {
            match s {
                Shape::Rect {
                    x,
                    y,
                    w,
                    h,
                    fill,
                    stroke,
                } => {
                    let _ = writeln!(
                        out,
                        "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\"{}/>",
                        paint(*fill, *stroke)
                    );
                }
                Shape::Circle {
                    cx,
                    cy,
                    r,
                    fill,
                    stroke,
                } => {
                    let _ = writeln!(
                        out,
                        "<circle cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{r:.1}\"{}/>",
                        paint(*fill, *stroke)
                    );
                }
                Shape::Line { pts, color, width } => {
                    let _ = writeln!(
                        out,
                        "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{width:.2}\" stroke-linecap=\"round\"/>",
                        points(pts),
                        color.hex()
                    );
                }
                Shape::Polygon { pts, fill } => {
                    let _ = writeln!(
                        out,
                        "<polygon points=\"{}\" fill=\"{}\"/>",
                        points(pts),
                        fill.hex()
                    );
                }
                Shape::Text {
                    x,
                    y,
                    text,
                    size,
                    color,
                    anchor,
                } => {
                    let a = match anchor {
                        Anchor::Start => "start",
                        Anchor::Middle => "middle",
                        Anchor::End => "end",
                    };
                    let _ = writeln!(
                        out,
                        "<text x=\"{x:.1}\" y=\"{y:.1}\" font-size=\"{size:.1}\" fill=\"{}\" text-anchor=\"{a}\" dominant-baseline=\"central\">{}</text>",
                        color.hex(),
                        esc(text)
                    );
                }
            }
        }
        out.push_str("</svg>\n");
        out
    }

    /// The picture rasterised to RGB pixels (3 bytes a pixel, row-major).
    pub fn to_rgb(&self) -> Result<Vec<u8>> {
        register_font();
        let (w, h) = (self.width, self.height);
        let mut buf = vec![0u8; w as usize * h as usize * 3];
        {
            let root = Raster::new(&mut buf, (w, h)).into_drawing_area();
            let rgb = |c: Rgb| RGBColor(c.0, c.1, c.2);
            let e = |e: DrawingAreaErrorKind<_>| RenderError::Draw(e.to_string());
            root.fill(&rgb(self.background)).map_err(e)?;
            let p = |x: f64, y: f64| (x.round() as i32, y.round() as i32);
            let width = |w: f64| (w.round() as u32).max(1);
            for s in &self.shapes {
                match s {
                    Shape::Rect {
                        x,
                        y,
                        w,
                        h,
                        fill,
                        stroke,
                    } => {
                        let (a, b) = (p(*x, *y), p(x + w, y + h));
                        if let Some(c) = fill {
                            root.draw(&Rectangle::new([a, b], rgb(*c).filled()))
                                .map_err(e)?;
                        }
                        if let Some((c, sw)) = stroke {
                            root.draw(&Rectangle::new([a, b], rgb(*c).stroke_width(width(*sw))))
                                .map_err(e)?;
                        }
                    }
                    Shape::Circle {
                        cx,
                        cy,
                        r,
                        fill,
                        stroke,
                    } => {
                        let c0 = p(*cx, *cy);
                        let rr = (r.round() as i32).max(1);
                        if let Some(c) = fill {
                            root.draw(&Circle::new(c0, rr, rgb(*c).filled()))
                                .map_err(e)?;
                        }
                        if let Some((c, sw)) = stroke {
                            root.draw(&Circle::new(c0, rr, rgb(*c).stroke_width(width(*sw))))
                                .map_err(e)?;
                        }
                    }
                    Shape::Line {
                        pts,
                        color,
                        width: lw,
                    } => {
                        let pts: Vec<(i32, i32)> = pts.iter().map(|&(x, y)| p(x, y)).collect();
                        root.draw(&PathElement::new(pts, rgb(*color).stroke_width(width(*lw))))
                            .map_err(e)?;
                    }
                    Shape::Polygon { pts, fill } => {
                        let pts: Vec<(i32, i32)> = pts.iter().map(|&(x, y)| p(x, y)).collect();
                        root.draw(&Polygon::new(pts, rgb(*fill).filled()))
                            .map_err(e)?;
                    }
                    Shape::Text {
                        x,
                        y,
                        text,
                        size,
                        color,
                        anchor,
                    } => {
                        let h = match anchor {
                            Anchor::Start => HPos::Left,
                            Anchor::Middle => HPos::Center,
                            Anchor::End => HPos::Right,
                        };
                        let style = ("sans-serif", *size)
                            .into_font()
                            .color(&rgb(*color))
                            .pos(Pos::new(h, VPos::Center));
                        root.draw(&Text::new(text.clone(), p(*x, *y), style))
                            .map_err(e)?;
                    }
                }
            }
            root.present().map_err(e)?;
        }
        Ok(buf)
    }

    /// The picture as PNG bytes.
    pub fn to_png(&self) -> Result<Vec<u8>> {
        let rgb = self.to_rgb()?;
        encode_png(&rgb, self.width, self.height)
    }
}

/// Encodes RGB pixels (3 bytes a pixel) as a PNG file.
pub fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header()?;
        w.write_image_data(rgb)?;
    }
    Ok(out)
}
