//! The model file: a TOML text format for [`Model`]s (schema `enterprise-modal/model/v1`).
//!
//! Layout (every key is documented in `models/README.md`):
//!
//! ```toml
//! format = "enterprise-modal/model/v1"
//! name = "cantilever"
//! gravity_m_s2 = [0.0, 0.0, -9.81]
//! beam_theory = "euler_bernoulli"          # or "timoshenko"
//!
//! [[parameters]]                           # optional, any number
//! name = "tip_spring_n_per_m"
//! value = 1.0e6                            # inf = rigid (springs to ground only)
//!
//! [[materials]]
//! name = "steel"
//! youngs_modulus_pa = 2.1e11
//! poisson_ratio = 0.3
//! density_kg_m3 = 7850.0
//!
//! [[sections]]
//! name = "tube"
//! shape = "rectangular_hollow"             # flat_bar, solid_round, hollow_round, general
//! width_m = 0.03
//! height_m = 0.05
//! thickness_m = 0.0029
//!
//! [mesh]
//! nodes = [ { id = 1, xyz_m = [0.0, 0.0, 0.0] }, { id = 2, xyz_m = [1.0, 0.0, 0.0] } ]
//! elements = [ { type = "beam", nodes = [1, 2], section = "tube", material = "steel",
//!                orientation = [0.0, 0.0, 1.0] } ]
//! supports = [ { node = 1, dofs = ["all"] } ]
//! springs = [ { nodes = [2], uz = "tip_spring_n_per_m" } ]
//! ```
//!
//! Reading reports the first problem as `file, line N, column <field path>: message`, where the
//! field path is the key in the file (`mesh.elements[3].section`). Writing produces the same
//! layout with one node or element per line, numbers in shortest round-trip form, so
//! `parse(write(model)) == model` exactly.

use std::fmt::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::error::location::LineIndex;
use crate::error::{Error, Location, Result};
use crate::fe::element::BeamTheory;
use crate::fe::material::Material;
use crate::fe::model::{
    CyclicSymmetry, Element, ElementType, MODEL_FORMAT, Model, ModelError, Node, NodeSet,
    PointMass, RemotePoint, Spring, Support,
};
use crate::fe::parameters::{Parameter, Value};
use crate::fe::section::{Section, SectionShape};

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileModel {
    format: Spanned<String>,
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default = "default_gravity")]
    gravity_m_s2: [f64; 3],
    #[serde(default)]
    beam_theory: BeamTheory,
    #[serde(default)]
    parameters: Vec<Spanned<Parameter>>,
    #[serde(default)]
    materials: Vec<Spanned<Material>>,
    #[serde(default)]
    sections: Vec<Spanned<Section>>,
    #[serde(default)]
    remote_points: Vec<Spanned<RemotePoint>>,
    #[serde(default)]
    node_sets: Vec<Spanned<NodeSet>>,
    #[serde(default)]
    cyclic_symmetry: Option<Spanned<CyclicSymmetry>>,
    mesh: FileMesh,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileMesh {
    nodes: Vec<Spanned<Node>>,
    #[serde(default)]
    elements: Vec<Spanned<Element>>,
    #[serde(default)]
    point_masses: Vec<Spanned<PointMass>>,
    #[serde(default)]
    springs: Vec<Spanned<Spring>>,
    #[serde(default)]
    supports: Vec<Spanned<Support>>,
}

/// Where each model item was found in its file, to turn item errors into file locations.
#[derive(Debug, Clone, Default)]
pub struct ModelSource {
    path: PathBuf,
    lines: LineIndex,
    spans: Vec<(&'static str, Vec<Range<usize>>)>,
}

impl ModelSource {
    /// The key of list `list` in the file (`nodes` -> `mesh.nodes`).
    fn file_key(list: &str) -> String {
        match list {
            "nodes" | "elements" | "point_masses" | "springs" | "supports" => {
                format!("mesh.{list}")
            }
            other => other.to_string(),
        }
    }

    /// The file location of a validation error.
    pub fn locate_item(&self, e: &ModelError) -> Error {
        let line = self
            .spans
            .iter()
            .find(|(l, _)| *l == e.item.list)
            .and_then(|(_, s)| s.get(e.item.index))
            .map(|s| self.lines.line(s.start));
        let mut column = format!("{}[{}]", Self::file_key(e.item.list), e.item.index);
        if e.item.list == "cyclic_symmetry" || e.item.list == "model" {
            column = Self::file_key(e.item.list);
        }
        if !e.item.field.is_empty() {
            column = if e.item.list == "model" {
                e.item.field.clone()
            } else {
                format!("{column}.{}", e.item.field)
            };
        }
        let mut loc = Location::file(&self.path);
        if let Some(l) = line {
            loc = loc.line(l);
        }
        Error::input(loc.column(column), e.message.clone())
    }

    /// Turns an error that names a model item as a parameter (`elements[5].orientation`, as
    /// [`crate::fe::System::build`] reports them) into a file location; other errors pass
    /// through unchanged.
    pub fn locate(&self, e: Error) -> Error {
        if let Error::InvalidParameter { name, message } = &e
            && let Some((list, rest)) = name.split_once('[')
            && let Some((index, field)) = rest.split_once(']')
            && let Ok(index) = index.parse::<usize>()
            && let Some((list, _)) = self.spans.iter().find(|(l, _)| *l == list)
        {
            let item = ModelError::new(list, index, field.trim_start_matches('.'), message.clone());
            return self.locate_item(&item);
        }
        e
    }
}

fn unspan<T>(v: Vec<Spanned<T>>) -> (Vec<T>, Vec<Range<usize>>) {
    let spans = v.iter().map(|s| s.span()).collect();
    (v.into_iter().map(Spanned::into_inner).collect(), spans)
}

/// Parses model-file text; `path` is only used in error messages.
pub fn parse_model(text: &str, path: &Path) -> Result<(Model, ModelSource)> {
    let mut source = ModelSource {
        path: path.to_path_buf(),
        lines: LineIndex::new(text.as_bytes()),
        spans: Vec::new(),
    };
    let file: FileModel = toml::from_str(text).map_err(|e| Error::toml(path, text, e))?;
    if file.format.get_ref() != MODEL_FORMAT {
        let line = source.lines.line(file.format.span().start);
        return Err(Error::input(
            Location::file(path).line(line).column("format"),
            format!(
                "unsupported format `{}`: expected \"{MODEL_FORMAT}\"",
                file.format.get_ref()
            ),
        ));
    }
    let (parameters, s_par) = unspan(file.parameters);
    let (materials, s_mat) = unspan(file.materials);
    let (sections, s_sec) = unspan(file.sections);
    let (remote_points, s_rp) = unspan(file.remote_points);
    let (node_sets, s_ns) = unspan(file.node_sets);
    let (nodes, s_nodes) = unspan(file.mesh.nodes);
    let (elements, s_el) = unspan(file.mesh.elements);
    let (point_masses, s_pm) = unspan(file.mesh.point_masses);
    let (springs, s_sp) = unspan(file.mesh.springs);
    let (supports, s_su) = unspan(file.mesh.supports);
    let (cyclic_symmetry, s_cs) = match file.cyclic_symmetry {
        Some(c) => {
            let span = c.span();
            (Some(c.into_inner()), vec![span])
        }
        None => (None, Vec::new()),
    };
    source.spans = vec![
        ("parameters", s_par),
        ("materials", s_mat),
        ("sections", s_sec),
        ("remote_points", s_rp),
        ("node_sets", s_ns),
        ("cyclic_symmetry", s_cs),
        ("nodes", s_nodes),
        ("elements", s_el),
        ("point_masses", s_pm),
        ("springs", s_sp),
        ("supports", s_su),
    ];
    let model = Model {
        name: file.name,
        description: file.description,
        gravity_m_s2: file.gravity_m_s2,
        beam_theory: file.beam_theory,
        parameters,
        materials,
        sections,
        remote_points,
        node_sets,
        cyclic_symmetry,
        nodes,
        elements,
        point_masses,
        springs,
        supports,
    };
    model.validate().map_err(|e| source.locate_item(&e))?;
    Ok((model, source))
}

/// Reads and validates a model file (a regular file of at most
/// [`crate::files::MODEL_LIMIT_BYTES`]).
pub fn read_model(path: &Path) -> Result<(Model, ModelSource)> {
    let text = crate::files::read_text(path, crate::files::MODEL_LIMIT_BYTES)?;
    parse_model(&text, path)
}

/// A TOML float in shortest round-trip form (`7.3`, `1e-7`, `inf`).
fn num(x: f64) -> String {
    if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else if x.is_nan() {
        "nan".into()
    } else {
        format!("{x:?}")
    }
}

/// A TOML basic string.
fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if (c as u32) < 0x20 || c as u32 == 0x7f => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn arr3(v: &[f64; 3]) -> String {
    format!("[{}, {}, {}]", num(v[0]), num(v[1]), num(v[2]))
}

fn ids(v: &[u64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| x.to_string()).collect();
    format!("[{}]", parts.join(", "))
}

fn value(v: &Value) -> String {
    match v {
        Value::Number(x) => num(*x),
        Value::Parameter(p) => string(p),
        Value::Scaled { parameter, factor } => {
            format!(
                "{{ parameter = {}, factor = {} }}",
                string(parameter),
                num(*factor)
            )
        }
    }
}

fn theory(t: BeamTheory) -> &'static str {
    match t {
        BeamTheory::EulerBernoulli => "\"euler_bernoulli\"",
        BeamTheory::Timoshenko => "\"timoshenko\"",
    }
}

/// Writes `model` as model-file text (the format [`parse_model`] reads).
pub fn model_to_toml(model: &Model) -> String {
    let mut o = String::new();
    write_header(&mut o, model);
    for p in &model.parameters {
        write_parameter(&mut o, p);
    }
    for m in &model.materials {
        write_material(&mut o, m);
    }
    for s in &model.sections {
        write_section(&mut o, s);
    }
    for r in &model.remote_points {
        write_remote_point(&mut o, r);
    }
    for s in &model.node_sets {
        let _ = writeln!(o, "\n[[node_sets]]");
        let _ = writeln!(o, "name = {}", string(&s.name));
        let _ = writeln!(o, "nodes = {}", ids(&s.nodes));
    }
    if let Some(c) = &model.cyclic_symmetry {
        let _ = writeln!(o, "\n[cyclic_symmetry]");
        let _ = writeln!(o, "sectors = {}", c.sectors);
        let _ = writeln!(o, "axis_point_m = {}", arr3(&c.axis_point_m));
        let _ = writeln!(o, "axis_direction = {}", arr3(&c.axis_direction));
        let _ = writeln!(o, "node_set = {}", string(&c.node_set));
    }
    let _ = writeln!(o, "\n[mesh]");
    write_inline_list(&mut o, "nodes", &model.nodes, node_fields);
    write_inline_list(&mut o, "elements", &model.elements, element_fields);
    write_inline_list(
        &mut o,
        "point_masses",
        &model.point_masses,
        point_mass_fields,
    );
    write_inline_list(&mut o, "springs", &model.springs, spring_fields);
    write_inline_list(&mut o, "supports", &model.supports, support_fields);
    o
}

/// The top-level keys.
fn write_header(o: &mut String, model: &Model) {
    let _ = writeln!(
        o,
        "# enterprise-modal model file; the format is documented in models/README.md."
    );
    let _ = writeln!(o, "format = {}", string(MODEL_FORMAT));
    let _ = writeln!(o, "name = {}", string(&model.name));
    let _ = writeln!(o, "description = {}", string(&model.description));
    let _ = writeln!(o, "gravity_m_s2 = {}", arr3(&model.gravity_m_s2));
    let _ = writeln!(o, "beam_theory = {}", theory(model.beam_theory));
}

/// `key = value` for an optional value.
fn write_optional(o: &mut String, key: &str, v: Option<String>) {
    if let Some(v) = v {
        let _ = writeln!(o, "{key} = {v}");
    }
}

fn write_parameter(o: &mut String, p: &Parameter) {
    let _ = writeln!(o, "\n[[parameters]]");
    let _ = writeln!(o, "name = {}", string(&p.name));
    let _ = writeln!(o, "value = {}", num(p.value));
    write_optional(o, "unit", p.unit.as_deref().map(string));
    write_optional(o, "description", p.description.as_deref().map(string));
    write_optional(o, "min", p.min.map(num));
    write_optional(o, "max", p.max.map(num));
    let scales = p.scales.map(|s| match s {
        crate::fe::parameters::ScaleTarget::Stiffness => string("stiffness"),
        crate::fe::parameters::ScaleTarget::Mass => string("mass"),
    });
    write_optional(o, "scales", scales);
    if !p.groups.is_empty() {
        let g: Vec<String> = p.groups.iter().map(|g| string(g)).collect();
        let _ = writeln!(o, "groups = [{}]", g.join(", "));
    }
}

fn write_material(o: &mut String, m: &Material) {
    let _ = writeln!(o, "\n[[materials]]");
    let _ = writeln!(o, "name = {}", string(&m.name));
    let _ = writeln!(o, "youngs_modulus_pa = {}", num(m.youngs_modulus_pa));
    let _ = writeln!(o, "poisson_ratio = {}", num(m.poisson_ratio));
    let _ = writeln!(o, "density_kg_m3 = {}", num(m.density_kg_m3));
}

/// The shape name of a section and its dimension fields (absent optional ones as `None`).
fn shape_fields(shape: &SectionShape) -> (&'static str, Vec<(&'static str, Option<f64>)>) {
    match *shape {
        SectionShape::RectangularHollow {
            width_m,
            height_m,
            thickness_m,
        } => (
            "rectangular_hollow",
            vec![
                ("width_m", Some(width_m)),
                ("height_m", Some(height_m)),
                ("thickness_m", Some(thickness_m)),
            ],
        ),
        SectionShape::FlatBar {
            width_m,
            thickness_m,
        } => (
            "flat_bar",
            vec![
                ("width_m", Some(width_m)),
                ("thickness_m", Some(thickness_m)),
            ],
        ),
        SectionShape::SolidRound { diameter_m } => {
            ("solid_round", vec![("diameter_m", Some(diameter_m))])
        }
        SectionShape::HollowRound {
            diameter_m,
            thickness_m,
        } => (
            "hollow_round",
            vec![
                ("diameter_m", Some(diameter_m)),
                ("thickness_m", Some(thickness_m)),
            ],
        ),
        SectionShape::General {
            area_m2,
            iy_m4,
            iz_m4,
            torsion_constant_m4,
            polar_moment_m4,
            shear_area_y_m2,
            shear_area_z_m2,
        } => (
            "general",
            vec![
                ("area_m2", Some(area_m2)),
                ("iy_m4", Some(iy_m4)),
                ("iz_m4", Some(iz_m4)),
                ("torsion_constant_m4", Some(torsion_constant_m4)),
                ("polar_moment_m4", polar_moment_m4),
                ("shear_area_y_m2", shear_area_y_m2),
                ("shear_area_z_m2", shear_area_z_m2),
            ],
        ),
    }
}

fn write_section(o: &mut String, s: &Section) {
    let _ = writeln!(o, "\n[[sections]]");
    let _ = writeln!(o, "name = {}", string(&s.name));
    let (shape, fields) = shape_fields(&s.shape);
    let _ = writeln!(o, "shape = \"{shape}\"");
    for (k, v) in fields {
        write_optional(o, k, v.map(num));
    }
}

fn write_remote_point(o: &mut String, r: &RemotePoint) {
    let _ = writeln!(o, "\n[[remote_points]]");
    let _ = writeln!(o, "name = {}", string(&r.name));
    let _ = writeln!(o, "node = {}", r.node);
    let _ = writeln!(o, "slaves = {}", ids(&r.slaves));
    write_optional(o, "group", r.group.as_deref().map(string));
}

/// `key = [` one inline table per item and line `]`, each item's fields from `fields`.
fn write_inline_list<T>(
    o: &mut String,
    key: &str,
    items: &[T],
    fields: fn(&T) -> Vec<(&'static str, String)>,
) {
    let _ = writeln!(o, "{key} = [");
    for item in items {
        let parts: Vec<String> = fields(item)
            .into_iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        let _ = writeln!(o, "  {{ {} }},", parts.join(", "));
    }
    let _ = writeln!(o, "]");
}

/// `group = "..."` if the item has one.
fn push_group(fields: &mut Vec<(&'static str, String)>, group: &Option<String>) {
    if let Some(g) = group {
        fields.push(("group", string(g)));
    }
}

fn node_fields(n: &Node) -> Vec<(&'static str, String)> {
    let mut f = vec![("id", n.id.to_string()), ("xyz_m", arr3(&n.xyz_m))];
    if let Some(name) = &n.name {
        f.push(("name", string(name)));
    }
    f
}

fn element_fields(e: &Element) -> Vec<(&'static str, String)> {
    let kind = match e.kind {
        ElementType::Beam => "\"beam\"",
        ElementType::Bar => "\"bar\"",
    };
    let mut f = vec![
        ("type", kind.to_string()),
        ("nodes", ids(&e.nodes)),
        ("section", string(&e.section)),
        ("material", string(&e.material)),
    ];
    if let Some(v) = &e.orientation {
        f.push(("orientation", arr3(v)));
    }
    if let Some(t) = e.theory {
        f.push(("theory", theory(t).to_string()));
    }
    if let Some(m) = e.mass {
        let name = match m {
            crate::fe::element::BarMass::Consistent => "\"consistent\"",
            crate::fe::element::BarMass::Lumped => "\"lumped\"",
        };
        f.push(("mass", name.to_string()));
    }
    push_group(&mut f, &e.group);
    f
}

fn point_mass_fields(m: &PointMass) -> Vec<(&'static str, String)> {
    let mut f = vec![("node", m.node.to_string()), ("mass_kg", value(&m.mass_kg))];
    if let Some(j) = &m.inertia_kg_m2 {
        f.push(("inertia_kg_m2", arr3(j)));
    }
    push_group(&mut f, &m.group);
    f
}

fn spring_fields(s: &Spring) -> Vec<(&'static str, String)> {
    let mut f = vec![("nodes", ids(&s.nodes))];
    for (c, v) in ["ux", "uy", "uz", "rx", "ry", "rz"]
        .into_iter()
        .zip(s.components())
    {
        if let Some(v) = v {
            f.push((c, value(v)));
        }
    }
    push_group(&mut f, &s.group);
    f
}

fn support_fields(s: &Support) -> Vec<(&'static str, String)> {
    let d: Vec<String> = s.dofs.iter().map(|d| string(d)).collect();
    let mut f = vec![
        ("node", s.node.to_string()),
        ("dofs", format!("[{}]", d.join(", "))),
    ];
    push_group(&mut f, &s.group);
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = r#"
format = "enterprise-modal/model/v1"
name = "cantilever"

[[parameters]]
name = "k_tip_n_per_m"
value = 1e6

[[materials]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850

[[sections]]
name = "tube"
shape = "rectangular_hollow"
width_m = 0.03
height_m = 0.05
thickness_m = 0.0029

[mesh]
nodes = [
  { id = 1, xyz_m = [0.0, 0.0, 0.0] },
  { id = 2, xyz_m = [1, 0, 0], name = "tip" },
]
elements = [
  { type = "beam", nodes = [1, 2], section = "tube", material = "steel", orientation = [0.0, 0.0, 1.0] },
]
supports = [ { node = 1, dofs = ["all"] } ]
springs = [ { nodes = [2], uz = "k_tip_n_per_m", ux = inf } ]
"#;

    fn parse(text: &str) -> Result<Model> {
        parse_model(text, Path::new("m.toml")).map(|(m, _)| m)
    }

    #[test]
    fn small_file_parses_and_round_trips() {
        let m = parse(SMALL).unwrap();
        assert_eq!(m.nodes.len(), 2);
        assert_eq!(m.nodes[1].xyz_m, [1.0, 0.0, 0.0]);
        assert_eq!(m.springs[0].ux, Some(Value::Number(f64::INFINITY)));
        let text = model_to_toml(&m);
        let back = parse(&text).unwrap();
        assert_eq!(back, m);
    }

    /// The line of the text where `needle` starts.
    fn line_of(text: &str, needle: &str) -> usize {
        let at = text.find(needle).unwrap();
        text[..at].matches('\n').count() + 1
    }

    #[test]
    fn an_error_in_column_1_of_line_n_is_reported_on_line_n() {
        // An unknown key starting in column 1 (the parser's span starts at the line start).
        let bad = SMALL.replace("poisson_ratio = 0.3\n", "poisson_ratio = 0.3\ncolour = 1\n");
        let line = line_of(&bad, "colour = 1");
        let e = parse(&bad).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "m.toml, line {line}, column 1: unknown field `colour`, expected one of \
                 `name`, `youngs_modulus_pa`, `poisson_ratio`, `density_kg_m3`"
            )
        );
        assert_eq!(e.exit_code(), 2);
        // A value error on a key in column 1 names its line too.
        let bad = SMALL.replace("value = 1e6", "value = \"x\"");
        let line = line_of(&bad, "value = \"x\"");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(e.starts_with(&format!("m.toml, line {line}, ")), "{e}");
    }

    #[test]
    fn errors_name_line_and_field() {
        let bad = SMALL.replace("section = \"tube\"", "section = \"pipe\"");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(e.contains("line 28"), "{e}");
        assert!(e.contains("mesh.elements[0].section"), "{e}");
        assert!(e.contains("unknown section `pipe`"), "{e}");

        let bad = SMALL.replace("thickness_m = 0.0029", "thickness_m = 0.03");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(
            e.contains("sections[0]") && e.contains("thickness_m"),
            "{e}"
        );

        let bad = SMALL.replace("xyz_m = [1, 0, 0]", "xyz_m = [1, 0]");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(e.contains("line 25"), "{e}");

        let bad = SMALL.replace("uz = \"k_tip_n_per_m\"", "uz = \"k_tip\"");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(
            e.contains("mesh.springs[0].uz") && e.contains("unknown parameter `k_tip`"),
            "{e}"
        );

        let bad = SMALL.replace("density_kg_m3", "density");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(e.contains("line 13") && e.contains("density"), "{e}");

        let bad = SMALL.replace("model/v1", "model/v9");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("unsupported format"),
            "{e}"
        );

        let bad = SMALL.replace("dofs = [\"all\"]", "dofs = [\"uw\"]");
        let e = parse(&bad).unwrap_err().to_string();
        assert!(
            e.contains("mesh.supports[0].dofs") && e.contains("unknown DOF `uw`"),
            "{e}"
        );
    }

    #[test]
    fn assembly_errors_are_located() {
        let bad = SMALL.replace(
            "orientation = [0.0, 0.0, 1.0]",
            "orientation = [2.0, 0.0, 0.0]",
        );
        let (m, source) = parse_model(&bad, Path::new("m.toml")).unwrap();
        let e = crate::fe::System::build(&m, &crate::fe::AssemblyOptions::default()).unwrap_err();
        let e = source.locate(e).to_string();
        assert!(
            e.contains("m.toml, line 28, column mesh.elements[0].orientation: the reference"),
            "{e}"
        );
        assert!(e.contains("parallel"), "{e}");
    }

    #[test]
    fn strings_are_escaped() {
        let mut m = parse(SMALL).unwrap();
        m.description = "quote \" backslash \\ newline \n tab \t".into();
        let back = parse(&model_to_toml(&m)).unwrap();
        assert_eq!(back.description, m.description);
    }
}
