//! The report's convergence plots, drawn by plotters as SVG (the browser draws the text, so
//! no font file is needed).

use plotters::prelude::*;

/// One curve: its legend and its points (x, y), y > 0 (the axis is logarithmic; smaller values
/// are drawn at the axis' floor).
pub struct Curve<'a> {
    pub label: &'a str,
    pub points: Vec<(f64, f64)>,
}

/// A horizontal threshold line: its legend and its height.
pub struct Threshold<'a> {
    pub label: &'a str,
    pub value: f64,
}

/// A 640 × 300 SVG plot of `curve` on a logarithmic y axis, with `threshold` dashed across it;
/// the x axis' labels with `x_decimals` decimals. None when the curve is empty.
pub fn log_plot(
    title: &str,
    (x_label, x_decimals): (&str, usize),
    y_label: &str,
    curve: &Curve,
    threshold: &Threshold,
) -> Option<String> {
    let (x0, x1) = curve
        .points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    if !x0.is_finite() {
        return None;
    }
    let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
    let positive = curve
        .points
        .iter()
        .map(|p| p.1)
        .chain([threshold.value])
        .filter(|y| *y > 0.0 && y.is_finite());
    let (lo, hi) = positive.fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    if !lo.is_finite() {
        return None;
    }
    let (y0, y1) = (lo / 2.0, hi * 2.0);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 300)).into_drawing_area();
        root.fill(&WHITE).ok()?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .ok()?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .x_label_formatter(&|x| format!("{x:.x_decimals$}"))
            .y_desc(y_label)
            .y_label_formatter(&|y| format!("{y:.0e}"))
            .draw()
            .ok()?;
        let blue = RGBColor(30, 80, 200);
        chart
            .draw_series(LineSeries::new(
                curve.points.iter().map(|&(x, y)| (x, y.max(y0))),
                blue.stroke_width(2),
            ))
            .ok()?
            .label(curve.label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2))
            });
        let red = RGBColor(200, 30, 30);
        let dashes: Vec<Vec<(f64, f64)>> = (0..40)
            .map(|k| {
                let a = x0 + (x1 - x0) * k as f64 / 40.0;
                vec![
                    (a, threshold.value),
                    (a + (x1 - x0) / 80.0, threshold.value),
                ]
            })
            .collect();
        chart
            .draw_series(
                dashes
                    .into_iter()
                    .map(|d| PathElement::new(d, red.stroke_width(1))),
            )
            .ok()?
            .label(threshold.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .draw()
            .ok()?;
        root.present().ok()?;
    }
    Some(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plot_is_an_svg_with_its_labels_and_a_path_per_curve() {
        let curve = Curve {
            label: "speed",
            points: (0..50)
                .map(|k| (k as f64 * 0.02, (-(k as f64) / 5.0).exp()))
                .collect(),
        };
        let svg = log_plot(
            "membrane",
            ("t (s)", 1),
            "m/s",
            &curve,
            &Threshold {
                label: "rest",
                value: 1e-3,
            },
        )
        .expect("a plot");
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        for text in ["membrane", "t (s)", "m/s", "speed", "rest"] {
            assert!(
                svg.contains(&format!(">{text}<")) || svg.contains(text),
                "{text}"
            );
        }
        assert!(svg.matches("<polyline").count() >= 2);
    }

    #[test]
    fn no_points_no_plot() {
        let curve = Curve {
            label: "x",
            points: vec![],
        };
        assert!(log_plot(
            "t",
            ("x", 0),
            "y",
            &curve,
            &Threshold {
                label: "e",
                value: 1.0
            }
        )
        .is_none());
        let zeros = Curve {
            label: "x",
            points: vec![(0.0, 0.0)],
        };
        assert!(log_plot(
            "t",
            ("x", 0),
            "y",
            &zeros,
            &Threshold {
                label: "e",
                value: 0.0
            }
        )
        .is_none());
    }
}
