//! Colour maps for reward maps and curriculum pictures (our own piecewise-linear ramps).

/// Linear interpolation through colour stops `(position in [0, 1], rgb)`.
fn ramp(stops: &[(f64, [f64; 3])], t: f64) -> [u8; 3] {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut out = stops[stops.len() - 1].1;
    for w in stops.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if t <= b {
            let u = if b > a { (t - a) / (b - a) } else { 0.0 };
            out = [0, 1, 2].map(|k| ca[k] + u * (cb[k] - ca[k]));
            break;
        }
    }
    out.map(|x| (x * 255.0).round().clamp(0.0, 255.0) as u8)
}

/// Diverging map for rewards: blue (negative) through near-white (0) to red (positive),
/// scaled by the largest magnitude.
pub fn diverging(value: f64, max_abs: f64) -> [u8; 3] {
    let t = if max_abs > 0.0 {
        0.5 + 0.5 * value / max_abs
    } else {
        0.5
    };
    ramp(
        &[
            (0.0, [0.13, 0.29, 0.62]),
            (0.5, [0.95, 0.95, 0.93]),
            (1.0, [0.70, 0.09, 0.17]),
        ],
        t,
    )
}

/// Sequential map for ranks: dark purple (t = 0) through orange to pale yellow (t = 1).
pub fn sequential(t: f64) -> [u8; 3] {
    ramp(
        &[
            (0.0, [0.10, 0.05, 0.25]),
            (0.4, [0.55, 0.12, 0.45]),
            (0.7, [0.93, 0.42, 0.20]),
            (1.0, [0.99, 0.94, 0.60]),
        ],
        t,
    )
}

/// A distinct colour per strategy name (stable across recordings).
pub fn strategy(name: &str) -> [u8; 3] {
    match name {
        "random" => [120, 120, 120],
        "r-cirl" => [31, 119, 180],
        "p-cirl" => [44, 160, 44],
        "anti-r" => [214, 39, 40],
        "anti-p" => [255, 127, 14],
        "omniscient" => [140, 86, 75],
        "batch" => [80, 80, 80],
        _ => {
            // SPIRL variants and anything else: a hue from the name.
            let h = name
                .bytes()
                .fold(7u32, |h, b| h.wrapping_mul(31).wrapping_add(b as u32));
            let t = (h % 1000) as f64 / 1000.0;
            ramp(
                &[
                    (0.0, [0.58, 0.40, 0.74]),
                    (0.5, [0.09, 0.75, 0.81]),
                    (1.0, [0.89, 0.47, 0.76]),
                ],
                t,
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_hit_their_ends() {
        assert_eq!(diverging(0.0, 1.0), [242, 242, 237]);
        assert_eq!(diverging(-1.0, 1.0), [33, 74, 158]);
        assert_eq!(diverging(2.0, 1.0), [179, 23, 43]);
        assert_eq!(sequential(f64::NAN), sequential(0.0));
        assert_ne!(strategy("spirl-0.01"), strategy("spirl-1"));
    }
}
