//! `index.html`: one page per output directory that shows a run's figures and key tables
//! together, with links to every machine-readable file the run wrote.
//!
//! The page is written last among a run's results (just before the manifest), from what the
//! run has written: the figures and files come from the file session's record (so a figure an
//! earlier run left in the directory is never shown as this run's), and the key tables are
//! read back from the run's own JSON results by [`super::index_tables`]. The page is static
//! HTML with relative links and no scripts, so it opens from the file system in any browser
//! and can be archived with the directory.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::files::session;

use super::index_tables;
use super::output::write_atomic;

/// File name of the page in every output directory.
pub const INDEX_FILE: &str = "index.html";

/// Which command wrote a directory (decides the page's key tables).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunKind {
    /// `identify`: modes.json of an identification.
    Identify,
    /// `modes`: modes.json of the FE modal analysis.
    Modes,
    /// `update`: update.json.
    Update,
    /// `reduce`: reduction.json.
    Reduce,
    /// `simulate`: ride.json.
    Simulate,
    /// `equilibrium`: equilibrium.json.
    Equilibrium,
}

impl RunKind {
    /// The subcommand's name.
    pub fn command(self) -> &'static str {
        match self {
            Self::Identify => "identify",
            Self::Modes => "modes",
            Self::Update => "update",
            Self::Reduce => "reduce",
            Self::Simulate => "simulate",
            Self::Equilibrium => "equilibrium",
        }
    }

    /// What the run computes, for the page title.
    fn title(self) -> &'static str {
        match self {
            Self::Identify => "Modal identification",
            Self::Modes => "Finite-element modes",
            Self::Update => "Model update",
            Self::Reduce => "Reduced model",
            Self::Simulate => "Ride simulation",
            Self::Equilibrium => "Instantaneous equilibrium",
        }
    }
}

/// A table of already formatted cells.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Shown above the table.
    pub caption: String,
    /// Column headings (with units).
    pub header: Vec<String>,
    /// Rows, each as long as `header`.
    pub rows: Vec<Vec<String>>,
}

/// A file the run wrote, as the page links it.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkedFile {
    /// File name, relative to the page.
    pub name: String,
    /// Size in bytes.
    pub bytes: u64,
}

/// Everything one page shows.
#[derive(Debug, Clone, Default)]
pub struct IndexPage {
    /// Page heading.
    pub title: String,
    /// The command line of the run (program first).
    pub command: Vec<String>,
    /// Key tables, in order.
    pub tables: Vec<Table>,
    /// Lines shown under the tables (e.g. a table that could not be read).
    pub notes: Vec<String>,
    /// SVG figures, relative to the page, in the order written.
    pub figures: Vec<String>,
    /// The other files (JSON, CSV, matrices...), relative to the page.
    pub files: Vec<LinkedFile>,
}

/// One step of the demo, for its summary page.
#[derive(Debug, Clone)]
pub struct DemoStep {
    /// What the step does.
    pub description: String,
    /// The command line (without the program name).
    pub command: Vec<String>,
    /// Its output directory, relative to the demo page.
    pub dir: String,
    /// Which command it runs (`None` for a step that writes no page).
    pub kind: Option<RunKind>,
    /// Wall time of the step (s).
    pub seconds: f64,
}

/// Writes `dir/index.html` for a run of `kind` with command line `command`, from the files
/// the open file session has recorded in `dir` so far and the key tables of the results in
/// `results` (usually `dir`; a separate report directory of `reduce` puts them elsewhere).
/// Call it after every other result.
pub fn write_run_index(
    kind: RunKind,
    dir: &Path,
    results: &Path,
    command: &[String],
) -> Result<PathBuf> {
    let written: Vec<LinkedFile> = session::outputs()
        .into_iter()
        .filter(|o| o.path.parent().map(normalise) == Some(normalise(dir)))
        .filter_map(|o| {
            let name = o.path.file_name()?.to_string_lossy().into_owned();
            (name != INDEX_FILE).then_some(LinkedFile {
                name,
                bytes: o.bytes,
            })
        })
        .collect();
    let page = run_page(kind, results, command, written);
    let path = dir.join(INDEX_FILE);
    write_atomic(&path, render(&page).as_bytes())?;
    Ok(path)
}

/// The page of a run of `kind` whose results are in `results` and that wrote `written`.
pub fn run_page(
    kind: RunKind,
    results: &Path,
    command: &[String],
    written: Vec<LinkedFile>,
) -> IndexPage {
    let (figures, files): (Vec<LinkedFile>, Vec<LinkedFile>) =
        written.into_iter().partition(|f| f.name.ends_with(".svg"));
    let (tables, notes) = match index_tables::key_tables(kind, results) {
        Ok(tables) => (tables, Vec::new()),
        Err(why) => (Vec::new(), vec![format!("key tables not available: {why}")]),
    };
    IndexPage {
        title: format!("{} ({})", kind.title(), kind.command()),
        command: command.to_vec(),
        tables,
        notes,
        figures: figures.into_iter().map(|f| f.name).collect(),
        files,
    }
}

/// Writes the demo's page `out/index.html`: every step with its command, a link to its own
/// page, its first key table and its headline figures.
pub fn write_demo_index(out: &Path, steps: &[DemoStep]) -> Result<PathBuf> {
    let mut html = String::new();
    head(&mut html, "enterprise-modal demo");
    html.push_str(
        "<p>The whole pipeline on the shipped <strong>synthetic</strong> example data \
         (parameters in <code>measurements/README.md</code>). Each step is an ordinary \
         command; its directory has its own page with all figures and files.</p>\n",
    );
    for (i, step) in steps.iter().enumerate() {
        let _ = writeln!(
            html,
            "<section><h2>{}. {}</h2>\n<p><code>$ enterprise-modal {}</code> ({:.2} s) \
             &mdash; <a href=\"{}/{INDEX_FILE}\">all results of this step</a></p>",
            i + 1,
            escape(&step.description),
            escape(&step.command.join(" ")),
            step.seconds,
            escape(&step.dir),
        );
        if let Some(kind) = step.kind {
            let dir = out.join(&step.dir);
            match index_tables::key_tables(kind, &dir) {
                Ok(tables) => {
                    if let Some(t) = tables.first() {
                        table(&mut html, t);
                    }
                }
                Err(why) => {
                    let _ = writeln!(html, "<p class=note>{}</p>", escape(&why));
                }
            }
            let figures: Vec<String> = headline_figures(kind)
                .iter()
                .filter(|f| dir.join(f).is_file())
                .map(|f| format!("{}/{f}", step.dir))
                .collect();
            gallery(&mut html, &figures);
        }
        html.push_str("</section>\n");
    }
    html.push_str("</body>\n</html>\n");
    let path = out.join(INDEX_FILE);
    write_atomic(&path, html.as_bytes())?;
    Ok(path)
}

/// The figures the demo page shows for a step of `kind`.
fn headline_figures(kind: RunKind) -> &'static [&'static str] {
    match kind {
        RunKind::Identify => &["spectra.svg", "stabilisation.svg"],
        RunKind::Modes => &["mode_01.svg", "static.svg"],
        RunKind::Update => &["frequencies.svg", "mac-after.svg"],
        RunKind::Reduce => &["convergence.svg"],
        RunKind::Simulate => &["fig14-swing.svg", "fig16-frame-deflection.svg"],
        RunKind::Equilibrium => &["fig05-theta-eq.svg"],
    }
}

/// The page as HTML.
pub fn render(page: &IndexPage) -> String {
    let mut html = String::new();
    head(&mut html, &page.title);
    if !page.command.is_empty() {
        let _ = writeln!(
            html,
            "<p><code>$ {}</code></p>",
            escape(&page.command.join(" "))
        );
    }
    for t in &page.tables {
        table(&mut html, t);
    }
    for n in &page.notes {
        let _ = writeln!(html, "<p class=note>{}</p>", escape(n));
    }
    if !page.figures.is_empty() {
        html.push_str("<h2>Figures</h2>\n");
        gallery(&mut html, &page.figures);
    }
    html.push_str("<h2>Files</h2>\n<ul>\n");
    for f in &page.files {
        let _ = writeln!(
            html,
            "<li><a href=\"{0}\">{0}</a> ({1})</li>",
            escape(&f.name),
            human_size(f.bytes)
        );
    }
    let _ = writeln!(
        html,
        "<li><a href=\"{0}\">{0}</a> (the run manifest: command, inputs and outputs with \
         SHA-256)</li>\n</ul>\n</body>\n</html>",
        super::output::MANIFEST_FILE
    );
    html
}

fn head(html: &mut String, title: &str) {
    let _ = writeln!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{0}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n<h1>{0}</h1>",
        escape(title)
    );
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em auto;max-width:1280px;\
padding:0 1em;color:#222}\n\
table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.9em}\n\
caption{text-align:left;font-weight:bold;padding:0.3em 0}\n\
th,td{border:1px solid #bbb;padding:0.2em 0.5em;text-align:right}\n\
th{background:#eee}\ntd:first-child,th:first-child{text-align:left}\n\
.gallery{display:grid;grid-template-columns:repeat(auto-fill,minmax(560px,1fr));gap:1em}\n\
figure{margin:0}\n\
figure img{width:100%;border:1px solid #ddd}\n\
figcaption{font-size:0.85em;color:#555}\n.note{color:#a40}\n\
code{background:#f4f4f4;padding:0.1em 0.3em}\n";

fn table(html: &mut String, t: &Table) {
    let _ = writeln!(html, "<table>\n<caption>{}</caption>", escape(&t.caption));
    html.push_str("<tr>");
    for h in &t.header {
        let _ = write!(html, "<th>{}</th>", escape(h));
    }
    html.push_str("</tr>\n");
    for row in &t.rows {
        html.push_str("<tr>");
        for cell in row {
            let _ = write!(html, "<td>{}</td>", escape(cell));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n");
}

fn gallery(html: &mut String, figures: &[String]) {
    if figures.is_empty() {
        return;
    }
    html.push_str("<div class=gallery>\n");
    for f in figures {
        let name = escape(f);
        let _ = writeln!(
            html,
            "<figure><a href=\"{name}\"><img src=\"{name}\" alt=\"{name}\" loading=\"lazy\"></a>\
             <figcaption>{name}: {}</figcaption></figure>",
            escape(figure_caption(f))
        );
    }
    html.push_str("</div>\n");
}

/// What a figure shows, by its file name.
fn figure_caption(path: &str) -> &'static str {
    let name = path.rsplit('/').next().unwrap_or(path);
    if name.starts_with("mode_") {
        return "FE mode shape";
    }
    match name {
        "time_signals.svg" => "the recorded channels",
        "spectra.svg" => "singular values of the cross-spectral matrix (FDD) with the modes",
        "stabilisation.svg" => "SSI-cov stabilisation diagram",
        "estimates.svg" => "frequency and damping of each mode with their standard deviations",
        "mode_shapes.svg" => "mode shapes on the wheel",
        "modes_bandpassed.svg" => "band-passed responses around each mode",
        "frf.svg" => "frequency response functions and coherence",
        "static.svg" => "static gravity deflection",
        "convergence.svg" => "convergence",
        "frequencies.svg" => "model against measured frequencies",
        "mac-before.svg" => "MAC before the update",
        "mac-after.svg" => "MAC after the update",
        "parameters.svg" => "parameter values over the iterations",
        "fig04-sequence.svg" => "ride sequence: lift and spin (paper fig. 4)",
        "fig14-swing.svg" => "gondola swing, all models (paper fig. 14)",
        "fig15-g-forces.svg" => "passenger g-forces, all models (paper fig. 15)",
        "fig16-frame-deflection.svg" => "frame deflection along the wheel axis (paper fig. 16)",
        "frame-deflection.svg" => "frame deflection of the interface points",
        "frame-spectrum.svg" => "spectrum of the frame's dynamic deflection",
        "fig05-theta-eq.svg" => "equilibrium swing angle (paper fig. 5)",
        "fig06-natural-frequency.svg" => "swing natural frequency (paper fig. 6)",
        "fig07-gz-eq.svg" => "equilibrium g-force (paper fig. 7)",
        _ => "figure",
    }
}

/// `text` safe inside HTML text and double-quoted attributes.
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

fn human_size(bytes: u64) -> String {
    match bytes {
        b if b >= 1 << 20 => format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64),
        b if b >= 1 << 10 => format!("{:.1} KiB", b as f64 / 1024.0),
        b => format!("{b} B"),
    }
}

/// `dir` without a leading `./` (the session records paths as the commands joined them).
fn normalise(dir: &Path) -> PathBuf {
    dir.components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_in_every_field() {
        let page = IndexPage {
            title: "a<b".into(),
            command: vec!["x".into(), "--out".into(), "\"q\"&".into()],
            tables: vec![Table {
                caption: "c>".into(),
                header: vec!["h'".into()],
                rows: vec![vec!["<script>".into()]],
            }],
            notes: vec![],
            figures: vec!["f&.svg".into()],
            files: vec![LinkedFile {
                name: "m<.json".into(),
                bytes: 2048,
            }],
        };
        let html = render(&page);
        assert!(!html.contains("<script>"), "{html}");
        assert!(html.contains("&lt;script&gt;"));
        assert!(html.contains("<title>a&lt;b</title>"));
        assert!(html.contains("&quot;q&quot;&amp;"));
        assert!(html.contains("src=\"f&amp;.svg\""));
        assert!(html.contains("m&lt;.json</a> (2.0 KiB)"));
        assert!(html.contains("<th>h&#39;</th>"));
    }

    #[test]
    fn every_table_row_becomes_one_html_row() {
        let t = Table {
            caption: "modes".into(),
            header: vec!["mode".into(), "f (Hz)".into()],
            rows: vec![
                vec!["1".into(), "1.6".into()],
                vec!["2".into(), "2.2".into()],
            ],
        };
        let mut html = String::new();
        table(&mut html, &t);
        assert_eq!(html.matches("<tr>").count(), 3);
        assert_eq!(html.matches("<td>").count(), 4);
        assert!(html.contains("<caption>modes</caption>"));
    }

    #[test]
    fn sizes_are_human() {
        assert_eq!(human_size(12), "12 B");
        assert_eq!(human_size(1536), "1.5 KiB");
        assert_eq!(human_size(3 << 20), "3.0 MiB");
    }

    #[test]
    fn dot_prefixed_directories_compare_equal() {
        assert_eq!(normalise(Path::new("./a/b")), PathBuf::from("a/b"));
    }
}
