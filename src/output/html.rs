//! One HTML page of results (`report.html`): headings, Markdown (the
//! report's own text, through `pulldown-cmark` with its tables), tables and
//! figures whose images lie beside the page, in one file with its style
//! and no script, so that it opens from the disk in any browser and can be
//! sent as a folder.

use std::fmt::Write as _;
use std::path::Path;

/// The page's style: readable widths, tables with rules, figures that fit.
const STYLE: &str = "\
body { font-family: system-ui, sans-serif; margin: 0; color: #1b1b1b; background: #fff; }
main { max-width: 1240px; margin: 0 auto; padding: 1em 1.5em 3em; }
h1 { font-size: 1.6em; } h2 { margin-top: 1.6em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
thead { background: #eef2f7; }
figure { display: inline-block; margin: 0.5em 1em 1em 0; vertical-align: top; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #444; max-width: 640px; }
.runs section { margin-bottom: 2em; }
.missing { color: #a00; }
code { background: #f3f3f3; padding: 0 0.2em; }
";

/// Text made safe inside HTML elements and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A figure of the page: an image beside it and its caption.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// The image's path relative to the page.
    pub src: String,
    pub caption: String,
    /// Its width on the page, px (None: its own, at most the page's).
    pub width_px: Option<u32>,
}

impl Figure {
    pub fn new(src: impl Into<String>, caption: impl Into<String>) -> Self {
        Self {
            src: src.into(),
            caption: caption.into(),
            width_px: None,
        }
    }

    pub fn width(mut self, px: u32) -> Self {
        self.width_px = Some(px);
        self
    }
}

/// A page being written.
#[derive(Clone, Debug, Default)]
pub struct HtmlPage {
    title: String,
    body: String,
}

impl HtmlPage {
    pub fn new(title: &str) -> Self {
        Self {
            title: title.to_string(),
            body: String::new(),
        }
    }

    pub fn heading(&mut self, level: u8, text: &str) -> &mut Self {
        let level = level.clamp(1, 6);
        let _ = writeln!(self.body, "<h{level}>{}</h{level}>", escape(text));
        self
    }

    pub fn paragraph(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<p>{}</p>", escape(text));
        self
    }

    /// Markdown (CommonMark with tables), as the report's `report.md` has it.
    pub fn markdown(&mut self, md: &str) -> &mut Self {
        let parser = pulldown_cmark::Parser::new_ext(md, pulldown_cmark::Options::ENABLE_TABLES);
        pulldown_cmark::html::push_html(&mut self.body, parser);
        self
    }

    /// A table with a header row; every cell is text.
    pub fn table(&mut self, header: &[&str], rows: &[Vec<String>]) -> &mut Self {
        self.body.push_str("<table>\n<thead><tr>");
        for h in header {
            let _ = write!(self.body, "<th>{}</th>", escape(h));
        }
        self.body.push_str("</tr></thead>\n<tbody>\n");
        for row in rows {
            self.body.push_str("<tr>");
            for cell in row {
                let _ = write!(self.body, "<td>{}</td>", escape(cell));
            }
            self.body.push_str("</tr>\n");
        }
        self.body.push_str("</tbody>\n</table>\n");
        self
    }

    /// Figures side by side; one whose image is not in `dir` (the page's
    /// folder) is named as missing rather than left as a broken image.
    pub fn figures(&mut self, dir: &Path, figures: &[Figure]) -> &mut Self {
        self.body.push_str("<div class=\"figures\">\n");
        for f in figures {
            if dir.join(&f.src).is_file() {
                let width = f
                    .width_px
                    .map_or(String::new(), |w| format!(" width=\"{w}\""));
                let _ = writeln!(
                    self.body,
                    "<figure><img src=\"{}\" alt=\"{}\"{width}><figcaption>{}</figcaption></figure>",
                    escape(&f.src),
                    escape(&f.caption),
                    escape(&f.caption)
                );
            } else {
                let _ = writeln!(
                    self.body,
                    "<p class=\"missing\">{}: no {} beside this page</p>",
                    escape(&f.caption),
                    escape(&f.src)
                );
            }
        }
        self.body.push_str("</div>\n");
        self
    }

    /// Raw HTML the caller made safe (sections around parts of the page).
    pub fn raw(&mut self, html: &str) -> &mut Self {
        self.body.push_str(html);
        self
    }

    pub fn render(&self) -> String {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n<main>\n{}</main>\n</body>\n</html>\n",
            escape(&self.title),
            self.body
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_markdown_tables_become_tables() {
        let mut page = HtmlPage::new("a <b> & c");
        page.markdown("| a | b |\n| --- | --- |\n| 1 | <2> |\n")
            .paragraph("x < y");
        let html = page.render();
        assert!(html.contains("<title>a &lt;b&gt; &amp; c</title>"));
        assert!(html.contains("<table>") && html.contains("<td>1</td>"));
        assert!(html.contains("x &lt; y"));
        assert!(!html.contains("<script"));
    }

    #[test]
    fn a_missing_image_is_named_not_drawn_broken() {
        let dir = std::env::temp_dir().join(format!("scoop-html-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("here.png"), b"x").unwrap();
        let mut page = HtmlPage::new("t");
        page.figures(
            &dir,
            &[
                Figure::new("here.png", "here"),
                Figure::new("gone.png", "gone"),
            ],
        );
        let html = page.render();
        assert!(html.contains("<img src=\"here.png\""));
        assert!(!html.contains("<img src=\"gone.png\""));
        assert!(html.contains("no gone.png beside this page"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
