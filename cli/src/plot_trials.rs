//! `spinal plot trials.csv -o map.png`: pictures of a trials campaign (`spinal trials --out`).
//! Against one varied key: the success rate with its Wilson 95 % interval, and the median
//! distance, per value of a grid (or per tenth of the key's range for random draws). Over two
//! keys: a heatmap of the success rate per grid cell, or every trial as a dot (filled for a
//! success) for random draws. Only the first arm (`base`) is drawn.

use plotters::coord::Shift;
use plotters::prelude::*;

/// The first arm's rows of a trials CSV: the varied keys' values, success and distance.
#[derive(Clone, Debug, Default)]
pub struct Trials {
    pub keys: Vec<String>,
    pub values: Vec<Vec<f64>>,
    pub success: Vec<bool>,
    pub distance: Vec<f64>,
}

impl Trials {
    /// `None` if `text` is not a trials table (its header starts `trial,seed,arm`).
    pub fn parse(text: &str) -> Option<Result<Trials, String>> {
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next()?.split(',').collect();
        if header.len() < 4 || header[..3] != ["trial", "seed", "arm"] {
            return None;
        }
        Some(Self::parse_rows(&header, lines))
    }

    fn parse_rows<'a>(
        header: &[&str],
        lines: impl Iterator<Item = &'a str>,
    ) -> Result<Trials, String> {
        let col = |n: &str| {
            header
                .iter()
                .position(|h| *h == n)
                .ok_or_else(|| format!("the trials table has no `{n}` column"))
        };
        let (succ, dist) = (col("success")?, col("distance_m")?);
        let keys: Vec<String> = header[3..succ].iter().map(|s| s.to_string()).collect();
        let mut t = Trials {
            keys,
            ..Default::default()
        };
        for (n, l) in lines.enumerate() {
            let f: Vec<&str> = l.split(',').collect();
            if f.len() < header.len() - 1 || f[2] != "base" {
                continue;
            }
            let num = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
            t.values.push((3..succ).map(|k| num(f[k])).collect());
            t.success.push(match f[succ] {
                "1" => true,
                "0" => false,
                other => return Err(format!("row {}: success `{other}` is not 0 or 1", n + 2)),
            });
            t.distance.push(num(f[dist]));
        }
        if t.success.is_empty() {
            return Err("the trials table has no rows".into());
        }
        Ok(t)
    }
}

/// The groups of one key: each distinct value when there are few (a grid), else ten equal
/// bins of its range; (centre, member indices).
fn groups(xs: &[f64]) -> Vec<(f64, Vec<usize>)> {
    let mut distinct: Vec<f64> = xs.to_vec();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if distinct.len() <= 30 {
        return distinct
            .iter()
            .map(|&v| (v, (0..xs.len()).filter(|&i| xs[i] == v).collect()))
            .collect();
    }
    let (lo, hi) = (distinct[0], distinct[distinct.len() - 1]);
    let w = (hi - lo) / 10.0;
    (0..10)
        .map(|b| {
            let (a, z) = (lo + w * b as f64, lo + w * (b + 1) as f64);
            let members = (0..xs.len())
                .filter(|&i| xs[i] >= a && (xs[i] < z || (b == 9 && xs[i] <= z)))
                .collect();
            ((a + z) / 2.0, members)
        })
        .filter(|(_, m): &(f64, Vec<usize>)| !m.is_empty())
        .collect()
}

type Err = Box<dyn std::error::Error>;

fn span(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() || hi - lo < 1e-12 {
        return (lo - 0.5, lo + 0.5);
    }
    let pad = 0.06 * (hi - lo);
    (lo - pad, hi + pad)
}

fn one_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &Trials,
    k: usize,
) -> Result<(), Err>
where
    DB::ErrorType: 'static,
{
    let xs: Vec<f64> = t.values.iter().map(|v| v[k]).collect();
    let g = groups(&xs);
    let centres: Vec<f64> = g.iter().map(|(c, _)| *c).collect();
    let (x0, x1) = span(&centres);
    let parts = area.split_evenly((2, 1));
    let mut chart = ChartBuilder::on(&parts[0])
        .margin(8)
        .caption(
            format!("success rate ({} trials, Wilson 95 %)", t.success.len()),
            ("sans-serif", 14),
        )
        .x_label_area_size(6)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, 0.0..100.0)?;
    chart
        .configure_mesh()
        .x_labels(0)
        .y_desc("success %")
        .label_style(("sans-serif", 11))
        .draw()?;
    let blue = RGBColor(31, 119, 180);
    for (c, m) in &g {
        let s = m.iter().filter(|&&i| t.success[i]).count();
        let (lo, hi) = crate::stats::wilson(s, m.len());
        let rate = 100.0 * s as f64 / m.len() as f64;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(*c, 100.0 * lo), (*c, 100.0 * hi)],
            blue.stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(Circle::new((*c, rate), 4, blue.filled())))?;
    }
    let rates: Vec<(f64, f64)> = g
        .iter()
        .map(|(c, m)| {
            (
                *c,
                100.0 * m.iter().filter(|&&i| t.success[i]).count() as f64 / m.len() as f64,
            )
        })
        .collect();
    chart.draw_series(LineSeries::new(rates, blue.stroke_width(1)))?;
    let medians: Vec<(f64, f64)> = g
        .iter()
        .filter_map(|(c, m)| {
            let d: Vec<f64> = m.iter().map(|&i| t.distance[i]).collect();
            crate::stats::quantile(&d, 0.5).map(|q| (*c, q))
        })
        .collect();
    let (y0, y1) = span(&medians.iter().map(|p| p.1).collect::<Vec<_>>());
    let mut chart = ChartBuilder::on(&parts[1])
        .margin(8)
        .caption("median distance", ("sans-serif", 14))
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(t.keys[k].as_str())
        .y_desc("m")
        .label_style(("sans-serif", 11))
        .draw()?;
    let orange = RGBColor(255, 127, 14);
    chart.draw_series(LineSeries::new(medians.clone(), orange.stroke_width(1)))?;
    chart.draw_series(medians.iter().map(|&p| Circle::new(p, 4, orange.filled())))?;
    Ok(())
}

/// Red (0 %) through yellow to green (100 %).
fn rate_colour(r: f64) -> RGBColor {
    let r = r.clamp(0.0, 1.0);
    if r < 0.5 {
        RGBColor(215, (215.0 * r * 2.0) as u8, 40)
    } else {
        RGBColor((215.0 * (1.0 - r) * 2.0) as u8, 180, 40)
    }
}

fn two_keys<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    t: &Trials,
    kx: usize,
    ky: usize,
) -> Result<(), Err>
where
    DB::ErrorType: 'static,
{
    let xs: Vec<f64> = t.values.iter().map(|v| v[kx]).collect();
    let ys: Vec<f64> = t.values.iter().map(|v| v[ky]).collect();
    let (gx, gy) = (groups(&xs), groups(&ys));
    let grid = gx.len() * gy.len() <= t.success.len() && gx.len() <= 30 && gy.len() <= 30;
    let (x0, x1) = span(&xs);
    let (y0, y1) = span(&ys);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .caption(
            format!(
                "success of {} trials over {} and {}",
                t.success.len(),
                t.keys[kx],
                t.keys[ky]
            ),
            ("sans-serif", 15),
        )
        .x_label_area_size(34)
        .y_label_area_size(52)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(t.keys[kx].as_str())
        .y_desc(t.keys[ky].as_str())
        .label_style(("sans-serif", 11))
        .draw()?;
    if grid {
        let step = |g: &[(f64, Vec<usize>)], k: usize| {
            let c: Vec<f64> = g.iter().map(|p| p.0).collect();
            let left = if k > 0 {
                (c[k] - c[k - 1]) / 2.0
            } else {
                f64::NAN
            };
            let right = if k + 1 < c.len() {
                (c[k + 1] - c[k]) / 2.0
            } else {
                f64::NAN
            };
            let h = if left.is_nan() {
                right
            } else if right.is_nan() {
                left
            } else {
                left.min(right)
            };
            if h.is_nan() { 0.5 } else { h }
        };
        for (i, (cx, _)) in gx.iter().enumerate() {
            for (j, (cy, _)) in gy.iter().enumerate() {
                let m: Vec<usize> = (0..xs.len())
                    .filter(|&n| xs[n] == *cx && ys[n] == *cy)
                    .collect();
                if m.is_empty() {
                    continue;
                }
                let s = m.iter().filter(|&&n| t.success[n]).count();
                let r = s as f64 / m.len() as f64;
                let (hx, hy) = (step(&gx, i), step(&gy, j));
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(cx - hx, cy - hy), (cx + hx, cy + hy)],
                    rate_colour(r).filled(),
                )))?;
                chart.draw_series(std::iter::once(Text::new(
                    format!("{s}/{}", m.len()),
                    (*cx - hx * 0.5, *cy),
                    ("sans-serif", 11),
                )))?;
            }
        }
    } else {
        for n in 0..xs.len() {
            let p = (xs[n], ys[n]);
            if t.success[n] {
                chart.draw_series(std::iter::once(Circle::new(
                    p,
                    4,
                    rate_colour(1.0).filled(),
                )))?;
            } else {
                chart.draw_series(std::iter::once(Cross::new(
                    p,
                    5,
                    rate_colour(0.0).stroke_width(2),
                )))?;
            }
        }
    }
    Ok(())
}

fn draw_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    t: &Trials,
    keys: &[usize],
) -> Result<(), Err>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    match keys {
        [k] => one_key(&area, t, *k)?,
        [x, y] => two_keys(&area, t, *x, *y)?,
        _ => return Err("draw one or two varied keys".into()),
    }
    area.present()?;
    Ok(())
}

/// Which keys to draw: `chosen` by name, else the first one or two.
pub fn pick(t: &Trials, chosen: Option<(&str, &str)>) -> Result<Vec<usize>, String> {
    let find = |n: &str| {
        t.keys.iter().position(|k| k == n).ok_or_else(|| {
            format!(
                "the trials table varies no `{n}`; it varies: {}",
                t.keys.join(", ")
            )
        })
    };
    match chosen {
        Some((x, y)) => Ok(vec![find(x)?, find(y)?]),
        None => match t.keys.len() {
            0 => Err(
                "the trials table varies nothing: run `spinal trials` with `--vary` or `--grid`"
                    .into(),
            ),
            1 => Ok(vec![0]),
            _ => Ok(vec![0, 1]),
        },
    }
}

pub fn svg(t: &Trials, keys: &[usize]) -> Result<String, String> {
    crate::plot::register_font();
    let mut out = String::new();
    {
        let area = SVGBackend::with_string(&mut out, (760, 560)).into_drawing_area();
        draw_on(area, t, keys).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

pub fn png(t: &Trials, keys: &[usize], path: &std::path::Path) -> Result<(), String> {
    crate::plot::register_font();
    let area = BitMapBackend::new(path, (760, 560)).into_drawing_area();
    draw_on(area, t, keys).map_err(|e| e.to_string())
}
