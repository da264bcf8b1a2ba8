//! The strip along the bottom of a video frame: the simulated time, and per foot (in the robot
//! file's order, under its name) a bar that is lit while the foot touches the ground. Drawn
//! into the RGB pixels with a 3x5 pixel font, so that it costs nothing and looks the same on
//! every machine.

/// Every colour the strip uses (a GIF's palette must hold them).
pub const COLOURS: [[u8; 3]; 4] = [BACK, TEXT, DOWN, UP];
const BACK: [u8; 3] = [24, 26, 30];
const TEXT: [u8; 3] = [235, 235, 235];
/// A foot on the ground.
const DOWN: [u8; 3] = [90, 200, 90];
/// A foot in the air.
const UP: [u8; 3] = [70, 72, 78];

/// 3x5 glyphs, five rows of three bits (top row first, high bit left).
fn glyph(c: char) -> [u8; 5] {
    match c.to_ascii_uppercase() {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        'C' => [3, 4, 4, 4, 3],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [3, 4, 5, 5, 3],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'J' => [1, 1, 1, 5, 2],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [2, 5, 5, 5, 2],
        'P' => [6, 5, 6, 4, 4],
        'Q' => [2, 5, 5, 6, 3],
        'R' => [6, 5, 6, 5, 5],
        'S' => [3, 4, 2, 1, 6],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        'W' => [5, 5, 7, 7, 5],
        'X' => [5, 5, 2, 5, 5],
        'Y' => [5, 5, 2, 2, 2],
        'Z' => [7, 1, 2, 4, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        '_' => [0, 0, 0, 0, 7],
        '/' => [1, 1, 2, 4, 4],
        ':' => [0, 2, 0, 2, 0],
        '+' => [0, 2, 7, 2, 0],
        _ => [0; 5],
    }
}

/// Pixels of one font pixel at a frame height (2 at 360 rows).
fn scale_for(height: u32) -> u32 {
    (height / 180).clamp(1, 6)
}

/// The strip's height in rows for a frame `height` rows tall.
pub fn strip_rows(height: u32) -> u32 {
    9 * scale_for(height)
}

struct Canvas<'a> {
    rgb: &'a mut [u8],
    width: u32,
    height: u32,
}

impl Canvas<'_> {
    fn rect(&mut self, x: u32, y: u32, w: u32, h: u32, c: [u8; 3]) {
        for row in y..(y + h).min(self.height) {
            for col in x..(x + w).min(self.width) {
                let i = 3 * (row * self.width + col) as usize;
                self.rgb[i..i + 3].copy_from_slice(&c);
            }
        }
    }

    /// Writes `text` at (x, y) (top left); returns the x after it.
    fn text(&mut self, mut x: u32, y: u32, s: u32, text: &str) -> u32 {
        for ch in text.chars() {
            let g = glyph(ch);
            for (r, bits) in g.iter().enumerate() {
                for b in 0..3 {
                    if bits & (4 >> b) != 0 {
                        self.rect(x + b * s, y + r as u32 * s, s, s, TEXT);
                    }
                }
            }
            x += 4 * s;
        }
        x
    }
}

/// Draws the strip over the bottom rows of `rgb` (`width` x `height`, RGB, top row first).
pub fn strip(rgb: &mut [u8], width: u32, height: u32, t: f64, feet: &[String], down: &[bool]) {
    let s = scale_for(height);
    let rows = strip_rows(height);
    if rows >= height || (rgb.len() as u64) < 3 * width as u64 * height as u64 {
        return;
    }
    let top = height - rows;
    let mut c = Canvas { rgb, width, height };
    c.rect(0, top, width, rows, BACK);
    let y = top + 2 * s;
    let mut x = c.text(3 * s, y, s, &format!("T {t:6.2} S"));
    x += 4 * s;
    for (k, foot) in feet.iter().enumerate() {
        let label: String = foot.chars().take(5).collect();
        x = c.text(x, y, s, &label) + s;
        let on = down.get(k).copied().unwrap_or(false);
        c.rect(x, y, 6 * s, 5 * s, if on { DOWN } else { UP });
        x += 10 * s;
        if x >= width {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_strip_lights_the_feet_that_are_down() {
        let (w, h) = (200, 90);
        let mut rgb = vec![0u8; 3 * w * h];
        let feet = ["A".to_string(), "B".to_string()];
        strip(&mut rgb, w as u32, h as u32, 1.5, &feet, &[true, false]);
        let px = |x: usize, y: usize| {
            [
                rgb[3 * (y * w + x)],
                rgb[3 * (y * w + x) + 1],
                rgb[3 * (y * w + x) + 2],
            ]
        };
        let rows: Vec<[u8; 3]> = (0..w).map(|x| px(x, h - 5)).collect();
        assert!(rows.contains(&DOWN) && rows.contains(&UP) && rows.contains(&TEXT));
        // Above the strip nothing is drawn.
        assert!((0..w).all(|x| px(x, 0) == [0, 0, 0]));
    }
}
