//! Model file: round trip of the generated Enterprise model and errors that name the field.

use std::path::Path;

use enterprise_modal::fe::model_file::{model_to_toml, parse_model, read_model};
use enterprise_modal::fe::{AssemblyOptions, System};

mod support;

use support::coarse_wheel as small_enterprise;

#[test]
fn enterprise_model_round_trips_exactly_through_a_file() {
    let model = small_enterprise();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wheel.toml");
    std::fs::write(&path, model_to_toml(&model)).unwrap();
    let (back, _) = read_model(&path).unwrap();
    assert_eq!(back, model);
    // And the matrices are identical.
    let a = System::build(&model, &AssemblyOptions::default()).unwrap();
    let b = System::build(&back, &AssemblyOptions::default()).unwrap();
    assert_eq!(a.stiffness().val(), b.stiffness().val());
    assert_eq!(a.mass().val(), b.mass().val());
}

fn error_of(text: &str) -> String {
    parse_model(text, Path::new("wheel.toml"))
        .map(|_| ())
        .unwrap_err()
        .to_string()
}

/// Replaces the first occurrence of `from` and returns the new text and the 1-based line of
/// the change.
fn edit(text: &str, from: &str, to: &str) -> (String, usize) {
    let at = text
        .find(from)
        .unwrap_or_else(|| panic!("`{from}` not in the file"));
    let line = text[..at].matches('\n').count() + 1;
    (text.replacen(from, to, 1), line)
}

#[test]
fn bad_model_files_name_line_and_field() {
    let text = model_to_toml(&small_enterprise());

    let (bad, line) = edit(
        &text,
        "section = \"rhs_80x40x4\"",
        "section = \"rhs_80x40\"",
    );
    let e = error_of(&bad);
    assert!(
        e.contains(&format!(
            "wheel.toml, line {line}, column mesh.elements[0].section"
        )) && e.contains("unknown section `rhs_80x40`"),
        "{e}"
    );

    let (bad, line) = edit(&text, "width_m = 0.04", "widht_m = 0.04");
    let e = error_of(&bad);
    assert!(e.contains("widht_m"), "{e}");
    assert!(
        e.contains(&format!("line {}", line - 3)) || e.contains(&format!("line {line}")),
        "{e}"
    );

    let (bad, line) = edit(&text, "value = 194.0", "value = -194.0");
    let e = error_of(&bad);
    assert!(
        e.contains("parameters[0].value") && e.contains(">= 0"),
        "{e}"
    );
    assert!(e.contains(&format!("line {}", line - 2)), "{e}");

    let (bad, _) = edit(
        &text,
        "mass_kg = { parameter = \"gondola_mass_kg\"",
        "mass_kg = { parameter = \"gondola_kg\"",
    );
    let e = error_of(&bad);
    assert!(
        e.contains("mesh.point_masses[0].mass_kg") && e.contains("unknown parameter `gondola_kg`"),
        "{e}"
    );

    let (bad, line) = edit(&text, "{ id = 2, xyz_m = [", "{ id = 1, xyz_m = [");
    let e = error_of(&bad);
    assert!(
        e.contains(&format!("line {line}, column mesh.nodes[1].id"))
            && e.contains("duplicate node id 1"),
        "{e}"
    );

    let (bad, line) = edit(
        &text,
        "xyz_m = [0.8, 0.0, 0.0]",
        "xyz_m = [0.8, 0.0, \"zero\"]",
    );
    let e = error_of(&bad);
    assert!(e.contains(&format!("line {line}")), "{e}");

    let (bad, _) = edit(
        &text,
        "[cyclic_symmetry]\nsectors = 20",
        "[cyclic_symmetry]\nsectors = 1",
    );
    let e = error_of(&bad);
    assert!(
        e.contains("cyclic_symmetry.sectors") && e.contains("at least 2"),
        "{e}"
    );

    let (bad, _) = edit(&text, "[mesh]", "[mash]");
    let e = error_of(&bad);
    assert!(e.contains("mash") || e.contains("mesh"), "{e}");

    // An assembly-time error (a node coupled to two remote points) is located too.
    let (bad, _) = edit(&text, "slaves = [1, ", "slaves = [1, 2, ");
    let (model, source) = parse_model(&bad, Path::new("wheel.toml")).unwrap();
    let e = System::build(&model, &AssemblyOptions::default()).unwrap_err();
    let e = source.locate(e).to_string();
    assert!(
        e.contains("wheel.toml, line") && e.contains("remote_points["),
        "{e}"
    );
}

#[test]
fn missing_file_is_an_io_error_naming_it() {
    let e = read_model(Path::new("/nonexistent/wheel.toml"))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/wheel.toml"), "{e}");
}
