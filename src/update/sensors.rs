//! Where the measurement channels sit on the model: each channel maps to a node and a
//! measuring direction, which together select one linear combination of the model's
//! equations (the "observation" of a mode shape at the sensors).
//!
//! A node is named by id, by name (`interface_01`), or, on a cyclically symmetric model, by
//! the angle of its boom (`boom_angle_deg`, the node of the symmetry node set nearest that
//! angle, like the sensor layouts of `identify`). Directions are `normal` (along the symmetry
//! axis: what an accelerometer on a horizontal wheel measures), `radial`, `tangential`, or an
//! explicit vector in model axes; `polarity = -1` flips a sensor mounted the other way.
//!
//! The observation of an equation vector `q` is `c^T u(q)` with `u` the node's translation;
//! for a node eliminated by a rigid coupling `u` is the master's rigid-body combination, which
//! the DOF map already provides.

use faer::MatRef;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fe::dof::Component;
use crate::fe::modal::RingGeometry;
use crate::fe::{Model, NodeId, System};

/// How a sensor's node is named.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum NodeRef {
    /// Node id.
    Id(NodeId),
    /// Node name.
    Name(String),
}

/// A sensor's measuring direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SensorAxis {
    /// `normal`, `radial` or `tangential` relative to the model's symmetry axis.
    Named(String),
    /// A direction in model axes (normalised).
    Vector([f64; 3]),
}

/// One channel-to-model entry of a job file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Measurement channel (as in the `identify` result).
    pub channel: String,
    /// The node (id or name); or give `boom_angle_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<NodeRef>,
    /// Boom angle around the symmetry axis, degrees (cyclic models).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boom_angle_deg: Option<f64>,
    /// Measuring direction (default `normal`).
    #[serde(default = "default_axis")]
    pub direction: SensorAxis,
    /// +1 or -1.
    #[serde(default = "default_polarity")]
    pub polarity: i8,
}

fn default_axis() -> SensorAxis {
    SensorAxis::Named("normal".into())
}

fn default_polarity() -> i8 {
    1
}

/// A sensor resolved on a model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolvedSensor {
    /// Channel.
    pub channel: String,
    /// Node id.
    pub node: NodeId,
    /// Node name, if any.
    pub node_name: Option<String>,
    /// Unit measuring direction in model axes, polarity included.
    pub direction: [f64; 3],
}

fn normalise(v: [f64; 3]) -> Option<[f64; 3]> {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (n.is_finite() && n > 0.0).then(|| [v[0] / n, v[1] / n, v[2] / n])
}

/// The symmetry ring of a cyclic model: the symmetry, its node set's ids and their angles.
struct Ring<'a> {
    symmetry: &'a crate::fe::model::CyclicSymmetry,
    nodes: Vec<NodeId>,
    geometry: RingGeometry,
}

impl<'a> Ring<'a> {
    /// The ring of `model`, `None` for a model without cyclic symmetry.
    fn of(model: &'a Model) -> Result<Option<Self>> {
        let Some(symmetry) = &model.cyclic_symmetry else {
            return Ok(None);
        };
        let set = model.node_set(&symmetry.node_set).ok_or_else(|| {
            Error::parameter("cyclic_symmetry.node_set", "names no node set of the model")
        })?;
        let index = model.node_index_map();
        let positions: Vec<[f64; 3]> = set
            .nodes
            .iter()
            .map(|id| model.nodes[index[id]].xyz_m)
            .collect();
        Ok(Some(Self {
            symmetry,
            nodes: set.nodes.clone(),
            geometry: RingGeometry::new(symmetry, &positions)?,
        }))
    }

    /// The ring node nearest `angle_deg`; `None` if none is within half a sector.
    fn node_at(&self, angle_deg: f64) -> Option<NodeId> {
        let target = angle_deg.to_radians();
        let (best, dist) = self
            .geometry
            .angles_rad
            .iter()
            .enumerate()
            .map(|(k, a)| {
                let d = (a - target).rem_euclid(std::f64::consts::TAU);
                (k, d.min(std::f64::consts::TAU - d))
            })
            .fold((0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
        let half_sector = std::f64::consts::PI / self.symmetry.sectors.max(1) as f64;
        (dist <= half_sector).then(|| self.nodes[best])
    }
}

/// What resolving one sensor needs: the model, its node index and ring, and how errors name
/// the sensor's fields (`sensors[i].field`).
struct SensorContext<'a> {
    model: &'a Model,
    index: &'a std::collections::HashMap<NodeId, usize>,
    ring: Option<&'a Ring<'a>>,
    position: usize,
}

impl SensorContext<'_> {
    fn key(&self, field: &str) -> String {
        format!("sensors[{}].{field}", self.position)
    }

    fn error(&self, field: &str, message: impl Into<String>) -> Error {
        Error::parameter(self.key(field), message)
    }

    /// The node a sensor names: by id, by name or by boom angle.
    fn node(&self, s: &SensorSpec) -> Result<NodeId> {
        match (&s.node, s.boom_angle_deg) {
            (Some(_), Some(_)) => {
                Err(self.error("node", "give either `node` or `boom_angle_deg`, not both"))
            }
            (None, None) => Err(self.error(
                "node",
                "missing: give `node` (id or name) or `boom_angle_deg`",
            )),
            (Some(NodeRef::Id(id)), None) => {
                if self.index.contains_key(id) {
                    Ok(*id)
                } else {
                    Err(self.error("node", format!("the model has no node {id}")))
                }
            }
            (Some(NodeRef::Name(name)), None) => {
                self.model.node_by_name(name).map(|n| n.id).ok_or_else(|| {
                    self.error("node", format!("the model has no node named `{name}`"))
                })
            }
            (None, Some(angle)) => self.node_at_boom_angle(angle),
        }
    }

    fn node_at_boom_angle(&self, angle: f64) -> Result<NodeId> {
        let Some(ring) = self.ring else {
            return Err(self.error(
                "boom_angle_deg",
                "needs a model with cyclic_symmetry; give `node` instead",
            ));
        };
        if !angle.is_finite() {
            return Err(self.error("boom_angle_deg", format!("must be finite, got {angle}")));
        }
        ring.node_at(angle).ok_or_else(|| {
            self.error(
                "boom_angle_deg",
                format!(
                    "no node of set `{}` within half a sector of {angle} deg",
                    ring.symmetry.node_set
                ),
            )
        })
    }

    /// The unit measuring direction of a sensor at `position` (polarity not applied).
    fn direction(&self, s: &SensorSpec, position: [f64; 3]) -> Result<[f64; 3]> {
        let name = match &s.direction {
            SensorAxis::Vector(v) => {
                return normalise(*v).ok_or_else(|| {
                    self.error(
                        "direction",
                        "the direction vector must be finite and non-zero",
                    )
                });
            }
            SensorAxis::Named(name) => name,
        };
        let Some(sym) = &self.model.cyclic_symmetry else {
            return Err(self.error(
                "direction",
                format!(
                    "`{name}` needs a model with cyclic_symmetry (its axis); give a vector [x, y, z] instead"
                ),
            ));
        };
        let axis = normalise(sym.axis_direction).ok_or_else(|| {
            Error::parameter("cyclic_symmetry.axis_direction", "must be non-zero")
        })?;
        let d = [
            position[0] - sym.axis_point_m[0],
            position[1] - sym.axis_point_m[1],
            position[2] - sym.axis_point_m[2],
        ];
        let along = d[0] * axis[0] + d[1] * axis[1] + d[2] * axis[2];
        let radial = normalise([
            d[0] - along * axis[0],
            d[1] - along * axis[1],
            d[2] - along * axis[2],
        ]);
        match name.as_str() {
            "normal" => Ok(axis),
            "radial" | "tangential" => {
                let r = radial.ok_or_else(|| {
                    self.error(
                        "direction",
                        format!("`{name}` is undefined for a node on the symmetry axis"),
                    )
                })?;
                Ok(if name == "radial" {
                    r
                } else {
                    [
                        axis[1] * r[2] - axis[2] * r[1],
                        axis[2] * r[0] - axis[0] * r[2],
                        axis[0] * r[1] - axis[1] * r[0],
                    ]
                })
            }
            other => Err(self.error(
                "direction",
                format!(
                    "unknown direction `{other}`: expected normal, radial, tangential or [x, y, z]"
                ),
            )),
        }
    }

    /// +1 or -1 for the sensor's polarity.
    fn sign(&self, s: &SensorSpec) -> Result<f64> {
        match s.polarity {
            1 => Ok(1.0),
            -1 => Ok(-1.0),
            p => Err(self.error("polarity", format!("must be 1 or -1, got {p}"))),
        }
    }
}

/// Resolves the sensor specs on `model`; errors name `sensors[i].field`.
pub fn resolve_sensors(model: &Model, specs: &[SensorSpec]) -> Result<Vec<ResolvedSensor>> {
    if specs.is_empty() {
        return Ok(Vec::new());
    }
    let ring = Ring::of(model)?;
    let index = model.node_index_map();
    let mut out = Vec::with_capacity(specs.len());
    for (i, s) in specs.iter().enumerate() {
        let cx = SensorContext {
            model,
            index: &index,
            ring: ring.as_ref(),
            position: i,
        };
        if specs[..i].iter().any(|o| o.channel == s.channel) {
            return Err(cx.error(
                "channel",
                format!("channel `{}` is mapped twice", s.channel),
            ));
        }
        let node = cx.node(s)?;
        let direction = cx.direction(s, model.nodes[index[&node]].xyz_m)?;
        let sign = cx.sign(s)?;
        out.push(ResolvedSensor {
            channel: s.channel.clone(),
            node,
            node_name: model.nodes[index[&node]].name.clone(),
            direction: direction.map(|x| sign * x),
        });
    }
    Ok(out)
}

/// The sensors as sparse rows over the equations of a [`System`].
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    rows: Vec<Vec<(usize, f64)>>,
}

impl Observation {
    /// Builds the rows; fails if a sensor's node does not move at all in the system (fixed).
    pub fn new(system: &System, sensors: &[ResolvedSensor]) -> Result<Self> {
        let mut rows = Vec::with_capacity(sensors.len());
        for (i, s) in sensors.iter().enumerate() {
            let n = system.node_index(s.node).ok_or_else(|| {
                Error::parameter(
                    format!("sensors[{i}].node"),
                    "is not in the assembled system",
                )
            })?;
            let mut row: Vec<(usize, f64)> = Vec::new();
            for (c, w) in [Component::Ux, Component::Uy, Component::Uz]
                .into_iter()
                .zip(s.direction)
            {
                if w == 0.0 {
                    continue;
                }
                for &(eq, v) in system.dofs().row(n, c) {
                    match row.iter_mut().find(|(e, _)| *e == eq) {
                        Some(entry) => entry.1 += w * v,
                        None => row.push((eq, w * v)),
                    }
                }
            }
            row.retain(|(_, v)| *v != 0.0);
            if row.is_empty() {
                return Err(Error::parameter(
                    format!("sensors[{i}]"),
                    format!(
                        "channel `{}`: node {} cannot move in the measuring direction (fixed or unused DOFs)",
                        s.channel, s.node
                    ),
                ));
            }
            rows.push(row);
        }
        Ok(Self { rows })
    }

    /// Number of sensors.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no sensors.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Sensor values of an equation vector.
    pub fn observe(&self, q: &[f64]) -> Vec<f64> {
        self.rows
            .iter()
            .map(|row| row.iter().map(|&(eq, w)| w * q[eq]).sum())
            .collect()
    }

    /// Sensor values of column `j` of `vectors`.
    pub fn observe_column(&self, vectors: MatRef<'_, f64>, j: usize) -> Vec<f64> {
        self.rows
            .iter()
            .map(|row| row.iter().map(|&(eq, w)| w * vectors[(eq, j)]).sum())
            .collect()
    }
}
