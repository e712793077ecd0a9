//! The report document: one HTML file with inline CSS and inline SVG, made of the sections in
//! [`super::sections`] (what was run, the simple scenario, Maps A–F with Table I, the
//! disturbed scenarios and the unsteady-lead sweep, safety, timing), each built from [`super::table::Table`]s and [`super::figure`]s.

use super::ReportParams;
use super::data::SuiteData;
use super::paper::PaperResults;
use super::sections;

const CSS: &str = r#"
body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;color:#1d1d1d;margin:24px auto;max-width:1180px;padding:0 16px;line-height:1.4;font-size:14px}
h1{font-size:24px;margin:0 0 4px}h2{font-size:19px;margin:28px 0 8px;border-bottom:2px solid #1f67b3;padding-bottom:3px}
h3{font-size:15px;margin:18px 0 6px}
table{border-collapse:collapse;margin:6px 0 12px;font-size:13px}
th,td{border:1px solid #c8c8c8;padding:3px 8px;text-align:right;vertical-align:top}
th{background:#eef2f7;font-weight:600}
td.l,th.l{text-align:left}
tr:nth-child(even) td{background:#fafafa}
.note{color:#555;font-size:12.5px;margin:4px 0 10px}
.warn{background:#fff4e0;border-left:4px solid #e08a00;padding:6px 10px;margin:8px 0}
.bad{color:#b00020;font-weight:600}
.plots{display:flex;flex-wrap:wrap;gap:10px}
.plots figure{margin:0}
figure svg{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:12px;color:#555}
code{font-size:12.5px;background:#f3f3f3;padding:0 3px}
"#;

/// Renders the whole report.
pub fn render(data: &SuiteData, paper: &PaperResults, params: &ReportParams) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n");
    h.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    h.push_str("<title>MultiCruise validation report</title>\n<style>");
    h.push_str(CSS);
    h.push_str("</style></head><body>\n");
    sections::inputs::section(&mut h, data, paper);
    sections::simple::section(&mut h, data, paper, params);
    sections::maps::section(&mut h, data, paper, params);
    sections::disturbed::section(&mut h, data, paper, params);
    sections::safety::section(&mut h, data, paper);
    sections::timing::section(&mut h, data);
    h.push_str("</body></html>\n");
    h
}
