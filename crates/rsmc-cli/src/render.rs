//! Reports from one data model through templates (minijinja): the same
//! [`rsmc_sim::paper::Report`] renders as Markdown and as self-contained HTML, and nothing of
//! one format leaks into the other. Text in the data model is plain, with code in backticks;
//! Markdown keeps the backticks, HTML turns them into `<code>` after escaping.

use minijinja::{Environment, Value};
use rsmc_sim::io::report::Table;
use serde::Serialize;

/// A written figure: file stem, caption and the SVG text (for inlining).
#[derive(Clone, Debug, Serialize)]
pub struct Figure {
    /// File stem, e.g. `fig1`.
    pub stem: String,
    /// Caption.
    pub caption: String,
    /// SVG text, without its XML declaration.
    pub svg: String,
}

impl Figure {
    /// A figure from its SVG text (the XML declaration is removed: HTML does not allow it).
    pub fn new(stem: &str, caption: String, svg: &str) -> Self {
        let svg = svg.trim_start();
        let svg = match svg.strip_prefix("<?xml") {
            Some(rest) => rest.split_once("?>").map(|x| x.1).unwrap_or(rest),
            None => svg,
        };
        Figure {
            stem: stem.into(),
            caption,
            svg: svg.trim_start().to_string(),
        }
    }
}

/// A metric's name as part of a file name: `joints[1].max_e_tail` → `joints1-max_e_tail`
/// (a `.` would read as the extension, brackets are awkward in shells and URLs).
pub fn stem_of(name: &str) -> String {
    name.chars()
        .filter_map(|c| match c {
            '.' => Some('-'),
            c if c.is_ascii_alphanumeric() || c == '_' || c == '-' => Some(c),
            _ => None,
        })
        .collect()
}

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Escaped text with `` `code` `` spans as `<code>`.
pub fn html_text(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 16);
    for (i, part) in s.split('`').enumerate() {
        if i % 2 == 1 {
            out.push_str("<code>");
            out.push_str(&esc(part));
            out.push_str("</code>");
        } else {
            out.push_str(&esc(part));
        }
    }
    out
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// A table as GitHub-flavoured Markdown.
pub fn markdown_table(t: &Table) -> String {
    let mut s = format!(
        "| {} |\n",
        t.header
            .iter()
            .map(|c| md_cell(c))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    s.push_str(&format!("|{}\n", "---|".repeat(t.header.len())));
    for r in &t.rows {
        s.push_str(&format!(
            "| {} |\n",
            r.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | ")
        ));
    }
    s
}

/// A table as HTML.
pub fn html_table(t: &Table) -> String {
    let mut s = String::from("<table><thead><tr>");
    for h in &t.header {
        s.push_str(&format!("<th>{}</th>", html_text(h)));
    }
    s.push_str("</tr></thead><tbody>");
    for r in &t.rows {
        s.push_str("<tr>");
        for c in r {
            s.push_str(&format!("<td>{}</td>", html_text(c)));
        }
        s.push_str("</tr>");
    }
    s.push_str("</tbody></table>");
    s
}

/// A table aligned as plain text for the terminal.
pub fn plain_table(t: &Table) -> String {
    let n = t.header.len();
    let mut w = vec![0usize; n];
    for r in std::iter::once(&t.header).chain(t.rows.iter()) {
        for (i, c) in r.iter().enumerate().take(n) {
            w[i] = w[i].max(c.chars().count());
        }
    }
    let line = |r: &Vec<String>| {
        r.iter()
            .enumerate()
            .map(|(i, c)| format!("{c:<width$}", width = w[i]))
            .collect::<Vec<_>>()
            .join("  ")
            .trim_end()
            .to_string()
    };
    let mut s = line(&t.header);
    s.push('\n');
    s.push_str(
        &w.iter()
            .map(|k| "-".repeat(*k))
            .collect::<Vec<_>>()
            .join("  "),
    );
    s.push('\n');
    for r in &t.rows {
        s.push_str(&line(r));
        s.push('\n');
    }
    s
}

fn table_of(v: &Value) -> Result<Table, minijinja::Error> {
    let header: Vec<String> = v
        .get_attr("header")?
        .try_iter()?
        .map(|c| c.to_string())
        .collect();
    let rows = v
        .get_attr("rows")?
        .try_iter()?
        .map(|r| Ok(r.try_iter()?.map(|c| c.to_string()).collect()))
        .collect::<Result<Vec<Vec<String>>, minijinja::Error>>()?;
    Ok(Table { header, rows })
}

const TEMPLATES: [(&str, &str); 6] = [
    ("montecarlo.md", include_str!("../templates/montecarlo.md")),
    (
        "montecarlo.html",
        include_str!("../templates/montecarlo.html"),
    ),
    ("reproduce.md", include_str!("../templates/reproduce.md")),
    (
        "reproduce.html",
        include_str!("../templates/reproduce.html"),
    ),
    ("table1.md", include_str!("../templates/table1.md")),
    ("compare.md", include_str!("../templates/compare.md")),
];

fn environment(html: bool) -> Environment<'static> {
    let mut env = Environment::new();
    if let Ok(syntax) = minijinja::syntax::SyntaxConfig::builder()
        .keep_trailing_newline(true)
        .build()
    {
        env.set_syntax(syntax);
    }
    for (name, src) in TEMPLATES {
        if name.ends_with(".html") == html {
            env.add_template(name, src)
                .unwrap_or_else(|e| panic!("template {name} does not parse: {e}"));
        }
    }
    if html {
        env.add_function("table", |t: Value| {
            Ok(Value::from_safe_string(html_table(&table_of(&t)?)))
        });
        env.add_filter("code", |s: String| Value::from_safe_string(html_text(&s)));
    } else {
        env.add_function("table", |t: Value| Ok(markdown_table(&table_of(&t)?)));
        env.add_filter("code", |s: String| s);
    }
    env
}

/// Renders template `name` (`reproduce.md`, `reproduce.html`, `table1.md`, `compare.md`)
/// with `ctx`.
pub fn render<S: Serialize>(name: &str, ctx: S) -> Result<String, rsmc_sim::Error> {
    let env = environment(name.ends_with(".html"));
    env.get_template(name)
        .and_then(|t| t.render(minijinja::value::Serde(ctx)))
        .map_err(|e| rsmc_sim::Error::internal(format!("template {name}"), format!("{e:#}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn code_spans_become_code_elements_in_html_only() {
        assert_eq!(
            html_text("see `rmse` & <b>"),
            "see <code>rmse</code> &amp; &lt;b&gt;"
        );
        let t = Table {
            header: vec!["a|b".into()],
            rows: vec![vec!["`x`".into()]],
        };
        assert_eq!(markdown_table(&t), "| a\\|b |\n|---|\n| `x` |\n");
        assert!(html_table(&t).contains("<td><code>x</code></td>"));
    }
}
