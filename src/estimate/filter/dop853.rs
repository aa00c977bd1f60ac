//! DOP853 for the filter's day steps: the explicit Runge–Kutta pair of order 8(5,3) of
//! Dormand & Prince (Hairer, Nørsett & Wanner 1993, *Solving ODEs I*, §II.10, code DOP853),
//! written out term for term as `differential_equations`' `ExplicitRungeKutta::dop853`
//! (0.7) computes it — the same tableau, the same error estimate
//! err = |h| e₅ / √(n (e₅ + 0.01 e₃)) from the weighted sums of squares e₅, e₃ of the two
//! embedded estimates (weights atol + rtol max(|y|, |y_new|)), the same step control
//! (factor 0.9 err^(−1/8) clamped to [0.2, 10], not above 1 right after a rejection, at most
//! `h_max_s`, the last step cut to end exactly at the end) — but without that
//! implementation's three dense-output stages per accepted step, which only serve
//! interpolation between steps: the filter needs the state at the end of the day only.
//!
//! **Steps on a grid** ([`Dop853::grid_steps`]): the step the control proposes is taken
//! down to the largest h_max_s/2^k (k ≥ 0) not above it of which the current time is a
//! multiple, so that every step starts on a multiple of its own length and all stage times
//! are t_n + c_i h on a fixed set of nodes of the interval: integrations of nearby states
//! over the same interval, whose controls propose nearly the same steps, meet the same
//! right-hand-side times. The error control is
//! unchanged; a step only ever gets shorter than the control allows, so the local error
//! stays within the tolerances.
//! Its stiffness test is left out: it can stop an integration only after 15 failed checks
//! 100 steps apart (1 500 steps), and a filter day step takes ≈ 140.
//!
//! Pure: no IO.

use nalgebra::SVector;

/// Stages of a step.
const STAGES: usize = 12;

const C: [f64; STAGES] = [
    0.0,
    5.260015195876773E-2,
    7.89002279381516E-2,
    1.183503419072274E-1,
    2.816496580927726E-1,
    3.333333333333333E-1,
    0.25E+00,
    3.076923076923077E-1,
    6.512820512820513E-1,
    0.6E+00,
    8.571428571428571E-1,
    1.0,
];
const A: [[f64; STAGES]; STAGES] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [
        5.260015195876773E-2,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        1.97250569845379E-2,
        5.91751709536137E-2,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        2.958758547680685E-2,
        0.0,
        8.876275643042054E-2,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        2.413651341592667E-1,
        0.0,
        -8.845494793282861E-1,
        9.24834003261792E-1,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        3.7037037037037035E-2,
        0.0,
        0.0,
        1.7082860872947386E-1,
        1.2546768756682242E-1,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        3.7109375E-2,
        0.0,
        0.0,
        1.7025221101954405E-1,
        6.021653898045596E-2,
        -1.7578125E-2,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        3.709200011850479E-2,
        0.0,
        0.0,
        1.7038392571223998E-1,
        1.0726203044637328E-1,
        -1.5319437748624402E-2,
        8.273789163814023E-3,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        6.241109587160757E-1,
        0.0,
        0.0,
        -3.3608926294469414,
        -8.68219346841726E-1,
        2.759209969944671E1,
        2.0154067550477894E1,
        -4.348988418106996E1,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        4.7766253643826434E-1,
        0.0,
        0.0,
        -2.4881146199716677,
        -5.90290826836843E-1,
        2.1230051448181193E1,
        1.5279233632882423E1,
        -3.328821096898486E1,
        -2.0331201708508627E-2,
        0.0,
        0.0,
        0.0,
    ],
    [
        -9.371424300859873E-1,
        0.0,
        0.0,
        5.186372428844064,
        1.0914373489967295,
        -8.149787010746927,
        -1.852006565999696E1,
        2.2739487099350505E1,
        2.4936055526796523,
        -3.0467644718982196,
        0.0,
        0.0,
    ],
    [
        2.273310147516538,
        0.0,
        0.0,
        -1.053449546673725E1,
        -2.0008720582248625,
        -1.79589318631188E1,
        2.794888452941996E1,
        -2.8589982771350235,
        -8.87285693353063,
        1.2360567175794303E1,
        6.433927460157636E-1,
        0.0,
    ],
];
const B: [f64; STAGES] = [
    5.4293734116568765E-2,
    0.0,
    0.0,
    0.0,
    0.0,
    4.450312892752409,
    1.8915178993145003,
    -5.801203960010585,
    3.111643669578199E-1,
    -1.521609496625161E-1,
    2.0136540080403034E-1,
    4.471061572777259E-2,
];
const BH: [f64; STAGES] = [
    2.440944881889764E-1,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    0.0,
    7.338466882816118E-1,
    0.0,
    0.0,
    2.2058823529411766E-2,
];
const ER: [f64; STAGES] = [
    1.312004499419488E-2,
    0.0,
    0.0,
    0.0,
    0.0,
    -1.2251564463762044,
    -4.957589496572502E-1,
    1.6643771824549864,
    -3.5032884874997366E-1,
    3.341791187130175E-1,
    8.192320648511571E-2,
    -2.2355307863886294E-2,
];

/// Safety factor of the step control.
const SAFETY: f64 = 0.9;
/// Smallest and largest step change factor.
const MIN_SCALE: f64 = 0.2;
/// Largest step change factor.
const MAX_SCALE: f64 = 10.0;
/// Order of the propagating formula (the error exponent is its inverse).
const ORDER: f64 = 8.0;

/// Why an integration stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Dop853Error {
    /// The step size fell below 1e-14 of the previous one at t (s).
    StepSize {
        /// Time reached (s).
        t_s: f64,
        /// The state reached there.
        y: Vec<f64>,
    },
    /// More than the allowed steps at t (s).
    MaxSteps {
        /// Time reached (s).
        t_s: f64,
        /// The state reached there.
        y: Vec<f64>,
    },
}

impl Dop853Error {
    /// Time reached (s) and the state there.
    pub fn reached(&self) -> (f64, &[f64]) {
        match self {
            Dop853Error::StepSize { t_s, y } | Dop853Error::MaxSteps { t_s, y } => (*t_s, y),
        }
    }
}

/// The integrator's settings.
#[derive(Debug, Clone)]
pub struct Dop853<const N: usize> {
    /// Relative tolerance of each component.
    pub rtol: [f64; N],
    /// Absolute tolerance of each component.
    pub atol: [f64; N],
    /// Largest step (s).
    pub h_max_s: f64,
    /// First step (s), 0 < h0_s ≤ min(h_max_s, t_end_s).
    pub h0_s: f64,
    /// Most steps (accepted and rejected).
    pub max_steps: usize,
    /// Steps of h_max_s/2^k starting on multiples of themselves (see the module notes);
    /// `h0_s` is taken to that grid too.
    pub grid_steps: bool,
}

/// Smallest grid step, as a fraction of h_max_s (2⁻⁶⁰): below it the step is not taken to
/// the grid (the step-size failure of the control comes first in practice).
const GRID_MIN_FRACTION: f64 = 8.673_617_379_884_035e-19;

/// The largest h_max_s/2^k (k ≥ 0) ≤ `h` (s) of which `t` (s) is a multiple; `h` itself
/// when that would be below [`GRID_MIN_FRACTION`] h_max_s.
fn grid_step(h_max_s: f64, t: f64, h: f64) -> f64 {
    let floor = h_max_s * GRID_MIN_FRACTION;
    let mut q = h_max_s;
    while q > h || t % q != 0.0 {
        q *= 0.5;
        if q < floor {
            return h;
        }
    }
    q
}

fn add_scaled<const N: usize>(y: &mut SVector<f64, N>, alpha: f64, x: &SVector<f64, N>) {
    for i in 0..N {
        y[i] += alpha * x[i];
    }
}

impl<const N: usize> Dop853<N> {
    fn error_norm(&self, y: &SVector<f64, N>, y_new: &SVector<f64, N>, e: &SVector<f64, N>) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            let sk = self.atol[i] + self.rtol[i] * y[i].abs().max(y_new[i].abs());
            let q = e[i] / sk;
            sum += q * q;
        }
        sum
    }

    /// Integrates dy/dt = `f`(t, y) from t = 0 (state `y0`) to `t_end_s` (s, > 0); returns
    /// y(t_end_s) and the evaluations of `f`.
    // The step factor is bounded by max then min, not `clamp`, as the reference
    // implementation does: a NaN error estimate then shrinks the step instead of spreading.
    #[allow(clippy::manual_clamp)]
    pub fn integrate<F>(
        &self,
        f: F,
        t_end_s: f64,
        y0: SVector<f64, N>,
    ) -> Result<(SVector<f64, N>, usize), Dop853Error>
    where
        F: Fn(f64, &SVector<f64, N>, &mut SVector<f64, N>),
    {
        let mut t = 0.0;
        let mut y = y0;
        let mut h = if self.grid_steps {
            grid_step(self.h_max_s, 0.0, self.h0_s)
        } else {
            self.h0_s
        };
        let mut h_prev = 0.0f64;
        let mut k = [SVector::<f64, N>::zeros(); STAGES];
        f(t, &y, &mut k[0]);
        let mut evals = 1;
        let mut steps = 0;
        let mut rejected = false;
        loop {
            if t + h - t_end_s > 0.0 {
                let h_new = t_end_s - t;
                if h_new.abs() < f64::EPSILON * 10.0 {
                    return Ok((y, evals));
                }
                h = h_new;
            }
            if h.abs() < h_prev.abs() * 1e-14 {
                return Err(Dop853Error::StepSize {
                    t_s: t,
                    y: y.as_slice().to_vec(),
                });
            }
            if steps >= self.max_steps {
                return Err(Dop853Error::MaxSteps {
                    t_s: t,
                    y: y.as_slice().to_vec(),
                });
            }
            steps += 1;
            for i in 1..STAGES {
                let mut y_stage = y;
                for j in 0..i {
                    add_scaled(&mut y_stage, A[i][j] * h, &k[j]);
                }
                let mut ki = SVector::<f64, N>::zeros();
                f(t + C[i] * h, &y_stage, &mut ki);
                k[i] = ki;
            }
            let mut yseg = SVector::<f64, N>::zeros();
            for i in 0..STAGES {
                add_scaled(&mut yseg, B[i], &k[i]);
            }
            let mut y_new = y;
            add_scaled(&mut y_new, h, &yseg);
            evals += STAGES - 1;
            let mut err_state = SVector::<f64, N>::zeros();
            for j in 0..STAGES {
                add_scaled(&mut err_state, ER[j], &k[j]);
            }
            let mut err = self.error_norm(&y, &y_new, &err_state);
            let mut err2_state = yseg;
            for j in 0..STAGES {
                add_scaled(&mut err2_state, -BH[j], &k[j]);
            }
            let err2 = self.error_norm(&y, &y_new, &err2_state);
            let mut deno = err + 0.01 * err2;
            if deno <= 0.0 {
                deno = 1.0;
            }
            err = h.abs() * err * (1.0 / (deno * N as f64)).sqrt();
            let mut scale = SAFETY * err.powf(-(1.0 / ORDER));
            scale = scale.max(MIN_SCALE).min(MAX_SCALE);
            if err <= 1.0 {
                let mut dydt = SVector::<f64, N>::zeros();
                f(t + h, &y_new, &mut dydt);
                evals += 1;
                h_prev = h;
                t += h;
                y = y_new;
                k[0] = dydt;
                if rejected {
                    rejected = false;
                    scale = scale.min(1.0);
                }
            } else {
                rejected = true;
            }
            h *= scale;
            if h.abs() > self.h_max_s {
                h = h.signum() * self.h_max_s;
            }
            if self.grid_steps {
                h = grid_step(self.h_max_s, t, h);
            }
            if !rejected && (t_end_s - t).abs() <= f64::EPSILON * 10.0 {
                return Ok((y, evals));
            }
        }
    }
}
