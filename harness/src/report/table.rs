//! The builder of every table of the report: columns named with their unit, typed cells
//! (number with precision, signed number, spread "mean ± sd", text, status, count), escaping
//! done here so that no section writes cell markup itself.
//!
//! Text columns and cells are left-aligned (`class="l"`), figures right-aligned.

use std::fmt::Display;

use super::markup::{self, esc};
use crate::stats::Spread;

/// A column header: label, unit (shown as "label [unit]"), an optional second line.
#[derive(Debug, Clone)]
pub struct Col {
    label: String,
    unit: Option<String>,
    second_line: Option<String>,
    left: bool,
}

impl Col {
    /// A text column (left-aligned, no unit).
    pub fn text(label: &str) -> Self {
        Self {
            label: label.into(),
            unit: None,
            second_line: None,
            left: true,
        }
    }

    /// A figure with its unit ("–" for a count or a ratio without dimension).
    pub fn num(label: &str, unit: &str) -> Self {
        Self {
            unit: Some(unit.into()),
            left: false,
            ..Self::text(label)
        }
    }

    /// A right-aligned column whose cells carry their own meaning (no unit in the header).
    pub fn plain(label: &str) -> Self {
        Self {
            left: false,
            ..Self::text(label)
        }
    }

    /// Left-aligned instead.
    pub fn left(mut self) -> Self {
        self.left = true;
        self
    }

    /// A second header line (e.g. "mean ± sd").
    pub fn second_line(mut self, s: &str) -> Self {
        self.second_line = Some(s.into());
        self
    }

    fn html(&self) -> String {
        let mut content = esc(&self.label);
        if let Some(u) = &self.unit {
            content.push_str(&format!(" [{}]", esc(u)));
        }
        if let Some(l) = &self.second_line {
            content.push_str(&format!("<br>{}", esc(l)));
        }
        element("th", self.left.then_some("l"), None, &content)
    }
}

#[derive(Debug, Clone, Copy)]
enum Span {
    Cols(usize),
    Rows(usize),
}

/// One table cell.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Escaped content.
    html: String,
    class: Option<&'static str>,
    span: Option<Span>,
    header: bool,
}

impl Cell {
    fn right_aligned(html: String) -> Self {
        Self {
            html,
            class: None,
            span: None,
            header: false,
        }
    }

    /// Text, escaped, left-aligned.
    pub fn text(s: &str) -> Self {
        Self {
            class: Some("l"),
            ..Self::right_aligned(esc(s))
        }
    }

    /// Text set as code, left-aligned.
    pub fn code(s: &str) -> Self {
        Self {
            class: Some("l"),
            ..Self::right_aligned(format!("<code>{}</code>", esc(s)))
        }
    }

    /// An empty cell.
    pub fn empty() -> Self {
        Self::right_aligned(String::new())
    }

    /// A number with `prec` decimals ("—" if not finite).
    pub fn num(x: f64, prec: usize) -> Self {
        Self::right_aligned(markup::num(x, prec))
    }

    /// A number that may be missing ("—").
    pub fn opt(x: Option<f64>, prec: usize) -> Self {
        Self::right_aligned(markup::opt(x, prec))
    }

    /// A number with an explicit sign ("+1.2", "−1.2"; "—" if missing).
    pub fn signed(x: Option<f64>, prec: usize) -> Self {
        Self::right_aligned(markup::signed_opt(x, prec))
    }

    /// "mean ± sd" of a spread, the mean signed.
    pub fn spread(s: &Spread, prec: usize) -> Self {
        Self::right_aligned(markup::spread(s, prec))
    }

    /// An integer count or any other figure that formats itself.
    pub fn count(n: impl Display) -> Self {
        Self::right_aligned(esc(&n.to_string()))
    }

    /// A count that is highlighted as bad when above zero (failures, collisions).
    pub fn flagged(n: u64) -> Self {
        if n > 0 {
            Self::empty().then_bad(&n.to_string())
        } else {
            Self::count(n)
        }
    }

    /// A run status: "ok", or the status highlighted as bad.
    pub fn status(status: &str) -> Self {
        let c = Self::text("");
        if status == "ok" {
            c.then(status)
        } else {
            c.then_bad(status)
        }
    }

    /// Text of a whole cell highlighted as bad.
    pub fn failure(s: &str) -> Self {
        Self {
            class: Some("l bad"),
            ..Self::right_aligned(esc(s))
        }
    }

    /// Appends text.
    pub fn then(mut self, s: &str) -> Self {
        self.html.push_str(&esc(s));
        self
    }

    /// Appends text highlighted as bad.
    pub fn then_bad(mut self, s: &str) -> Self {
        self.html
            .push_str(&format!("<span class=\"bad\">{}</span>", esc(s)));
        self
    }

    /// Right-aligned instead.
    pub fn right(mut self) -> Self {
        self.class = None;
        self
    }

    /// Spans `n` columns.
    pub fn colspan(mut self, n: usize) -> Self {
        self.span = Some(Span::Cols(n));
        self
    }

    /// Spans `n` rows.
    pub fn rowspan(mut self, n: usize) -> Self {
        self.span = Some(Span::Rows(n));
        self
    }

    /// A header cell (`th`: row labels, totals).
    pub fn th(mut self) -> Self {
        self.header = true;
        self
    }

    fn html(&self) -> String {
        let tag = if self.header { "th" } else { "td" };
        element(tag, self.class, self.span, &self.html)
    }
}

fn element(tag: &str, class: Option<&str>, span: Option<Span>, content: &str) -> String {
    let mut open = format!("<{tag}");
    if let Some(c) = class {
        open.push_str(&format!(" class=\"{c}\""));
    }
    match span {
        Some(Span::Cols(n)) => open.push_str(&format!(" colspan=\"{n}\"")),
        Some(Span::Rows(n)) => open.push_str(&format!(" rowspan=\"{n}\"")),
        None => {}
    }
    format!("{open}>{content}</{tag}>")
}

/// A table: optional id, a header row (none for a list of labelled rows), rows of cells.
#[derive(Debug, Clone, Default)]
pub struct Table {
    id: Option<String>,
    columns: Vec<Col>,
    rows: Vec<Vec<Cell>>,
    tight_end: bool,
}

impl Table {
    /// A table with these columns (empty: no header row).
    pub fn new(columns: Vec<Col>) -> Self {
        Self {
            columns,
            ..Self::default()
        }
    }

    /// Sets the element id (what tests and links find the table by).
    pub fn id(mut self, id: &str) -> Self {
        self.id = Some(id.into());
        self
    }

    /// No line break between the last row and `</table>` (the layout some tables of the
    /// report have always had; kept so that a report stays byte-identical across versions).
    pub fn tight_end(mut self) -> Self {
        self.tight_end = true;
        self
    }

    /// Adds a row.
    pub fn row(&mut self, cells: Vec<Cell>) {
        self.rows.push(cells);
    }

    /// The table's HTML, ending in a line break.
    pub fn html(&self) -> String {
        let mut h = match &self.id {
            Some(id) => format!("<table id=\"{}\">", esc(id)),
            None => "<table>".into(),
        };
        if !self.columns.is_empty() {
            h.push_str("<tr>");
            h.extend(self.columns.iter().map(Col::html));
            h.push_str("</tr>");
        }
        h.push('\n');
        for (i, row) in self.rows.iter().enumerate() {
            h.push_str("<tr>");
            h.extend(row.iter().map(Cell::html));
            h.push_str("</tr>");
            if !(self.tight_end && i + 1 == self.rows.len()) {
                h.push('\n');
            }
        }
        h.push_str("</table>\n");
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_carry_units_and_left_alignment_of_text() {
        let t = Table::new(vec![
            Col::text("map"),
            Col::num("fuel", "g"),
            Col::num("relative fuel", "%").second_line("mean ± sd"),
            Col::plain("runs"),
        ]);
        assert_eq!(
            t.html(),
            "<table><tr><th class=\"l\">map</th><th>fuel [g]</th>\
             <th>relative fuel [%]<br>mean ± sd</th><th>runs</th></tr>\n</table>\n"
        );
    }

    #[test]
    fn every_text_is_escaped_once() {
        let mut t = Table::new(vec![Col::num("a<b", "g/s & more")]).id("x\"y");
        t.row(vec![Cell::text("<script>'&'</script>")]);
        t.row(vec![Cell::status("fail<ed>"), Cell::code("a&b")]);
        let h = t.html();
        assert!(
            h.starts_with("<table id=\"x&quot;y\"><tr><th>a&lt;b [g/s &amp; more]</th>"),
            "{h}"
        );
        assert!(
            h.contains("<td class=\"l\">&lt;script&gt;&#39;&amp;&#39;&lt;/script&gt;</td>"),
            "{h}"
        );
        assert!(
            h.contains("<td class=\"l\"><span class=\"bad\">fail&lt;ed&gt;</span></td>"),
            "{h}"
        );
        assert!(h.contains("<code>a&amp;b</code>"), "{h}");
        assert!(!h.contains("<script>"), "{h}");
    }

    #[test]
    fn signed_cells_show_the_sign_and_a_true_minus() {
        let cell = |c: Cell| c.html();
        assert_eq!(cell(Cell::signed(Some(1.24), 1)), "<td>+1.2</td>");
        assert_eq!(cell(Cell::signed(Some(-1.26), 1)), "<td>−1.3</td>");
        // Rounds to zero: no sign either way.
        assert_eq!(cell(Cell::signed(Some(0.04), 1)), "<td>0.0</td>");
        assert_eq!(cell(Cell::signed(Some(-0.04), 1)), "<td>0.0</td>");
        assert_eq!(cell(Cell::signed(None, 1)), "<td>—</td>");
        assert_eq!(
            cell(Cell::spread(&Spread::of(vec![-6.0, -8.0]), 2)),
            "<td>−7.00 ± 1.41</td>"
        );
        assert_eq!(
            cell(Cell::spread(&Spread::of(vec![3.0]), 2)),
            "<td>+3.00</td>"
        );
    }

    #[test]
    fn spans_header_cells_flags_and_the_tight_end() {
        let mut t = Table::default().tight_end();
        t.row(vec![
            Cell::text("runs").th(),
            Cell::text("4 (3 ok")
                .then(", ")
                .then_bad("1 failed")
                .then(")"),
        ]);
        t.row(vec![
            Cell::text("none").colspan(4),
            Cell::flagged(0),
            Cell::flagged(2),
        ]);
        t.row(vec![
            Cell::num(2.0, 0).rowspan(2).th(),
            Cell::failure("unreadable"),
        ]);
        assert_eq!(
            t.html(),
            "<table>\n<tr><th class=\"l\">runs</th><td class=\"l\">4 (3 ok, <span class=\"bad\">1 failed</span>)</td></tr>\n\
             <tr><td class=\"l\" colspan=\"4\">none</td><td>0</td><td><span class=\"bad\">2</span></td></tr>\n\
             <tr><th rowspan=\"2\">2</th><td class=\"l bad\">unreadable</td></tr></table>\n"
        );
    }
}
