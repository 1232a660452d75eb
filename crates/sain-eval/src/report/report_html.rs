//! `report.html`: a static, self-contained page of a run (inline CSS and script, no network):
//! the report's tables, the budget plot, and every episode as a row (variant, episode,
//! outcome, failure kind, questions, SPL, NE, steps) that sorts by a click on a column header
//! and filters by text, variant and outcome; each row opens its dialogue inline and links the
//! episode's pictures when the run folder holds them (`pictures/<variant>/<episode>/*.png`).
//!
//! The page's state can also be given in the address's fragment, which is how a headless
//! browser test drives it: `#sort=spl&dir=desc&q=chair&variant=sain-d&outcome=fail` (every
//! part optional). The script reports what it shows in `#shown` ("N of M episodes").

use std::fmt::Write;
use std::path::{Path, PathBuf};

use crate::report::tables::Report;
use crate::store::records::EpisodeRecord;

/// Pictures of one episode, as paths relative to the page.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EpisodePictures {
    /// Relative paths of the PNG files.
    pub files: Vec<String>,
}

/// What the page shows besides the report.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HtmlInputs<'a> {
    /// The episode records (rows), in any order.
    pub records: &'a [EpisodeRecord],
    /// The plot, as a path relative to the page, if there is one.
    pub plot: Option<String>,
    /// Pictures per (variant, episode id).
    pub pictures: Vec<((String, String), EpisodePictures)>,
}

/// HTML-escapes text for element content and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// A Markdown pipe table (as the report writes them) as an HTML table.
fn markdown_table_html(markdown: &str) -> String {
    let mut out = String::from("<table class=\"summary\">\n");
    let mut header = true;
    for line in markdown
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with('|'))
    {
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if cells
            .iter()
            .all(|c| !c.is_empty() && c.chars().all(|ch| matches!(ch, '-' | ':')))
        {
            continue;
        }
        let tag = if header { "th" } else { "td" };
        out.push_str("<tr>");
        for c in cells {
            let _ = write!(out, "<{tag}>{}</{tag}>", escape(c));
        }
        out.push_str("</tr>\n");
        header = false;
    }
    out.push_str("</table>\n");
    out
}

/// A number for a cell and its sort key (`-` and an empty key when unknown).
fn number(value: Option<f64>, decimals: usize) -> (String, String) {
    match value.filter(|v| v.is_finite()) {
        Some(v) => (format!("{v:.decimals$}"), format!("{v}")),
        None => ("-".into(), String::new()),
    }
}

const STYLE: &str = r#"
body { font-family: system-ui, sans-serif; margin: 1.5em; color: #222; }
h1 { font-size: 1.4em; } h2 { font-size: 1.15em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th:first-child, td:first-child, td.text { text-align: left; }
table.summary tr:nth-child(even) td { background: #f6f6f6; }
#episodes th { cursor: pointer; user-select: none; background: #eef2f7; position: sticky; top: 0; }
#episodes th[data-dir="asc"]::after { content: " \25B2"; }
#episodes th[data-dir="desc"]::after { content: " \25BC"; }
#episodes tr.success td.outcome { color: #08752e; } #episodes tr.fail td.outcome { color: #b3161b; }
details summary { cursor: pointer; color: #1f5fa8; }
.dialogue { text-align: left; margin: 0.3em 0; } .dialogue dt { font-weight: 600; } .dialogue dd { margin: 0 0 0.4em 1em; }
.controls { margin: 0.6em 0; display: flex; gap: 1em; flex-wrap: wrap; align-items: center; }
img.plot { max-width: 100%; border: 1px solid #ddd; }
.pictures img { max-width: 420px; margin: 0.2em; border: 1px solid #ddd; }
"#;

const SCRIPT: &str = r#"
(function () {
  var table = document.getElementById('episodes');
  var body = table.tBodies[0];
  var heads = Array.prototype.slice.call(table.tHead.rows[0].cells);
  var filter = document.getElementById('filter');
  var variant = document.getElementById('variant');
  var outcome = document.getElementById('outcome');
  var shown = document.getElementById('shown');
  var rows = Array.prototype.slice.call(body.rows);
  function key(row, col) {
    var cell = row.cells[col];
    var k = cell.getAttribute('data-key');
    return k === null ? cell.textContent.trim() : k;
  }
  function sortBy(col, dir) {
    var numeric = heads[col].getAttribute('data-type') === 'number';
    var sign = dir === 'desc' ? -1 : 1;
    var sorted = rows.slice().sort(function (a, b) {
      var x = key(a, col), y = key(b, col);
      if (numeric) {
        // Unknown values last in either direction.
        if (x === '' || y === '') { return (x === '') - (y === ''); }
        var d = parseFloat(x) - parseFloat(y);
        if (d !== 0) { return sign * d; }
      } else {
        var c = x.localeCompare(y);
        if (c !== 0) { return sign * c; }
      }
      return rows.indexOf(a) - rows.indexOf(b);
    });
    sorted.forEach(function (r) { body.appendChild(r); });
    heads.forEach(function (h, i) {
      if (i === col) { h.setAttribute('data-dir', dir); } else { h.removeAttribute('data-dir'); }
    });
  }
  function apply() {
    var q = filter.value.trim().toLowerCase();
    var v = variant.value, o = outcome.value, n = 0;
    rows.forEach(function (r) {
      var ok = (v === '' || r.getAttribute('data-variant') === v) &&
               (o === '' || r.getAttribute('data-outcome') === o) &&
               (q === '' || r.textContent.toLowerCase().indexOf(q) >= 0);
      r.hidden = !ok;
      if (ok) { n += 1; }
    });
    shown.textContent = n + ' of ' + rows.length + ' episodes';
  }
  heads.forEach(function (h, i) {
    h.addEventListener('click', function () {
      sortBy(i, h.getAttribute('data-dir') === 'asc' ? 'desc' : 'asc');
    });
  });
  [filter, variant, outcome].forEach(function (el) {
    el.addEventListener('input', apply);
    el.addEventListener('change', apply);
  });
  // State from the address fragment: #sort=COLUMN&dir=asc|desc&q=TEXT&variant=V&outcome=O.
  var state = {};
  location.hash.replace(/^#/, '').split('&').forEach(function (part) {
    var i = part.indexOf('=');
    if (i > 0) { state[decodeURIComponent(part.slice(0, i))] = decodeURIComponent(part.slice(i + 1)); }
  });
  if (state.q !== undefined) { filter.value = state.q; }
  if (state.variant !== undefined) { variant.value = state.variant; }
  if (state.outcome !== undefined) { outcome.value = state.outcome; }
  if (state.sort !== undefined) {
    heads.forEach(function (h, i) {
      if (h.getAttribute('data-col') === state.sort) { sortBy(i, state.dir === 'desc' ? 'desc' : 'asc'); }
    });
  }
  apply();
  document.body.setAttribute('data-ready', 'yes');
})();
"#;

/// The page.
pub fn report_html(report: &Report, inputs: &HtmlInputs<'_>) -> String {
    let mut out = String::new();
    let title = escape(&report.title);
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{title}</h1>\n"
    );
    let _ = writeln!(
        out,
        "<p>{} episodes of the built-in IIGN world. SR, SPL and OS in percent, NE in metres, Steps and Avg Q per episode. The same tables as <a href=\"report.md\">report.md</a>.</p>",
        report.episodes
    );
    out.push_str("<h2>Results</h2>\n");
    out.push_str(&markdown_table_html(&report.results_table_markdown()));
    out.push_str("<h2>Failures</h2>\n");
    out.push_str(&markdown_table_html(&report.failure_table_markdown()));
    out.push_str("<h2>Intervals and counters</h2>\n");
    out.push_str(&markdown_table_html(&report.details_table_markdown()));
    if let Some(plot) = &inputs.plot {
        let _ = writeln!(
            out,
            "<h2>SR and SPL against questions</h2>\n<img class=\"plot\" src=\"{}\" alt=\"SR and SPL against Avg Q\">",
            escape(plot)
        );
    }

    // Episode rows: in the report's variant order, then by episode id.
    let order: Vec<&str> = report.rows.iter().map(|r| r.variant.as_str()).collect();
    let mut records: Vec<&EpisodeRecord> = inputs
        .records
        .iter()
        .filter(|r| order.contains(&r.variant.as_str()))
        .collect();
    records.sort_by(|a, b| {
        let ia = order.iter().position(|v| *v == a.variant);
        let ib = order.iter().position(|v| *v == b.variant);
        ia.cmp(&ib).then_with(|| a.episode_id.cmp(&b.episode_id))
    });
    out.push_str("<h2>Episodes</h2>\n<div class=\"controls\">\n<label>Filter <input id=\"filter\" type=\"search\" placeholder=\"any text\"></label>\n<label>Variant <select id=\"variant\"><option value=\"\">all</option>");
    for r in &report.rows {
        let _ = write!(
            out,
            "<option value=\"{}\">{}</option>",
            escape(&r.variant),
            escape(&r.variant)
        );
    }
    out.push_str("</select></label>\n<label>Outcome <select id=\"outcome\"><option value=\"\">all</option><option value=\"success\">success</option><option value=\"fail\">fail</option></select></label>\n<span id=\"shown\"></span>\n</div>\n");
    out.push_str("<table id=\"episodes\">\n<thead><tr>");
    for (col, name, kind) in [
        ("variant", "Variant", "text"),
        ("episode", "Episode", "text"),
        ("category", "Target", "text"),
        ("outcome", "Outcome", "text"),
        ("failure", "Failure", "text"),
        ("questions", "Questions", "number"),
        ("spl", "SPL", "number"),
        ("ne", "NE (m)", "number"),
        ("steps", "Steps", "number"),
        ("details", "Dialogue and pictures", "text"),
    ] {
        let _ = write!(
            out,
            "<th data-col=\"{col}\" data-type=\"{kind}\">{name}</th>"
        );
    }
    out.push_str("</tr></thead>\n<tbody>\n");
    for r in records {
        let outcome = if r.success { "success" } else { "fail" };
        let failure = r.failure.map_or("-", |f| f.name());
        let (spl, spl_key) = number(Some(r.spl), 3);
        let (ne, ne_key) = number(r.ne_m, 2);
        let _ = write!(
            out,
            "<tr class=\"{outcome}\" data-variant=\"{v}\" data-outcome=\"{outcome}\"><td class=\"text\">{v}</td><td class=\"text\">{e}</td><td class=\"text\">{c}</td><td class=\"text outcome\">{outcome}</td><td class=\"text\">{failure}</td><td data-key=\"{q}\">{q}</td><td data-key=\"{spl_key}\">{spl}</td><td data-key=\"{ne_key}\">{ne}</td><td data-key=\"{s}\">{s}</td><td class=\"text\">",
            v = escape(&r.variant),
            e = escape(&r.episode_id),
            c = escape(&r.target_category),
            q = r.questions.total,
            s = r.steps,
        );
        let pictures = inputs
            .pictures
            .iter()
            .find(|((v, e), _)| *v == r.variant && *e == r.episode_id)
            .map(|(_, p)| p);
        let _ = write!(
            out,
            "<details><summary>{} turn(s){}</summary><dl class=\"dialogue\">",
            r.dialogue.len(),
            pictures.map_or(String::new(), |p| format!(", {} picture(s)", p.files.len()))
        );
        for turn in &r.dialogue {
            let kind = turn.kind.map_or("refused", |k| k.name());
            let _ = write!(
                out,
                "<dt>step {}, {}: {}</dt><dd>{}</dd>",
                turn.step_index,
                escape(kind),
                escape(&turn.question),
                escape(&turn.answer)
            );
        }
        out.push_str("</dl>");
        if let Some(p) = pictures {
            out.push_str("<div class=\"pictures\">");
            for f in &p.files {
                let f = escape(f);
                let _ = write!(
                    out,
                    "<a href=\"{f}\"><img loading=\"lazy\" src=\"{f}\" alt=\"{f}\"></a>"
                );
            }
            out.push_str("</div>");
        }
        out.push_str("</details></td></tr>\n");
    }
    let _ = write!(
        out,
        "</tbody>\n</table>\n<script>{SCRIPT}</script>\n</body>\n</html>\n"
    );
    out
}

/// The folder, under a run folder, of an episode's pictures: `pictures/<variant>/<episode>`.
pub fn pictures_dir(run_dir: &Path, variant: &str, episode_id: &str) -> PathBuf {
    run_dir.join(PICTURES_DIR).join(variant).join(episode_id)
}

/// The folder of pictures in a run folder.
pub const PICTURES_DIR: &str = "pictures";

/// The PNG files of one episode's picture folder, relative to the run folder, sorted; empty
/// when there is no such folder.
fn pictures_of(run_dir: &Path, variant: &str, episode_id: &str) -> Vec<String> {
    let dir = pictures_dir(run_dir, variant, episode_id);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut files: Vec<String> = entries
        .filter_map(Result::ok)
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|name| name.ends_with(".png"))
        .map(|name| format!("{PICTURES_DIR}/{variant}/{episode_id}/{name}"))
        .collect();
    files.sort();
    files
}

/// The page of a run folder: its records, its plot (when `budget_plot.png` is there) and the
/// pictures found under `pictures/`.
pub fn report_html_of_folder(report: &Report, records: &[EpisodeRecord], run_dir: &Path) -> String {
    let plot_name = crate::store::run_folder::PLOT_FILE;
    let plot = run_dir
        .join(plot_name)
        .exists()
        .then(|| plot_name.to_string());
    let pictures = records
        .iter()
        .filter_map(|r| {
            let files = pictures_of(run_dir, &r.variant, &r.episode_id);
            (!files.is_empty()).then(|| {
                (
                    (r.variant.clone(), r.episode_id.clone()),
                    EpisodePictures { files },
                )
            })
        })
        .collect();
    report_html(
        report,
        &HtmlInputs {
            records,
            plot,
            pictures,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::tables::{build_report, ReportOptions};
    use crate::test_support::record;

    #[test]
    fn every_record_is_a_row_with_escaped_text_and_its_dialogue() {
        let mut a = record("sain-d", "ep-1", true);
        a.target_category = "<chair>".into();
        let b = record("fbe", "ep-1", false);
        let records = vec![a, b];
        let variants = vec!["fbe".to_string(), "sain-d".to_string()];
        let report = build_report(
            &records,
            &variants,
            &["ep-1".to_string()],
            None,
            &ReportOptions::default(),
        );
        let inputs = HtmlInputs {
            records: &records,
            plot: Some("budget_plot.png".into()),
            pictures: vec![(
                ("fbe".into(), "ep-1".into()),
                EpisodePictures {
                    files: vec!["pictures/fbe/ep-1/topdown.png".into()],
                },
            )],
        };
        let html = report_html(&report, &inputs);
        assert_eq!(html.matches("<tr class=\"").count(), 2);
        // fbe first (the report's order).
        let fbe = html.find("data-variant=\"fbe\"").expect("fbe row");
        let sain = html.find("data-variant=\"sain-d\"").expect("sain-d row");
        assert!(fbe < sain);
        assert!(html.contains("&lt;chair&gt;") && !html.contains("<chair>"));
        assert!(html.contains("src=\"pictures/fbe/ep-1/topdown.png\""));
        assert!(html.contains("<img class=\"plot\" src=\"budget_plot.png\""));
        assert!(!html.contains("http://") && !html.contains("https://"));
        // The summary tables came through as HTML.
        assert!(html.contains("<th>Method</th>"), "{html}");
    }

    #[test]
    fn markdown_tables_become_html_tables() {
        let t = markdown_table_html("| A | B |\n|---|---:|\n| 1 | x<y |\n");
        assert_eq!(
            t,
            "<table class=\"summary\">\n<tr><th>A</th><th>B</th></tr>\n<tr><td>1</td><td>x&lt;y</td></tr>\n</table>\n"
        );
        assert_eq!(escape("a&\"'"), "a&amp;&quot;&#39;");
    }
}
