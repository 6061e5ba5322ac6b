//! The `primitive-line` object of docs/json.md: `pick --lines-radius`'s
//! answer, a triangle hit (the `hit` object), a line segment or a point,
//! told apart by `kind`.

use raypick::select::{LineHit, PointHit, PrimitiveHit};
use raypick::{Scene, Source};
use serde::Serialize;

use crate::json::{source_of, HitObject};

/// `pick --lines-radius PX --json`: the ray's index (0), whether anything
/// was found, its kind and its keys.
#[derive(Serialize)]
pub struct PrimitiveLine {
    ray: usize,
    hit: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    kind: Option<&'static str>,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    triangle: Option<HitObject>,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    line: Option<LineObject>,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    point: Option<PointObject>,
}

/// A line segment found within the radius.
#[derive(Serialize)]
pub struct LineObject {
    instance: u32,
    source: Source,
    segment: u32,
    param: f32,
    point: [f32; 3],
    pixel_distance: f32,
}

/// A point found within the radius.
#[derive(Serialize)]
pub struct PointObject {
    instance: u32,
    source: Source,
    point_index: u32,
    point: [f32; 3],
    pixel_distance: f32,
}

impl PrimitiveLine {
    /// The line for `hit`, sources looked up in `scene`.
    pub fn new(hit: Option<&PrimitiveHit>, scene: &Scene) -> Self {
        let mut out = Self {
            ray: 0,
            hit: hit.is_some(),
            kind: None,
            triangle: None,
            line: None,
            point: None,
        };
        match hit {
            None => {}
            Some(PrimitiveHit::Triangle(h)) => {
                out.kind = Some("triangle");
                out.triangle = Some(HitObject::new(h, scene));
            }
            Some(PrimitiveHit::Line(h)) => {
                out.kind = Some("line");
                out.line = Some(LineObject {
                    instance: h.instance.0,
                    source: source_of(h.instance, scene),
                    segment: h.segment,
                    param: h.param,
                    point: h.point.to_array(),
                    pixel_distance: h.pixel_distance,
                });
            }
            Some(PrimitiveHit::Point(h)) => {
                out.kind = Some("point");
                out.point = Some(PointObject {
                    instance: h.instance.0,
                    source: source_of(h.instance, scene),
                    point_index: h.point_index,
                    point: h.point.to_array(),
                    pixel_distance: h.pixel_distance,
                });
            }
        }
        out
    }
}

/// Human-readable text for a line segment.
pub fn describe_line(h: &LineHit, scene: &Scene) -> String {
    format!(
        "line instance {}{}, segment {} at param {}\n  point  {:?}\n  {} px from the cursor",
        h.instance.0,
        source_text(source_of(h.instance, scene)),
        h.segment,
        h.param,
        h.point.to_array(),
        h.pixel_distance
    )
}

/// Human-readable text for a point.
pub fn describe_point(h: &PointHit, scene: &Scene) -> String {
    format!(
        "point instance {}{}, point {}\n  point  {:?}\n  {} px from the cursor",
        h.instance.0,
        source_text(source_of(h.instance, scene)),
        h.point_index,
        h.point.to_array(),
        h.pixel_distance
    )
}

fn source_text(source: Source) -> String {
    match source {
        Source::Code => String::new(),
        source => format!(" ({source})"),
    }
}
