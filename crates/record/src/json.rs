//! Bus payloads as JSON messages with a JSON Schema built from the bus's own layout tables
//! (`lightseek_bus::layout`): Foxglove plots any field without setup, and replay reads the
//! exact values back. The JSON is the payloads' own serde form (`lightseek-msg`, feature
//! `serde`): every field in declaration order under its name, integers as integers, flag
//! words as their `u32`, doubles printed shortest-round-trip (parsed with `float_roundtrip`,
//! so every f64 comes back with the same bits) and NaN and the infinities as the strings
//! `"NaN"`, `"inf"`, `"-inf"`.

use lightseek_bus::layout::PayloadLayout;
use lightseek_bus::{
    Battery, EscTelemetry, GroundTruth, Health, LightSample, ManualCommand, ModeRequest, ModeState, Topic,
    WheelCommand, WheelState,
};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

/// A recorded message could not be turned back into its payload: not JSON, or a field
/// missing or of the wrong type or range (the message names the field).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{type_name}: {message}")]
pub struct DecodeError {
    /// The payload type.
    pub type_name: &'static str,
    /// serde_json's description, with the field and position.
    pub message: String,
}

/// A value of a derived (plot) channel, written the way the payloads write theirs.
pub trait PlotValue {
    /// Writes the value's JSON into `out`.
    fn write_json(&self, out: &mut Vec<u8>);
}

/// Doubles as the payloads write them: non-finite ones as `"NaN"`, `"inf"`, `"-inf"`.
impl PlotValue for f64 {
    fn write_json(&self, out: &mut Vec<u8>) {
        lightseek_msg::field::wire::serialize(self, &mut serde_json::Serializer::new(&mut *out)).unwrap_or(());
    }
}

impl PlotValue for bool {
    fn write_json(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(if *self { b"true" } else { b"false" });
    }
}

/// Writes one JSON object field by field into a buffer (names are plain identifiers: no
/// escaping needed): the recorder's derived channels.
pub struct ObjectWriter<'a> {
    out: &'a mut Vec<u8>,
    first: bool,
}

impl<'a> ObjectWriter<'a> {
    /// Clears `out` and opens the object.
    pub fn new(out: &'a mut Vec<u8>) -> Self {
        out.clear();
        out.push(b'{');
        ObjectWriter { out, first: true }
    }

    /// Adds `"name":value`.
    pub fn field<T: PlotValue>(&mut self, name: &str, value: &T) -> &mut Self {
        if !self.first {
            self.out.push(b',');
        }
        self.first = false;
        self.out.push(b'"');
        self.out.extend_from_slice(name.as_bytes());
        self.out.extend_from_slice(b"\":");
        value.write_json(self.out);
        self
    }

    /// Closes the object.
    pub fn finish(&mut self) {
        self.out.push(b'}');
    }
}

/// A bus payload the recorder writes: its layout (the schema) and its JSON form (serde).
pub trait Recorded: Topic + Serialize + DeserializeOwned {
    /// The bus's layout table for the type.
    const LAYOUT: PayloadLayout;

    /// The payload's JSON object, written into `out` (cleared first; no allocation once `out`
    /// has grown).
    fn write_json(&self, out: &mut Vec<u8>) {
        out.clear();
        serde_json::to_writer(&mut *out, self).unwrap_or(());
    }

    /// The payload back from a recorded message's bytes.
    fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        serde_json::from_slice(bytes)
            .map_err(|e| DecodeError { type_name: Self::LAYOUT.type_name, message: e.to_string() })
    }
}

macro_rules! recorded {
    ($($ty:ident),* $(,)?) => {$(
        impl Recorded for $ty {
            const LAYOUT: PayloadLayout = $ty::LAYOUT;
        }
    )*};
}

recorded!(
    ModeState,
    ModeRequest,
    ManualCommand,
    Battery,
    LightSample,
    WheelCommand,
    WheelState,
    EscTelemetry,
    Health,
    GroundTruth
);

/// The JSON Schema of a payload, from its layout table: every field with its JSON type and
/// its unit and C type as description.
pub fn schema(layout: &PayloadLayout) -> Value {
    let mut props = Map::new();
    for f in layout.fields {
        let kind = if f.c_type == "double" {
            serde_json::json!({ "type": ["number", "string"] })
        } else if f.c_type.ends_with(']') {
            serde_json::json!({ "type": "array", "items": { "type": "integer" } })
        } else {
            serde_json::json!({ "type": "integer" })
        };
        let mut kind = kind;
        if let Value::Object(o) = &mut kind {
            o.insert("description".into(), Value::from(format!("{} ({}, offset {})", f.unit, f.c_type, f.offset)));
        }
        props.insert(f.name.to_owned(), kind);
    }
    let required: Vec<Value> = layout.fields.iter().map(|f| Value::from(f.name)).collect();
    serde_json::json!({
        "title": layout.type_name,
        "type": "object",
        "properties": props,
        "required": required,
    })
}

/// Every payload the recorder knows, for the layout fingerprint (docs/bus.md's order, ground
/// truth last). The operating modes' payloads (`ModeState`, `ModeRequest`, `ManualCommand`)
/// and `Battery` are recorded but left out: replay reads none of them, and files from before the modes keep
/// their fingerprint, so they stay readable.
pub const RECORDED_LAYOUTS: [&PayloadLayout; 6] = [
    &LightSample::LAYOUT,
    &WheelCommand::LAYOUT,
    &WheelState::LAYOUT,
    &EscTelemetry::LAYOUT,
    &Health::LAYOUT,
    &GroundTruth::LAYOUT,
];

/// A short fingerprint of the bus layout this build speaks: FNV-1a over every type name,
/// size and field row. A recording keeps it; replay refuses a file whose fingerprint differs.
pub fn layout_fingerprint() -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |s: &str| {
        for b in s.bytes().chain(std::iter::once(0)) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for l in RECORDED_LAYOUTS {
        eat(l.type_name);
        eat(&l.size.to_string());
        for f in l.fields {
            eat(&format!("{}:{}:{}:{}", f.name, f.offset, f.size, f.c_type));
        }
    }
    format!("{h:016x}")
}

/// `Type=size` for every payload, e.g. `EscTelemetry=192`: what the error for another layout
/// shows, so the reader sees which payload changed.
pub fn layout_sizes() -> String {
    RECORDED_LAYOUTS
        .iter()
        .map(|l| format!("{}={}", l.type_name.trim_start_matches("lightseek::"), l.size))
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use lightseek_bus::TelemetryFlags;

    fn json<T: Recorded>(value: &T) -> Vec<u8> {
        let mut out = Vec::new();
        value.write_json(&mut out);
        out
    }

    #[test]
    fn doubles_round_trip_to_the_bit() {
        let mut t = EscTelemetry::zeroed();
        (t.seq, t.tick, t.f, t.a_x, t.grad_y, t.theta_rad) = (7, 9, 0.1 + 0.2, 1e-300, -f64::MIN_POSITIVE, f64::NAN);
        t.j_x = f64::INFINITY;
        t.flags = TelemetryFlags::from_bits_retain(0x8000_0011);
        let back = EscTelemetry::decode(&json(&t)).unwrap();
        for (a, b) in [(t.f, back.f), (t.a_x, back.a_x), (t.grad_y, back.grad_y), (t.j_x, back.j_x)] {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        assert!(back.theta_rad.is_nan());
        assert_eq!((back.seq, back.tick, back.flags.bits()), (7, 9, 0x8000_0011));
        // Every f64 in a sweep of magnitudes.
        let mut x = 1.234_567_890_123_456_7e-12_f64;
        while x < 1e12 {
            let mut s = LightSample::zeroed();
            s.value = x;
            let back = LightSample::decode(&json(&s)).unwrap();
            assert_eq!(back.value.to_bits(), x.to_bits(), "{x:e}");
            x *= 1.618_033_988_749_895;
        }
    }

    /// The JSON the recorder wrote before serde (one hand-mapped field after another), byte
    /// for byte: recordings keep their form.
    #[test]
    fn written_json_is_the_recorded_form() {
        let mut s = LightSample::zeroed();
        (s.seq, s.t_read_ns, s.device_seq, s.device_ms, s.value, s.t_publish_ns) = (1, 2, 3, 4, 0.1, 5);
        s.flags = lightseek_bus::LightFlags::from_bits_retain(0x8000_0003);
        assert_eq!(
            String::from_utf8(json(&s)).unwrap(),
            r#"{"seq":1,"t_read_ns":2,"device_seq":3,"device_ms":4,"value":0.1,"flags":2147483651,"_pad":0,"t_publish_ns":5}"#
        );
        let mut w = WheelState::zeroed();
        (w.left_ticks, w.right_ticks, w.left_radps, w.right_radps) = (-7, 2_000_000_000, -1.5, f64::NEG_INFINITY);
        assert_eq!(
            String::from_utf8(json(&w)).unwrap(),
            r#"{"seq":0,"t_ns":0,"left_ticks":-7,"right_ticks":2000000000,"left_radps":-1.5,"right_radps":"-inf","flags":0,"_pad":0,"t_cmd_written_ns":0,"cmd_seq_applied":0}"#
        );
        let mut h = Health::zeroed();
        h.counters[3] = u64::MAX;
        (h.process, h.state) = (2, 3);
        assert_eq!(
            String::from_utf8(json(&h)).unwrap(),
            r#"{"seq":0,"t_ns":0,"process":2,"state":3,"fault":0,"_pad":0,"counters":[0,0,0,18446744073709551615,0,0,0,0]}"#
        );
        let mut t = EscTelemetry::zeroed();
        (t.f, t.theta_rad, t.j_x, t.ux_mps) = (1e-300, f64::NAN, f64::INFINITY, 1.0);
        let text = String::from_utf8(json(&t)).unwrap();
        assert!(text.contains(r#","f":1e-300,"#) && text.contains(r#""theta_rad":"NaN""#), "{text}");
        assert!(text.contains(r#""j_x":"inf""#) && text.contains(r#""ux_mps":1.0,"#), "{text}");
        let mut buf = Vec::new();
        let mut o = ObjectWriter::new(&mut buf);
        o.field("x", &1.5_f64).field("stale", &true).field("n", &f64::NAN);
        o.finish();
        assert_eq!(buf, br#"{"x":1.5,"stale":true,"n":"NaN"}"#);
    }

    #[test]
    fn every_field_is_written_under_its_layout_name_in_order() {
        fn names<T: Recorded>(value: &T) -> (Vec<String>, Vec<&'static str>) {
            let v: Value = serde_json::from_slice(&json(value)).unwrap();
            let keys = v.as_object().unwrap().keys().cloned().collect();
            (keys, T::LAYOUT.fields.iter().map(|f| f.name).collect())
        }
        let mut pairs = vec![
            names(&LightSample::zeroed()),
            names(&WheelCommand::zeroed()),
            names(&WheelState::zeroed()),
            names(&EscTelemetry::zeroed()),
            names(&Health::zeroed()),
            names(&GroundTruth::zeroed()),
            names(&ModeState::zeroed()),
            names(&ModeRequest::zeroed()),
            names(&ManualCommand::zeroed()),
            names(&Battery::zeroed()),
        ];
        for (mut keys, layout) in pairs.drain(..) {
            let mut sorted = layout.clone();
            sorted.sort_unstable();
            keys.sort_unstable();
            assert_eq!(keys, sorted);
        }
        let text = String::from_utf8(json(&ModeRequest::zeroed())).unwrap();
        assert_eq!(text, r#"{"seq":0,"t_ns":0,"request_id":0,"action":0,"source":0}"#);
    }

    #[test]
    fn bad_fields_name_the_field() {
        let err = WheelState::decode(br#"{"seq": 1}"#).unwrap_err();
        assert!(err.to_string().starts_with("lightseek::WheelState: missing field `t_ns`"), "{err}");
        assert!(WheelState::decode(b"{not json").is_err());
        let mut w: Value = serde_json::from_slice(&json(&WheelState::zeroed())).unwrap();
        w["left_ticks"] = Value::from(1_u64 << 40);
        let err = WheelState::decode(&serde_json::to_vec(&w).unwrap()).unwrap_err();
        assert!(err.to_string().contains("1099511627776"), "{err}");
        w["left_ticks"] = Value::from(1);
        w["left_radps"] = Value::from("fast");
        let err = WheelState::decode(&serde_json::to_vec(&w).unwrap()).unwrap_err();
        assert!(err.to_string().contains("\"fast\""), "{err}");
    }

    #[test]
    fn schema_lists_every_field_with_its_json_type() {
        let s = schema(&Health::LAYOUT);
        assert_eq!(s["title"], "lightseek::Health");
        assert_eq!(s["properties"]["counters"]["type"], "array");
        assert_eq!(s["properties"]["seq"]["type"], "integer");
        assert_eq!(s["required"].as_array().map(Vec::len), Some(7));
        assert_eq!(layout_fingerprint().len(), 16);
        assert!(layout_sizes().contains("EscTelemetry=192"));
    }

    /// A recording made before the payloads' serde form (the committed replay fixture): each
    /// payload message decodes and writes back to the same bytes, and each channel's schema is
    /// the one this build's layout tables give.
    #[test]
    fn an_older_recording_writes_back_byte_for_byte() {
        use crate::topics;
        fn again<T: Recorded>(data: &[u8]) -> (Vec<u8>, Value) {
            (json(&T::decode(data).unwrap()), schema(&T::LAYOUT))
        }
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../cli/tests/fixtures/demo-monotonic-2026-12-24.mcap");
        let bytes = std::fs::read(path).unwrap();
        let mut seen = std::collections::BTreeMap::<String, usize>::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            let topic = m.channel.topic.as_str();
            let (written, expected_schema) = match topic {
                topics::LIGHT => again::<LightSample>(&m.data),
                topics::WHEEL_CMD => again::<WheelCommand>(&m.data),
                topics::WHEEL_STATE => again::<WheelState>(&m.data),
                topics::TELEMETRY => again::<EscTelemetry>(&m.data),
                topics::GROUND_TRUTH => again::<GroundTruth>(&m.data),
                topics::MODE => again::<ModeState>(&m.data),
                topics::MODE_REQUEST => again::<ModeRequest>(&m.data),
                topics::MANUAL_CMD => again::<ManualCommand>(&m.data),
                topics::BATTERY => again::<Battery>(&m.data),
                t if t.starts_with("/bus/health/") => again::<Health>(&m.data),
                _ => continue,
            };
            assert_eq!(String::from_utf8_lossy(&written), String::from_utf8_lossy(&m.data), "{topic}");
            let recorded_schema: Value = serde_json::from_slice(&m.channel.schema.as_ref().unwrap().data).unwrap();
            assert_eq!(recorded_schema, expected_schema, "{topic} schema");
            *seen.entry(topic.to_owned()).or_default() += 1;
        }
        for topic in [topics::LIGHT, topics::WHEEL_CMD, topics::WHEEL_STATE, topics::TELEMETRY, topics::GROUND_TRUTH] {
            assert!(seen.get(topic).copied().unwrap_or(0) > 10, "{topic}: {seen:?}");
        }
    }
}
