//! The viewer's heads-up display: lines of text in softgpu-scene's label font over a darkened
//! panel in the top-left corner of a frame (RGBA8, rows top-down).

use softgpu_scene::font::{text_mesh, text_width};

/// The window-pixel rectangle (x, y, width, height; y from the top) the HUD covers.
pub fn hud_rect(lines: &[String], width: u32, height: u32) -> (u32, u32, u32, u32) {
    let scale = hud_scale(width);
    let widest = lines.iter().map(|l| text_width(l, scale as f32) as u32).max().unwrap_or(0);
    let line_height = 9 * scale;
    let w = (widest + 2 * PAD * scale).min(width);
    let h = (lines.len() as u32 * line_height + 2 * PAD * scale).min(height);
    (0, 0, w, h)
}

/// Font pixels of padding around the text.
const PAD: u32 = 2;

/// Window pixels per font pixel: 1, or 2 from 1000 pixels wide.
fn hud_scale(width: u32) -> u32 {
    if width >= 1000 {
        2
    } else {
        1
    }
}

/// Draws `lines` over `rgba` (`width`×`height`): the panel of [`hud_rect`] at half brightness,
/// the text in light yellow.
pub fn draw_hud(rgba: &mut [u8], width: u32, height: u32, lines: &[String]) {
    let (_, _, w, h) = hud_rect(lines, width, height);
    for y in 0..h {
        for x in 0..w {
            let i = ((y * width + x) * 4) as usize;
            for c in &mut rgba[i..i + 3] {
                *c /= 3;
            }
        }
    }
    let scale = hud_scale(width);
    for (n, line) in lines.iter().enumerate() {
        // The font's meshes are in GL window coordinates (y up); draw each font pixel's quad.
        let top = PAD * scale + n as u32 * 9 * scale;
        let baseline_from_bottom = height as f32 - (top + 7 * scale) as f32;
        let mesh = text_mesh(line, (PAD * scale) as f32, baseline_from_bottom, scale as f32, [1.0; 4]);
        for quad in mesh.attributes.positions.chunks_exact(6) {
            let (x0, y0) = (quad[0][0], quad[0][1]);
            let (x1, y1) = (quad[2][0], quad[2][1]);
            fill(rgba, width, height, x0, height as f32 - y1, x1, height as f32 - y0);
        }
    }
}

/// Fills the pixels whose centres lie in [x0, x1) × [y0, y1) (y from the top) with the HUD's text colour.
fn fill(rgba: &mut [u8], width: u32, height: u32, x0: f32, y0: f32, x1: f32, y1: f32) {
    let clamp = |v: f32, max: u32| (v.round().max(0.0) as u32).min(max);
    for y in clamp(y0, height)..clamp(y1, height) {
        for x in clamp(x0, width)..clamp(x1, width) {
            let i = ((y * width + x) * 4) as usize;
            rgba[i..i + 3].copy_from_slice(&[255, 240, 160]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hud_changes_only_its_rectangle() {
        let (w, h) = (200, 100);
        let before = vec![90u8; (w * h * 4) as usize];
        let mut after = before.clone();
        let lines = vec!["SV-ZFAIL".to_string(), "12.5 MS".to_string()];
        draw_hud(&mut after, w, h, &lines);
        let (_, _, rw, rh) = hud_rect(&lines, w, h);
        assert_eq!(rw, text_width("SV-ZFAIL", 1.0) as u32 + 4);
        assert_eq!(rh, 2 * 9 + 4);
        let mut text = 0;
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 4) as usize;
                let inside = x < rw && y < rh;
                if !inside {
                    assert_eq!(&after[i..i + 4], &before[i..i + 4], "({x}, {y}) outside the HUD changed");
                } else if after[i] == 255 {
                    text += 1;
                } else {
                    assert_eq!(after[i], 30, "({x}, {y}) is neither panel nor text");
                }
            }
        }
        // One pixel per lit font pixel at scale 1.
        let lit = text_mesh("SV-ZFAIL", 0.0, 0.0, 1.0, [1.0; 4]).attributes.positions.len() / 6
            + text_mesh("12.5 MS", 0.0, 0.0, 1.0, [1.0; 4]).attributes.positions.len() / 6;
        assert_eq!(text, lit);
    }
}
