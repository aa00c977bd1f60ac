//! Piecewise polynomial tables of smooth functions of time: on each segment of a fixed
//! length, the Chebyshev interpolant at the Chebyshev points of the first kind (Press et
//! al., *Numerical Recipes* 3rd ed. §5.8), converted to the power basis
//! (T₀ = 1, T₁ = x, T_{j+1} = 2x T_j − T_{j−1}) and evaluated by Horner's rule.
//!
//! For a segment of length h and a function whose fastest harmonic has angular frequency
//! ω, the interpolation error of degree N − 1 is below (ω h / 2)ᴺ / N! of that harmonic's
//! amplitude. The propagators evaluate the environment along the orbit millions of times a
//! day; a table replaces a Kepler solve, a field synthesis and the Sun's series by N − 1
//! multiply-adds per component.
//!
//! Pure: no IO.

/// A function of time t ∈ [0, t_end] (s) with `D` components, as polynomials with `N`
/// coefficients (degree N − 1) per segment and component.
#[derive(Debug, Clone, PartialEq)]
pub struct ChebyshevTable<const D: usize, const N: usize> {
    segment_s: f64,
    t_end_s: f64,
    /// Per segment, power-basis coefficients in x ∈ [−1, 1], lowest degree first,
    /// `[coefficient][component]`.
    coefficients: Vec<[[f64; D]; N]>,
}

impl<const D: usize, const N: usize> ChebyshevTable<D, N> {
    /// Tabulates `f` (components at `t_s` seconds after the start) over [0, `t_end_s`]
    /// (a non-finite or negative end is taken as 0) on segments of `segment_s` seconds;
    /// the last segment's polynomial extends past `t_end_s`.
    pub fn new(f: impl Fn(f64) -> [f64; D], segment_s: f64, t_end_s: f64) -> Self {
        let t_end_s = if t_end_s.is_finite() {
            t_end_s.max(0.0)
        } else {
            0.0
        };
        let segments = ((t_end_s / segment_s).ceil() as usize).max(1);
        let nf = N as f64;
        // Power-basis coefficients of T_0..T_{N−1}.
        let mut cheb = [[0.0; N]; N];
        cheb[0][0] = 1.0;
        if N > 1 {
            cheb[1][1] = 1.0;
        }
        for j in 1..N.saturating_sub(1) {
            for i in 0..N {
                let shifted = if i > 0 { 2.0 * cheb[j][i - 1] } else { 0.0 };
                cheb[j + 1][i] = shifted - cheb[j - 1][i];
            }
        }
        let mut coefficients = Vec::with_capacity(segments);
        for seg in 0..segments {
            let t_mid = (seg as f64 + 0.5) * segment_s;
            let values: Vec<[f64; D]> = (0..N)
                .map(|k| {
                    let x = (std::f64::consts::PI * (k as f64 + 0.5) / nf).cos();
                    f(t_mid + 0.5 * segment_s * x)
                })
                .collect();
            let mut power = [[0.0; D]; N];
            for (j, cheb_j) in cheb.iter().enumerate() {
                let mut cj = [0.0; D];
                for (k, v) in values.iter().enumerate() {
                    let w = (std::f64::consts::PI * j as f64 * (k as f64 + 0.5) / nf).cos();
                    for d in 0..D {
                        cj[d] += v[d] * w;
                    }
                }
                let scale = if j == 0 { 1.0 / nf } else { 2.0 / nf };
                for c in &mut cj {
                    *c *= scale;
                }
                for (i, p) in power.iter_mut().enumerate() {
                    for d in 0..D {
                        p[d] += cj[d] * cheb_j[i];
                    }
                }
            }
            coefficients.push(power);
        }
        Self {
            segment_s,
            t_end_s,
            coefficients,
        }
    }

    /// The tabulated span (s).
    pub fn t_end_s(&self) -> f64 {
        self.t_end_s
    }

    /// Whether `t_s` lies in [0, t_end].
    pub fn covers(&self, t_s: f64) -> bool {
        (0.0..=self.t_end_s).contains(&t_s)
    }

    /// The components at `t_s` (s after the start; outside [0, t_end] the first or the
    /// last segment's polynomial).
    pub fn at(&self, t_s: f64) -> [f64; D] {
        let seg =
            ((t_s.max(0.0) * (1.0 / self.segment_s)) as usize).min(self.coefficients.len() - 1);
        let x = (t_s - seg as f64 * self.segment_s) * (2.0 / self.segment_s) - 1.0;
        let c = &self.coefficients[seg];
        let mut v = c[N - 1];
        for cj in c.iter().rev().skip(1) {
            // Plain multiply-add: `f64::mul_add` is a slow library call without the FMA
            // target feature.
            for d in 0..D {
                v[d] = v[d] * x + cj[d];
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Interpolation of a smooth function at rounding level (the bound (ω h/2)⁸/8! for
    /// ω = 1e-2 rad/s, h = 20 s is 2.5e-13 of the amplitude).
    const TABLE_TOL: f64 = 1e-12;

    #[test]
    fn val_a_degree_seven_table_reproduces_a_slow_harmonic_and_a_polynomial() {
        let f = |t: f64| [(1e-2 * t).sin(), 3.0 + 2.0 * t - 1e-4 * t * t];
        let table: ChebyshevTable<2, 8> = ChebyshevTable::new(f, 20.0, 3_600.0);
        for k in 0..=3_600 {
            let t = k as f64 + 0.37;
            let [a, b] = table.at(t);
            let [ea, eb] = f(t);
            assert!((a - ea).abs() < TABLE_TOL, "t = {t}: {a} vs {ea}");
            assert!(
                (b - eb).abs() < TABLE_TOL * eb.abs().max(1.0),
                "t = {t}: {b} vs {eb}"
            );
        }
        assert!(table.covers(3_600.0) && !table.covers(-1.0));
        assert_eq!(
            ChebyshevTable::<1, 8>::new(|_| [1.0], 20.0, f64::NAN).t_end_s(),
            0.0
        );
    }
}
