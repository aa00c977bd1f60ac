//! Short-memory estimate of the unmodelled axial torque from the recent spin-rate
//! residuals, with its memory chosen by prequential (one-step-ahead) validation on the
//! history itself.
//!
//! **Why.** The spin-down of a passive spinner is smooth in the eddy-current model
//! (dW/dt = −P W B⊥²/I_z, seed 000 eq. 09 spin-averaged), but the CCS records show the
//! decay rate changing in steps: SCD1 loses 0.10 rpm/day until 3 August 1993, 0.19 rpm/day
//! from 4 August and 0.07 rpm/day from 24 August (seed 001 Table 1); SCD2's rate goes
//! up, flat and down between its coil manoeuvres (Table 2). A 14-day fit of P averages
//! over such a step and lags it by about a week. The spin-rate residuals of the fit
//! (recorded − predicted rate over each record pair) then carry the current level of the
//! unmodelled axial torque N_a, which this module estimates as the mean of the last n
//! residual rates of the current arc:
//!
//!   N_a = I_z · (1/n) Σ_{last n pairs} (W_rec,j − W_pred,j)/Δt_j        (N·m)
//!
//! added to the model as an axial (k̂) bias torque, dW/dt += N_a/I_z (Euler's equation
//! about the spin axis).
//!
//! **Memory chosen from the history only.** n is chosen among [`MEMORY_CANDIDATES`]
//! (0 = no correction) by prequential validation: each residual rate of the window is
//! predicted by the mean of the up to n residual rates before it in the same arc, and the
//! n with the smallest mean absolute one-step error wins (ties → the shorter memory, and
//! n = 0 first). Everything used is in the fit window, i.e. strictly before the cutoff.
//!
//! **Manoeuvres reset the memory.** Only residuals of the current arc (the arc the
//! history's last record belongs to) enter N_a: an attitude manoeuvre (SCD2's coil
//! operations) changes the spin-rate trend, so a prediction that starts from a manoeuvre
//! record gets no correction until the new arc has record pairs of its own.
//!
//! Pure arithmetic: no IO, no propagation (the caller supplies the residuals).

use chrono::NaiveDate;
use serde::Serialize;

/// Memory lengths (record pairs) tried; 0 means no correction.
pub const MEMORY_CANDIDATES: [usize; 6] = [0, 1, 2, 3, 5, 7];

/// One spin-rate residual: recorded − predicted rate of change over one record pair.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RateResidual {
    /// First record of the arc the pair belongs to.
    pub arc_start: NaiveDate,
    /// The pair's end date.
    pub end: NaiveDate,
    /// (W_rec − W_pred)/Δt (rpm/day).
    pub rate_rpm_per_day: f64,
}

/// The prequential score of one memory length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MemoryScore {
    /// Memory (pairs; 0 = no correction).
    pub memory_pairs: usize,
    /// Mean |one-step error| of the residual rate (rpm/day).
    pub mean_abs_error_rpm_per_day: f64,
}

/// The chosen correction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpinRateCorrection {
    /// Chosen memory (pairs; 0 = no correction).
    pub memory_pairs: usize,
    /// Residual rates of the current arc averaged (≤ memory_pairs; 0 = no correction).
    pub pairs_used: usize,
    /// The correction to dW/dt (rpm/day).
    pub rate_rpm_per_day: f64,
    /// One-step scores of every candidate, over `scored_steps` steps.
    pub scores: Vec<MemoryScore>,
    /// Residuals that had at least one earlier residual in their arc (the steps scored).
    pub scored_steps: usize,
}

impl SpinRateCorrection {
    /// No correction (no scorable steps, or n = 0 chosen).
    fn none(scores: Vec<MemoryScore>, scored_steps: usize) -> Self {
        Self {
            memory_pairs: 0,
            pairs_used: 0,
            rate_rpm_per_day: 0.0,
            scores,
            scored_steps,
        }
    }
}

fn mean_of_last(v: &[f64], n: usize) -> f64 {
    if n == 0 || v.is_empty() {
        return 0.0;
    }
    let tail = &v[v.len().saturating_sub(n)..];
    tail.iter().sum::<f64>() / tail.len() as f64
}

/// Chooses the memory by prequential validation over `residuals` (in date order) and
/// returns the correction for a prediction starting in the arc that begins at
/// `current_arc_start`.
pub fn select(residuals: &[RateResidual], current_arc_start: NaiveDate) -> SpinRateCorrection {
    // Split into arcs (consecutive residuals with the same arc start).
    let mut arcs: Vec<(NaiveDate, Vec<f64>)> = Vec::new();
    for r in residuals {
        match arcs.last_mut() {
            Some((start, v)) if *start == r.arc_start => v.push(r.rate_rpm_per_day),
            _ => arcs.push((r.arc_start, vec![r.rate_rpm_per_day])),
        }
    }
    let scored_steps: usize = arcs.iter().map(|(_, v)| v.len().saturating_sub(1)).sum();
    let scores: Vec<MemoryScore> = MEMORY_CANDIDATES
        .iter()
        .map(|&n| {
            let total: f64 = arcs
                .iter()
                .flat_map(|(_, v)| {
                    (1..v.len()).map(move |j| (v[j] - mean_of_last(&v[..j], n)).abs())
                })
                .sum();
            MemoryScore {
                memory_pairs: n,
                mean_abs_error_rpm_per_day: if scored_steps == 0 {
                    f64::NAN
                } else {
                    total / scored_steps as f64
                },
            }
        })
        .collect();
    if scored_steps == 0 {
        return SpinRateCorrection::none(scores, 0);
    }
    // First minimum in candidate order: n = 0 on a tie, then the shorter memory.
    let best = scores.iter().fold(scores[0], |b, s| {
        if s.mean_abs_error_rpm_per_day < b.mean_abs_error_rpm_per_day {
            *s
        } else {
            b
        }
    });
    let current: &[f64] = arcs
        .iter()
        .rev()
        .find(|(start, _)| *start == current_arc_start)
        .map(|(_, v)| v.as_slice())
        .unwrap_or(&[]);
    if best.memory_pairs == 0 {
        return SpinRateCorrection::none(scores, scored_steps);
    }
    // The chosen memory is reported even when the current arc has no pairs yet (a
    // prediction from a manoeuvre record): then nothing is averaged and there is no
    // correction.
    let used = best.memory_pairs.min(current.len());
    SpinRateCorrection {
        memory_pairs: best.memory_pairs,
        pairs_used: used,
        rate_rpm_per_day: mean_of_last(current, used),
        scores,
        scored_steps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(day: u32) -> NaiveDate {
        NaiveDate::from_ymd_opt(2000, 1, day).unwrap()
    }

    fn series(arc_start: u32, rates: &[f64]) -> Vec<RateResidual> {
        rates
            .iter()
            .enumerate()
            .map(|(k, &r)| RateResidual {
                arc_start: d(arc_start),
                end: d(arc_start + 1 + k as u32),
                rate_rpm_per_day: r,
            })
            .collect()
    }

    #[test]
    fn a_step_in_the_decay_rate_is_followed_with_a_short_memory() {
        // Residuals of a fit that averaged over a step: +0.04 before, −0.05 after.
        let r = series(
            1,
            &[0.04, 0.04, 0.04, 0.04, 0.04, -0.05, -0.05, -0.05, -0.05],
        );
        let c = select(&r, d(1));
        // n = 1 predicts every step but the jump exactly: total error 0.09 over 8 steps.
        assert_eq!(c.memory_pairs, 1, "{c:?}");
        assert!((c.scores[1].mean_abs_error_rpm_per_day - 0.09 / 8.0).abs() < 1e-12);
        assert!((c.rate_rpm_per_day + 0.05).abs() < 1e-12);
        assert_eq!(c.pairs_used, 1);
        assert_eq!(c.scored_steps, 8);
    }

    #[test]
    fn white_noise_gets_no_correction() {
        // Alternating residuals around zero: any mean of the past predicts them worse than 0.
        let r = series(1, &[0.01, -0.01, 0.01, -0.01, 0.01, -0.01, 0.01, -0.01]);
        let c = select(&r, d(1));
        assert_eq!(c.memory_pairs, 0, "{c:?}");
        assert_eq!(c.rate_rpm_per_day, 0.0);
    }

    #[test]
    fn a_constant_offset_is_followed_and_ties_go_to_the_shorter_memory() {
        let r = series(1, &[0.03; 6]);
        let c = select(&r, d(1));
        // All n ≥ 1 predict perfectly; the first (shortest) wins and gives the offset.
        assert_eq!(c.memory_pairs, 1);
        assert!((c.rate_rpm_per_day - 0.03).abs() < 1e-15);
    }

    #[test]
    fn a_manoeuvre_resets_the_memory() {
        let mut r = series(1, &[0.05, 0.05, 0.05, 0.05]);
        // The history ends with a manoeuvre record on day 6 (no pairs in its arc yet).
        let c = select(&r, d(6));
        assert_eq!(c.memory_pairs, 1);
        assert_eq!(c.pairs_used, 0);
        assert_eq!(c.rate_rpm_per_day, 0.0);
        // One pair into the new arc: only that arc's residual is used, never the old one's.
        r.extend(series(6, &[-0.02]));
        let c = select(&r, d(6));
        assert!((c.rate_rpm_per_day + 0.02).abs() < 1e-15, "{c:?}");
        // Steps are scored within arcs only: the new arc's first residual is not a step.
        assert_eq!(c.scored_steps, 3);
    }

    #[test]
    fn nothing_to_score_means_no_correction() {
        let c = select(&series(1, &[0.2]), d(1));
        assert_eq!(c.scored_steps, 0);
        assert_eq!(c.memory_pairs, 0);
        assert!(
            c.scores
                .iter()
                .all(|s| s.mean_abs_error_rpm_per_day.is_nan())
        );
        let c = select(&[], d(1));
        assert_eq!(c.rate_rpm_per_day, 0.0);
    }
}
