//! Feature statistics as LeRobot's `stats.json` holds them: per dimension `min`, `max`,
//! `mean`, `std` (population, as numpy's default), `count`, and the quantiles `q01`, `q10`,
//! `q50`, `q90`, `q99`.
//!
//! Computed exactly, not from LeRobot's 5000-bin histograms: vectors are sorted per dimension
//! (quantiles interpolated linearly, as numpy's default), and image channels, whose values
//! are bytes, from 256-bin histograms, which is exact for bytes. Images are in [0, 1] and
//! their statistics have shape (3, 1, 1), per channel, as LeRobot's image statistics do.

use serde_json::{Value, json};

use crate::render::Image;

/// The quantiles LeRobot records, and their keys.
pub const QUANTILES: [(f64, &str); 5] = [
    (0.01, "q01"),
    (0.10, "q10"),
    (0.50, "q50"),
    (0.90, "q90"),
    (0.99, "q99"),
];

/// Statistics of one feature, per dimension (or per image channel).
#[derive(Clone, Debug, PartialEq)]
pub struct Stats {
    /// Smallest value.
    pub min: Vec<f64>,
    /// Largest value.
    pub max: Vec<f64>,
    /// Mean.
    pub mean: Vec<f64>,
    /// Population standard deviation.
    pub std: Vec<f64>,
    /// Samples (frames) counted.
    pub count: usize,
    /// Per [`QUANTILES`] entry, per dimension.
    pub quantiles: Vec<Vec<f64>>,
}

impl Stats {
    /// Of `rows × width` values given row by row. An empty input gives zeros with count 0.
    pub fn of_rows(values: &[f32], width: usize) -> Self {
        let width = width.max(1);
        let rows = values.len() / width;
        let dims: Vec<Vec<f64>> = (0..width)
            .map(|d| {
                let mut v: Vec<f64> = (0..rows)
                    .map(|r| f64::from(values[r * width + d]))
                    .collect();
                v.sort_by(f64::total_cmp);
                v
            })
            .collect();
        let mut s = Self::empty(width, rows);
        for (d, v) in dims.iter().enumerate() {
            if v.is_empty() {
                continue;
            }
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            s.min[d] = v[0];
            s.max[d] = v[v.len() - 1];
            s.mean[d] = mean;
            s.std[d] = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
            for (q, (p, _)) in QUANTILES.iter().enumerate() {
                s.quantiles[q][d] = quantile_sorted(v, *p);
            }
        }
        s
    }

    /// Of scalars (a feature of shape (1,)).
    pub fn of_scalars(values: impl Iterator<Item = f64>) -> Self {
        let v: Vec<f32> = values.map(|x| x as f32).collect();
        Self::of_rows(&v, 1)
    }

    fn empty(width: usize, count: usize) -> Self {
        Self {
            min: vec![0.0; width],
            max: vec![0.0; width],
            mean: vec![0.0; width],
            std: vec![0.0; width],
            count,
            quantiles: vec![vec![0.0; width]; QUANTILES.len()],
        }
    }

    /// Every statistic by its key, per dimension (the count as one value).
    pub fn entries(&self) -> Vec<(&'static str, Vec<f64>)> {
        let mut e = vec![
            ("min", self.min.clone()),
            ("max", self.max.clone()),
            ("mean", self.mean.clone()),
            ("std", self.std.clone()),
            ("count", vec![self.count as f64]),
        ];
        for (q, (_, key)) in QUANTILES.iter().enumerate() {
            e.push((key, self.quantiles[q].clone()));
        }
        e
    }

    /// As `stats.json` holds a vector feature's: `{"min": [..], …, "count": [N]}`.
    pub fn to_json(&self) -> Value {
        let mut m = serde_json::Map::new();
        for (key, v) in self.entries() {
            let v = if key == "count" {
                json!([self.count])
            } else {
                json!(v)
            };
            m.insert(key.into(), v);
        }
        Value::Object(m)
    }

    /// As `stats.json` holds an image feature's: each statistic of shape (3, 1, 1).
    pub fn to_image_json(&self) -> Value {
        let mut m = serde_json::Map::new();
        for (key, v) in self.entries() {
            let v = if key == "count" {
                json!([self.count])
            } else {
                Value::Array(v.iter().map(|c| json!([[c]])).collect())
            };
            m.insert(key.into(), v);
        }
        Value::Object(m)
    }
}

/// numpy's default (linear) quantile of sorted values.
fn quantile_sorted(v: &[f64], p: f64) -> f64 {
    let pos = p * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    v[lo] + (pos - lo as f64) * (v[hi] - v[lo])
}

/// Per-channel byte histograms of RGB frames, for image statistics.
#[derive(Clone, Debug)]
pub struct ChannelHistogram {
    counts: Box<[[u64; 256]; 3]>,
    frames: usize,
}

impl Default for ChannelHistogram {
    fn default() -> Self {
        Self {
            counts: Box::new([[0; 256]; 3]),
            frames: 0,
        }
    }
}

impl ChannelHistogram {
    /// Counts every `stride`-th pixel of `img` (in both directions), as LeRobot also samples
    /// images down for their statistics. Measured on two demo episodes (three-quarter camera,
    /// 640×480, every 5th frame): every 4th pixel's mean and std differ from all pixels' by at
    /// most 0.0005 (of 1), the quantiles not at all; every 5th frame's mean from every
    /// frame's by 0.00001.
    pub fn add(&mut self, img: &Image, stride: u32) {
        let stride = stride.max(1);
        for y in (0..img.height).step_by(stride as usize) {
            for x in (0..img.width).step_by(stride as usize) {
                let p = img.pixel(x, y);
                for (counts, &value) in self.counts.iter_mut().zip(&p[..3]) {
                    counts[value as usize] += 1;
                }
            }
        }
        self.frames += 1;
    }

    /// The channels' statistics in [0, 1]; `count` is the frames added.
    pub fn stats(&self) -> Stats {
        let mut s = Stats::empty(3, self.frames);
        for c in 0..3 {
            let h = &self.counts[c];
            let n: u64 = h.iter().sum();
            if n == 0 {
                continue;
            }
            let value = |b: usize| b as f64 / 255.0;
            let mean = h
                .iter()
                .enumerate()
                .map(|(b, &k)| k as f64 * value(b))
                .sum::<f64>()
                / n as f64;
            let var = h
                .iter()
                .enumerate()
                .map(|(b, &k)| k as f64 * (value(b) - mean).powi(2))
                .sum::<f64>()
                / n as f64;
            s.min[c] = value(h.iter().position(|&k| k > 0).unwrap_or(0));
            s.max[c] = value(h.iter().rposition(|&k| k > 0).unwrap_or(0));
            s.mean[c] = mean;
            s.std[c] = var.sqrt();
            for (q, (p, _)) in QUANTILES.iter().enumerate() {
                let pos = p * (n - 1) as f64;
                let (lo, hi) = (pos.floor() as u64, pos.ceil() as u64);
                let (a, b) = (value(nth(h, lo)), value(nth(h, hi)));
                s.quantiles[q][c] = a + (pos - lo as f64) * (b - a);
            }
        }
        s
    }
}

/// The byte value of the `i`-th smallest sample in a histogram.
fn nth(h: &[u64; 256], i: u64) -> usize {
    let mut seen = 0;
    for (b, &k) in h.iter().enumerate() {
        seen += k;
        if seen > i {
            return b;
        }
    }
    255
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_stats_match_numpys_definitions() {
        // numpy: x = [[1, 10], [2, 20], [3, 30], [4, 40]]; np.quantile(x, 0.5, axis=0) = [2.5, 25];
        // np.std(x, axis=0) = [1.118034, 11.18034]; np.quantile(x[:, 0], 0.1) = 1.3.
        let s = Stats::of_rows(&[1.0, 10.0, 2.0, 20.0, 3.0, 30.0, 4.0, 40.0], 2);
        assert_eq!(s.count, 4);
        assert_eq!(s.min, vec![1.0, 10.0]);
        assert_eq!(s.max, vec![4.0, 40.0]);
        assert_eq!(s.mean, vec![2.5, 25.0]);
        assert!((s.std[0] - 1.118034).abs() < 1e-6);
        assert_eq!(s.quantiles[2], vec![2.5, 25.0]);
        assert!((s.quantiles[1][0] - 1.3).abs() < 1e-12);
        let j = s.to_json();
        assert_eq!(j["count"], json!([4]));
        assert_eq!(j["q50"], json!([2.5, 25.0]));
    }

    #[test]
    fn image_stats_are_per_channel_in_unit_range_with_shape_3_1_1() {
        let mut img = Image {
            width: 2,
            height: 1,
            rgba: vec![0, 255, 51, 255, 255, 255, 51, 255],
        };
        let mut h = ChannelHistogram::default();
        h.add(&img, 1);
        img.rgba[0] = 255;
        h.add(&img, 1);
        let s = h.stats();
        assert_eq!(s.count, 2);
        assert_eq!(s.min, vec![0.0, 1.0, 0.2]);
        assert_eq!(s.mean, vec![0.75, 1.0, 0.2]);
        // red samples 0, 255, 255, 255: the median is 1.0, q01 interpolates 0.03 of the way.
        assert_eq!(s.quantiles[2][0], 1.0);
        assert!((s.quantiles[0][0] - 0.03).abs() < 1e-12);
        let j = s.to_image_json();
        assert_eq!(j["mean"], json!([[[0.75]], [[1.0]], [[0.2]]]));
    }
}
