//! MSP: mean success per question, as the paper recomputes it.

/// MSP = `(SR - SR_baseline) / Avg Q`, with SR in percent and `SR_baseline` the no-dialogue
/// success rate of the same method family (SAIN-D0 for SAIN variants).
///
/// `None` when `avg_questions` is not positive (the paper prints 0.00 for no-dialogue rows)
/// or any input is not finite.
///
/// The paper divides unrounded averages, so recomputing from its printed two-decimal Avg Q
/// can differ in the last digit: SAIN-D gives (25.4 - 11.6) / 4.58 = 3.013, printed as 3.02
/// (an Avg Q of 4.575, which prints as 4.58, gives 3.016).
///
/// ```
/// use sain_eval::report::metrics::msp;
/// assert_eq!(msp(20.6, 11.6, 1.0).map(|m| (m * 100.0).round() / 100.0), Some(9.0));
/// assert_eq!(msp(11.6, 11.6, 0.0), None);
/// ```
pub fn msp(sr_pct: f64, baseline_sr_pct: f64, avg_questions: f64) -> Option<f64> {
    let finite = sr_pct.is_finite() && baseline_sr_pct.is_finite() && avg_questions.is_finite();
    (finite && avg_questions > 0.0).then(|| (sr_pct - baseline_sr_pct) / avg_questions)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Option<f64>, b: f64, tol: f64) -> bool {
        a.is_some_and(|a| (a - b).abs() < tol)
    }

    #[test]
    fn papers_sain_rows() {
        // SAIN-D1 (Info Only): 9.00.
        assert!(close(msp(20.6, 11.6, 1.00), 9.0, 1e-9));
        // SAIN-D: 13.8 / 4.58 = 3.0131, printed 3.02 from an unrounded Avg Q.
        assert!(close(msp(25.4, 11.6, 4.58), 3.0131, 1e-4));
        assert!(close(msp(25.4, 11.6, 4.575), 3.0164, 1e-4));
        // Info+Route: 11.0 / 2.67 = 4.12, printed 4.13 (unrounded Avg Q).
        assert!(close(msp(22.6, 11.6, 2.67), 4.1199, 1e-4));
    }

    #[test]
    fn papers_vlln_row_against_its_own_family() {
        // VLLN-D against VLLN-D0: (20.2 - 15.4) / 1.76 = 2.727, printed 2.73.
        assert!(close(msp(20.2, 15.4, 1.76), 2.7273, 1e-4));
    }

    #[test]
    fn losing_success_gives_a_negative_msp() {
        assert!(close(msp(10.0, 12.0, 2.0), -1.0, 1e-12));
    }

    #[test]
    fn no_questions_or_bad_inputs_give_none() {
        assert_eq!(msp(11.6, 11.6, 0.0), None);
        assert_eq!(msp(20.0, 11.6, -1.0), None);
        assert_eq!(msp(f64::NAN, 11.6, 1.0), None);
        assert_eq!(msp(20.0, 11.6, f64::INFINITY), None);
    }
}
