//! The messages of our MCAP files: topics, schema texts and their JSON forms.
//!
//! Every message is JSON (message encoding `json`) described by a JSON Schema (schema encoding
//! `jsonschema`). Images use Foxglove's `foxglove.RawImage`, so generic viewers show them;
//! everything else uses our own `scaffolding.*` schemas. `docs/recording.md` is the reference
//! for people; the schema texts below are what the files carry.

use base64::Engine;
use base64::engine::general_purpose::STANDARD as BASE64;
use serde::{Deserialize, Serialize};

use super::RecordingError;

/// Taxels along each side of the tactile array.
pub const TACTILE_SIDE: usize = 16;
/// Taxels of the tactile array (16 × 16).
pub const TACTILE_TAXELS: usize = TACTILE_SIDE * TACTILE_SIDE;

/// Topic of a glance's pressure image (`foxglove.RawImage`, `32FC1`, 16 × 16).
pub const TOPIC_PRESSURE: &str = "/tactile/pressure";
/// Topic of a glance's pose, object, event and depth (`scaffolding.Glance`).
pub const TOPIC_GLANCE: &str = "/tactile/glance";
/// Topic of the world's 84 × 84 agent image after each step (`foxglove.RawImage`, `mono8`).
pub const TOPIC_AGENT_IMAGE: &str = "/world/agent_image";
/// Topic of a world step: poses, action, reward, episode end (`scaffolding.WorldStep`).
pub const TOPIC_WORLD_STEP: &str = "/world/step";

/// Topic of the glimpses an attention policy took on a world step's agent image
/// (`scaffolding.Glimpses`; `evaluate --record` with the RAA3C).
pub const TOPIC_GLIMPSES: &str = "/world/glimpses";

/// Name of the metadata record that says what produced a file.
pub const METADATA_NAME: &str = "scaffolding";

/// Nanoseconds between consecutive log times: the i-th glance, or the i-th recorded world
/// step of a file, is logged at `i × TICK_NS` (a 10 Hz timeline), so files are reproducible.
pub const TICK_NS: u64 = 100_000_000;

/// Schema name of the image messages.
pub const RAW_IMAGE_SCHEMA: &str = "foxglove.RawImage";
/// Schema name of the glance messages.
pub const GLANCE_SCHEMA: &str = "scaffolding.Glance";
/// Schema name of the world-step messages.
pub const WORLD_STEP_SCHEMA: &str = "scaffolding.WorldStep";
/// Schema name of the glimpse messages.
pub const GLIMPSES_SCHEMA: &str = "scaffolding.Glimpses";

/// `scaffolding.Glimpses` in JSON Schema form.
pub(crate) const GLIMPSES_JSON_SCHEMA: &str = r##"{
  "title": "scaffolding.Glimpses",
  "description": "The glimpses an attention policy took on the agent image of the world step with the same sequence number, in order; empty where it took none (the last state of an episode)",
  "type": "object",
  "$defs": {
    "pair": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}
  },
  "properties": {
    "episode": {"type": "integer", "minimum": 0},
    "step": {"type": "integer", "minimum": 0, "description": "Steps taken in the episode before the image"},
    "locations": {"type": "array", "items": {"$ref": "#/$defs/pair"}, "description": "Glimpse locations (u, v) in [-1, 1]^2, v up"},
    "centres": {"type": "array", "items": {"$ref": "#/$defs/pair"}, "description": "Glimpse centres (column, row) in pixels of the 84 x 84 image"}
  },
  "required": ["episode", "step", "locations", "centres"]
}"##;

/// The glimpses of one world step's agent image (`scaffolding.Glimpses`, `docs/recording.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepGlimpses {
    /// Episode index in the run, from 0.
    pub episode: u64,
    /// Steps taken in the episode before the image.
    pub step: u32,
    /// The locations `(u, v)` ∈ [-1, 1]², in the order taken.
    pub locations: Vec<[f32; 2]>,
    /// Their centres `(column, row)` in pixels of the agent image.
    pub centres: Vec<[f32; 2]>,
}

/// `frame_id` of the pressure images.
pub(crate) const PRESSURE_FRAME: &str = "tactile_array";
/// `frame_id` of the agent images.
pub(crate) const AGENT_IMAGE_FRAME: &str = "agent_view";

/// Foxglove's `foxglove.RawImage` in JSON Schema form (fields as in Foxglove's schemas).
pub(crate) const RAW_IMAGE_JSON_SCHEMA: &str = r#"{
  "title": "foxglove.RawImage",
  "description": "A raw image",
  "$comment": "Foxglove's RawImage, as written by scaffolding",
  "type": "object",
  "properties": {
    "timestamp": {
      "type": "object",
      "title": "time",
      "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}
      },
      "description": "Timestamp of image"
    },
    "frame_id": {"type": "string", "description": "Frame of reference for the image"},
    "width": {"type": "integer", "minimum": 0, "description": "Image width"},
    "height": {"type": "integer", "minimum": 0, "description": "Image height"},
    "encoding": {"type": "string", "description": "Encoding of the raw image data (32FC1: little-endian float32; mono8: bytes)"},
    "step": {"type": "integer", "minimum": 0, "description": "Byte length of a single row"},
    "data": {"type": "string", "contentEncoding": "base64", "description": "Raw image data"}
  }
}"#;

/// `scaffolding.Glance` in JSON Schema form.
pub(crate) const GLANCE_JSON_SCHEMA: &str = r#"{
  "title": "scaffolding.Glance",
  "description": "One haptic glance: where the tactile array touched which object, and how it ended. Its pressure image is the /tactile/pressure message with the same sequence number and log time.",
  "type": "object",
  "properties": {
    "index": {"type": "integer", "minimum": 0, "description": "Position of the glance in the file, from 0"},
    "object": {"type": "string", "description": "Name of the stimulus object"},
    "x": {"type": "number", "minimum": -1, "maximum": 1, "description": "Position across the object's exploration zone, normalised to [-1, 1]"},
    "phi": {"type": "number", "description": "Tilt of the array about the zone's y axis, radians, in [-0.3 pi, 0.3 pi]"},
    "event": {"type": "string", "description": "How the glance ended: tactile (a taxel passed the threshold), no-contact, over-force or deviation"},
    "depth": {"type": "number", "description": "Contact depth: how far the array moved after first touching the object, millimetres (0 without contact)"}
  },
  "required": ["index", "object", "x", "phi", "event", "depth"]
}"#;

/// `scaffolding.WorldStep` in JSON Schema form.
pub(crate) const WORLD_STEP_JSON_SCHEMA: &str = r##"{
  "title": "scaffolding.WorldStep",
  "description": "One step of an episode of the tool-use world (step 0 is the start state, without an action). Its agent image is the /world/agent_image message with the same sequence number and log time.",
  "type": "object",
  "$defs": {
    "pose": {
      "type": "object",
      "properties": {
        "x": {"type": "number", "description": "World units, origin at the goal centre"},
        "y": {"type": "number", "description": "World units"},
        "angle": {"type": "number", "description": "Radians, counter-clockwise"}
      },
      "required": ["x", "y", "angle"]
    }
  },
  "properties": {
    "episode": {"type": "integer", "minimum": 0},
    "step": {"type": "integer", "minimum": 0, "description": "Steps taken in the episode so far"},
    "target": {"$ref": "#/$defs/pose", "description": "Target pose after the step"},
    "tool": {"$ref": "#/$defs/pose", "description": "Tool pose after the step"},
    "action": {"type": ["integer", "null"], "description": "Action chosen by the policy (null at step 0)"},
    "executed_action": {"type": ["integer", "null"], "description": "Action executed after action noise (null at step 0)"},
    "reward": {"type": "number", "description": "Reward of the step (0 at step 0)"},
    "terminated": {"type": "boolean", "description": "The target reached the goal area"},
    "truncated": {"type": "boolean", "description": "The step limit was reached"}
  },
  "required": ["episode", "step", "target", "tool", "action", "executed_action", "reward", "terminated", "truncated"]
}"##;

/// One haptic glance: the pose the tactile array touched, the object, how the glance ended,
/// and the pressure image.
#[derive(Clone, Debug, PartialEq)]
pub struct Glance {
    /// Name of the stimulus object.
    pub object: String,
    /// Position across the object's exploration zone, normalised to [−1, 1].
    pub x: f32,
    /// Tilt of the array about the zone's y axis, radians, in [−0.3π, 0.3π].
    pub phi: f32,
    /// How the glance ended: `tactile`, `no-contact`, `over-force` or `deviation`
    /// ([`tactile::Event::name`](crate::tactile::Event::name)).
    pub event: String,
    /// How far the array moved after first touching the object, millimetres (0 without
    /// contact).
    pub depth: f32,
    /// Pressure per taxel, row-major 16 × 16, in units of the sensor's full scale (0 = no
    /// pressure, 1 = the largest reading).
    pub pressure: [f32; TACTILE_TAXELS],
}

/// A pose in the tool-use world.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanarPose {
    /// World units, origin at the goal centre.
    pub x: f32,
    /// World units.
    pub y: f32,
    /// Radians, counter-clockwise.
    pub angle: f32,
}

/// One step of a world episode, as `scaffolding.WorldStep` describes it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldStep {
    /// Episode index in the run, from 0.
    pub episode: u64,
    /// Steps taken in the episode so far (0 for the start state).
    pub step: u32,
    /// Target pose after the step.
    pub target: PlanarPose,
    /// Tool pose after the step.
    pub tool: PlanarPose,
    /// Action chosen by the policy (`None` at step 0).
    pub action: Option<u32>,
    /// Action executed after action noise (`None` at step 0).
    pub executed_action: Option<u32>,
    /// Reward of the step (0 at step 0).
    pub reward: f32,
    /// The target reached the goal area.
    pub terminated: bool,
    /// The step limit was reached.
    pub truncated: bool,
}

/// The JSON form of `scaffolding.Glance` (the pressure travels on its own topic).
#[derive(Serialize, Deserialize)]
pub(crate) struct GlanceJson {
    pub index: u64,
    pub object: String,
    pub x: f32,
    pub phi: f32,
    pub event: String,
    pub depth: f32,
}

#[derive(Serialize, Deserialize)]
pub(crate) struct TimeJson {
    pub sec: u64,
    pub nsec: u32,
}

/// The JSON form of `foxglove.RawImage`.
#[derive(Serialize, Deserialize)]
pub(crate) struct RawImageJson {
    pub timestamp: TimeJson,
    pub frame_id: String,
    pub width: u32,
    pub height: u32,
    pub encoding: String,
    pub step: u32,
    pub data: String,
}

impl TimeJson {
    pub(crate) fn from_nanos(ns: u64) -> Self {
        TimeJson {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

fn schema_error(topic: &str, reason: impl Into<String>) -> RecordingError {
    RecordingError::Schema {
        topic: topic.to_string(),
        reason: reason.into(),
    }
}

/// Encodes a pressure image as a `32FC1` RawImage.
pub(crate) fn pressure_image(pressure: &[f32; TACTILE_TAXELS], log_time: u64) -> RawImageJson {
    let bytes: Vec<u8> = pressure.iter().flat_map(|v| v.to_le_bytes()).collect();
    RawImageJson {
        timestamp: TimeJson::from_nanos(log_time),
        frame_id: PRESSURE_FRAME.to_string(),
        width: TACTILE_SIDE as u32,
        height: TACTILE_SIDE as u32,
        encoding: "32FC1".to_string(),
        step: (TACTILE_SIDE * 4) as u32,
        data: BASE64.encode(bytes),
    }
}

/// Encodes an 8-bit grayscale image as a `mono8` RawImage.
pub(crate) fn mono8_image(pixels: &[u8], side: usize, log_time: u64) -> RawImageJson {
    RawImageJson {
        timestamp: TimeJson::from_nanos(log_time),
        frame_id: AGENT_IMAGE_FRAME.to_string(),
        width: side as u32,
        height: side as u32,
        encoding: "mono8".to_string(),
        step: side as u32,
        data: BASE64.encode(pixels),
    }
}

/// Decodes a pressure image: 16 × 16 `32FC1` (little-endian float32), every value finite.
pub(crate) fn decode_pressure(data: &[u8]) -> Result<[f32; TACTILE_TAXELS], RecordingError> {
    let bytes = decode_square_image(TOPIC_PRESSURE, data, "32FC1", TACTILE_SIDE, 4)?;
    let mut pressure = [0.0f32; TACTILE_TAXELS];
    for (out, b) in pressure.iter_mut().zip(bytes.chunks_exact(4)) {
        *out = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    }
    if pressure.iter().any(|v| !v.is_finite()) {
        return Err(schema_error(TOPIC_PRESSURE, "non-finite pressure value"));
    }
    Ok(pressure)
}

/// Decodes a `side` × `side` `mono8` image message into its pixel bytes.
pub(crate) fn decode_mono8(
    topic: &str,
    data: &[u8],
    side: usize,
) -> Result<Vec<u8>, RecordingError> {
    decode_square_image(topic, data, "mono8", side, 1)
}

/// The pixel bytes of a `side` × `side` RawImage of `encoding` (`pixel` bytes a pixel), row
/// after row without the rows' padding (a `step` beyond the row), after checking the
/// declared size and that the data holds every row.
fn decode_square_image(
    topic: &str,
    data: &[u8],
    encoding: &str,
    side: usize,
    pixel: usize,
) -> Result<Vec<u8>, RecordingError> {
    let image = decode_raw_image(topic, data)?;
    let row = side * pixel;
    if image.encoding != encoding
        || image.width as usize != side
        || image.height as usize != side
        || (image.step as usize) < row
    {
        return Err(schema_error(
            topic,
            format!(
                "expected a {side}×{side} {encoding} image, found {}×{} {} with step {}",
                image.width, image.height, image.encoding, image.step
            ),
        ));
    }
    let bytes = image_bytes(topic, &image)?;
    let step = image.step as usize;
    if bytes.len() < step * (side - 1) + row {
        return Err(schema_error(
            topic,
            format!(
                "{} bytes do not hold {side} rows of step {step}",
                bytes.len()
            ),
        ));
    }
    Ok(bytes
        .chunks(step)
        .take(side)
        .flat_map(|r| &r[..row])
        .copied()
        .collect())
}

fn decode_raw_image(topic: &str, data: &[u8]) -> Result<RawImageJson, RecordingError> {
    serde_json::from_slice(data)
        .map_err(|e| schema_error(topic, format!("not a foxglove.RawImage: {e}")))
}

fn image_bytes(topic: &str, image: &RawImageJson) -> Result<Vec<u8>, RecordingError> {
    BASE64
        .decode(&image.data)
        .map_err(|e| schema_error(topic, format!("image data is not base64: {e}")))
}

/// Parses one JSON message of `topic`.
pub(crate) fn decode_json<T: for<'de> Deserialize<'de>>(
    topic: &str,
    data: &[u8],
) -> Result<T, RecordingError> {
    serde_json::from_slice(data).map_err(|e| schema_error(topic, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schema_texts_are_json() {
        for text in [
            RAW_IMAGE_JSON_SCHEMA,
            GLANCE_JSON_SCHEMA,
            WORLD_STEP_JSON_SCHEMA,
        ] {
            let value: serde_json::Value = serde_json::from_str(text).unwrap();
            assert_eq!(value["type"], "object");
        }
    }

    #[test]
    fn pressure_round_trips_bit_for_bit() {
        let mut pressure = [0.0f32; TACTILE_TAXELS];
        for (i, v) in pressure.iter_mut().enumerate() {
            *v = i as f32 / 7.0;
        }
        let json = serde_json::to_vec(&pressure_image(&pressure, 3 * TICK_NS)).unwrap();
        let back = decode_pressure(&json).unwrap();
        assert!(
            pressure
                .iter()
                .zip(&back)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }

    #[test]
    fn pressure_of_the_wrong_size_is_a_schema_error() {
        let mut image = pressure_image(&[0.0; TACTILE_TAXELS], 0);
        image.width = 8;
        let json = serde_json::to_vec(&image).unwrap();
        assert!(matches!(
            decode_pressure(&json),
            Err(RecordingError::Schema { .. })
        ));
    }

    #[test]
    fn padded_rows_decode_to_the_same_pixels() {
        let pixels: Vec<u8> = (0..9).collect();
        let mut image = mono8_image(&pixels, 3, 0);
        let padded: Vec<u8> = pixels
            .chunks(3)
            .flat_map(|r| [r[0], r[1], r[2], 255])
            .collect();
        image.step = 4;
        image.data = BASE64.encode(&padded[..11]); // the last row's padding may be absent
        let json = serde_json::to_vec(&image).unwrap();
        assert_eq!(decode_mono8("image", &json, 3).unwrap(), pixels);
    }
}
