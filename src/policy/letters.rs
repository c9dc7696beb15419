//! Two-dimensional letters for the paper's 2-D studies: a built-in synthetic handwritten "B",
//! and single-stroke glyphs of the Hershey script fonts (Debian's `hershey-fonts-data`), which
//! give letters with self-crossing strokes that this project did not design.
//!
//! Letters are scaled like the paper's data: about 1.5 units tall, ending at the origin (the
//! authors' notebook takes (pos − last) / 10 of the raw letter), sampled at 30 Hz.

use std::path::Path;

use super::demo::Demonstration;

/// Sampling rate of the letters, Hz (the bimanual recording rate).
pub const LETTER_RATE_HZ: f64 = 30.0;

/// Samples of the built-in B.
pub const B_SAMPLES: usize = 190;

/// A polyline resampled to `n` points equally spaced in arc length.
pub fn resample(poly: &[[f64; 2]], n: usize) -> Vec<[f64; 2]> {
    let mut cum = vec![0.0];
    for w in poly.windows(2) {
        let d = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
        cum.push(cum.last().copied().unwrap_or(0.0) + d);
    }
    let total = *cum.last().unwrap_or(&0.0);
    let mut out = Vec::with_capacity(n);
    let mut seg = 0;
    for k in 0..n {
        let s = total * k as f64 / (n.max(2) - 1) as f64;
        while seg + 2 < cum.len() && cum[seg + 1] < s {
            seg += 1;
        }
        let len = cum[seg + 1] - cum[seg];
        let u = if len > 0.0 {
            ((s - cum[seg]) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (a, b) = (poly[seg], poly[seg + 1]);
        out.push([a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]);
    }
    out
}

/// Scales a raw letter to `height` units tall and shifts it to end at the origin; timestamps at
/// [`LETTER_RATE_HZ`].
pub fn normalise(raw: &[[f64; 2]], height: f64) -> Demonstration<2> {
    let (lo, hi) = raw
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p[1]), h.max(p[1]))
        });
    let scale = if hi > lo { height / (hi - lo) } else { 1.0 };
    let last = raw.last().copied().unwrap_or([0.0, 0.0]);
    let positions = raw
        .iter()
        .map(|p| [(p[0] - last[0]) * scale, (p[1] - last[1]) * scale])
        .collect();
    let times = (0..raw.len()).map(|i| i as f64 / LETTER_RATE_HZ).collect();
    Demonstration::new(times, positions)
}

fn arc(center: [f64; 2], radius: f64, from_deg: f64, to_deg: f64, steps: usize) -> Vec<[f64; 2]> {
    (0..=steps)
        .map(|k| {
            let a = (from_deg + (to_deg - from_deg) * k as f64 / steps as f64).to_radians();
            [center[0] + radius * a.cos(), center[1] + radius * a.sin()]
        })
        .collect()
}

/// The synthetic handwritten B, written in one stroke as a person does: up the stem, the upper
/// hump clockwise back into the stem at mid-height, then out again along nearly the same line
/// for the lower hump, ending near the foot of the stem. The in- and out-strokes of the middle
/// overlap (they meet at a cusp that touches the stem), which is the ambiguity of paper §III-D.
pub fn letter_b() -> Demonstration<2> {
    // Raw units: 15 tall, as the 2Dletters data before the authors' division by 10.
    let mut poly = vec![[0.0, 0.0], [0.0, 15.0], [4.0, 15.0]];
    poly.extend(arc([4.0, 11.4], 3.6, 90.0, -90.0, 40).into_iter().skip(1));
    // Into the stem, heading left, to a cusp 0.1 from it ...
    poly.push([0.1, 7.65]);
    // ... and out again along nearly the same line (0.3 apart at most), heading right.
    poly.push([4.5, 7.5]);
    poly.extend(arc([4.5, 3.75], 3.75, 90.0, -90.0, 40).into_iter().skip(1));
    poly.push([1.0, 0.0]);
    normalise(&resample(&poly, B_SAMPLES), 1.5)
}

/// The demonstration of a 2-D study: the CSV at `path` (columns t, x, y; read by
/// [`Demonstration::read_csv`], under its caps) if given, else the built-in B; with the name
/// the manifest records.
pub fn demo_or_builtin_b(
    path: Option<&Path>,
) -> Result<(Demonstration<2>, String), super::DemoError> {
    match path {
        None => Ok((letter_b(), "builtin:B".to_owned())),
        Some(p) => Ok((Demonstration::read_csv(p)?, p.display().to_string())),
    }
}

/// Folder of Debian's `hershey-fonts-data`.
pub const HERSHEY_DIR: &str = "/usr/share/hershey-fonts";

/// Why a Hershey glyph could not be read.
#[derive(Debug, thiserror::Error)]
pub enum GlyphError {
    /// The font file cannot be read.
    #[error("{path}: {source} (install Debian's hershey-fonts-data)")]
    Font {
        /// The font file.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// No such glyph, or a truncated one, in the font.
    #[error("{path}: no usable glyph for {c:?}")]
    NoGlyph {
        /// The font file.
        path: std::path::PathBuf,
        /// The character.
        c: char,
    },
}

/// The strokes of one glyph of a Hershey `.jhf` font (y up), for ASCII character `c`.
/// The `.jhf` format: one glyph per line in ASCII order from the space, each a 5-character id,
/// a 3-character vertex count, two margin characters, then coordinate pairs as characters
/// offset from 'R', with " R" lifting the pen.
pub fn hershey_strokes(font: &Path, c: char) -> Result<Vec<Vec<[f64; 2]>>, GlyphError> {
    let text = std::fs::read_to_string(font).map_err(|source| GlyphError::Font {
        path: font.to_owned(),
        source,
    })?;
    let no_glyph = || GlyphError::NoGlyph {
        path: font.to_owned(),
        c,
    };
    let index = (c as usize).checked_sub(32).ok_or_else(no_glyph)?;
    let line = text.lines().nth(index).ok_or_else(no_glyph)?;
    let body = line.get(10..).ok_or_else(no_glyph)?;
    let bytes = body.as_bytes();
    let mut strokes = vec![Vec::new()];
    for pair in bytes.chunks(2) {
        if pair == b" R" {
            strokes.push(Vec::new());
        } else if pair.len() == 2 {
            let x = pair[0] as f64 - b'R' as f64;
            let y = -(pair[1] as f64 - b'R' as f64);
            strokes.last_mut().expect("one stroke").push([x, y]);
        }
    }
    strokes.retain(|s| s.len() >= 2);
    Ok(strokes)
}

/// The longest stroke of a Hershey glyph as a demonstration of `samples` samples.
pub fn hershey_letter(
    font: &Path,
    c: char,
    samples: usize,
) -> Result<Demonstration<2>, GlyphError> {
    let strokes = hershey_strokes(font, c)?;
    let longest = strokes
        .iter()
        .max_by(|a, b| a.len().cmp(&b.len()))
        .ok_or_else(|| GlyphError::NoGlyph {
            path: font.to_owned(),
            c,
        })?;
    Ok(normalise(&resample(longest, samples), 1.5))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn b_is_one_and_a_half_units_tall_ends_at_the_origin_and_is_evenly_sampled() {
        let b = letter_b();
        assert_eq!(b.len(), B_SAMPLES);
        let (lo, hi) = b
            .positions
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p[1]), h.max(p[1]))
            });
        assert!((hi - lo - 1.5).abs() < 1e-12);
        assert_eq!(*b.positions.last().unwrap(), [0.0, 0.0]);
        let steps: Vec<f64> = b
            .positions
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .collect();
        let (min, max) = steps
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &s| (l.min(s), h.max(s)));
        // Equal arc length; a chord straddling the hairpin of the cusp is shorter than the arc.
        assert!(min > 0.5 * max, "steps {min}..{max}");
        // The middle strokes overlap: some sample of the in-stroke has a sample of the
        // out-stroke (at least 20 samples later) within 0.03 units.
        let close_pairs = (0..b.len())
            .flat_map(|i| (i + 20..b.len()).map(move |j| (i, j)))
            .filter(|&(i, _)| b.positions[i][1] > 0.6 && b.positions[i][1] < 0.9)
            .filter(|&(i, j)| {
                let (p, q) = (b.positions[i], b.positions[j]);
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() < 0.03
            })
            .count();
        assert!(close_pairs >= 3, "{close_pairs}");
    }
}
