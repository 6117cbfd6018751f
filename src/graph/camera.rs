//! The graph file's default camera: where `cascades render`, the gallery and the editor's
//! preview look from when nothing else is asked for. Plain numbers (no `gpu` here); checked as
//! it is read, so a bad value is an error at its line in the file.

use serde::{Deserialize, Serialize};

/// Largest pitch a view camera may have, radians (the orbit camera's own limit).
pub const MAX_CAMERA_PITCH_RAD: f32 = 1.5;
/// Largest distance from the target, world units (the orbit camera's zoom limit).
pub const MAX_CAMERA_DISTANCE: f32 = 1000.0;

/// An orbit camera as the file stores it: `camera: (target: (0.0, 0.3, 0.0), yaw: 0.6,
/// pitch: 0.35, distance: 4.2)`. The eye sits `distance` from `target`, `yaw` radians about +Y
/// (0 looks from +Z) and `pitch` radians above the horizon.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename = "camera", try_from = "CameraRecord")]
pub struct ViewCamera {
    /// The point looked at (world units).
    pub target: [f32; 3],
    /// Angle about +Y, radians.
    pub yaw: f32,
    /// Angle above the horizon, radians, within [`MAX_CAMERA_PITCH_RAD`] either way.
    pub pitch: f32,
    /// Distance from the eye to the target, world units, above 0 and at most [`MAX_CAMERA_DISTANCE`].
    pub distance: f32,
}

/// The fields as read, before they are checked.
#[derive(Deserialize)]
#[serde(rename = "camera")]
struct CameraRecord {
    target: [f32; 3],
    yaw: f32,
    pitch: f32,
    distance: f32,
}

impl TryFrom<CameraRecord> for ViewCamera {
    type Error = String;

    fn try_from(r: CameraRecord) -> Result<Self, String> {
        let c = ViewCamera {
            target: r.target,
            yaw: r.yaw,
            pitch: r.pitch,
            distance: r.distance,
        };
        match c.problem() {
            Some(p) => Err(format!("camera: {p}")),
            None => Ok(c),
        }
    }
}

impl ViewCamera {
    /// Why this camera is not acceptable, if it is not: numbers that are not finite, a target
    /// absurdly far, a pitch beyond [`MAX_CAMERA_PITCH_RAD`], a distance not in (0, [`MAX_CAMERA_DISTANCE`]].
    pub fn problem(&self) -> Option<String> {
        let [x, y, z] = self.target;
        if !self
            .target
            .iter()
            .all(|c| c.is_finite() && c.abs() <= 1.0e4)
        {
            return Some(format!(
                "target ({x}, {y}, {z}) must be a finite point within 10000 of the origin"
            ));
        }
        if !self.yaw.is_finite() {
            return Some(format!("yaw {} is not a finite angle", self.yaw));
        }
        if !(self.pitch.is_finite() && self.pitch.abs() <= MAX_CAMERA_PITCH_RAD) {
            return Some(format!(
                "pitch {} must be between -{MAX_CAMERA_PITCH_RAD} and {MAX_CAMERA_PITCH_RAD} radians",
                self.pitch
            ));
        }
        if !(self.distance.is_finite()
            && self.distance > 0.0
            && self.distance <= MAX_CAMERA_DISTANCE)
        {
            return Some(format!(
                "distance {} must be above 0 and at most {MAX_CAMERA_DISTANCE}",
                self.distance
            ));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::ViewCamera;
    use crate::graph::{parse, to_ron};
    use std::path::Path;

    const GOOD: &str = "(target: (0.0, 0.3, -0.25), yaw: 0.6, pitch: 0.35, distance: 4.2)";

    #[test]
    fn camera_round_trips_in_canonical_form_and_is_omitted_when_none() {
        let text = format!("(version: 2, nodes: [], edges: [], camera: {GOOD})");
        let g = parse(&text, Path::new("c.ron")).unwrap();
        let c = g.camera.unwrap();
        assert_eq!(
            c,
            ViewCamera {
                target: [0.0, 0.3, -0.25],
                yaw: 0.6,
                pitch: 0.35,
                distance: 4.2
            }
        );
        let written = to_ron(&g);
        assert!(
            written.contains(&format!("    camera: {GOOD},\n")),
            "{written}"
        );
        assert_eq!(parse(&written, Path::new("c.ron")).unwrap(), g);
        let none = parse("(version: 2, nodes: [], edges: [])", Path::new("n.ron")).unwrap();
        assert_eq!(none.camera, None);
        assert!(!to_ron(&none).contains("camera"));
    }

    #[test]
    fn bad_cameras_are_errors_at_their_line() {
        for (camera, want) in [
            (
                "(target: (0.0, 0.0, 0.0), yaw: 0.0, pitch: 2.0, distance: 3.0)",
                "pitch 2",
            ),
            (
                "(target: (0.0, 0.0, 0.0), yaw: 0.0, pitch: 0.1, distance: 0.0)",
                "distance 0",
            ),
            (
                "(target: (0.0, 0.0, 0.0), yaw: 0.0, pitch: 0.1, distance: -1.0)",
                "distance -1",
            ),
            (
                "(target: (0.0, 1e9, 0.0), yaw: 0.0, pitch: 0.1, distance: 3.0)",
                "target",
            ),
            (
                "(target: (0.0, 0.0, 0.0), yaw: NaN, pitch: 0.1, distance: 3.0)",
                "yaw NaN",
            ),
            (
                "(target: (0.0, 0.0, 0.0), yaw: 0.0, distance: 3.0)",
                "pitch",
            ),
        ] {
            let text = format!("(\n    version: 2,\n    nodes: [],\n    camera: {camera},\n)");
            let err = parse(&text, Path::new("bad.ron")).unwrap_err().to_string();
            assert!(err.contains("bad.ron:4:"), "{camera}: {err}");
            assert!(err.contains(want), "{camera}: {err}");
        }
    }
}
