//! The documentation stays true to the code: every flag `identify` can print is in the glossary
//! of docs/identify.md, every page of docs/ is linked from the README exactly once, and every
//! relative link in the README and docs/ points at a file that exists.

use std::path::{Path, PathBuf};

use enterprise_modal::identify::ModeFlag;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The targets of the Markdown links `[text](target)` in `text`, without `#anchor`.
fn link_targets(text: &str) -> Vec<String> {
    text.split("](")
        .skip(1)
        .filter_map(|rest| rest.split(')').next())
        .map(|t| t.split('#').next().unwrap_or_default().to_string())
        .filter(|t| !t.is_empty() && !t.starts_with("http"))
        .collect()
}

#[test]
fn every_identify_flag_is_in_the_glossary() {
    let glossary = read(&root().join("docs/identify.md"));
    for flag in ModeFlag::ALL {
        assert!(
            glossary.contains(&format!("| `{}` |", flag.name())),
            "docs/identify.md has no glossary row for `{}`",
            flag.name()
        );
    }
}

#[test]
fn every_docs_page_is_linked_once_from_the_readme() {
    let readme = read(&root().join("README.md"));
    let links = link_targets(&readme);
    for entry in std::fs::read_dir(root().join("docs")).expect("docs/") {
        let name = entry
            .expect("entry")
            .file_name()
            .to_string_lossy()
            .into_owned();
        if !name.ends_with(".md") {
            continue;
        }
        let target = format!("docs/{name}");
        // Linked from the documentation list; other links in the README may repeat it.
        assert!(links.contains(&target), "README.md does not link {target}");
        let listed = readme
            .split("## Documentation")
            .nth(1)
            .map_or(0, |list| list.matches(&format!("]({target})")).count());
        assert_eq!(
            listed, 1,
            "{target} is listed {listed} times under Documentation"
        );
    }
}

#[test]
fn relative_links_resolve() {
    let mut pages = vec![root().join("README.md")];
    for entry in std::fs::read_dir(root().join("docs")).expect("docs/") {
        pages.push(entry.expect("entry").path());
    }
    for page in pages
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
    {
        let dir = page.parent().expect("a parent");
        for target in link_targets(&read(page)) {
            assert!(
                dir.join(&target).exists(),
                "{} links `{target}`, which does not exist",
                page.display()
            );
        }
    }
}
