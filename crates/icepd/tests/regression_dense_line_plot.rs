//! Regression: a load history with many rows per pixel column was drawn with holes
//! (`docs/results/diagnostics/sheet-edges/wide-50m-4-layers/plots/ice_load.png`, session 19).
//! plotters fills a thick polyline as one even-odd polygon, so where the line doubles back on
//! itself inside a column the overlapping parts cancel and show the background.

use std::fs;
use std::path::PathBuf;

use icepd::output::{line_plot_png, LinePlot, Series};

/// The series' colour (the first of the palette).
const BLUE: [u8; 3] = [31, 119, 180];

fn decode(path: &PathBuf) -> (usize, usize, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(fs::read(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let px = buf[..info.buffer_size()]
        .chunks(ch)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width as usize, info.height as usize, px)
}

#[test]
fn dense_zigzag_fills_its_envelope() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("regression-dense-line-plot");
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    // 20,000 rows alternating between ±1 (about 25 per pixel column): the line's pixels are
    // the whole band between the two levels.
    let n = 20_000;
    let xs: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
    let ys: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    let plot = LinePlot {
        title: "dense".into(),
        series: vec![Series::new("zigzag", xs, ys)],
        legend: icepd::output::LegendPosition::Hidden,
        ..Default::default()
    };
    let path = dir.join("dense.png");
    line_plot_png(&path, &plot).unwrap();
    let (w, h, px) = decode(&path);

    // In the middle half of the picture, each column's blue pixels must form one solid run.
    let mut columns = 0;
    let mut holes = 0;
    for x in w / 4..3 * w / 4 {
        let blue: Vec<usize> = (0..h).filter(|&y| px[y * w + x] == BLUE).collect();
        let (Some(&top), Some(&bottom)) = (blue.first(), blue.last()) else {
            continue;
        };
        columns += 1;
        holes += (bottom - top + 1) - blue.len();
        assert!(
            bottom - top > h / 2,
            "column {x}: the band spans only rows {top}..{bottom} of {h}"
        );
    }
    assert!(columns > w / 3, "only {columns} columns hold the series");
    assert_eq!(holes, 0, "{holes} background pixels inside the band");
}
