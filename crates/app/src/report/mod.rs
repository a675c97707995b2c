//! What a plan looks like: a Foxglove MCAP of the scene and the motion
//! ([`write_mcap`]), and a PNG picture of the robot, the object and the motion from
//! three sides, with a title and a legend ([`write_png`], [`write_failure_png`]).

mod mcap;
mod png;

use std::path::Path;

use nalgebra::{Isometry3, Point3};
use plotters::prelude::*;

use anyhow::Result;

pub use mcap::{
    write_failure_mcap, write_handover_mcap, write_mcap, write_sequence_failure_mcap,
    write_sequence_mcap,
};
pub use png::{
    palette, write_failure_png, write_handover_png, write_png, write_sequence_failure_png,
    write_sequence_png, WIDTH as PNG_WIDTH,
};

/// An output file that cannot be drawn or written, named as the CLI reports it.
pub(crate) fn out_err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("output: {e}")
}

/// The position of the hand's TCP at each configuration of `qs` of arm
/// `arm` of `pipeline`'s scene: the chain's tool frame carried to the hand's
/// TCP ([`goalgrasp::grasp_gen::Hand::tcp_in_tool`]; the same point for a hand
/// whose tip link is the chain's tip, 10.7 cm on for the three-finger hand
/// on the Panda's flange). What the picture and the recording draw as the tool path.
/// Configurations that are not the arm's are left out.
pub fn hand_tcp(pipeline: &goalgrasp::Pipeline, arm: usize, qs: &[&[f64]]) -> Vec<Point3<f64>> {
    let scene = pipeline.scene();
    let Some(arm) = scene.arms.get(arm) else {
        return Vec::new();
    };
    // a scene whose hand does not fit the arm is refused on load
    // (Scene::arm_worlds); the flange is the honest fallback
    let tcp_in_tool = scene
        .hand
        .tcp_in_tool(&arm.model)
        .unwrap_or_else(|_| Isometry3::identity());
    let mut d = arm.model.data();
    qs.iter()
        .filter_map(|q| arm.model.fk(&mut d, q).ok())
        .map(|p| Point3::from((p * tcp_in_tool).translation.vector))
        .collect()
}

/// The font every picture's text is drawn in (DejaVu Sans Mono, compiled in:
/// a machine without fonts draws the same picture), registered once as
/// `sans-serif`.
fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../../../assets/fonts/DejaVuSansMono.ttf");
        // a font that does not parse is a build defect: tests draw text
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// Draws a `size` (width, height) picture with `draw` and writes it to `path` as
/// PNG, whatever the path's extension (plotters' own file backend picks the
/// format by extension and fails on names without one).
///
/// # Errors
/// If drawing, encoding or writing fails.
pub fn draw_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<()>,
) -> Result<()> {
    use image::ImageEncoder as _;
    register_font();
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root)?;
        root.present().map_err(out_err)?;
    }
    let file = std::fs::File::create(path).map_err(out_err)?;
    let mut w = std::io::BufWriter::new(file);
    image::codecs::png::PngEncoder::new(&mut w)
        .write_image(&rgb, size.0, size.1, image::ColorType::Rgb8)
        .map_err(out_err)?;
    std::io::Write::flush(&mut w).map_err(out_err)?;
    Ok(())
}

/// The colour of a rejection reason, the same in the picture and the
/// recording: the hand's own checks warm, the arm's at the goal blue to violet,
/// at the start green, the moves dark.
pub fn reason_colour(reason: goalgrasp::grasp_gen::Reason) -> RGBColor {
    use goalgrasp::grasp_gen::Reason;
    match reason {
        Reason::TooWide => RGBColor(255, 160, 0),
        Reason::TooNarrow => RGBColor(255, 210, 0),
        Reason::NoContact => RGBColor(240, 110, 60),
        Reason::Slip => RGBColor(200, 160, 90),
        Reason::Palm => RGBColor(170, 110, 40),
        Reason::SeenSurface => RGBColor(200, 50, 30),
        Reason::HandCollisionGoal => RGBColor(100, 60, 220),
        Reason::HandCollisionStart => RGBColor(0, 150, 110),
        Reason::NoIkGoal => RGBColor(230, 30, 140),
        Reason::NoIkStart => RGBColor(0, 170, 220),
        Reason::NoApproachStart => RGBColor(60, 130, 40),
        Reason::NoLiftStart => RGBColor(120, 190, 40),
        Reason::NoLoweringGoal => RGBColor(150, 40, 120),
        Reason::NoRetreatGoal => RGBColor(90, 20, 160),
        Reason::CannotHold => RGBColor(120, 120, 120),
    }
}

/// Colour of object `id` of a cloud (a qualitative palette, repeating): the
/// same in every picture and recording.
pub fn object_colour(id: usize) -> RGBColor {
    const P: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let (r, g, b) = P[id % P.len()];
    RGBColor(r, g, b)
}

/// Lines of at most `width` characters, broken at spaces.
pub(crate) fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let last = lines.last_mut().expect("one line at least");
        if !last.is_empty() && last.len() + 1 + word.len() > width {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}
