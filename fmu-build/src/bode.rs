//! The Bode plot of the controller's default weights (docs/design.md, "Control"), as an SVG for the FMU's
//! documentation: |W(j w)| of each W1 channel and of W2, s-domain (dashed) and Tustin at the
//! default sample time (solid, up to the Nyquist frequency), from `mfosc::weights`.

use mfosc::weights::{ChannelWeight, WeightDesign};

/// Default sample time of the controller (s), the design point of the default weights.
pub const DEFAULT_SAMPLE_TIME: f64 = 0.01;

const W: f64 = 640.0;
const H: f64 = 400.0;
const LEFT: f64 = 60.0;
const RIGHT: f64 = 160.0;
const TOP: f64 = 30.0;
const BOTTOM: f64 = 45.0;

fn db(re: f64, im: f64) -> f64 {
    20.0 * re.hypot(im).log10()
}

/// The SVG of the default weights' magnitudes over 1e-2 .. pi / dt rad/s.
pub fn default_weights_svg() -> String {
    let design = WeightDesign::default();
    let dt = DEFAULT_SAMPLE_TIME;
    let channels: [(&str, ChannelWeight, &str); 4] = [
        ("W1 position", design.w1_position, "#1f77b4"),
        ("W1 velocity", design.w1_velocity, "#ff7f0e"),
        ("W1 acceleration", design.w1_acceleration, "#2ca02c"),
        ("W2 torque", design.w2, "#d62728"),
    ];
    let (w_lo, w_hi) = (1e-2f64, std::f64::consts::PI / dt);
    let n = 200;
    let omegas: Vec<f64> = (0..n).map(|k| w_lo * (w_hi / w_lo).powf(k as f64 / (n - 1) as f64)).collect();
    let mut curves = Vec::new();
    for (name, ch, color) in channels {
        let cont: Vec<f64> = omegas
            .iter()
            .map(|&w| {
                let (re, im) = ch.frequency_response_s(w);
                db(re, im)
            })
            .collect();
        let disc = ch.tustin(dt).expect("the default weights discretize");
        let (mags, _) = disc.bode(&omegas);
        let dis: Vec<f64> = mags.iter().map(|m| 20.0 * m[(0, 0)].log10()).collect();
        curves.push((name, color, cont, dis));
    }
    let all = curves.iter().flat_map(|c| c.2.iter().chain(&c.3)).copied();
    let (mut y_lo, mut y_hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    y_lo = (y_lo / 20.0).floor() * 20.0;
    y_hi = (y_hi / 20.0).ceil() * 20.0;
    let px = |w: f64| LEFT + (w / w_lo).log10() / (w_hi / w_lo).log10() * (W - LEFT - RIGHT);
    let py = |v: f64| TOP + (y_hi - v) / (y_hi - y_lo) * (H - TOP - BOTTOM);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" font-family=\"sans-serif\" font-size=\"11\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{LEFT}\" y=\"18\" font-size=\"13\">Default weights: |W(jw)| in dB; dashed s-domain, solid Tustin at dt = {dt} s</text>\n"
    );
    let mut dec = w_lo;
    while dec <= w_hi * 1.0001 {
        let x = px(dec);
        s += &format!("<line x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#ddd\"/>\n<text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{dec:e}</text>\n", H - BOTTOM, H - BOTTOM + 14.0);
        dec *= 10.0;
    }
    let mut v = y_lo;
    while v <= y_hi + 1e-9 {
        let y = py(v);
        s += &format!("<line x1=\"{LEFT}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/>\n<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{v:.0}</text>\n", W - RIGHT, LEFT - 4.0, y + 4.0);
        v += 20.0;
    }
    s += &format!(
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">frequency [rad/s]</text>\n",
        (LEFT + W - RIGHT) / 2.0,
        H - 8.0
    );
    for (k, (name, color, cont, dis)) in curves.iter().enumerate() {
        for (vals, dash) in [(cont, " stroke-dasharray=\"5,3\""), (dis, "")] {
            let pts: Vec<String> = omegas.iter().zip(vals.iter()).map(|(&w, &m)| format!("{:.1},{:.1}", px(w), py(m))).collect();
            s += &format!(
                "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"1.5\"{dash} points=\"{}\"/>\n",
                pts.join(" ")
            );
        }
        let y = TOP + 14.0 + 16.0 * k as f64;
        s += &format!(
            "<line x1=\"{:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"{color}\" stroke-width=\"2\"/><text x=\"{:.1}\" y=\"{:.1}\">{name}</text>\n",
            W - RIGHT + 10.0, W - RIGHT + 30.0, W - RIGHT + 34.0, y + 4.0
        );
    }
    s += "</svg>\n";
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plot_has_both_curves_of_every_weight() {
        let svg = default_weights_svg();
        assert_eq!(svg.matches("<polyline").count(), 8);
        for name in ["W1 position", "W1 velocity", "W1 acceleration", "W2 torque"] {
            assert!(svg.contains(name));
        }
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }
}
