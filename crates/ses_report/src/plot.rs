//! PNG plots: plotters draws into an RGB buffer, `png` encodes it. Text uses the DejaVu Sans
//! subset compiled into the crate (`fonts/`), registered once as plotters' "sans-serif".

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;

static FONT: &[u8] = include_bytes!("../fonts/DejaVuSans-subset.ttf");

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The compiled-in font was refused by the font loader.
    #[error("the compiled-in font cannot be loaded")]
    Font,
    /// Drawing failed.
    #[error("drawing {name}: {message}")]
    Draw {
        /// The plot.
        name: String,
        /// What plotters said.
        message: String,
    },
    /// Encoding or writing the PNG failed.
    #[error("writing {path}: {message}")]
    Write {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// Registers the font once per process.
///
/// # Errors
/// [`PlotError::Font`] if the font data is not a usable font.
pub fn init_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// Encodes an RGB buffer as PNG.
///
/// # Errors
/// [`PlotError::Write`] when the file cannot be created or encoded.
pub fn write_png(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<(), PlotError> {
    let err = |message: String| PlotError::Write { path: path.display().to_string(), message };
    let file = std::fs::File::create(path).map_err(|e| err(e.to_string()))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| err(e.to_string()))?;
    writer.write_image_data(rgb).map_err(|e| err(e.to_string()))?;
    writer.finish().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Draws with `draw` onto a white `width` x `height` canvas and writes it to `path`.
///
/// # Errors
/// [`PlotError`] from drawing or writing.
pub fn render<F>(path: &Path, width: u32, height: u32, draw: F) -> Result<(), PlotError>
where
    F: FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
{
    init_font()?;
    let name = path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let mut buffer = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| PlotError::Draw { name: name.clone(), message: e.to_string() })?;
        draw(&root).map_err(|message| PlotError::Draw { name: name.clone(), message })?;
        root.present().map_err(|e| PlotError::Draw { name: name.clone(), message: e.to_string() })?;
    }
    write_png(path, &buffer, width, height)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plot_with_text_renders() {
        let dir = std::env::temp_dir().join(format!("ses-report-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.png");
        render(&path, 300, 200, |root| {
            let mut chart = ChartBuilder::on(root)
                .caption("Test 5° ± 1", ("sans-serif", 18))
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(30)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)
                .map_err(|e| e.to_string())?;
            chart.configure_mesh().draw().map_err(|e| e.to_string())?;
            chart.draw_series(LineSeries::new([(0.0, 0.0), (1.0, 1.0)], &BLUE)).map_err(|e| e.to_string())?;
            Ok(())
        })
        .unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
