//! Evaluation: IIGN metrics, episode runs, records and reports.
