//! The JUnit XML report of a comparison: one testsuite, one testcase per run.

use std::fmt::Write as _;

use super::{Comparison, Verdict};

fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            // XML 1.0 forbids most control characters, even escaped.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => o.push(' '),
            c => o.push(c),
        }
    }
    o
}

/// The JUnit XML document: one testsuite, one testcase per run.
pub fn junit_xml(c: &Comparison) -> String {
    let blocking = c.blocking_input_changes();
    let failures = c.regressed() + usize::from(!blocking.is_empty());
    let skipped = c
        .runs
        .iter()
        .filter(|r| matches!(r.verdict, Verdict::New | Verdict::GoneFailed))
        .count();
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        s,
        "<testsuite name=\"multicruise regress\" tests=\"{}\" failures=\"{failures}\" errors=\"0\" skipped=\"{skipped}\">",
        c.runs.len() + 1
    );
    let _ = write!(s, "  <testcase classname=\"regress\" name=\"inputs\"");
    if blocking.is_empty() {
        let _ = writeln!(s, "/>");
    } else {
        let msg: Vec<&str> = blocking.iter().map(|c| c.text.as_str()).collect();
        let _ = writeln!(
            s,
            ">\n    <failure type=\"input-change\" message=\"{}\">{}</failure>\n  </testcase>",
            xml_escape(&msg.join("; ")),
            xml_escape(&msg.join("\n"))
        );
    }
    for r in &c.runs {
        let _ = write!(
            s,
            "  <testcase classname=\"regress.{}.{}\" name=\"{}\"",
            xml_escape(&r.key.map),
            xml_escape(&r.key.traffic),
            xml_escape(&r.id)
        );
        match r.verdict {
            Verdict::Regressed | Verdict::StillFailed => {
                let msg = r.reasons.join("; ");
                let _ = writeln!(
                    s,
                    ">\n    <failure type=\"regression\" message=\"{}\">{}</failure>\n  </testcase>",
                    xml_escape(&msg),
                    xml_escape(&r.reasons.join("\n"))
                );
            }
            Verdict::New | Verdict::GoneFailed => {
                let _ = writeln!(
                    s,
                    ">\n    <skipped message=\"{}\"/>\n  </testcase>",
                    xml_escape(r.verdict.as_str())
                );
            }
            Verdict::Pass | Verdict::Fixed => {
                let _ = writeln!(s, "/>");
            }
        }
    }
    s.push_str("</testsuite>\n");
    s
}
