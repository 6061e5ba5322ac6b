//! The JSON objects the command prints, one type per object of
//! docs/json.md: a hit is serialised by [`HitObject`] alone, whether it
//! stands in a ray's line (`pick`, `cast`), in a list (`cast --all`) or in a
//! drag's result. Numbers are written from the f32 they are (shortest
//! round-trip digits), keys in the order of the fields.

use glam::Vec3;
use raypick::{Hit, InstanceId, Scene, Source};
use serde::Serialize;

/// One line of `cast --json`, and the output of `pick --json`: the ray's
/// index, whether it hit, and the hit's fields when it did.
#[derive(Serialize)]
pub struct HitLine {
    ray: usize,
    hit: bool,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    body: Option<HitObject>,
}

/// One line of `cast --all --json`: every hit along the ray, nearest first.
#[derive(Serialize)]
pub struct AllHitsLine {
    ray: usize,
    hit: bool,
    hits: Vec<HitObject>,
}

impl AllHitsLine {
    /// The line for ray `ray` with its hits, sorted as the query sorts them.
    pub fn new(ray: usize, hits: &[Hit], scene: &Scene) -> Self {
        Self {
            ray,
            hit: !hits.is_empty(),
            hits: hits.iter().map(|h| HitObject::new(h, scene)).collect(),
        }
    }
}

/// The fields of a hit. A method that cannot give a field leaves it out
/// (an ID-buffer pick without barycentrics has no `t`, `u`, `v`, `point`,
/// `uv` or frame).
#[derive(Serialize)]
pub struct HitObject {
    instance: u32,
    /// `{"node": n, "primitive": p}`, `{"model": k}`, or `null` for
    /// instances made in code.
    source: Source,
    triangle: u32,
    #[serde(skip_serializing_if = "Option::is_none")]
    t: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    u: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    v: Option<f32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    point: Option<[f32; 3]>,
    /// World geometric normal (unit, world winding).
    normal: [f32; 3],
    front_face: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    uv: Option<[f32; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    shading_normal: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tangent: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bitangent: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    handedness: Option<f32>,
}

impl HitLine {
    /// The line for ray `ray` with its hit, if any.
    pub fn new(ray: usize, hit: Option<&Hit>, scene: &Scene) -> Self {
        Self {
            ray,
            hit: hit.is_some(),
            body: hit.map(|h| HitObject::new(h, scene)),
        }
    }

    /// The instance and triangle of the hit, if any.
    pub fn instance_and_triangle(&self) -> Option<(u32, u32)> {
        self.body.as_ref().map(|b| (b.instance, b.triangle))
    }

    /// The line for ray `ray` with a pick that names only the instance and
    /// triangle (an ID-buffer pixel without barycentrics): the triangle's
    /// world normal and the face it shows to the ray, and nothing of the
    /// point.
    pub fn triangle_only(
        ray: usize,
        instance: InstanceId,
        triangle: u32,
        direction: Vec3,
        scene: &Scene,
    ) -> Self {
        let normal = scene
            .geometric_normal(instance, triangle)
            .unwrap_or(Vec3::ZERO);
        Self {
            ray,
            hit: true,
            body: Some(HitObject {
                instance: instance.0,
                source: source_of(instance, scene),
                triangle,
                t: None,
                u: None,
                v: None,
                point: None,
                normal: normal.to_array(),
                front_face: direction.dot(normal) < 0.0,
                uv: None,
                shading_normal: None,
                tangent: None,
                bitangent: None,
                handedness: None,
            }),
        }
    }
}

/// Where an instance came from (`Code` for one the scene no longer has).
pub fn source_of(instance: InstanceId, scene: &Scene) -> Source {
    scene.instance(instance).map_or(Source::Code, |i| i.source)
}

impl HitObject {
    /// The object of `h`, its source looked up in `scene`.
    pub fn new(h: &Hit, scene: &Scene) -> Self {
        Self {
            instance: h.instance.0,
            source: source_of(h.instance, scene),
            triangle: h.triangle,
            t: Some(h.t),
            u: Some(h.u),
            v: Some(h.v),
            point: Some(h.point.to_array()),
            normal: h.geometric_normal.to_array(),
            front_face: h.front_face,
            uv: h.uv.map(|uv| uv.to_array()),
            shading_normal: h.frame.map(|f| f.normal.to_array()),
            tangent: h.frame.map(|f| f.tangent.to_array()),
            bitangent: h.frame.map(|f| f.bitangent.to_array()),
            handedness: h.frame.map(|f| f.handedness),
        }
    }
}

/// Serialises one JSON object to a line (without the line break).
pub fn to_line(value: &impl Serialize) -> Result<String, String> {
    serde_json::to_string(value).map_err(|e| e.to_string())
}

/// Human-readable lines for a hit.
pub fn describe(h: &Hit, scene: &Scene) -> String {
    let source = match scene.instance(h.instance).map(|i| i.source) {
        Some(Source::Code) | None => String::new(),
        Some(source) => format!(" ({source})"),
    };
    let mut s = format!(
        "hit instance {}{source}, triangle {}\n  t = {}  u = {}  v = {}\n  point  {:?}\n  normal {:?} ({} face)",
        h.instance.0,
        h.triangle,
        h.t,
        h.u,
        h.v,
        h.point.to_array(),
        h.geometric_normal.to_array(),
        if h.front_face { "front" } else { "back" },
    );
    if let Some(uv) = h.uv {
        s += &format!("\n  uv     {:?}", uv.to_array());
    }
    if let Some(f) = h.frame {
        s += &format!(
            "\n  frame  n {:?}\n         t {:?}\n         b {:?}  (handedness {})",
            f.normal.to_array(),
            f.tangent.to_array(),
            f.bitangent.to_array(),
            f.handedness
        );
    }
    s
}
