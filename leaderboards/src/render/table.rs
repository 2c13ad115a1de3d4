//! One table model for both renderings: a [`Table`] is built once from the board
//! (`super::tables`) and written by the Markdown renderer (`super::markdown::table`) and
//! the HTML renderer (`super::html::table`), so no table is written twice and the two
//! renderings cannot disagree on a column, a cell or a header.
//!
//! Cells are sequences of typed [`Span`]s: plain text (escaped by each renderer for its
//! markup), code, links to an entry's section, emphasis, and formatted numbers (written as
//! they are). A few spans only carry presentation that one markup can show (a model's
//! colour swatch, a rank badge, a second line): the other renders their text alone.

/// A table.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Table {
    /// How the table is laid out.
    pub layout: Layout,
    /// The columns, in order.
    pub columns: Vec<Column>,
    /// The rows, each with one cell per column.
    pub rows: Vec<Row>,
}

/// How a table is laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Layout {
    /// A header row, then one row per item. `id` names the HTML table; `scroll` puts it in
    /// a horizontally scrolling box (wide tables).
    Data {
        /// The HTML table's `id`.
        id: Option<&'static str>,
        /// Whether the HTML table scrolls sideways.
        scroll: bool,
    },
    /// Key-value pairs: each row's first cell heads it, and the columns have no headers.
    KeyValue,
}

/// A column: its header and what its cells hold.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Column {
    /// The header.
    pub header: Header,
    /// What the cells hold (their alignment and style).
    pub role: Role,
}

/// A column header: a main line and an optional qualifier under it (`accuracy %` over
/// `[95 % CI]`). Markdown writes both on one line, the qualifier in parentheses unless it
/// is bracketed already.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Header {
    /// The first line.
    pub main: String,
    /// The qualifier, if any.
    pub sub: Option<String>,
}

/// What a column's cells hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Role {
    /// Text, left-aligned.
    Text,
    /// Figures, right-aligned.
    Number,
    /// The entry (or model entry) a row is about.
    Entry,
    /// A verification level.
    Level,
}

/// A row.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Row {
    /// One cell per column.
    pub cells: Vec<Cell>,
    /// The entry the row is about, when it is one of the board's entries (HTML
    /// `data-entry`).
    pub entry: Option<String>,
    /// Whether this is the best-ranked row (its primary figure stands out).
    pub best: bool,
}

/// A cell: its spans, in order.
pub(crate) type Cell = Vec<Span>;

/// A typed piece of a cell.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Span {
    /// Plain text, escaped for the markup.
    Text(String),
    /// Inline code (hashes, ids, code versions).
    Code(String),
    /// A formatted figure (digits, signs, brackets, `—`), written as it is.
    Number(String),
    /// A link, with its text.
    Link {
        /// The link's text (escaped).
        text: String,
        /// Where it leads.
        to: Target,
    },
    /// A figure with emphasis.
    Emphasis(Emphasis, String),
    /// The colour swatch of a model (HTML only).
    Swatch(&'static str),
    /// A rank, as a badge in HTML.
    Rank(usize),
    /// A second line (HTML), or the same line after `sep` (Markdown).
    Below {
        /// What separates it from the first line on one line.
        sep: &'static str,
        /// Its spans.
        spans: Vec<Span>,
    },
    /// A bracketed figure beside the one before it (an interval).
    Beside(String),
}

/// Where a link leads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Target {
    /// The section of the entry at `rank` (from 1), whose name is the link's text.
    Entry {
        /// The entry's rank.
        rank: usize,
    },
}

/// How a figure stands out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Emphasis {
    /// The ranking figure (strong in the best row).
    Primary,
    /// A difference whose interval lies above 0.
    Better,
    /// A difference whose interval lies below 0.
    Worse,
    /// A difference whose interval contains 0.
    Even,
}

impl Header {
    /// A header of one line.
    pub fn new(main: impl Into<String>) -> Header {
        Header {
            main: main.into(),
            sub: None,
        }
    }

    /// A header with a qualifier.
    pub fn sub(main: impl Into<String>, sub: impl Into<String>) -> Header {
        Header {
            main: main.into(),
            sub: Some(sub.into()),
        }
    }

    /// The header on one line: the qualifier after the main line, in parentheses unless
    /// it is bracketed already.
    pub fn one_line(&self) -> String {
        match &self.sub {
            None => self.main.clone(),
            Some(s) if s.starts_with(['(', '[']) => format!("{} {s}", self.main),
            Some(s) => format!("{} ({s})", self.main),
        }
    }
}

impl Column {
    /// A column of `role` under `header`.
    pub fn new(header: Header, role: Role) -> Column {
        Column { header, role }
    }

    /// Whether the column's cells are right-aligned.
    pub fn right(&self) -> bool {
        self.role == Role::Number
    }
}

impl Row {
    /// A row of `cells` about no entry.
    pub fn plain(cells: Vec<Cell>) -> Row {
        Row {
            cells,
            entry: None,
            best: false,
        }
    }
}

/// A cell of plain text.
pub(crate) fn text(s: impl Into<String>) -> Cell {
    vec![Span::Text(s.into())]
}

/// A cell of one figure.
pub(crate) fn number(s: impl Into<String>) -> Cell {
    vec![Span::Number(s.into())]
}

/// A cell of inline code.
pub(crate) fn code(s: impl Into<String>) -> Cell {
    vec![Span::Code(s.into())]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_on_one_line() {
        assert_eq!(Header::new("rank").one_line(), "rank");
        assert_eq!(
            Header::sub("accuracy %", "[95 % CI]").one_line(),
            "accuracy % [95 % CI]"
        );
        assert_eq!(
            Header::sub("CI units", "(recordings)").one_line(),
            "CI units (recordings)"
        );
        assert_eq!(
            Header::sub("model size", "claimed").one_line(),
            "model size (claimed)"
        );
        assert!(Column::new(Header::new("x"), Role::Number).right());
        assert!(!Column::new(Header::new("x"), Role::Entry).right());
    }
}

#[cfg(test)]
mod rendering_tests {
    use super::*;

    /// A two-row table with every kind of span.
    fn sample() -> Table {
        let row = |best: bool, name: &str| Row {
            cells: vec![
                vec![Span::Rank(1)],
                vec![Span::Link {
                    text: name.into(),
                    to: Target::Entry { rank: 1 },
                }],
                vec![
                    Span::Swatch("#123456"),
                    Span::Text("a_b".into()),
                    Span::Below {
                        sep: " / ",
                        spans: code("c|d"),
                    },
                ],
                vec![
                    Span::Emphasis(Emphasis::Primary, "84.47".into()),
                    Span::Beside("[1, 2]".into()),
                ],
            ],
            entry: Some(name.into()),
            best,
        };
        Table {
            layout: Layout::Data {
                id: Some("t"),
                scroll: true,
            },
            columns: vec![
                Column::new(Header::new("rank"), Role::Number),
                Column::new(Header::new("entry"), Role::Entry),
                Column::new(Header::sub("model", "claimed"), Role::Text),
                Column::new(Header::sub("accuracy %", "[95 % CI]"), Role::Number),
            ],
            rows: vec![row(true, "x<y"), row(false, "z")],
        }
    }

    #[test]
    fn one_table_two_markups() {
        let md = crate::render::markdown::table(&sample());
        assert_eq!(
            md,
            "| rank | entry | model (claimed) | accuracy % [95 % CI] |\n|---:|---|---|---:|\n\
             | 1 | [x&lt;y](#1-xy) | a\\_b / `c\\|d` | **84.47** [1, 2] |\n\
             | 1 | [z](#1-z) | a\\_b / `c\\|d` | 84.47 [1, 2] |\n"
        );
        let html = crate::render::html::table(&sample());
        assert!(html.starts_with(
            "<div class=\"scroll\"><table class=\"data\" id=\"t\">\n<thead><tr><th class=\"n\">\
             rank</th><th>entry</th><th>model<br>claimed</th><th class=\"n\">accuracy %<br>\
             [95 % CI]</th></tr></thead>\n<tbody>\n<tr data-entry=\"x&lt;y\" class=\"best\">"
        ));
        assert!(html.contains(
            "<td class=\"entry\"><a href=\"#entry-1\">x&lt;y</a></td><td><span class=\"sw\" \
             style=\"background:#123456\"></span>a_b<span class=\"sub2\"><code>c|d</code>\
             </span></td><td class=\"n\"><span class=\"big\">84.47</span><span class=\"ci\">\
             [1, 2]</span></td></tr>\n<tr data-entry=\"z\">"
        ));
        assert!(html.ends_with("</tbody></table></div>\n"));
    }
}
