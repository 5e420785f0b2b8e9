//! Bus payloads as JSON messages with a JSON Schema built from the bus's own layout tables
//! (`lightseek_bus::layout`): Foxglove plots any field without setup, and replay reads the
//! exact values back (integers as integers, doubles printed shortest-round-trip and parsed
//! with `float_roundtrip`, so every f64 comes back with the same bits).

use lightseek_bus::layout::PayloadLayout;
use lightseek_bus::{
    Battery, CommandFlags, EscTelemetry, GroundTruth, Health, LightFlags, LightSample, ManualCommand, ModeRequest,
    ModeState, TelemetryFlags, Topic, WheelCommand, WheelState, WheelStateFlags,
};
use serde_json::{Map, Value};

/// A recorded message could not be turned back into its payload.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    /// The message is not valid JSON.
    #[error("not JSON: {0}")]
    Json(String),
    /// A field is missing or has the wrong type or range.
    #[error("field `{field}` of {type_name}: missing or not a {expected}")]
    Field {
        /// The payload type.
        type_name: &'static str,
        /// The field.
        field: &'static str,
        /// What it must be.
        expected: &'static str,
    },
}

/// One field's JSON form.
pub trait FieldJson: Sized {
    /// What the JSON must be, for error messages.
    const EXPECTED: &'static str;
    /// The value as JSON.
    fn to_json(&self) -> Value;
    /// The value back from JSON; `None` if the type or range is wrong.
    fn from_json(v: &Value) -> Option<Self>;
    /// The same JSON as [`FieldJson::to_json`], written straight into `out` (the recorder's
    /// path: no `Value` tree, no allocation once `out` has grown).
    fn write_json(&self, out: &mut Vec<u8>);
}

/// Serializes a scalar into `out` (writing to a `Vec` cannot fail).
fn put<T: serde::Serialize + ?Sized>(out: &mut Vec<u8>, v: &T) {
    serde_json::to_writer(&mut *out, v).unwrap_or(());
}

impl FieldJson for u64 {
    const EXPECTED: &'static str = "u64";
    fn write_json(&self, out: &mut Vec<u8>) {
        put(out, self);
    }
    fn to_json(&self) -> Value {
        Value::from(*self)
    }
    fn from_json(v: &Value) -> Option<Self> {
        v.as_u64()
    }
}

impl FieldJson for u32 {
    const EXPECTED: &'static str = "u32";
    fn write_json(&self, out: &mut Vec<u8>) {
        put(out, self);
    }
    fn to_json(&self) -> Value {
        Value::from(*self)
    }
    fn from_json(v: &Value) -> Option<Self> {
        v.as_u64().and_then(|x| u32::try_from(x).ok())
    }
}

impl FieldJson for i32 {
    const EXPECTED: &'static str = "i32";
    fn write_json(&self, out: &mut Vec<u8>) {
        put(out, self);
    }
    fn to_json(&self) -> Value {
        Value::from(*self)
    }
    fn from_json(v: &Value) -> Option<Self> {
        v.as_i64().and_then(|x| i32::try_from(x).ok())
    }
}

/// Doubles: finite values as JSON numbers; NaN and the infinities (JSON has none) as the
/// strings `"NaN"`, `"inf"`, `"-inf"` so nothing is lost.
impl FieldJson for f64 {
    const EXPECTED: &'static str = "f64";
    fn write_json(&self, out: &mut Vec<u8>) {
        if self.is_finite() {
            put(out, self);
        } else if self.is_nan() {
            out.extend_from_slice(b"\"NaN\"");
        } else if *self > 0.0 {
            out.extend_from_slice(b"\"inf\"");
        } else {
            out.extend_from_slice(b"\"-inf\"");
        }
    }
    fn to_json(&self) -> Value {
        if self.is_finite() {
            serde_json::Number::from_f64(*self).map_or(Value::Null, Value::Number)
        } else if self.is_nan() {
            Value::from("NaN")
        } else if *self > 0.0 {
            Value::from("inf")
        } else {
            Value::from("-inf")
        }
    }
    fn from_json(v: &Value) -> Option<Self> {
        match v {
            Value::Number(n) => n.as_f64(),
            Value::String(s) => match s.as_str() {
                "NaN" => Some(f64::NAN),
                "inf" => Some(f64::INFINITY),
                "-inf" => Some(f64::NEG_INFINITY),
                _ => None,
            },
            _ => None,
        }
    }
}

impl<const N: usize> FieldJson for [u64; N] {
    const EXPECTED: &'static str = "array of u64";
    fn write_json(&self, out: &mut Vec<u8>) {
        out.push(b'[');
        for (i, x) in self.iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            put(out, x);
        }
        out.push(b']');
    }
    fn to_json(&self) -> Value {
        Value::Array(self.iter().map(|x| Value::from(*x)).collect())
    }
    fn from_json(v: &Value) -> Option<Self> {
        let a = v.as_array()?;
        let mut out = [0; N];
        if a.len() != N {
            return None;
        }
        for (slot, x) in out.iter_mut().zip(a) {
            *slot = x.as_u64()?;
        }
        Some(out)
    }
}

macro_rules! flags_json {
    ($($ty:ty),*) => {$(
        impl FieldJson for $ty {
            const EXPECTED: &'static str = "u32 flag word";
            fn to_json(&self) -> Value {
                Value::from(self.bits())
            }
            fn from_json(v: &Value) -> Option<Self> {
                u32::from_json(v).map(<$ty>::from_bits_retain)
            }
            fn write_json(&self, out: &mut Vec<u8>) {
                put(out, &self.bits());
            }
        }
    )*};
}
flags_json!(LightFlags, CommandFlags, WheelStateFlags, TelemetryFlags);

impl FieldJson for bool {
    const EXPECTED: &'static str = "bool";
    fn to_json(&self) -> Value {
        Value::Bool(*self)
    }
    fn from_json(v: &Value) -> Option<Self> {
        v.as_bool()
    }
    fn write_json(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(if *self { b"true" } else { b"false" });
    }
}

/// Writes one JSON object field by field into a buffer (names are plain identifiers: no
/// escaping needed).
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
    pub fn field<T: FieldJson>(&mut self, name: &str, value: &T) -> &mut Self {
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

/// A bus payload the recorder writes: its layout (the schema) and its JSON form.
pub trait Recorded: Topic {
    /// The bus's layout table for the type.
    const LAYOUT: PayloadLayout;
    /// The struct's fields in the order `to_json` writes them (a test checks them against
    /// the layout table, so the schema cannot drift from the code).
    const FIELDS: &'static [&'static str];
    /// The payload as a JSON object.
    fn to_json(&self) -> Value;
    /// The payload back from a JSON object.
    fn from_json(v: &Value) -> Result<Self, DecodeError>;
    /// The payload as [`Recorded::to_json`]'s object, written into `out` (cleared first).
    fn write_json(&self, out: &mut Vec<u8>);

    /// The payload back from a recorded message's bytes.
    fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let v: Value = serde_json::from_slice(bytes).map_err(|e| DecodeError::Json(e.to_string()))?;
        Self::from_json(&v)
    }
}

macro_rules! recorded {
    ($ty:ident { $($field:ident),* $(,)? }) => {
        impl Recorded for $ty {
            const LAYOUT: PayloadLayout = $ty::LAYOUT;
            const FIELDS: &'static [&'static str] = &[$(stringify!($field)),*];
            fn to_json(&self) -> Value {
                let mut m = Map::new();
                $( m.insert(stringify!($field).to_owned(), FieldJson::to_json(&self.$field)); )*
                Value::Object(m)
            }
            fn write_json(&self, out: &mut Vec<u8>) {
                let mut w = ObjectWriter::new(out);
                $( w.field(stringify!($field), &self.$field); )*
                w.finish();
            }
            fn from_json(v: &Value) -> Result<Self, DecodeError> {
                let mut out = $ty::zeroed();
                $(
                    out.$field = v.get(stringify!($field)).and_then(FieldJson::from_json).ok_or(DecodeError::Field {
                        type_name: $ty::TYPE_NAME,
                        field: stringify!($field),
                        expected: field_expected(&out.$field),
                    })?;
                )*
                Ok(out)
            }
        }
    };
}

fn field_expected<T: FieldJson>(_: &T) -> &'static str {
    T::EXPECTED
}

recorded!(ModeState {
    seq,
    t_ns,
    mode,
    cause,
    t_mode_ns,
    request_id,
    request_action,
    request_result,
    request_source,
    manual_source,
    manual_linear_mps,
    manual_angular_radps,
    manual_accepted,
    manual_refused,
    manual_clamped,
    deadman_stops,
    requests
});
recorded!(ModeRequest { seq, t_ns, request_id, action, source });
recorded!(ManualCommand { seq, t_ns, linear_mps, angular_radps, source, _pad });
recorded!(Battery { seq, t_ns, voltage_v, charge_percent });
recorded!(LightSample { seq, t_read_ns, device_seq, device_ms, value, flags, _pad, t_publish_ns });
recorded!(WheelCommand {
    seq,
    t_ns,
    t_sample_ns,
    t_tick_ns,
    left_radps,
    right_radps,
    linear_mps,
    angular_radps,
    flags,
    _pad
});
recorded!(WheelState {
    seq,
    t_ns,
    left_ticks,
    right_ticks,
    left_radps,
    right_radps,
    flags,
    _pad,
    t_cmd_written_ns,
    cmd_seq_applied
});
recorded!(EscTelemetry {
    seq,
    t_ns,
    tick,
    t_sample_ns,
    f,
    fx,
    fy,
    a_x,
    a_y,
    grad_x,
    grad_y,
    j_x,
    j_y,
    ux_mps,
    uy_mps,
    theta_rad,
    overruns,
    filter_resets,
    flags,
    tick_cost_ns,
    t0_ns,
    light_seq,
    wheel_seq,
    light_count,
    _pad,
    t_tick_ns
});
recorded!(Health { seq, t_ns, process, state, fault, _pad, counters });
recorded!(GroundTruth {
    seq,
    t_ns,
    t_s,
    x_m,
    y_m,
    theta_rad,
    src_x_m,
    src_y_m,
    light,
    cmd_v_mps,
    cmd_w_radps,
    wheel_l_radps,
    wheel_r_radps,
    motor_zeroed,
    _pad
});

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

    fn names(l: &PayloadLayout) -> Vec<&'static str> {
        l.fields.iter().map(|f| f.name).collect()
    }

    #[test]
    fn fields_are_the_layout_tables() {
        assert_eq!(LightSample::FIELDS, names(&LightSample::LAYOUT));
        assert_eq!(WheelCommand::FIELDS, names(&WheelCommand::LAYOUT));
        assert_eq!(WheelState::FIELDS, names(&WheelState::LAYOUT));
        assert_eq!(EscTelemetry::FIELDS, names(&EscTelemetry::LAYOUT));
        assert_eq!(Health::FIELDS, names(&Health::LAYOUT));
        assert_eq!(GroundTruth::FIELDS, names(&GroundTruth::LAYOUT));
    }

    #[test]
    fn doubles_round_trip_to_the_bit() {
        let mut t = EscTelemetry::zeroed();
        (t.seq, t.tick, t.f, t.a_x, t.grad_y, t.theta_rad) = (7, 9, 0.1 + 0.2, 1e-300, -f64::MIN_POSITIVE, f64::NAN);
        t.j_x = f64::INFINITY;
        t.flags = TelemetryFlags::from_bits_retain(0x8000_0011);
        let bytes = serde_json::to_vec(&t.to_json()).unwrap();
        let back = EscTelemetry::decode(&bytes).unwrap();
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
            let back = LightSample::decode(&serde_json::to_vec(&s.to_json()).unwrap()).unwrap();
            assert_eq!(back.value.to_bits(), x.to_bits(), "{x:e}");
            x *= 1.618_033_988_749_895;
        }
    }

    #[test]
    fn written_json_is_the_value_tree() {
        let mut t = EscTelemetry::zeroed();
        (t.seq, t.tick, t.f, t.a_x, t.grad_y, t.theta_rad) = (7, 9, 0.1 + 0.2, 1e-300, -f64::MIN_POSITIVE, f64::NAN);
        (t.j_x, t.j_y, t.ux_mps) = (f64::INFINITY, f64::NEG_INFINITY, 1.0);
        t.flags = TelemetryFlags::from_bits_retain(0x8000_0011);
        let mut h = Health::zeroed();
        h.counters[3] = u64::MAX;
        let mut buf = Vec::new();
        t.write_json(&mut buf);
        assert_eq!(serde_json::from_slice::<Value>(&buf).unwrap(), t.to_json());
        h.write_json(&mut buf);
        assert_eq!(serde_json::from_slice::<Value>(&buf).unwrap(), h.to_json());
        let mut w = ObjectWriter::new(&mut buf);
        w.field("x", &1.5_f64).field("stale", &true);
        w.finish();
        assert_eq!(buf, br#"{"x":1.5,"stale":true}"#);
    }

    #[test]
    fn bad_fields_name_the_field() {
        let err = WheelState::decode(br#"{"seq": 1}"#).unwrap_err();
        assert_eq!(err.to_string(), "field `t_ns` of lightseek::WheelState: missing or not a u64");
        let err = WheelState::decode(b"{not json").unwrap_err();
        assert!(matches!(err, DecodeError::Json(_)));
        let mut w = WheelState::zeroed().to_json();
        w["left_ticks"] = Value::from(1_u64 << 40);
        assert!(WheelState::from_json(&w).unwrap_err().to_string().contains("`left_ticks`"));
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
}
