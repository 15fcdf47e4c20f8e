//! How a model hangs together: connected parts and which of them are held, found before any
//! matrix is factored, so that a model that falls apart is named by its node ids instead of
//! showing up as unexplained zero-frequency modes.
//!
//! Nodes are joined by elements, node-to-node springs and remote points (master to slaves).
//! A part is *held* if one of its nodes has a support, a spring to ground or a rigid spring.
//! Nodes that nothing refers to are not counted.

use crate::fe::model::{Model, NodeId};

/// One connected part of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// Its node ids, ascending.
    pub nodes: Vec<NodeId>,
    /// Whether a support or a spring to ground holds it.
    pub held: bool,
}

/// The connected parts of `model` without the groups for which `excluded` is true, largest
/// first.
pub fn parts(model: &Model, excluded: &dyn Fn(&Option<String>) -> bool) -> Vec<Part> {
    let index = model.node_index_map();
    let n = model.nodes.len();
    let mut parent: Vec<usize> = (0..n).collect();
    let mut used = vec![false; n];
    let mut held = vec![false; n];
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let join = |parent: &mut Vec<usize>, a: usize, b: usize| {
        let (ra, rb) = (root(parent, a), root(parent, b));
        if ra != rb {
            parent[ra.max(rb)] = ra.min(rb);
        }
    };
    for e in model.elements.iter().filter(|e| !excluded(&e.group)) {
        let (a, b) = (index[&e.nodes[0]], index[&e.nodes[1]]);
        used[a] = true;
        used[b] = true;
        join(&mut parent, a, b);
    }
    for s in model.springs.iter().filter(|s| !excluded(&s.group)) {
        let ids: Vec<usize> = s.nodes.iter().map(|id| index[id]).collect();
        for &i in &ids {
            used[i] = true;
        }
        match ids.as_slice() {
            [one] => held[*one] = true,
            [a, b] => join(&mut parent, *a, *b),
            _ => {}
        }
    }
    for s in model.supports.iter().filter(|s| !excluded(&s.group)) {
        let i = index[&s.node];
        used[i] = true;
        held[i] = true;
    }
    for r in model.remote_points.iter().filter(|r| !excluded(&r.group)) {
        let m = index[&r.node];
        used[m] = true;
        for s in &r.slaves {
            let si = index[s];
            used[si] = true;
            join(&mut parent, m, si);
        }
    }
    for m in model.point_masses.iter().filter(|m| !excluded(&m.group)) {
        used[index[&m.node]] = true;
    }
    let mut by_root: std::collections::BTreeMap<usize, Part> = std::collections::BTreeMap::new();
    for i in (0..n).filter(|&i| used[i]) {
        let r = root(&mut parent, i);
        let part = by_root.entry(r).or_insert_with(|| Part {
            nodes: Vec::new(),
            held: false,
        });
        part.nodes.push(model.nodes[i].id);
        part.held |= held[i];
    }
    let mut parts: Vec<Part> = by_root.into_values().collect();
    for p in &mut parts {
        p.nodes.sort_unstable();
    }
    parts.sort_by(|a, b| {
        b.nodes
            .len()
            .cmp(&a.nodes.len())
            .then(a.nodes.cmp(&b.nodes))
    });
    parts
}

/// `1, 2, 3, ... (n nodes)`: at most `shown` ids of `nodes`.
pub fn list_nodes(nodes: &[NodeId], shown: usize) -> String {
    let ids: Vec<String> = nodes.iter().take(shown).map(|id| id.to_string()).collect();
    let more = if nodes.len() > shown { ", ..." } else { "" };
    format!(
        "{}{more} ({} node{})",
        ids.join(", "),
        nodes.len(),
        if nodes.len() == 1 { "" } else { "s" }
    )
}

/// The warning for a model that falls apart, if it does: the parts that are not held when
/// another part is (they are free and move as rigid bodies), or every part of a model that
/// nothing holds.
pub fn parts_warning(parts: &[Part]) -> Option<String> {
    if parts.len() < 2 {
        return None;
    }
    let any_held = parts.iter().any(|p| p.held);
    let free: Vec<&Part> = parts.iter().filter(|p| !p.held).collect();
    if any_held && free.is_empty() {
        // Several parts, each held on its own: unusual but not singular.
        return Some(format!(
            "the model consists of {} parts that are not connected to each other (each is held \
             on its own); the smaller ones: {}",
            parts.len(),
            parts[1..]
                .iter()
                .take(3)
                .map(|p| format!("nodes {}", list_nodes(&p.nodes, 5)))
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    let described: Vec<String> = free
        .iter()
        .take(3)
        .map(|p| format!("nodes {}", list_nodes(&p.nodes, 5)))
        .collect();
    Some(if any_held {
        format!(
            "{} part{} of the model {} connected neither to the rest nor to a support: {}{}; \
             {} free and give rigid-body (zero-frequency) modes",
            free.len(),
            if free.len() == 1 { "" } else { "s" },
            if free.len() == 1 { "is" } else { "are" },
            described.join("; "),
            if free.len() > 3 { "; ..." } else { "" },
            if free.len() == 1 { "it is" } else { "they are" }
        )
    } else {
        format!(
            "the model falls apart into {} parts that are not connected to each other: {}{}",
            parts.len(),
            described.join("; "),
            if free.len() > 3 { "; ..." } else { "" }
        )
    })
}
