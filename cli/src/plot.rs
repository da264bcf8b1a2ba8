//! `spinal plot`: pictures of traces with plotters. A [`Table`] is read from the CSV of
//! `spinal run`, `spinal sim --record` or a `spinal test` snapshot; `draw` renders time-series
//! panels, a phase portrait (`--xy a,b`) or a gait diagram (contact bars per foot, from a sim
//! record's `contact_<foot>` columns) as SVG or PNG. The text uses the DejaVu Sans font shipped
//! in `cli/assets/`, so a PNG is the same on every machine (an SVG names the font).

use plotters::coord::Shift;
use plotters::prelude::*;

/// The most rows a picture draws (a longer trace is thinned evenly).
pub const MAX_ROWS: usize = 2000;

/// Named columns of numbers (empty or unparsable fields read as NaN and are not drawn).
#[derive(Clone, Debug, Default)]
pub struct Table {
    pub names: Vec<String>,
    pub cols: Vec<Vec<f64>>,
}

impl Table {
    /// A CSV whose first line is the header; a `spinal test` snapshot (insta's `---` front
    /// matter, then the CSV) is read from its body.
    pub fn parse(text: &str) -> Result<Table, String> {
        let body = if text.starts_with("---") {
            text.split("\n---\n").nth(1).unwrap_or("")
        } else {
            text
        };
        let mut lines = body.lines().filter(|l| !l.trim().is_empty());
        let header = lines.next().ok_or("the file has no header line")?;
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        if names.iter().all(|n| n.parse::<f64>().is_ok()) {
            return Err(
                "the first line is numbers: it must name the columns (a header such as `t,x,y`)"
                    .into(),
            );
        }
        let mut cols = vec![Vec::new(); names.len()];
        for (n, l) in lines.enumerate() {
            let fields: Vec<&str> = l.split(',').collect();
            if fields.len() != names.len() {
                return Err(format!(
                    "line {}: {} fields, the header has {}",
                    n + 2,
                    fields.len(),
                    names.len()
                ));
            }
            for (c, f) in cols.iter_mut().zip(fields) {
                c.push(f.trim().parse().unwrap_or(f64::NAN));
            }
        }
        if cols.first().is_none_or(|c| c.is_empty()) {
            return Err("the file has no rows".into());
        }
        Ok(Table { names, cols }.thinned(MAX_ROWS))
    }

    /// Every k-th row, so that at most `max` remain (a picture needs no more).
    fn thinned(self, max: usize) -> Table {
        let n = self.cols[0].len();
        if n <= max {
            return self;
        }
        let k = n.div_ceil(max);
        let cols = self
            .cols
            .iter()
            .map(|c| c.iter().step_by(k).copied().collect())
            .collect();
        Table {
            names: self.names,
            cols,
        }
    }

    pub fn col(&self, name: &str) -> Result<&[f64], String> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.cols[i].as_slice())
            .ok_or_else(|| {
                format!(
                    "no column `{name}`; the columns are {}",
                    self.names.join(", ")
                )
            })
    }

    /// The time axis: `t` if present, else `step`, else the row number.
    fn time(&self) -> (String, Vec<f64>) {
        for k in ["t", "step"] {
            if let Ok(c) = self.col(k) {
                return (if k == "t" { "t (s)" } else { "step" }.into(), c.to_vec());
            }
        }
        let n = self.cols[0].len();
        ("row".into(), (0..n).map(|i| i as f64).collect())
    }
}

/// What to draw.
#[derive(Clone, Debug)]
pub enum Picture {
    /// One panel per group of columns (each group shares a y axis).
    Series(Vec<Vec<String>>),
    /// y against x.
    PhasePortrait { x: String, y: String },
    /// Contact bars per foot.
    Gait,
}

/// The default panels: every column but the time ones, an array's elements (`q[0]`, `q[1]`, …)
/// sharing a panel; at most 8 panels.
pub fn default_panels(t: &Table) -> Vec<Vec<String>> {
    let mut groups: Vec<(String, Vec<String>)> = Vec::new();
    for (n, c) in t.names.iter().zip(&t.cols) {
        // Time, contacts (the gait diagram's) and columns with no number (text) are not drawn.
        if ["t", "step"].contains(&n.as_str())
            || n.starts_with("contact_")
            || c.iter().all(|v| v.is_nan())
        {
            continue;
        }
        let base = n.split('[').next().unwrap_or(n).to_string();
        match groups.iter_mut().find(|(b, _)| *b == base) {
            Some((_, g)) => g.push(n.clone()),
            None => groups.push((base, vec![n.clone()])),
        }
    }
    groups.into_iter().take(8).map(|(_, g)| g).collect()
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

type Err = Box<dyn std::error::Error>;

fn series<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &Table,
    panels: &[Vec<String>],
) -> Result<(), Err>
where
    DB::ErrorType: 'static,
{
    let (t_name, time) = t.time();
    let (t0, t1) = range(time.iter().copied());
    let parts = area.split_evenly((panels.len().max(1), 1));
    for (k, (part, group)) in parts.iter().zip(panels).enumerate() {
        let cols: Vec<&[f64]> = group.iter().map(|n| t.col(n)).collect::<Result<_, _>>()?;
        let (y0, y1) = range(cols.iter().flat_map(|c| c.iter().copied()));
        let last = k + 1 == panels.len();
        let mut chart = ChartBuilder::on(part)
            .margin(6)
            .x_label_area_size(if last { 28 } else { 6 })
            .y_label_area_size(56)
            .build_cartesian_2d(t0..t1, y0..y1)?;
        let mut mesh = chart.configure_mesh();
        mesh.light_line_style(WHITE.mix(0.0))
            .label_style(("sans-serif", 11));
        if last {
            mesh.x_desc(t_name.as_str());
        } else {
            mesh.x_labels(0);
        }
        mesh.draw()?;
        for (i, (name, c)) in group.iter().zip(&cols).enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            let pts = time
                .iter()
                .zip(c.iter())
                .filter(|(_, y)| y.is_finite())
                .map(|(&x, &y)| (x, y));
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(1)))?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], colour));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.3))
            .label_font(("sans-serif", 11))
            .draw()?;
    }
    Ok(())
}

fn portrait<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &Table,
    x: &str,
    y: &str,
) -> Result<(), Err>
where
    DB::ErrorType: 'static,
{
    let (xs, ys) = (t.col(x)?, t.col(y)?);
    let (x0, x1) = range(xs.iter().copied());
    let (y0, y1) = range(ys.iter().copied());
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .caption(format!("{y} against {x}"), ("sans-serif", 14))
        .x_label_area_size(32)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x)
        .y_desc(y)
        .label_style(("sans-serif", 11))
        .draw()?;
    let pts = xs
        .iter()
        .zip(ys)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (a, b));
    chart.draw_series(LineSeries::new(pts, PALETTE[0].stroke_width(1)))?;
    Ok(())
}

fn gait<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, t: &Table) -> Result<(), Err>
where
    DB::ErrorType: 'static,
{
    let feet: Vec<&String> = t
        .names
        .iter()
        .filter(|n| n.starts_with("contact_"))
        .collect();
    if feet.is_empty() {
        return Err(
            "a gait diagram needs the `contact_<foot>` columns of a `spinal sim --record` file"
                .into(),
        );
    }
    let (t_name, time) = t.time();
    let (t0, t1) = range(time.iter().copied());
    let labels: Vec<String> = feet
        .iter()
        .map(|f| f.trim_start_matches("contact_").to_string())
        .collect();
    let n = feet.len();
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .caption("foot contacts (bars: on the ground)", ("sans-serif", 14))
        .x_label_area_size(32)
        .y_label_area_size(56)
        .build_cartesian_2d(t0..t1, 0.0..n as f64)?;
    let names = labels.clone();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(n * 2 + 1)
        .y_label_formatter(&move |v| {
            let k = (*v - 0.5).round();
            if (v - 0.5 - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < names.len() {
                names[names.len() - 1 - k as usize].clone()
            } else {
                String::new()
            }
        })
        .x_desc(t_name.as_str())
        .label_style(("sans-serif", 11))
        .draw()?;
    for (k, f) in feet.iter().enumerate() {
        let c = t.col(f)?;
        let row = (n - 1 - k) as f64;
        let colour = PALETTE[k % PALETTE.len()];
        let mut bars = Vec::new();
        let mut start: Option<f64> = None;
        for (i, &v) in c.iter().enumerate() {
            let on = v > 0.5;
            match (on, start) {
                (true, None) => start = Some(time[i]),
                (false, Some(s)) => {
                    bars.push((s, time[i]));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            bars.push((s, *time.last().unwrap()));
        }
        chart
            .draw_series(bars.into_iter().map(|(a, b)| {
                Rectangle::new([(a, row + 0.15), (b, row + 0.85)], colour.filled())
            }))?;
    }
    Ok(())
}

fn draw_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    t: &Table,
    what: &Picture,
) -> Result<(), Err>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    match what {
        Picture::Series(p) => series(&area, t, p)?,
        Picture::PhasePortrait { x, y } => portrait(&area, t, x, y)?,
        Picture::Gait => gait(&area, t)?,
    }
    area.present()?;
    Ok(())
}

pub(crate) fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let font: &'static [u8] = include_bytes!("../assets/DejaVuSans.ttf");
        // The font is a valid TrueType file; a failure here would leave the default.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, font);
    });
}

/// The picture's size in pixels: series panels get 180 px each.
pub fn size(what: &Picture) -> (u32, u32) {
    match what {
        Picture::Series(p) => (900, (p.len().max(1) as u32 * 180).clamp(240, 1440)),
        Picture::PhasePortrait { .. } => (640, 600),
        Picture::Gait => (900, 320),
    }
}

/// An SVG document.
pub fn svg(t: &Table, what: &Picture) -> Result<String, String> {
    register_font();
    let mut out = String::new();
    {
        let area = SVGBackend::with_string(&mut out, size(what)).into_drawing_area();
        draw_on(area, t, what).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Draws a PNG file at `path`.
pub fn png(t: &Table, what: &Picture, path: &std::path::Path) -> Result<(), String> {
    register_font();
    let area = BitMapBackend::new(path, size(what)).into_drawing_area();
    draw_on(area, t, what).map_err(|e| e.to_string())
}
