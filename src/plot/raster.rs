//! A tiny RGB raster with PNG output (no system libraries).

use crate::error::{Error, Result};
use std::path::Path;

pub struct Raster {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

impl Raster {
    pub fn new(width: u32, height: u32, background: [u8; 3]) -> Self {
        let mut data = Vec::with_capacity((width * height * 3) as usize);
        for _ in 0..width * height {
            data.extend_from_slice(&background);
        }
        Raster { width, height, data }
    }

    pub fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            let i = ((y as u32 * self.width + x as u32) * 3) as usize;
            self.data[i..i + 3].copy_from_slice(&c);
        }
    }

    /// A shaded disc (a sphere lit from the viewer's upper left).
    pub fn sphere(&mut self, cx: f64, cy: f64, r: f64, c: [u8; 3]) {
        let (x0, x1) = ((cx - r).floor() as i64, (cx + r).ceil() as i64);
        let (y0, y1) = ((cy - r).floor() as i64, (cy + r).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let dx = (x as f64 + 0.5 - cx) / r.max(0.5);
                let dy = (y as f64 + 0.5 - cy) / r.max(0.5);
                let q = dx * dx + dy * dy;
                if q <= 1.0 {
                    let nz = (1.0 - q).sqrt();
                    let light = (0.45 + 0.55 * (nz * 0.8 - dx * 0.35 - dy * 0.45).max(0.0)).min(1.0);
                    self.put(x, y, [(c[0] as f64 * light) as u8, (c[1] as f64 * light) as u8, (c[2] as f64 * light) as u8]);
                }
            }
        }
    }

    pub fn write_png(&self, path: &Path) -> Result<()> {
        crate::io::write_atomic(path, |f| {
            let mut enc = png::Encoder::new(std::io::BufWriter::new(f), self.width, self.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().map_err(|e| Error::io(path, e))?;
            w.write_image_data(&self.data).map_err(|e| Error::io(path, e))?;
            w.finish().map_err(|e| Error::io(path, e))?;
            Ok(())
        })
    }
}

/// A perceptually ordered colour map (dark blue → teal → yellow), t ∈ [0, 1].
pub fn colormap(t: f64) -> [u8; 3] {
    let stops: [[f64; 3]; 5] = [[68.0, 1.0, 84.0], [59.0, 82.0, 139.0], [33.0, 145.0, 140.0], [94.0, 201.0, 98.0], [253.0, 231.0, 37.0]];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let c = |k: usize| (stops[i][k] + f * (stops[i + 1][k] - stops[i][k])) as u8;
    [c(0), c(1), c(2)]
}
