//! Drawing a Plot with plotters to SVG and PNG.

use super::*;

/// Renders `plot` to SVG and PNG bytes.
pub fn render(stem: &str, plot: &Plot) -> Result<Figure> {
    register_fonts()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root, plot).map_err(|e| anyhow!("drawing {stem}.svg: {e}"))?;
        root.present()
            .map_err(|e| anyhow!("drawing {stem}.svg: {e}"))?;
    }
    let mut rgb = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root, plot).map_err(|e| anyhow!("drawing {stem}.png: {e}"))?;
        root.present()
            .map_err(|e| anyhow!("drawing {stem}.png: {e}"))?;
    }
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, WIDTH, HEIGHT);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc
            .write_header()
            .map_err(|e| anyhow!("encoding {stem}.png: {e}"))?;
        w.write_image_data(&rgb)
            .map_err(|e| anyhow!("encoding {stem}.png: {e}"))?;
        w.finish()
            .map_err(|e| anyhow!("encoding {stem}.png: {e}"))?;
    }
    Ok(Figure {
        svg: svg.into_bytes(),
        png: png_bytes,
    })
}

pub(super) type DrawResult<T> = std::result::Result<T, Box<dyn std::error::Error>>;

pub(super) fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plot: &Plot) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let area = root.titled(&plot.title, (FONT, 20).into_font())?;
    let legend_w = legend_width(&area, plot)?;
    let (plot_area, legend_area) = area.split_horizontally(WIDTH - legend_w);
    draw_chart(&plot_area, plot)?;
    draw_legend(&legend_area, plot)
}

/// The font of the legend's entries.
fn legend_font() -> TextStyle<'static> {
    TextStyle::from((FONT, 13).into_font())
}

/// The font of the notes under the legend.
fn note_font() -> TextStyle<'static> {
    TextStyle::from((FONT, 12).into_font()).color(&RGBColor(80, 80, 80))
}

/// The width of the legend strip on the right: as wide as its longest entry, at most half the
/// figure.
fn legend_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, plot: &Plot) -> DrawResult<u32>
where
    DB::ErrorType: 'static,
{
    let legend_font = legend_font();
    let note_font = note_font();
    let mut legend_w: u32 = 150;
    for s in plot
        .series
        .iter()
        .map(|s| &s.label)
        .chain(plot.hlines.iter().map(|h| &h.label))
        .flat_map(|l| l.lines())
    {
        let (w, _) = area.estimate_text_size(s, &legend_font)?;
        legend_w = legend_w.max(w + 54);
    }
    for n in &plot.notes {
        let (w, _) = area.estimate_text_size(n, &note_font)?;
        legend_w = legend_w.max(w + 20);
    }
    Ok(legend_w.min(WIDTH / 2 - 20))
}

/// The chart itself: axes and grid, the horizontal lines, then each series.
fn draw_chart<DB: DrawingBackend>(plot_area: &DrawingArea<DB, Shift>, plot: &Plot) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let x = AxisMap::new(
        plot.x.scale,
        &plot
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.x))
            .collect::<Vec<_>>(),
    );
    let mut yvals: Vec<f64> = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().flat_map(|p| [Some(p.y), p.lo, p.hi]))
        .flatten()
        .collect();
    yvals.extend(plot.hlines.iter().map(|h| h.y));
    let y = AxisMap::new(plot.y.scale, &yvals);

    let mut chart = ChartBuilder::on(plot_area)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x.coord(), y.coord())?;
    let xl = |v: &f64| x.label(*v);
    let yl = |v: &f64| y.label(*v);
    chart
        .configure_mesh()
        .x_desc(plot.x.label.as_str())
        .y_desc(plot.y.label.as_str())
        .axis_desc_style((FONT, 16).into_font())
        .label_style((FONT, 13).into_font())
        .x_label_formatter(&xl)
        .y_label_formatter(&yl)
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()?;

    let (x0, x1) = x.range;
    for h in &plot.hlines {
        let yy = y.t(h.y);
        chart.draw_series(std::iter::once(DashedPathElement::new(
            vec![(x0, yy), (x1, yy)],
            9,
            6,
            h.color.stroke_width(2),
        )))?;
    }
    for s in &plot.series {
        draw_one_series(&mut chart, &x, &y, plot.y.scale, s)?;
    }
    Ok(())
}

/// One series on the chart: its line, its whiskers, then its markers.
fn draw_one_series<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<TickedAxis, TickedAxis>>,
    x: &AxisMap,
    y: &AxisMap,
    y_scale: Scale,
    s: &Series,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let pts: Vec<(f64, f64)> = s.points.iter().map(|p| (x.t(p.x), y.t(p.y))).collect();
    let line = s.style.color.stroke_width(2);
    if s.style.dashed {
        chart.draw_series(std::iter::once(DashedPathElement::new(
            pts.clone(),
            7,
            4,
            line,
        )))?;
    } else {
        chart.draw_series(LineSeries::new(pts.clone(), line))?;
    }
    let whisker = s.style.color.stroke_width(1);
    for p in &s.points {
        let (Some(lo), Some(hi)) = (p.lo, p.hi) else {
            continue;
        };
        if y_scale != Scale::Linear && lo <= 0.0 {
            continue;
        }
        let (xx, ylo, yhi) = (x.t(p.x), y.t(lo), y.t(hi));
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(xx, ylo), (xx, yhi)],
            whisker,
        )))?;
        for end in [ylo, yhi] {
            chart.draw_series(std::iter::once(
                EmptyElement::at((xx, end)) + PathElement::new(vec![(-4, 0), (4, 0)], whisker),
            ))?;
        }
    }
    let marker = if s.style.hollow {
        s.style.color.stroke_width(2)
    } else {
        s.style.color.filled()
    };
    // Long series (a study's time trace) get small markers, so that the line stays visible.
    let radius = if pts.len() > 80 { 2 } else { 4 };
    chart.draw_series(pts.iter().map(|p| Circle::new(*p, radius, marker)))?;
    if s.style.hollow {
        chart.draw_series(
            pts.iter()
                .map(|p| Circle::new(*p, radius / 2, WHITE.filled())),
        )?;
    }
    Ok(())
}

/// The legend; a label's second and later lines go under its first, closer together.
fn draw_legend<DB: DrawingBackend>(
    legend_area: &DrawingArea<DB, Shift>,
    plot: &Plot,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let extra_lines: usize = plot
        .series
        .iter()
        .map(|s| &s.label)
        .chain(plot.hlines.iter().map(|h| &h.label))
        .map(|l| l.lines().count().saturating_sub(1))
        .sum();
    let n_entries = (plot.series.len() + plot.hlines.len()) as i32;
    let avail = HEIGHT as i32 - 60 - 16 * plot.notes.len() as i32 - 20 - 15 * extra_lines as i32;
    let spacing = (avail / n_entries.max(1)).clamp(11, 21);
    let mut yy = 22;
    let text_style = legend_font().pos(Pos::new(HPos::Left, VPos::Center));
    let label = |yy: &mut i32, text: &str| -> DrawResult<()> {
        for (i, line) in text.lines().enumerate() {
            if i > 0 {
                *yy += 15;
            }
            legend_area.draw_text(line, &text_style, (44, *yy))?;
        }
        Ok(())
    };
    for s in &plot.series {
        let line = s.style.color.stroke_width(2);
        if s.style.dashed {
            legend_area.draw(&DashedPathElement::new(vec![(8, yy), (36, yy)], 6, 3, line))?;
        } else {
            legend_area.draw(&PathElement::new(vec![(8, yy), (36, yy)], line))?;
        }
        if s.style.hollow {
            legend_area.draw(&Circle::new((22, yy), 4, line))?;
            legend_area.draw(&Circle::new((22, yy), 2, WHITE.filled()))?;
        } else {
            legend_area.draw(&Circle::new((22, yy), 4, s.style.color.filled()))?;
        }
        label(&mut yy, &s.label)?;
        yy += spacing;
    }
    for h in &plot.hlines {
        legend_area.draw(&DashedPathElement::new(
            vec![(8, yy), (36, yy)],
            6,
            3,
            h.color.stroke_width(2),
        ))?;
        label(&mut yy, &h.label)?;
        yy += spacing;
    }
    yy += 10;
    let note_style = note_font().pos(Pos::new(HPos::Left, VPos::Center));
    for n in &plot.notes {
        legend_area.draw_text(n, &note_style, (8, yy))?;
        yy += 16;
    }
    Ok(())
}
