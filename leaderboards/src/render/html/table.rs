//! A [`Table`] as HTML: a data table (`<table class="data">`, optionally in a sideways
//! scrolling box) with a header row and one `<tr>` per row, or a key-value table
//! (`<table class="kv">`) whose first cells head their rows. Every string is escaped with
//! [`escape`]; figures are written as they are.

use std::fmt::Write as _;

use crate::render::svg::escape;
use crate::render::table::{Emphasis, Layout, Role, Span, Table, Target};

/// `t` as HTML.
pub(crate) fn table(t: &Table) -> String {
    let mut out = String::new();
    match t.layout {
        Layout::KeyValue => {
            out.push_str("<table class=\"kv\">\n");
            for r in &t.rows {
                out.push_str("<tr>");
                for (i, c) in r.cells.iter().enumerate() {
                    let tag = if i == 0 { "th" } else { "td" };
                    let _ = write!(out, "<{tag}>{}</{tag}>", spans(c));
                }
                out.push_str("</tr>\n");
            }
            out.push_str("</table>\n");
        }
        Layout::Data { id, scroll } => {
            let id = id.map_or(String::new(), |id| format!(" id=\"{id}\""));
            if scroll {
                let _ = writeln!(out, "<div class=\"scroll\"><table class=\"data\"{id}>");
            } else {
                let _ = write!(out, "<table class=\"data\"{id}>");
            }
            out.push_str("<thead><tr>");
            for c in &t.columns {
                let h = &c.header;
                let text = match &h.sub {
                    Some(sub) => format!("{}<br>{sub}", h.main),
                    None => h.main.clone(),
                };
                let class = if c.right() { " class=\"n\"" } else { "" };
                let _ = write!(out, "<th{class}>{text}</th>");
            }
            out.push_str("</tr></thead>\n<tbody>\n");
            for r in &t.rows {
                out.push_str("<tr");
                if let Some(e) = &r.entry {
                    let _ = write!(out, " data-entry=\"{}\"", escape(e));
                }
                out.push_str(if r.best { " class=\"best\">" } else { ">" });
                for (c, cell) in t.columns.iter().zip(&r.cells) {
                    let class = match c.role {
                        Role::Text => "",
                        Role::Number => " class=\"n\"",
                        Role::Entry => " class=\"entry\"",
                        Role::Level => " class=\"level\"",
                    };
                    let _ = write!(out, "<td{class}>{}</td>", spans(cell));
                }
                out.push_str("</tr>\n");
            }
            out.push_str(if scroll {
                "</tbody></table></div>\n"
            } else {
                "</tbody></table>\n"
            });
        }
    }
    out
}

/// `spans` (a cell, or a sentence: [`crate::render::text::prose`]) in HTML.
pub(crate) fn spans(spans: &[Span]) -> String {
    spans
        .iter()
        .map(|s| match s {
            Span::Text(t) => escape(t),
            Span::Code(t) => format!("<code>{}</code>", escape(t)),
            Span::Number(t) => t.clone(),
            Span::Link {
                text,
                to: Target::Entry { rank },
            } => format!("<a href=\"#entry-{rank}\">{}</a>", escape(text)),
            Span::Emphasis(e, t) => {
                let class = match e {
                    Emphasis::Primary => " class=\"big\"",
                    Emphasis::Better => " class=\"pos\"",
                    Emphasis::Worse => " class=\"neg\"",
                    Emphasis::Even => "",
                };
                format!("<span{class}>{t}</span>")
            }
            Span::Swatch(c) => format!("<span class=\"sw\" style=\"background:{c}\"></span>"),
            Span::Rank(n) => format!("<span class=\"rank\">{n}</span>"),
            Span::Below { spans: below, .. } => {
                format!("<span class=\"sub2\">{}</span>", self::spans(below))
            }
            Span::Beside(t) => format!("<span class=\"ci\">{t}</span>"),
        })
        .collect()
}
