//! Reporting: the IIGN metrics, the tables (`report.md/.csv/.json`), `report.html`, plots, pictures and the step timeline.

pub mod metrics;
pub mod pictures;
pub mod plot;
pub mod report_html;
pub mod tables;
pub mod timeline;
